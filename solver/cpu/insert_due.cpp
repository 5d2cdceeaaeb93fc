// Stage (fill.mode continuous): the queued grains that are due go in.
#include "solver/cpu/kernels.h"

namespace sp::cpu {

// Stage (fill.mode continuous): every queued grain that is due goes in,
// in pour order, by the shared rule of solver/insertion.h (a centre drawn
// in the insertion region whose bounding sphere overlaps no sphere; the
// funnel wall is kept away by the region itself; a grain that finds no
// room waits to the next batch with the grains behind it, counted; none is
// ever placed overlapping). Serial and drawn from its own seeded stream:
// the same for every thread count, and the GPU backend draws the same way.
template <class Real>
auto CpuSolver<Real>::insertDue() -> void {
  // Batched insertion (fill.insertion_interval_s): only every so many steps.
  if (!insertionBatchStep(substepCount_, insertionEverySteps_)) return;
  const double now = insertionStepTime(substepCount_, double(dt_));
  const double dueBy = insertionDueBy(substepCount_, double(dt_));
  if (nextQueued_ >= queue_.size() || queue_[nextQueued_].dueTimeS > dueBy) return;
  // fill.source "apex": the band sits drop_height_m above the pile's top,
  // measured now (a grain still falling from the source is not yet pile).
  if (insertion_.followsApex) setApexBand(insertion_, apexTop());
  // Spheres that can reach the band: those of grains whose bounding
  // sphere comes within a new grain's bound of its bottom, at their
  // current poses (spherePos_ is a step old: the integrator has moved them).
  const double bandBottom = insertion_.zLowM - insertion_.grainBoundM;
  std::vector<InsertionObstacle> near;
  const auto addSpheresOf = [&](int g) {
    for (int sI = firstSphere_[g], e = firstSphere_[g] + sphereCountOf_[g]; sI < e; ++sI)
      near.push_back(InsertionObstacle(real4(pos_[g] + L::rotateVector(quat_[g], bodyOffset_[sI]), radius_[sI])));
  };
  for (int g = 0; g < int(pos_.size()); ++g)
    if (double(pos_[g].z) + double(boundingRadius_[g]) >= bandBottom) addSpheresOf(g);
  const size_t grainsBefore = pos_.size();
  const size_t inserted = insertDueGrains(queue_, nextQueued_, dueBy, insertion_, near, insertionRng_, insertionWaits_,
                                          [&](const GrainInit& g) {
                                            // The first change of the sphere arrays this step: take the contact
                                            // histories while the lists still match the numbering.
                                            if (pos_.size() == grainsBefore) harvestHistory();
                                            appendGrain(g);
                                            addSpheresOf(int(pos_.size()) - 1);
                                          });
  if (inserted == 0) return;
  lastInsertionS_ = now;
  // New spheres start with no wall history; the existing spheres keep
  // their indices (the new ones are appended), so theirs stays in place.
  if (pairPath_) {
    const size_t n = size_t(kWallParts) * bodyOffset_.size();
    wallSpring_.resize(n, real3(Real(0)));
    wallRolling_.resize(n, real3(Real(0)));
    wallHeld_.clear();
  }
  resizeSphereArrays();  // clears the lists: the next force pass rebuilds them and restores the histories
}

// The pile's top near the source axis: the highest point (centre plus
// bounding radius) of the pile grains whose centre is within the apex search
// radius of the axis; 0 (the floor) when there is none.
template <class Real>
auto CpuSolver<Real>::apexTop() const -> double {
  const double r2 = insertion_.apexSearchRadiusM * insertion_.apexSearchRadiusM;
  double top = 0;
  for (size_t g = 0; g < pos_.size(); ++g) {
    if (region_[g] != kRegionPile) continue;
    const double dx = double(pos_[g].x) - insertion_.centreXM, dy = double(pos_[g].y) - insertion_.centreYM;
    if (dx * dx + dy * dy <= r2) top = std::max(top, double(pos_[g].z) + double(boundingRadius_[g]));
  }
  return top;
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::insertDue() -> void; \
  template auto CpuSolver<Real>::apexTop() const -> double;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
