// The fused per-grain passes: where every grain is awake, the stages that
// follow one another over the same grains run as one pass a chunk of grains at
// a time.
#include "solver/cpu/kernels.h"

namespace sp::cpu {

// The grains of a fused pass's chunk: eight chunks a thread, so that a
// static split of a few thousand grains stays even (kKickChunk's 1,024
// would split the default pour's 5,000 grains 3:2), and a chunk's grains
// stay in cache from one stage to the next; whole batches of the kick's
// lanes. (Each grain's arithmetic is its own: the chunks change nothing
// in the results.)
template <class Real>
auto CpuSolver<Real>::fusedChunk() const -> int {
  const int ng = int(pos_.size()), parts = 8 * std::max(1, threads_);
  return std::max(64, ((ng + parts - 1) / parts + 15) / 16 * 16);
}

template <class Real>
auto CpuSolver<Real>::kickAndUpdateSpheres() -> void {
  const int ng = int(pos_.size());
  simd::KickArgs<Real> args = kickArgs();
  args.scalarKick = [](void* solver, int g) { static_cast<CpuSolver*>(solver)->kickGrain(g); };
  const simd::KickStage<Real> kick = batchedKick_;
  const SphereUpdate update = sphereUpdate();
  const real3 lo(scene_.domain.minM), hi(scene_.domain.maxM);
  const int chunk = fusedChunk(), chunks = (ng + chunk - 1) / chunk;
  int stale = 0, outside = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(| : stale, outside)
  for (int c = 0; c < chunks; ++c) {
    const int begin = c * chunk, end = std::min(ng, (c + 1) * chunk);
    if (kick) {
      kick(args, begin, end);
    } else {
      for (int g = begin; g < end; ++g) kickGrain(g);
    }
    // removeEscaped's test for the next step, on the centres as the drift
    // has left them (nothing moves them before then; see escapeKnown_)
    for (int g = begin; g < end; ++g) outside |= outsideBoxBits(pos_[size_t(g)], lo, hi);
    for (int s = firstSphereOf(begin), e = firstSphereOf(end); s < e; ++s) stale |= updateSphere(update, s) ? 1 : 0;
  }
  movedHalfSkin_ = stale != 0;
  escapeKnown_ = true;
  escapeAny_ = outside != 0;
}

// (With an Euler scheme the drift is here, and so is removeEscaped's test
// for the next step.)
template <class Real>
auto CpuSolver<Real>::reduceIntegrateAndCheck(bool verlet) -> void {
  const int ng = int(pos_.size());
  simd::KickArgs<Real> args = kickArgs();
  args.scalarKick = [](void* solver, int g) { static_cast<CpuSolver*>(solver)->closingKickGrain(g); };
  const simd::KickStage<Real> kick = batchedClosingKick_;
  const RegionUpdate regions = regionUpdate();
  const Integrator scheme = scene_.integration.scheme;
  const Real dt = dt_;
  const real3 lo(scene_.domain.minM), hi(scene_.domain.maxM);
  const int chunk = fusedChunk(), chunks = (ng + chunk - 1) / chunk;
  Real maxRatio = 0;
  Bits anyBad = 0;
  int outside = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : maxRatio) reduction(| : anyBad, outside)
  for (int c = 0; c < chunks; ++c) {
    const int begin = c * chunk, end = std::min(ng, (c + 1) * chunk);
    for (int g = begin; g < end; ++g) maxRatio = std::max(maxRatio, reduceGrain(g));
    if (!verlet) {
      for (int g = begin; g < end; ++g) eulerGrain(g, scheme, dt);
    } else if (kick) {
      kick(args, begin, end);
    } else {
      for (int g = begin; g < end; ++g) closingKickGrain(g);
    }
    for (int g = begin; g < end; ++g) {
      updateRegion(regions, g);
      anyBad |= nonFiniteBits(pos_[g]) | nonFiniteBits(vel_[g]) | nonFiniteBits(angMom_[g]);
      if (!verlet) outside |= outsideBoxBits(pos_[size_t(g)], lo, hi);
    }
  }
  takeStepMaxOverlap(maxRatio);
  judge(anyBad);
  if (!verlet) {
    escapeKnown_ = true;
    escapeAny_ = outside != 0;
  }
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::fusedChunk() const -> int; \
  template auto CpuSolver<Real>::kickAndUpdateSpheres() -> void; \
  template auto CpuSolver<Real>::reduceIntegrateAndCheck(bool verlet) -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
