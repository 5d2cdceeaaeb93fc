#pragma once
// The batched pair stage (pair_kernel.h), written once for every
// instruction set: each pair_kernel_<isa>.cpp includes this and instantiates
// it for its xsimd architecture.
//
// The listed pairs of a range of owners are taken a block at a time: a
// first pass over the block's positions finds the pairs in contact (the
// others forget their history at once), then the touching pairs go W at a
// time in list order (a batch may span owners). Each lane gathers its two
// spheres' packed records and the pair's history, the shared law runs on
// the lanes, and the results go back lane by lane in list order: the
// partner's share to its slot, the history beside the list entry, and the
// owner's force, torque and flags summed exactly as the scalar loop sums
// them.
#include <algorithm>
#include <bit>
#include <type_traits>

#include "solver/simd/lanes.h"
#include "solver/simd/pair_kernel.h"

namespace sp::simd {

// Lanes from the packed records and the pairs' histories. xsimd 8's
// generic gather takes each index and each element through memory (a store
// and a reload per element: 4-5x the loads), so the lanes are filled from
// plain index arrays instead: scalar loads into an aligned buffer, one
// vector load of it (RecordLoader), or, where four reals are one register
// (doubles on AVX2), whole Vec4 loads and a 4 x 4 transpose.
template <class Real, class Arch>
struct RecordLoader {
  using lane = xsimd::batch<Real, Arch>;
  static constexpr int W = int(lane::size);
  // The Vec4 at `offset` of each lane's record (position, velocity, spin or
  // centre), one component per lane batch.
  template <class Index>
  static void load(const Real* records, const Index* at, int offset, lane& x, lane& y, lane& z, lane& w) {
    alignas(64) Real buffer[4][W];
    for (int l = 0; l < W; ++l) {
      const Real* r = records + at[l] + offset;
      buffer[0][l] = r[0];
      buffer[1][l] = r[1];
      buffer[2][l] = r[2];
      buffer[3][l] = r[3];
    }
    x = lane::load_aligned(buffer[0]);
    y = lane::load_aligned(buffer[1]);
    z = lane::load_aligned(buffer[2]);
    w = lane::load_aligned(buffer[3]);
  }
};

#if XSIMD_WITH_AVX2
template <>
struct RecordLoader<double, xsimd::avx2> {
  using lane = xsimd::batch<double, xsimd::avx2>;
  template <class Index>
  static void load(const double* records, const Index* at, int offset, lane& x, lane& y, lane& z, lane& w) {
    const __m256d r0 = _mm256_loadu_pd(records + at[0] + offset), r1 = _mm256_loadu_pd(records + at[1] + offset);
    const __m256d r2 = _mm256_loadu_pd(records + at[2] + offset), r3 = _mm256_loadu_pd(records + at[3] + offset);
    const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);  // x0 x1 z0 z1, y0 y1 w0 w1
    const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
    x = _mm256_permute2f128_pd(t0, t2, 0x20);
    y = _mm256_permute2f128_pd(t1, t3, 0x20);
    z = _mm256_permute2f128_pd(t0, t2, 0x31);
    w = _mm256_permute2f128_pd(t1, t3, 0x31);
  }
};
#endif

// The Vec3s base[at[0]], ..., base[at[count-1]] (the histories of a
// batch's pairs), one component per lane batch; spare lanes repeat the last.
template <class Real, class Arch>
void loadVec3s(const Vec3<Real>* base, const unsigned* at, int count, Vec3<xsimd::batch<Real, Arch>>& v) {
  using lane = xsimd::batch<Real, Arch>;
  constexpr int W = int(lane::size);
  alignas(64) Real buffer[3][W];
  for (int l = 0; l < W; ++l) {
    const Vec3<Real>& e = base[at[std::min(l, count - 1)]];
    buffer[0][l] = e.x;
    buffer[1][l] = e.y;
    buffer[2][l] = e.z;
  }
  v = Vec3<lane>(lane::load_aligned(buffer[0]), lane::load_aligned(buffer[1]), lane::load_aligned(buffer[2]));
}

