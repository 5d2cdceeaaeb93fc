#pragma once
// The grain-grain pair stage of the CPU backend with Verlet lists, several
// listed pairs at a time in SIMD lanes (xsimd; the instruction set is chosen
// at run time: AVX-512, AVX2 or SSE2, whichever this CPU has and measured
// fastest; pair_kernel.cpp). It computes what
// CpuSolver's scalar pair loop computes, bit for bit: the law is the shared
// text (solver/shared/contact_law.glsl) on lanes, built without FMA
// contraction, and both spheres' sums are added in pair order, lane by lane
// (PairChunk says which order that is).
//
// Used when the run allows it (pairKernelFor): grains of one mass (one
// damping coefficient) and no sleeping sets; otherwise the scalar loop runs.
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "solver/contact_law.h"

namespace sp::simd {

/// Packed kinematics of one sphere, what the pair stage reads of both
/// spheres of a pair (CpuSolver::updateSpheres writes it). Aligned to a
/// cache line, so that a float record is one line and a double one two
/// (unaligned, three quarters of the float records straddled two lines).
template <class Real>
struct alignas(64) SphereState {
  Vec4<Real> position;  // centre, radius
  Vec4<Real> velocity;  // grain velocity, grain mass
  Vec4<Real> spin;      // grain angular velocity, 1 if asleep
  Vec4<Real> centre;    // grain centre, 1 if in the pile
};

/// What a sphere's contacts sum to: the force and torque (with the rolling
/// couples), the largest overlap / min radius of its contacts, and 1 if one
/// of them is the floor or a pile grain, else 0: two rows of four reals
/// (force, ratio; torque, flag), which is also how one contact's side joins
/// the sums (SumRows) and how a spilled partner side is kept (PairChunk).
template <class Real>
struct alignas(8 * sizeof(Real)) ContactSums {
  Vec3<Real> force;
  Real overlapRatio;
  Vec3<Real> torque;
  Real touchesPile;  // 0 or 1
};

/// GCC vectors of Bytes bytes (the attribute needs a concrete type).
template <class Real, int Bytes>
struct VectorOf;
template <>
struct VectorOf<double, 16> {
  typedef double type __attribute__((vector_size(16)));
  typedef long long bits __attribute__((vector_size(16)));
};
template <>
struct VectorOf<double, 32> {
  typedef double type __attribute__((vector_size(32)));
  typedef long long bits __attribute__((vector_size(32)));
};
template <>
struct VectorOf<float, 16> {
  typedef float type __attribute__((vector_size(16)));
  typedef int bits __attribute__((vector_size(16)));
};

/// The one rule by which a contact's row of four reals (a force or torque
/// and its flag) joins a sum: x, y and z added, the fourth the larger of
/// the two (std::max(sum, row): the overlap ratio, and a 0/1 flag as an
/// or). A row is held as GCC vectors of Bytes bytes: 16 (SSE, every build)
/// or, for doubles in the AVX2 unit, 32. Every lane is the IEEE operation
/// the scalar sums did, so the sums are bit for bit those of adding
/// component by component. (Rows go by reference, never by value: a 32-byte
/// vector argument changes the ABI in the baseline build.)
template <class Real, int Bytes = 16>
struct SumRows {
  using part = typename VectorOf<Real, Bytes>::type;
  using bits = typename VectorOf<Real, Bytes>::bits;
  static constexpr int kLanes = Bytes / int(sizeof(Real)), kParts = 4 / kLanes;
  struct row {
    part p[kParts];
  };
  static_assert(sizeof(row) == 4 * sizeof(Real));
  [[gnu::always_inline]] static void load(row& r, const Real* from) {
    for (int i = 0; i < kParts; ++i) __builtin_memcpy(&r.p[i], from + i * kLanes, Bytes);
  }
  [[gnu::always_inline]] static void store(Real* to, const row& r) {
    for (int i = 0; i < kParts; ++i) __builtin_memcpy(to + i * kLanes, &r.p[i], Bytes);
  }
  [[gnu::always_inline]] static Real at(const row& r, int c) { return r.p[c / kLanes][c % kLanes]; }
  /// r = from where take, else r as it is (bitwise: a select, not a branch).
  [[gnu::always_inline]] static void select(row& r, bool take, const row& from) {
    using bit = std::conditional_t<sizeof(Real) == 8, long long, int>;
    const bits mask = bits{} - bit(take);
    for (int i = 0; i < kParts; ++i) r.p[i] = (part)(((bits)from.p[i] & mask) | ((bits)r.p[i] & ~mask));
  }
  [[gnu::always_inline]] static void add(row& sum, const row& x) {
    for (int i = 0; i + 1 < kParts; ++i) sum.p[i] += x.p[i];
    part& s = sum.p[kParts - 1];
    const part& v = x.p[kParts - 1];
    const part added = s + v;
    const part larger = s < v ? v : s;
    // (added x, y, z with larger w: for four floats in two shuffles, which
    // SSE2 has as two SHUFPS; GCC made seven instructions of the one-step form)
    if constexpr (kLanes == 2) {
      s = __builtin_shuffle(added, larger, bits{0, 3});
    } else if constexpr (sizeof(Real) == 4) {
      const part wz = __builtin_shuffle(larger, added, bits{3, 3, 6, 6});  // (larger w, larger w, added z, added z)
      s = __builtin_shuffle(added, wz, bits{0, 1, 6, 4});
    } else {
      s = __builtin_shuffle(added, larger, bits{0, 1, 2, 7});
    }
  }
};

/// A contact's history vector padded to four reals (the padding stays +0),
/// so that the batched stage loads and stores it as one aligned vector.
template <class Real>
struct alignas(4 * sizeof(Real)) HistoryVector {
  Vec3<Real> v;
  Real padding = 0;
};

/// Sets a history vector to +0 (an open contact forgets it). Most open
/// slots are +0 already: testing first leaves their cache lines clean
/// instead of rewriting every one of them every step (the floor's, the
/// funnel's and the gate's slot of every sphere). Compares the bits, so a
/// -0 is still rewritten and the result is the same as the plain store.
template <class Real>
inline void forgetHistory(Vec3<Real>& v) {
  static constexpr Vec3<Real> kZero{};
  if (std::memcmp(&v, &kZero, sizeof v) != 0) v = kZero;
}

template <class Real>
inline void forgetHistory(HistoryVector<Real>& h) {
  forgetHistory(h.v);
}

template <class Real>
struct PairStageArgs {
  const SphereState<Real>* state = nullptr;
  const unsigned* listStart = nullptr;  // CSR: the pairs of owner s are listStart[s] .. listStart[s+1]-1
  const int* listPartner = nullptr;
  const int* pairOwner = nullptr;  // pair -> its owner
  HistoryVector<Real>* pairSpring = nullptr;   // history (when history is set)
  HistoryVector<Real>* pairRolling = nullptr;  // (when rollingHistory is set; else it stays +0)
  std::uint8_t* pairHeld = nullptr;  // (with history) per pair: 0 when its histories are known to be +0
  ContactSums<Real>* sums = nullptr;  // every sphere's sums (those of the chunk's owners are written)
  typename Law<Real>::PairLaw law{};
  Real damping = 0;  // the grain-grain damping coefficient (grains of one mass)
  Real dt = 0;
  bool history = false;  // contactWithHistory (tangential springs, rolling); else contactForce
  bool rolling = false;  // add the rolling couples
  bool rollingHistory = false;  // a law keeps a rolling spring (epsd); without, every rolling spring stays +0
};

/// One chunk of owners for the pair stage, and what it leaves. Each
/// touching pair adds its two sides into the two spheres' sums (Newton's
/// third law, as LIGGGHTS does it), in pair order; a partner past the
/// chunk's last owner belongs to a later chunk, which may be running on
/// another thread, so its side is spilled instead, in pair order, and
/// joined after every chunk is done, chunk after chunk (joinSpills). The
/// chunks are fixed by their length alone, never by the thread count, so
/// each sum is added in one order: its own chunk's pairs in pair order,
/// then the earlier chunks' spills in chunk order (then the walls).
template <class Real>
struct PairChunk {
  int ownerBegin = 0, ownerEnd = 0;  // the owners [begin, end): their sums are zeroed and summed here
  ContactSums<Real>* spillRows = nullptr;  // room for every listed pair of the chunk whose partner is >= ownerEnd
  int* spillTarget = nullptr;  // the partner of each spilled row
  unsigned spills = 0;  // out: rows spilled
  long contacts = 0;  // out: contact sides summed (two per touching pair of awake spheres)
};

/// Runs the pairs of one chunk of owners.
template <class Real>
using PairStage = void (*)(const PairStageArgs<Real>& args, PairChunk<Real>& chunk);

/// One contact's side (its two rows) joins a sphere's sums by the one rule
/// of SumRows (the scalar pair loop and the spills' join).
template <class Real>
inline void addSide(ContactSums<Real>& sum, const ContactSums<Real>& side) {
  using Rows = SumRows<Real>;
  typename Rows::row sumForce, sumTorque, force, torque;
  Rows::load(sumForce, &sum.force.x);
  Rows::load(sumTorque, &sum.torque.x);
  Rows::load(force, &side.force.x);
  Rows::load(torque, &side.torque.x);
  Rows::add(sumForce, force);
  Rows::add(sumTorque, torque);
  Rows::store(&sum.force.x, sumForce);
  Rows::store(&sum.torque.x, sumTorque);
}

/// Adds the chunk's spilled rows whose partner is in [lo, hi) into their
/// sums, in order (CpuSolver calls it chunk after chunk, each thread for
/// the partners of its own chunks).
template <class Real>
inline void joinSpills(const PairChunk<Real>& chunk, ContactSums<Real>* sums, int lo, int hi) {
  for (unsigned i = 0; i < chunk.spills; ++i) {
    const int target = chunk.spillTarget[i];
    if (target >= lo && target < hi) addSide(sums[target], chunk.spillRows[i]);
  }
}

/// The best batched pair stage this CPU runs, or nullptr (not x86-64); isa
/// names it ("avx512", "avx2", "sse2", else "scalar"). The environment
/// variable SANDPILE_SIMD picks one: off (the scalar loop), sse2, avx2,
/// avx512, auto (default: the widest this CPU has, as measured;
/// pair_kernel.cpp).
template <class Real>
PairStage<Real> bestPairStage(const char** isa = nullptr);

/// For tests and benchmarks: the stage of one instruction set, nullptr when
/// this CPU or build lacks it.
template <class Real>
PairStage<Real> pairStageFor(const char* isa);

}  // namespace sp::simd
