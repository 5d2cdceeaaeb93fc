#pragma once
// Velocity-verlet's first half (kick by the previous forces, drift) for
// several grains at a time in SIMD lanes: the shared formulas of
// solver/shared/contact_law.glsl on lanes (quaternionProduct,
// orientationIncrementSeries, renormaliseNearUnit), bit for bit what
// CpuSolver's scalar kick computes. A batch runs on lanes only where every
// grain in it takes the scalar kick's common path (equal principal moments,
// a turn between 1e-12 and 0.05 rad of half angle, a product within 1e-6 of
// unit norm); any other batch, and the last partial one, goes grain by grain
// to the scalar kick (`scalarKick`), so nothing is approximated.
#include "solver/vec.h"

namespace sp::simd {

template <class Real>
struct KickArgs {
  const int* grains = nullptr;  // the awake grains
  bool consecutive = false;      // grains[k] == k for every k (none asleep): a batch's entries are one run of memory
  Vec3<Real>* velocity = nullptr;
  Vec3<Real>* position = nullptr;
  Vec3<Real>* angularMomentum = nullptr;
  Vec4<Real>* orientation = nullptr;
  Vec3<Real>* angularVelocity = nullptr;
  const Vec3<Real>* force = nullptr;
  const Vec3<Real>* torque = nullptr;
  const Real* mass = nullptr;
  const Vec3<Real>* inverseInertia = nullptr;  // body frame, principal axes
  Real dt = 0;
  void (*scalarKick)(void* context, int grain) = nullptr;  // the scalar kick of one grain
  void* context = nullptr;
};

/// Kicks the grains grains[begin .. end); returns how many went to the
/// scalar kick.
template <class Real>
using KickStage = int (*)(const KickArgs<Real>& args, int begin, int end);

/// The best batched kick this CPU runs (the pair stage's choice: AVX2, else
/// SSE2; SANDPILE_SIMD picks as for the pair stage), or nullptr.
template <class Real>
KickStage<Real> bestKickStage();

/// For tests: the kick of one instruction set, nullptr when unavailable.
template <class Real>
KickStage<Real> kickStageFor(const char* isa);

/// Velocity-verlet's second half, the closing kick by the new forces
/// (CpuSolver::integrate): a = force / mass, vel += a dt/2, L += torque dt/2,
/// omega from L, on lanes where every grain of a batch has equal principal
/// moments (omega = L / I), else grain by grain by `scalarKick`, which is
/// then the scalar closing kick (position and orientation are not read).
/// The same choice of instruction set as the kick.
template <class Real>
KickStage<Real> bestClosingKickStage();
template <class Real>
KickStage<Real> closingKickStageFor(const char* isa);

}  // namespace sp::simd
