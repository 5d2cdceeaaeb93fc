#pragma once
// The grain-grain pair stage of the CPU backend with Verlet lists, several
// listed pairs at a time in SIMD lanes (xsimd; the instruction set is chosen
// at run time: AVX2 where the CPU has it, else SSE2). It computes what
// CpuSolver's scalar pair loop computes, bit for bit: the law is the shared
// text (solver/shared/contact_law.glsl) on lanes, built without FMA
// contraction, and the owner's sums are added in list order, lane by lane.
//
// Used when the run allows it (pairKernelFor): grains of one mass (one
// damping coefficient) and no sleeping sets; otherwise the scalar loop runs.
#include <cstdint>
#include <cstring>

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

/// The partner's side of one listed pair, in the partner's slot: two
/// vectors of four reals (the batched stage writes each with one vector
/// store after a transpose), one cache line for doubles, half a line for
/// floats. All zero for a pair not in contact (the partner adds every slot).
template <class Real>
struct alignas(8 * sizeof(Real)) PartnerShare {
  Vec3<Real> force;
  Real ratio;  // overlap / min radius; 0: not in contact
  Vec3<Real> torque;  // of the force about the partner's grain centre, plus the rolling couple on the partner
  Real ownerPile;     // 1 if the owner's grain is in the pile, else 0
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
  const unsigned* partnerSlot = nullptr;  // pair -> slot in share
  PartnerShare<Real>* share = nullptr;
  HistoryVector<Real>* pairSpring = nullptr;   // history (when history is set)
  HistoryVector<Real>* pairRolling = nullptr;  // (when rollingHistory is set; else it stays +0)
  std::uint8_t* pairHeld = nullptr;  // (with history) per pair: 0 when its histories and its share are known to be +0
  Vec3<Real>* sphereForce = nullptr;  // the owner's sums (every owner of the range is written)
  Vec3<Real>* sphereTorque = nullptr;
  std::uint8_t* touchesPile = nullptr;
  Real* overlapRatio = nullptr;
  typename Law<Real>::PairLaw law{};
  Real damping = 0;  // the grain-grain damping coefficient (grains of one mass)
  Real dt = 0;
  bool history = false;  // contactWithHistory (tangential springs, rolling); else contactForce
  bool rolling = false;  // add the rolling couples
  bool rollingHistory = false;  // a law keeps a rolling spring (epsd); without, every rolling spring stays +0
};

/// Runs the pairs of owners [ownerBegin, ownerEnd); returns the contacts.
template <class Real>
using PairStage = long (*)(const PairStageArgs<Real>& args, int ownerBegin, int ownerEnd);

/// The best batched pair stage this CPU runs, or nullptr (not x86-64); isa
/// names it ("avx2", "sse2", else "scalar"). The environment variable
/// SANDPILE_SIMD picks one: off (the scalar loop), sse2, avx2, auto (default).
template <class Real>
PairStage<Real> bestPairStage(const char** isa = nullptr);

/// For tests and benchmarks: the stage of one instruction set, nullptr when
/// this CPU or build lacks it.
template <class Real>
PairStage<Real> pairStageFor(const char* isa);

}  // namespace sp::simd