template <class Real, class Arch>
long pairStageBatched(const PairStageArgs<Real>& a, int ownerBegin, int ownerEnd) {
  using Lanes = BatchLanes<Real, Arch>;
  using L = Law<Real, Lanes>;
  using lane = typename L::lane;
  using lane3 = typename L::lane3;
  using mask = typename L::lmask;
  using real3 = Vec3<Real>;
  constexpr int W = Lanes::kWidth;
  constexpr int kPrefetchBatches = 3;
  using Index = std::ptrdiff_t;  // a record's first real
  constexpr Index kStride = Index(sizeof(SphereState<Real>) / sizeof(Real));
  static_assert(sizeof(typename L::PairLaw) == sizeof(a.law), "the same PairLaw layout on lanes");
  const typename L::PairLaw law = std::bit_cast<typename L::PairLaw>(a.law);
  const Real* records = reinterpret_cast<const Real*>(a.state);
  const Real damping = a.damping, dt = a.dt;
  const bool history = a.history, rolling = a.rolling;

  const unsigned kBegin = a.listStart[ownerBegin], kEnd = a.listStart[ownerEnd];
  // The owner whose sums are open, and its sums (the scalar loop's f, t, pile, ratio).
  int current = ownerBegin;
  real3 f(Real(0)), t(Real(0));
  int pile = 0;
  Real ratio = 0;
  long contacts = 0;
  const auto closeOwner = [&]() {
    a.sphereForce[current] = f;
    a.sphereTorque[current] = t;
    a.touchesPile[current] = std::uint8_t(pile);
    a.overlapRatio[current] = ratio;
    f = real3(Real(0));
    t = real3(Real(0));
    pile = 0;
    ratio = 0;
    ++current;
  };
  using Loader = RecordLoader<Real, Arch>;
  // The pairs are taken a block at a time in two passes: the first finds
  // which listed pairs touch (positions only; a third of a dense pile's
  // listed pairs are within the skin but apart) and lets the others forget,
  // the second runs the law on the touching ones only, W at a time, in list
  // order.
  constexpr int kBlock = 256;
  unsigned touchingPairs[kBlock];
  for (unsigned b0 = kBegin; b0 < kEnd; b0 += unsigned(kBlock)) {
    const unsigned b1 = std::min(kEnd, b0 + unsigned(kBlock));
    int m = 0;
    for (unsigned k0 = b0; k0 < b1; k0 += unsigned(W)) {
      const int count = int(std::min<unsigned>(unsigned(W), b1 - k0));
      Index ownerAt[W], partnerAt[W];
      for (int l = 0; l < W; ++l) {
        const unsigned k = k0 + unsigned(std::min(l, count - 1));  // spare lanes repeat the last pair
        ownerAt[l] = Index(a.pairOwner[k]) * kStride;
        partnerAt[l] = Index(a.listPartner[k]) * kStride;
      }
      // Partner records and slots a few batches ahead (the second pass reads them too).
      for (int l = 0; l < W; ++l) {
        const unsigned ahead = k0 + unsigned(kPrefetchBatches * W + l);
        if (ahead < kEnd) {
          __builtin_prefetch(a.state + a.listPartner[ahead]);
          if constexpr (sizeof(SphereState<Real>) > 64) __builtin_prefetch(reinterpret_cast<const char*>(a.state + a.listPartner[ahead]) + 64);
          __builtin_prefetch(a.share + a.partnerSlot[ahead], 1);
        }
      }
      lane3 xi, xj;
      lane ri, rj;
      Loader::load(records, ownerAt, 0, xi.x, xi.y, xi.z, ri);
      Loader::load(records, partnerAt, 0, xj.x, xj.y, xj.z, rj);
      const lane3 d(xj.x - xi.x, xj.y - xi.y, xj.z - xi.z);
      const lane reach = ri + rj;
      const mask touching = !(L::dot(d, d) >= reach * reach);
      alignas(64) Real touchingLane[W];
      Lanes::select(touching, lane(Real(1)), lane(Real(0))).store_aligned(touchingLane);
      for (int l = 0; l < count; ++l) {
        const unsigned k = k0 + unsigned(l);
        if (touchingLane[l] > Real(0)) {
          touchingPairs[m++] = k;
          continue;
        }
        a.share[a.partnerSlot[k]].ratio = Real(0);
        if (history) {  // an open contact forgets its history
          forgetHistory(a.pairSpring[k]);
          forgetHistory(a.pairRolling[k]);
        }
      }
    }
    for (int q0 = 0; q0 < m; q0 += W) {
      const unsigned* pairs = touchingPairs + q0;
      const int count = std::min(W, m - q0);
      Index ownerAt[W], partnerAt[W];
      int ownerOf[W];
      for (int l = 0; l < W; ++l) {
        const unsigned k = pairs[std::min(l, count - 1)];
        ownerOf[l] = a.pairOwner[k];
        ownerAt[l] = Index(ownerOf[l]) * kStride;
        partnerAt[l] = Index(a.listPartner[k]) * kStride;
      }
      lane3 xi, xj, Xi, Xj, Vi, Vj, Wi, Wj;
      lane ri, rj, unused;
      Loader::load(records, ownerAt, 0, xi.x, xi.y, xi.z, ri);
      Loader::load(records, partnerAt, 0, xj.x, xj.y, xj.z, rj);
      const lane3 d(xj.x - xi.x, xj.y - xi.y, xj.z - xi.z);
      const lane reach = ri + rj;
      const lane dist = Lanes::sqrt(L::dot(d, d));
      const lane3 normal = L::ifElse(dist > lane(Real(0)), d / dist, lane3(lane(Real(0)), lane(Real(0)), lane(Real(1))));  // owner < partner
      const lane overlap = reach - dist;
      const lane3 c = xi + normal * (ri - Real(0.5) * overlap);
      Loader::load(records, ownerAt, 4, Vi.x, Vi.y, Vi.z, unused);
      Loader::load(records, ownerAt, 8, Wi.x, Wi.y, Wi.z, unused);
      Loader::load(records, ownerAt, 12, Xi.x, Xi.y, Xi.z, unused);
      Loader::load(records, partnerAt, 4, Vj.x, Vj.y, Vj.z, unused);
      Loader::load(records, partnerAt, 8, Wj.x, Wj.y, Wj.z, unused);
      Loader::load(records, partnerAt, 12, Xj.x, Xj.y, Xj.z, unused);
      const lane3 vci = Vi + L::cross(Wi, c - Xi);
      const lane3 vcj = Vj + L::cross(Wj, c - Xj);
      // Rows: the owner's force, torque and couple (0-8), the partner's (9-17),
      // the overlap ratio (18), the springs to keep (19-24).
      alignas(64) Real out[25][W];
      lane3 F, couple(lane(Real(0)));
      if (history) {
        typename L::ContactHistory h;
        loadVec3s<Real, Arch>(a.pairSpring, pairs, count, h.spring);
        loadVec3s<Real, Arch>(a.pairRolling, pairs, count, h.rollingSpring);
        const typename L::ContactResult r = L::contactWithHistory(law, damping, normal, overlap, vcj - vci, Wi - Wj, h, dt);
        F = r.force;
        couple = r.couple;
        r.history.spring.x.store_aligned(out[19]);
        r.history.spring.y.store_aligned(out[20]);
        r.history.spring.z.store_aligned(out[21]);
        r.history.rollingSpring.x.store_aligned(out[22]);
        r.history.rollingSpring.y.store_aligned(out[23]);
        r.history.rollingSpring.z.store_aligned(out[24]);
      } else {
        F = L::contactForce(law, damping, normal, overlap, vcj - vci);
      }
      const lane pairRatio = overlap / Lanes::min(ri, rj);
      const lane3 torque = L::cross(c - Xi, F);
      const lane3 Fj = F * lane(Real(-1));
      const lane3 torqueJ = L::cross(c - Xj, Fj);
      const lane3 coupleJ = couple * lane(Real(-1));
      const lane3* parts[6] = {&F, &torque, &couple, &Fj, &torqueJ, &coupleJ};
      for (int p = 0; p < 6; ++p) {
        parts[p]->x.store_aligned(out[3 * p]);
        parts[p]->y.store_aligned(out[3 * p + 1]);
        parts[p]->z.store_aligned(out[3 * p + 2]);
      }
      pairRatio.store_aligned(out[18]);
      for (int l = 0; l < count; ++l) {
        const unsigned k = pairs[l];
        while (current < ownerOf[l]) closeOwner();
        const auto v = [&](int row) { return real3(out[row][l], out[row + 1][l], out[row + 2][l]); };
        PartnerShare<Real>& share = a.share[a.partnerSlot[k]];
        share.force = v(9);
        share.torque = v(12);
        share.ratio = out[18][l];
        share.ownerPile = a.state[ownerOf[l]].centre.w != Real(0) ? 1 : 0;
        if (rolling) share.couple = v(15);
        if (history) {
          a.pairSpring[k] = v(19);
          a.pairRolling[k] = v(22);
        }
        f += v(0);
        t += v(3);
        if (rolling) t += v(6);
        pile |= a.state[a.listPartner[k]].centre.w != Real(0) ? 1 : 0;
        ratio = std::max(ratio, out[18][l]);
        ++contacts;
      }
    }
  }
  while (current < ownerEnd) closeOwner();
  return contacts;
}

}  // namespace sp::simd
