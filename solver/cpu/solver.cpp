// The backend glue: construction, the step as its ordered list of stages, and
// what a run reads (stats, samples, snapshots).
#include "solver/cpu/kernels.h"

namespace sp::cpu {

// A new run from `grains`, or (resume != nullptr) the continuation of a
// run of the same scene from its checkpoint.
template <class Real>
CpuSolver<Real>::CpuSolver(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model, int threads,
                           const CpuOptions& options, const SolverCheckpoint* resume)
    : scene_(scene), threads_(std::max(1, threads)), options_(options) {
  options_.pairChunkOwners = std::clamp(options_.pairChunkOwners, 1, 1 << 20);
  for (int k = 0; k < kPairKinds; ++k) laws_[k] = convertLaw<Real>(model.laws[k]);
  for (int k = 0; k < kPairKinds; ++k) {
    history_ = history_ || L::lawHasHistory(laws_[k]);
    rolling_ = rolling_ || laws_[k].rollingModel != L::kRollingNone;
    rollingHistory_ = rollingHistory_ || laws_[k].rollingModel == L::kRollingEpsd;  // the only rolling model with a spring
  }
  // Springs and couples need each pair once (the list path); without a
  // skin the lists are rebuilt every step and hold just the contacts.
  pairPath_ = history_ || rolling_;
  dt_ = Real(model.stepS);
  substeps_ = model.substeps;
  gravity_ = real3(scene.gravityMps2);
  funnel_ = funnelShapeFor<Real>(scene.funnel);
  plateBounded_ = scene.plate.bounded();
  plate_ = plateShapeFor<Real>(scene.plate);
  impact_ = impactZone(scene);
  gateOpen_ = !(scene.funnel.enabled && !scene.hasExplicitGrains && scene.fill.mode == FillMode::Gate &&
                scene.fill.gateOpenTimeS > 0);
  std::vector<GrainInit> present;
  for (const GrainInit& g : grains) (g.queued ? queue_ : present).push_back(g);
  if (!queue_.empty()) insertion_ = insertionRegion(scene);
  insertionEverySteps_ = std::max<std::int64_t>(1, std::llround(scene.fill.insertionIntervalS / model.stepS));
  // A fixed stream of its own: the draws do not depend on anything else.
  insertionRng_.seed(scene.seed ^ 0x9e3779b97f4a7c15ull);
  if (resume) restore(*resume);
  else load(present);
  // Grains of one mass (the usual case: clumps differ only in their
  // inertia) share one grain-grain damping coefficient: what dampingFor
  // returns for that reduced mass, taken once instead of per pair.
  {
    const Real m = !mass_.empty() ? mass_.front() : !queue_.empty() ? Real(queue_.front().clump.massKg) : Real(0);
    uniformMass_ = !mass_.empty() || !queue_.empty();
    for (const Real mg : mass_) uniformMass_ = uniformMass_ && mg == m;
    for (const GrainInit& g : queue_) uniformMass_ = uniformMass_ && Real(g.clump.massKg) == m;
    if (uniformMass_) {
      uniformDamping_ = L::dampingFor(laws_[kGrainGrain], m * m / (m + m));
      // a wall has infinite mass: the reduced mass is the grain's
      for (int k = 0; k < kPairKinds; ++k) uniformWallDamping_[k] = L::dampingFor(laws_[k], m);
    }
  }
  // The grid is sized for every grain the run will hold, queued ones too.
  double maxR = 0;
  for (const GrainInit& g : grains) maxR = std::max(maxR, g.clump.sphereRadiusM);
  // Verlet lists need cells as wide as the largest reach plus the skin.
  skin_ = Real(scene.savings.neighbourSkinRatio * maxR);
  useLists_ = scene.savings.neighbourSkinRatio > 0 || pairPath_;
  cellSize_ = Real(2.0 * std::max(maxR, 1e-9)) + skin_;
  origin_ = real3(scene.domain.minM);
  sleepSpeed_ = Real(scene.savings.sleepSpeedMps);
  wakeSpeed_ = Real(scene.savings.wakeSpeed());
  wakeMargin_ = Real(scene.savings.wakeMarginRatio * maxR);
  if (resume) {
    restoreLists(*resume);
    updateSpheres();  // a snapshot before the first step shows the spheres
    return;           // forces, torques and histories come from the checkpoint
  }
  computeForces();  // velocity-verlet needs the forces of the initial state
  clearHistory();   // the springs start stretching in the first step
}

// ---- Backend ----------------------------------------------------------------
template <class Real>
auto CpuSolver<Real>::step(std::int64_t n) -> void {
  for (std::int64_t s = 0; s < n && !diag_.failed; ++s) {
    for (int k = 0; k < substeps_ && !diag_.failed; ++k) integrationStep();
    ++steps_;
  }
}

template <class Real>
auto CpuSolver<Real>::device() const -> std::string {
  return "CPU, " + std::to_string(threads_) + " OpenMP thread(s), pair stage " + (batchedPairApplies() ? pairStageIsa_ : "scalar");
}

template <class Real>
auto CpuSolver<Real>::stats() const -> RunStats {
  RunStats s;
  s.steps = steps_;
  s.sphereSteps = sphereSteps_;
  s.contactsPerStep = substepCount_ ? double(contactSum_) / double(substepCount_) : 0.0;
  s.removedGrains = removed_;
  s.maxOverlapRatio = runMaxOverlap_;
  s.awakeSphereSteps = awakeSphereSteps_;
  s.funnelTestsSkipped = funnelSkipped_;
  s.sleepingGrains = int(pos_.size()) - awakeGrainCount_;
  s.neighbourListBuilds = listBuilds_;
  s.wakeUps = wakeUps_;
  s.plannedInsertions = int(queue_.size());
  s.insertedGrains = int(nextQueued_);
  s.insertionWaitSteps = insertionWaits_;
  s.lastInsertionTimeS = lastInsertionS_;
  if (options_.stageTimes) {
    for (int k = 0; k < kStageCount; ++k) s.stageWallS.emplace_back(kStageNames[k], stageWallS_[k]);
    s.pairStageThreadBusyS = pairThreadBusyS_;
  }
  return s;
}

template <class Real>
auto CpuSolver<Real>::sample() -> EnergySample {
  EnergySample e;
  e.timeS = time();
  // The potential in the gravity of the sample's time (gravity_tilt turns it).
  const real3 g = scene_.gravityTilt.enabled() ? real3(gravityAt(scene_, time())) : gravity_;
  for (size_t i = 0; i < pos_.size(); ++i) {
    const double m = mass_[i];
    const double ep = -m * (double(g.x) * pos_[i].x + double(g.y) * pos_[i].y + double(g.z) * pos_[i].z);
    e.potentialJ += ep;
    if (region_[i] == kRegionPile) e.potentialPileJ += ep;
    const double k[3] = {0.5 * m * double(vel_[i].x) * vel_[i].x, 0.5 * m * double(vel_[i].y) * vel_[i].y,
                         0.5 * m * double(vel_[i].z) * vel_[i].z};
    e.kineticJ += k[0] + k[1] + k[2];
    if (region_[i] == kRegionPile &&
        L::onTheFlank(pos_[i], Real(impact_.centreXM), Real(impact_.centreYM), Real(impact_.radiusM)))
      e.kineticFlankJ += k[0] + k[1] + k[2];
    for (int a = 0; a < 3; ++a) {
      if (region_[i] == kRegionPile) e.kineticPileJ[a] += k[a];
      if (region_[i] == kRegionStream) e.kineticStreamJ[a] += k[a];
      e.rotationalJ[a] += 0.5 * double(omega_[i][a]) * double(angMom_[i][a]);
    }
    e.grainsPerRegion[region_[i]]++;
    if (region_[i] == kRegionPile && pos_[i].z >= Real(0)) e.pileMassKg += m;
  }
  e.removedGrains = int(removed_);
  e.maxOverlapRatio = sampleMaxOverlap_;
  sampleMaxOverlap_ = 0;
  return e;
}

template <class Real>
auto CpuSolver<Real>::snapshot() -> Snapshot {
  Snapshot s;
  s.timeS = time();
  s.step = steps_;
  const size_t ns = spherePos_.size(), ng = pos_.size();
  s.spherePositionM.resize(ns);
  s.sphereVelocityMps.resize(ns);
  s.sphereRadiusM.resize(ns);
  s.sphereGrain.resize(ns);
  s.sphereForceN.resize(ns);
  for (size_t i = 0; i < ns; ++i) {
    const int g = sphereGrain_[i];
    s.spherePositionM[i] = Vec3d(spherePos_[i]);
    s.sphereVelocityMps[i] = Vec3d(vel_[g] + cross(omega_[g], lever_[i]));
    s.sphereRadiusM[i] = radius_[i];
    s.sphereGrain[i] = g;
    s.sphereForceN[i] = Vec3d(sphereSums_[i].force);
  }
  s.grainId = id_;
  s.grainLayer = layer_;
  s.grainRegion = region_;
  s.grainPositionM.resize(ng);
  s.grainVelocityMps.resize(ng);
  s.grainAngularVelocityRadps.resize(ng);
  s.grainOrientation.resize(ng);
  for (size_t g = 0; g < ng; ++g) {
    s.grainPositionM[g] = Vec3d(pos_[g]);
    s.grainVelocityMps[g] = Vec3d(vel_[g]);
    s.grainAngularVelocityRadps[g] = Vec3d(omega_[g]);
    s.grainOrientation[g] = Vec4d(quat_[g]);
  }
  return s;
}

// ---- one integration step ------------------------------------------------------
template <class Real>
auto CpuSolver<Real>::integrationStep() -> void {
  if (!gateOpen_ && time() + double(dt_) * 0.5 >= scene_.fill.gateOpenTimeS) gateOpen_ = true;
  // A tilting gravity (gravity_tilt) takes its value at the step's start,
  // from the step count alone (a resumed run takes the same).
  if (scene_.gravityTilt.enabled()) gravity_ = real3(gravityAt(scene_, double(substepCount_) * double(dt_)));
  const bool verlet = scene_.integration.scheme == Integrator::VelocityVerlet;
  // Removal and reordering come first, so that the sphere arrays a
  // snapshot reads after the step belong to the grain order they show.
  timed(kStageRemoveEscaped, [&] { removeEscaped(); });
  if (!queue_.empty()) timed(kStageInsertDue, [&] { insertDue(); });
  // Where every grain is awake, the per-grain stages that follow one
  // another over the same grains run as one pass a chunk of grains at a
  // time (fused passes, below).
  const bool fused = fusedPassesApply();
  if (fused && verlet) {
    timed(kStageKickAndUpdateSpheres, [&] { kickAndUpdateSpheres(); });
  } else if (verlet) {
    timed(kStageKickAndDrift, [&] { kickAndDrift(); });
  }
  computeForces(/*spheresUpdated=*/fused && verlet, /*reduce=*/!fused);
  if (fused) {
    timed(kStageReduceAndIntegrate, [&] { reduceIntegrateAndCheck(verlet); });  // (the regions and the watchdog too)
  } else {
    timed(kStageIntegrate, [&] { integrate(verlet); });
  }
  ++substepCount_;
  sphereSteps_ += std::int64_t(spherePos_.size());
  awakeSphereSteps_ += std::int64_t(awakeSpheres_.size());
  if (fused) return;
  timed(kStageUpdateRegions, [&] { updateRegions(); });
  if (scene_.savings.sleep) timed(kStageUpdateSleep, [&] { updateSleep(); });
  timed(kStageWatchdog, [&] { watchdog(); });
}

template <class Real>
auto CpuSolver<Real>::computeForces(bool spheresUpdated, bool reduce) -> void {
  if (!spheresUpdated) timed(kStageUpdateSpheres, [&] { updateSpheres(); });
  bool stale = true;
  if (useLists_) timed(kStageListsStale, [&] { stale = listsStale(); });
  if (stale) {
    timed(kStageBuildGrid, [&] { buildGrid(); });
    if (useLists_) timed(kStageBuildNeighbourLists, [&] { buildNeighbourLists(); });
  }
  if (useLists_) pairForces();  // (times its pair stage and joins itself)
  timed(kStageSphereContacts, [&] { sphereContacts(); });
  if (reduce) timed(kStageReduceToGrains, [&] { reduceToGrains(); });
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template CpuSolver<Real>::CpuSolver(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model, int threads, \
                                      const CpuOptions& options, const SolverCheckpoint* resume); \
  template auto CpuSolver<Real>::step(std::int64_t n) -> void; \
  template auto CpuSolver<Real>::device() const -> std::string; \
  template auto CpuSolver<Real>::stats() const -> RunStats; \
  template auto CpuSolver<Real>::sample() -> EnergySample; \
  template auto CpuSolver<Real>::snapshot() -> Snapshot; \
  template auto CpuSolver<Real>::integrationStep() -> void; \
  template auto CpuSolver<Real>::computeForces(bool spheresUpdated, bool reduce) -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
