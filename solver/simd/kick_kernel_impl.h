#pragma once
// The batched kick (kick_kernel.h), written once for every instruction set:
// each pair_kernel_<isa>.cpp includes this and instantiates it for its
// xsimd architecture (built without FMA contraction, like the pair stage).
#include <array>
#include <cstdint>
#include <type_traits>
#include <xsimd/xsimd.hpp>

#include "solver/contact_law.h"
#include "solver/simd/kick_kernel.h"
#include "solver/simd/lanes.h"

namespace sp::simd {

#if XSIMD_WITH_AVX512BW
// W consecutive Vec3 entries (3 W reals, three registers) to and from one
// register per component, by permutes: lane l's component c is real 3 l + c
// of the run. Each component takes the reals it needs from the first two
// registers in one two-source permute and the rest from the third in a
// masked one; the store is the same read the other way. (The generic path
// goes through a buffer, and a vector load of W scalar stores waits for
// them to retire: the kick's gathers cost half its time on the dense pile.)
template <class Real>
struct Avx512Runs {
  static constexpr int W = 64 / int(sizeof(Real));
  using Index = std::conditional_t<sizeof(Real) == 8, std::int64_t, std::int32_t>;
  using Mask = std::conditional_t<sizeof(Real) == 8, __mmask8, __mmask16>;
  struct Table {
    std::array<Index, W> firstTwo, third;
    Mask fromThird;
  };
  // Runs of N = 3 (Vec3) or 4 (Vec4) reals an entry, N registers. Loads:
  // component c of lane l is real N l + c, taken from registers 0/1 by a
  // two-source permute, or past them from register 2 (or 2/3): the same
  // index modulo 2 W, the lane's bit set in the mask.
  static constexpr Table loadTable(int c, int N) {
    Table t{};
    unsigned bits = 0;
    for (int l = 0; l < W; ++l) {
      const int e = N * l + c;
      t.firstTwo[size_t(l)] = t.third[size_t(l)] = Index(e % (2 * W));
      if (e >= 2 * W) bits |= 1u << l;
    }
    t.fromThird = Mask(bits);
    return t;
  }
  // Stores: real j of register v is component c of lane l; x and y come
  // from a two-source permute of (x, y), z (and w) from z alone (of (z, w)),
  // lane l of the first or the second.
  static constexpr Table storeTable(int v, int N) {
    Table t{};
    unsigned bits = 0;
    for (int j = 0; j < W; ++j) {
      const int e = v * W + j, l = e / N, c = e % N;
      t.firstTwo[size_t(j)] = t.third[size_t(j)] = Index(l + (c % 2) * W);
      if (c >= 2) bits |= 1u << j;
    }
    t.fromThird = Mask(bits);
    return t;
  }
  static constexpr Table kLoad4[4] = {loadTable(0, 4), loadTable(1, 4), loadTable(2, 4), loadTable(3, 4)};
  static constexpr Table kStore4[4] = {storeTable(0, 4), storeTable(1, 4), storeTable(2, 4), storeTable(3, 4)};
  [[gnu::always_inline]] static __m512d pick4(__m512d a, __m512d b, __m512d c, __m512d d, const Table& t) {
    return _mm512_mask_blend_pd(t.fromThird, _mm512_permutex2var_pd(a, indices(t.firstTwo), b), _mm512_permutex2var_pd(c, indices(t.third), d));
  }
  [[gnu::always_inline]] static __m512 pick4(__m512 a, __m512 b, __m512 c, __m512 d, const Table& t) {
    return _mm512_mask_blend_ps(t.fromThird, _mm512_permutex2var_ps(a, indices(t.firstTwo), b), _mm512_permutex2var_ps(c, indices(t.third), d));
  }
  template <class Lane>
  [[gnu::always_inline]] static void load4(const Real* run, Lane& x, Lane& y, Lane& z, Lane& w) {
    const Lane p = Lane::load_unaligned(run), q = Lane::load_unaligned(run + W), r = Lane::load_unaligned(run + 2 * W),
               u = Lane::load_unaligned(run + 3 * W);
    x = Lane(pick4(p, q, r, u, kLoad4[0]));
    y = Lane(pick4(p, q, r, u, kLoad4[1]));
    z = Lane(pick4(p, q, r, u, kLoad4[2]));
    w = Lane(pick4(p, q, r, u, kLoad4[3]));
  }
  template <class Lane>
  [[gnu::always_inline]] static void store4(Real* run, const Lane& x, const Lane& y, const Lane& z, const Lane& w) {
    for (int v = 0; v < 4; ++v) Lane(pick4(x, y, z, w, kStore4[v])).store_unaligned(run + v * W);
  }
  static constexpr Table kLoad[3] = {loadTable(0, 3), loadTable(1, 3), loadTable(2, 3)};
  static constexpr Table kStore[3] = {storeTable(0, 3), storeTable(1, 3), storeTable(2, 3)};
  static __m512i indices(const std::array<Index, W>& i) { return _mm512_loadu_si512(i.data()); }
  [[gnu::always_inline]] static __m512d pick(__m512d a, __m512d b, __m512d c, const Table& t) {
    return _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(a, indices(t.firstTwo), b), t.fromThird, indices(t.third), c);
  }
  [[gnu::always_inline]] static __m512 pick(__m512 a, __m512 b, __m512 c, const Table& t) {
    return _mm512_mask_permutexvar_ps(_mm512_permutex2var_ps(a, indices(t.firstTwo), b), t.fromThird, indices(t.third), c);
  }
  template <class Lane>
  [[gnu::always_inline]] static void load(const Real* run, Lane& x, Lane& y, Lane& z) {
    const Lane p = Lane::load_unaligned(run), q = Lane::load_unaligned(run + W), r = Lane::load_unaligned(run + 2 * W);
    x = Lane(pick(p, q, r, kLoad[0]));
    y = Lane(pick(p, q, r, kLoad[1]));
    z = Lane(pick(p, q, r, kLoad[2]));
  }
  template <class Lane>
  [[gnu::always_inline]] static void store(Real* run, const Lane& x, const Lane& y, const Lane& z) {
    for (int v = 0; v < 3; ++v) Lane(pick(x, y, z, kStore[v])).store_unaligned(run + v * W);
  }
};
#endif

