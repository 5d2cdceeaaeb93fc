// Stages: each grain's region (funnel, stream, pile), and the sleeping sets
// (savings.sleep).
#include "solver/cpu/kernels.h"

namespace sp::cpu {

// Stage: funnel -> stream by position; pile is sticky and set by contact
// with the floor or with a pile grain. Only awake grains can change: a
// sleeper is a pile grain (only those fall asleep), and pile is for good.
template <class Real>
auto CpuSolver<Real>::updateRegions() -> void {
  const int na = int(awakeGrains_.size());
  const RegionUpdate regions = regionUpdate();
#pragma omp parallel for num_threads(threads_) schedule(static) if (na > kParallelGrainPass)
  for (int a = 0; a < na; ++a) updateRegion(regions, awakeGrains_[size_t(a)]);
}

// Stage: sleeping sets. Pile grains that stayed slow for sleep_time_s fall
// asleep (velocity and spin set to zero: they become fixed obstacles);
// sleepers flagged by a moving neighbour in sphereContacts wake. The set
// changes rarely, so the awake lists are rebuilt only when it does.
template <class Real>
auto CpuSolver<Real>::updateSleep() -> void {
  bool changed = false;
  const Real dt = dt_;
  const Real limit = Real(scene_.savings.sleepTimeS);
  const Real v2 = sleepSpeed_ * sleepSpeed_;
  for (int g = 0; g < int(pos_.size()); ++g) {
    if (asleep_[g]) {
      if (wake_[g]) {
        asleep_[g] = 0;
        stillTime_[g] = 0;
        ++wakeUps_;
        changed = true;
      }
      wake_[g] = 0;
      continue;
    }
    const Real spin = length(omega_[g]) * boundingRadius_[g];
    if (region_[g] != kRegionPile || dot(vel_[g], vel_[g]) > v2 || spin * spin > v2) {
      stillTime_[g] = 0;
      continue;
    }
    stillTime_[g] += dt;
    if (stillTime_[g] >= limit) {
      asleep_[g] = 1;
      vel_[g] = real3(Real(0));
      omega_[g] = real3(Real(0));
      angMom_[g] = real3(Real(0));
      force_[g] = real3(Real(0));
      torque_[g] = real3(Real(0));
      // Its spheres keep their last contact forces for the frames, but not
      // their overlaps: the watchdog looks only at what was computed now.
      for (int k = firstSphere_[g], e = firstSphere_[g] + sphereCountOf_[g]; k < e; ++k) sphereSums_[k].overlapRatio = Real(0);
      // updateSpheres will no longer visit its spheres after the next pass,
      // which brings their records up to date once more (at rest, asleep).
      fellAsleep_.push_back(g);
      changed = true;
    }
  }
  if (changed) rebuildAwakeList();
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::updateRegions() -> void; \
  template auto CpuSolver<Real>::updateSleep() -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
