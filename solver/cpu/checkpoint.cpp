// Checkpoint and restore (solver/checkpoint.h): everything to go on exactly,
// the neighbour lists rebuilt as they were.
#include "solver/cpu/kernels.h"

namespace sp::cpu {

// Everything to go on exactly: see solver/checkpoint.h. Only reads the
// state, so a run's results do not depend on how often it is
// checkpointed. The lists are saved as the positions they were built from
// (restoreLists builds the same ones again), their histories by the pairs'
// stable keys.
template <class Real>
auto CpuSolver<Real>::checkpoint(SolverCheckpoint& c) const -> bool {
  c = SolverCheckpoint{};
  c.backend = name();
  c.step = steps_;
  c.substepCount = substepCount_;
  forEachGrainField(*this, [&c](const auto& mine, auto member) { convertInto(c.*member, mine); });
  convertInto(c.firstSphere, firstSphere_);
  convertInto(c.sphereCount, sphereCountOf_);
  convertInto(c.bodyOffset, bodyOffset_);
  convertInto(c.radius, radius_);
  if (history_)
    for (const CarriedContact& h : keyedHistories()) {
      c.pairKey.push_back(h.key);
      c.pairSpring.push_back(Vec3d(h.spring));
      c.pairRollingSpring.push_back(Vec3d(h.rollingSpring));
    }
  if (pairPath_)
    for (size_t k = 0; k < wallSpring_.size(); ++k) {
      c.wallSpring.push_back(Vec3d(wallSpring_[k]));
      c.wallRollingSpring.push_back(Vec3d(wallRolling_[k]));
    }
  if (useLists_ && listsBuilt()) {
    for (const real3& x : listPos_) c.listPosition.push_back(Vec3d(x));
    c.listGateOpen = listGateOpen_ ? 1 : 0;
    if (pairPath_ && pairHeld_.size() == listPartner_.size()) c.pairHeld = pairHeld_;
    if (pairPath_ && wallHeld_.size() == spherePos_.size()) c.wallHeld = wallHeld_;
  }
  for (size_t s = 0; s < wallGap_.size(); ++s) {
    c.wallGap.push_back(double(wallGap_[s]));
    c.wallCheckPosition.push_back(Vec3d(wallCheckPos_[s]));
  }
  c.stepsSinceReorder = stepsSinceReorder_;
  c.nextGrainId = nextId_;
  c.removedGrains = removed_;
  c.gateOpen = gateOpen_ ? 1 : 0;
  c.sphereSteps = sphereSteps_;
  c.contactSum = contactSum_;
  c.awakeSphereSteps = awakeSphereSteps_;
  c.funnelTestsSkipped = funnelSkipped_;
  c.listBuilds = listBuilds_;
  c.wakeUps = wakeUps_;
  c.runMaxOverlap = runMaxOverlap_;
  c.sampleMaxOverlap = sampleMaxOverlap_;
  c.insertedGrains = std::int64_t(nextQueued_);
  c.insertionWaitSteps = insertionWaits_;
  c.lastInsertionTimeS = lastInsertionS_;
  std::ostringstream rng;
  rng << insertionRng_;
  c.insertionRngState = rng.str();
  return true;
}

// The state of a checkpoint (checked by makeCpuBackendFromCheckpoint).
template <class Real>
auto CpuSolver<Real>::restore(const SolverCheckpoint& c) -> void {
  forEachGrainField(*this, [&c](auto& mine, auto member) { convertInto(mine, c.*member); });
  convertInto(firstSphere_, c.firstSphere);
  convertInto(sphereCountOf_, c.sphereCount);
  convertInto(bodyOffset_, c.bodyOffset);
  convertInto(radius_, c.radius);
  sphereGrain_.clear();
  for (size_t g = 0; g < c.grainId.size(); ++g)
    for (int k = 0; k < c.sphereCount[g]; ++k) sphereGrain_.push_back(int(g));
  resizeSphereArrays();
  wallHeld_.clear();  // (restoreLists takes the wall springs and flags)
  carried_.clear();
  for (size_t k = 0; k < c.pairKey.size(); ++k)
    carried_.push_back({c.pairKey[k], real3(c.pairSpring[k]), real3(c.pairRollingSpring[k])});
  std::sort(carried_.begin(), carried_.end());
  carriedPending_ = history_;  // the first list build takes them
  carriedReady_ = true;
  steps_ = c.step;
  substepCount_ = c.substepCount;
  stepsSinceReorder_ = c.stepsSinceReorder;
  nextId_ = c.nextGrainId;
  removed_ = c.removedGrains;
  gateOpen_ = c.gateOpen != 0;
  sphereSteps_ = c.sphereSteps;
  contactSum_ = c.contactSum;
  awakeSphereSteps_ = c.awakeSphereSteps;
  funnelSkipped_ = c.funnelTestsSkipped;
  listBuilds_ = c.listBuilds;
  wakeUps_ = c.wakeUps;
  runMaxOverlap_ = c.runMaxOverlap;
  sampleMaxOverlap_ = c.sampleMaxOverlap;
  nextQueued_ = size_t(c.insertedGrains);
  insertionWaits_ = c.insertionWaitSteps;
  lastInsertionS_ = c.lastInsertionTimeS;
  if (!c.insertionRngState.empty()) {
    std::istringstream rng(c.insertionRngState);
    rng >> insertionRng_;
  }
}

// The lists of a checkpoint, as they were: built again from the spheres'
// positions and the gate at their build (the same grid, the same pairs in
// the same order, the same pair-stage chunks), the histories taken by key,
// then what the steps since had learnt (held flags, culling gaps) and the
// wall springs as they are now (the build forgets the wall histories of
// spheres away from the walls; they were forgotten at the first build).
template <class Real>
auto CpuSolver<Real>::restoreLists(const SolverCheckpoint& c) -> void {
  const size_t n = spherePos_.size();
  if (useLists_ && n > 0 && c.listPosition.size() == n) {
    for (size_t s = 0; s < n; ++s) spherePos_[s] = real3(c.listPosition[s]);
    const bool gateNow = gateOpen_;
    gateOpen_ = c.listGateOpen != 0;
    buildGrid();
    buildNeighbourLists();
    gateOpen_ = gateNow;
    listBuilds_ = c.listBuilds;
    if (pairPath_ && c.pairHeld.size() == pairHeld_.size()) pairHeld_ = c.pairHeld;
    if (pairPath_ && c.wallHeld.size() == n) wallHeld_ = c.wallHeld;
  }
  if (pairPath_ && c.wallSpring.size() == wallSpring_.size())
    for (size_t k = 0; k < wallSpring_.size(); ++k) {
      wallSpring_[k] = real3(c.wallSpring[k]);
      wallRolling_[k] = real3(c.wallRollingSpring[k]);
    }
  if (c.wallGap.size() == n && c.wallCheckPosition.size() == n)
    for (size_t s = 0; s < n; ++s) {
      wallGap_[s] = Real(c.wallGap[s]);
      wallCheckPos_[s] = real3(c.wallCheckPosition[s]);
    }
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::checkpoint(SolverCheckpoint& c) const -> bool; \
  template auto CpuSolver<Real>::restore(const SolverCheckpoint& c) -> void; \
  template auto CpuSolver<Real>::restoreLists(const SolverCheckpoint& c) -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