// Lanes from the grains' array entries (through an aligned buffer: the
// arrays are of Vec3, 12 or 24 bytes apart) and back. (Consecutive grains:
// on AVX-512, one run of memory by permutes.)
template <class Real, class Arch>
struct GrainEntries {
  using lane = xsimd::batch<Real, Arch>;
  using lane3 = Vec3<lane>;
  static constexpr int W = int(lane::size);
  bool runs = false;  // the batch's grains are g[0], g[0] + 1, ... (and the arrays are packed)
  static bool runsOf(const KickArgs<Real>& a) {
    return a.consecutive && sizeof(Vec3<Real>) == 3 * sizeof(Real) && sizeof(Vec4<Real>) == 4 * sizeof(Real);
  }
  lane3 gather3(const Vec3<Real>* v, const int* g) const {
#if XSIMD_WITH_AVX512BW
    if constexpr (std::is_same_v<Arch, xsimd::avx512bw>) {
      if (runs) {
        lane3 x;
        Avx512Runs<Real>::load(&v[g[0]].x, x.x, x.y, x.z);
        return x;
      }
    }
#endif
    alignas(64) Real b[3][W];
    for (int l = 0; l < W; ++l) {
      b[0][l] = v[g[l]].x;
      b[1][l] = v[g[l]].y;
      b[2][l] = v[g[l]].z;
    }
    return lane3(lane::load_aligned(b[0]), lane::load_aligned(b[1]), lane::load_aligned(b[2]));
  }
  lane gather1(const Real* v, const int* g) const {
    if (runs) return lane::load_unaligned(v + g[0]);
    alignas(64) Real b[W];
    for (int l = 0; l < W; ++l) b[l] = v[g[l]];
    return lane::load_aligned(b);
  }
  void scatter3(const lane3& x, Vec3<Real>* v, const int* g) const {
#if XSIMD_WITH_AVX512BW
    if constexpr (std::is_same_v<Arch, xsimd::avx512bw>) {
      if (runs) {
        Avx512Runs<Real>::store(&v[g[0]].x, x.x, x.y, x.z);
        return;
      }
    }
#endif
    alignas(64) Real b[3][W];
    x.x.store_aligned(b[0]);
    x.y.store_aligned(b[1]);
    x.z.store_aligned(b[2]);
    for (int l = 0; l < W; ++l) v[g[l]] = Vec3<Real>(b[0][l], b[1][l], b[2][l]);
  }
};

