// Stages: the reduction of sphere sums to grains, and the integrators
// (symplectic Euler, explicit Euler, velocity-verlet's kicks and drift).
#include "solver/cpu/kernels.h"

namespace sp::cpu {

// Stage: sum the children's forces and torques per grain, add gravity.
// The largest overlap ratio of the step (pairs and walls: each sphere's
// sums hold its own) is taken here too, where every awake sphere's sums
// are read anyway (sphereContacts visits only the spheres near a wall).
template <class Real>
auto CpuSolver<Real>::reduceToGrains() -> void {
  const int ng = int(awakeGrains_.size());
  Real maxRatio = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : maxRatio)
  for (int a = 0; a < ng; ++a) maxRatio = std::max(maxRatio, reduceGrain(awakeGrains_[a]));
  takeStepMaxOverlap(maxRatio);
}

template <class Real>
auto CpuSolver<Real>::takeStepMaxOverlap(Real maxRatio) -> void {
  stepMaxOverlap_ = double(maxRatio);
  sampleMaxOverlap_ = std::max(sampleMaxOverlap_, stepMaxOverlap_);
  runMaxOverlap_ = std::max(runMaxOverlap_, stepMaxOverlap_);
}

// velocity-verlet first half: kick by the previous forces, drift. The
// batched kick (solver/simd/kick_kernel.h) runs the grains several at a
// time in SIMD lanes where it applies and hands the others back to
// kickGrain: the same result bit for bit.
template <class Real>
auto CpuSolver<Real>::kickAndDrift() -> void {
  const int ng = int(awakeGrains_.size());
  if (batchedKick_) {
    runBatchedKick(batchedKick_, [](void* solver, int g) { static_cast<CpuSolver*>(solver)->kickGrain(g); });
    return;
  }
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int a = 0; a < ng; ++a) kickGrain(awakeGrains_[a]);
}

// A batched kick stage over the awake grains, kKickChunk at a time, each
// thread the grains of its static part; `scalarKick` takes the grains the
// lanes hand back.
template <class Real>
auto CpuSolver<Real>::runBatchedKick(simd::KickStage<Real> stage, void (*scalarKick)(void*, int)) -> void {
  const int ng = int(awakeGrains_.size());
  simd::KickArgs<Real> args = kickArgs();
  args.scalarKick = scalarKick;
  const int chunks = (ng + kKickChunk - 1) / kKickChunk;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int c = 0; c < chunks; ++c) stage(args, c * kKickChunk, std::min(ng, (c + 1) * kKickChunk));
}

// The grain arrays for the batched kicks (the scalar kick is set by each).
template <class Real>
auto CpuSolver<Real>::kickArgs() -> simd::KickArgs<Real> {
  simd::KickArgs<Real> args;
  args.grains = awakeGrains_.data();
  args.consecutive = awakeGrains_.size() == pos_.size();  // (awakeGrains_ lists the grains in order, the sleepers left out)
  args.velocity = vel_.data();
  args.position = pos_.data();
  args.angularMomentum = angMom_.data();
  args.orientation = quat_.data();
  args.angularVelocity = omega_.data();
  args.force = force_.data();
  args.torque = torque_.data();
  args.mass = mass_.data();
  args.inverseInertia = invInertia_.data();
  args.dt = dt_;
  args.context = this;
  return args;
}

// Stage: advance velocities and poses with the chosen scheme.
template <class Real>
auto CpuSolver<Real>::integrate(bool verlet) -> void {
  const int ng = int(awakeGrains_.size());
  const Real dt = dt_;
  const Integrator scheme = scene_.integration.scheme;
  if (verlet) {
    // (on lanes where they apply, as the kick: the same result bit for bit)
    if (batchedClosingKick_) {
      runBatchedKick(batchedClosingKick_, [](void* solver, int g) { static_cast<CpuSolver*>(solver)->closingKickGrain(g); });
    } else {
#pragma omp parallel for num_threads(threads_) schedule(static)
      for (int k = 0; k < ng; ++k) closingKickGrain(awakeGrains_[k]);
    }
    return;
  }
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int k = 0; k < ng; ++k) eulerGrain(awakeGrains_[k], scheme, dt);
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::reduceToGrains() -> void; \
  template auto CpuSolver<Real>::takeStepMaxOverlap(Real maxRatio) -> void; \
  template auto CpuSolver<Real>::kickAndDrift() -> void; \
  template auto CpuSolver<Real>::runBatchedKick(simd::KickStage<Real> stage, void (*scalarKick)(void*, int)) -> void; \
  template auto CpuSolver<Real>::kickArgs() -> simd::KickArgs<Real>; \
  template auto CpuSolver<Real>::integrate(bool verlet) -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