template <class Real, class Arch>
int kickBatched(const KickArgs<Real>& a, int begin, int end) {
  using Lanes = BatchLanes<Real, Arch>;
  using L = Law<Real, Lanes>;
  using lane = typename L::lane;
  using lane3 = typename L::lane3;
  using lane4 = typename L::lane4;
  using mask = typename L::lmask;
  constexpr int W = Lanes::kWidth;
  // half a step: the kick's, and integrateOrientation's halfDt
  const Real dt = a.dt, h = Real(0.5) * a.dt;
  int scalar = 0;
  [[maybe_unused]] const bool runs = GrainEntries<Real, Arch>::runsOf(a);
  const GrainEntries<Real, Arch> entries{runs};
  const auto gather3 = [&](const Vec3<Real>* v, const int* g) { return entries.gather3(v, g); };
  const auto scatter3 = [&](const lane3& x, Vec3<Real>* v, const int* g) { entries.scatter3(x, v, g); };
  int k = begin;
  for (; k + W <= end; k += W) {
    const int* g = a.grains + k;
    alignas(64) Real q[4][W];
    const lane mass = entries.gather1(a.mass, g);
    lane4 previous;
#if XSIMD_WITH_AVX512BW
    if constexpr (std::is_same_v<Arch, xsimd::avx512bw>) {
      if (runs) Avx512Runs<Real>::load4(&a.orientation[g[0]].x, previous.x, previous.y, previous.z, previous.w);
    }
#endif
    if (!runs || !std::is_same_v<Arch, xsimd::avx512bw>) {
      for (int l = 0; l < W; ++l) {
        const Vec4<Real>& o = a.orientation[g[l]];
        q[0][l] = o.x;
        q[1][l] = o.y;
        q[2][l] = o.z;
        q[3][l] = o.w;
      }
      previous = lane4(lane::load_aligned(q[0]), lane::load_aligned(q[1]), lane::load_aligned(q[2]), lane::load_aligned(q[3]));
    }
    const lane3 inverseInertia = gather3(a.inverseInertia, g);
    // (the scalar kick: vel += force * (h / mass), pos += vel * dt, L += torque * h)
    const lane3 force = gather3(a.force, g);
    const lane kickScale = lane(h) / mass;
    const lane3 velocity = gather3(a.velocity, g) + force * kickScale;
    const lane3 position = gather3(a.position, g) + velocity * lane(dt);
    const lane3 angularMomentum = gather3(a.angularMomentum, g) + gather3(a.torque, g) * lane(h);
    // angularVelocityFromMomentum for equal principal moments: L / I
    const mask isotropic = (inverseInertia.x == inverseInertia.y) && (inverseInertia.y == inverseInertia.z);
    const lane3 spin = angularMomentum * inverseInertia.x;
    // integrateOrientation's series path, then renormalise's near-unit one
    const lane x2 = L::dot(spin, spin) * lane(h * h);
    const lane4 turned = L::quaternionProduct(L::orientationIncrementSeries(spin, x2, h), previous);
    const lane norm2 = L::dot(turned, turned);
    const mask common = isotropic && (x2 > lane(Real(1e-24))) && (x2 < lane(Real(0.0025))) &&
                        (L::abs(norm2 - lane(Real(1))) < lane(Real(1e-6)));
    if (!xsimd::all(common)) {
      for (int l = 0; l < W; ++l) a.scalarKick(a.context, g[l]);
      scalar += W;
      continue;
    }
    const lane4 orientation = L::renormaliseNearUnit(turned, norm2);
    scatter3(velocity, a.velocity, g);
    scatter3(position, a.position, g);
    scatter3(angularMomentum, a.angularMomentum, g);
    bool orientationStored = false;
#if XSIMD_WITH_AVX512BW
    if constexpr (std::is_same_v<Arch, xsimd::avx512bw>) {
      if (runs) {
        Avx512Runs<Real>::store4(&a.orientation[g[0]].x, orientation.x, orientation.y, orientation.z, orientation.w);
        orientationStored = true;
      }
    }
#endif
    if (!orientationStored) {
      orientation.x.store_aligned(q[0]);
      orientation.y.store_aligned(q[1]);
      orientation.z.store_aligned(q[2]);
      orientation.w.store_aligned(q[3]);
      for (int l = 0; l < W; ++l) a.orientation[g[l]] = Vec4<Real>(q[0][l], q[1][l], q[2][l], q[3][l]);
    }
    // omega from the new orientation: L / I again for equal moments
    scatter3(angularMomentum * inverseInertia.x, a.angularVelocity, g);
  }
  for (; k < end; ++k, ++scalar) a.scalarKick(a.context, a.grains[k]);
  return scalar;
}

// Velocity-verlet's second half (closingKick in kick_kernel.h): the scalar
// integrate's formulas, a = force / mass, vel += a h, L += torque h, and
// omega = L / I for equal principal moments; a batch with a grain of
// unequal moments goes to the scalar closing kick.
template <class Real, class Arch>
int closingKickBatched(const KickArgs<Real>& a, int begin, int end) {
  using Lanes = BatchLanes<Real, Arch>;
  using L = Law<Real, Lanes>;
  using lane = typename L::lane;
  using lane3 = typename L::lane3;
  using mask = typename L::lmask;
  constexpr int W = Lanes::kWidth;
  const Real h = Real(0.5) * a.dt;
  const GrainEntries<Real, Arch> entries{GrainEntries<Real, Arch>::runsOf(a)};
  int scalar = 0;
  int k = begin;
  for (; k + W <= end; k += W) {
    const int* g = a.grains + k;
    const lane3 inverseInertia = entries.gather3(a.inverseInertia, g);
    const mask isotropic = (inverseInertia.x == inverseInertia.y) && (inverseInertia.y == inverseInertia.z);
    if (!xsimd::all(isotropic)) {
      for (int l = 0; l < W; ++l) a.scalarKick(a.context, g[l]);
      scalar += W;
      continue;
    }
    const lane3 acceleration = entries.gather3(a.force, g) / entries.gather1(a.mass, g);
    entries.scatter3(entries.gather3(a.velocity, g) + acceleration * lane(h), a.velocity, g);
    const lane3 angularMomentum = entries.gather3(a.angularMomentum, g) + entries.gather3(a.torque, g) * lane(h);
    entries.scatter3(angularMomentum, a.angularMomentum, g);
    entries.scatter3(angularMomentum * inverseInertia.x, a.angularVelocity, g);
  }
  for (; k < end; ++k, ++scalar) a.scalarKick(a.context, a.grains[k]);
  return scalar;
}

}  // namespace sp::simd
