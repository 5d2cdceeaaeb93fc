// The CPU reference backend. One step is an ordered list of named stages over
// plain arrays (Box2D v3 style), run with OpenMP over spheres or grains:
//
//   removeEscaped (and every 200 steps: reorder grains along the grid)
//   -> insertDue (fill.mode continuous) -> [velocity-verlet: kick half, drift]
//   -> updateSpheres -> buildGrid [lists: -> buildNeighbourLists when stale, -> pairForces]
//   -> sphereContacts (+ walls) -> reduceToGrains
//   -> integrate -> updateRegions -> updateSleep -> watchdog
//
// Savings (scene.savings): sleeping grains keep their place in the grid, as
// fixed obstacles, but leave sphereContacts, reduceToGrains and integrate
// (the awake-sphere list is what those loops walk); wall culling skips the
// funnel test of a sphere that has moved less than its last measured gap.
//
// Forces are summed per sphere in a fixed order, so the result does not
// depend on the thread count: without lists each sphere gathers what acts
// on it; with Verlet lists (pairForces) each pair adds both of its sides,
// in owner chunks fixed by the sphere count alone, the sides that fall
// past a chunk joined after it in chunk order (simd::PairChunk).
//
// Persistent contacts (contact.tangential mindlin / linear-spring, rolling
// epsd): each grain-grain contact's history lives beside its Verlet-list
// entry (LAMMPS fix_neigh_history); before a rebuild or a renumbering the
// histories still in use are harvested under a stable key (grain ids and
// child indices of both spheres) and found again by that key in the new
// lists. Wall contacts keep theirs per sphere and wall part (floor, funnel,
// gate), moved with the sphere when grains are renumbered.
//
// Continuous fill: queued grains are appended, one serial stage at the start
// of a step, at positions drawn from a seeded generator where their bounding
// sphere touches nothing; new grains take fresh ids (ids key the history).
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>

#include "solver/backend.h"
#include "solver/contact_law.h"
#include "solver/insertion.h"
#include "solver/kernel_params.h"
#include "solver/pair_chunks.h"
#include "solver/simd/kick_kernel.h"
#include "solver/simd/pair_kernel.h"

namespace sp {
namespace {

bool modelHasHistory(const ResolvedModel& model) {
  for (const PairLawD& law : model.laws)
    if (Law<double>::lawHasHistory(law)) return true;
  return false;
}

template <class Real>
class CpuSolver final : public Backend {
  using L = Law<Real>;
  using real3 = Vec3<Real>;
  using real4 = Vec4<Real>;
  using PairLaw = typename L::PairLaw;
  using FunnelShape = typename L::FunnelShape;

 public:
  // A new run from `grains`, or (resume != nullptr) the continuation of a
  // run of the same scene from its checkpoint.
  CpuSolver(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model, int threads,
            const SolverCheckpoint* resume = nullptr)
      : scene_(scene), threads_(std::max(1, threads)) {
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
    wakeMargin_ = Real(scene.savings.wakeMarginRatio * maxR);
    if (resume) {
      restoreLists(*resume);
      updateSpheres();  // a snapshot before the first step shows the spheres
      return;           // forces, torques and histories come from the checkpoint
    }
    computeForces();  // velocity-verlet needs the forces of the initial state
    clearHistory();   // the springs start stretching in the first step
  }

  // Everything to go on exactly: see solver/checkpoint.h. Only reads the
  // state, so a run's results do not depend on how often it is
  // checkpointed. The lists are saved as the positions they were built from
  // (restoreLists builds the same ones again), their histories by the pairs'
  // stable keys.
  bool checkpoint(SolverCheckpoint& c) const override {
    c = SolverCheckpoint{};
    c.backend = name();
    c.step = steps_;
    c.substepCount = substepCount_;
    const size_t ng = pos_.size();
    for (size_t g = 0; g < ng; ++g) {
      c.grainId.push_back(id_[g]);
      c.layer.push_back(layer_[g]);
      c.region.push_back(region_[g]);
      c.firstSphere.push_back(firstSphere_[g]);
      c.sphereCount.push_back(sphereCountOf_[g]);
      c.position.push_back(Vec3d(pos_[g]));
      c.velocity.push_back(Vec3d(vel_[g]));
      c.angularMomentum.push_back(Vec3d(angMom_[g]));
      c.angularVelocity.push_back(Vec3d(omega_[g]));
      c.force.push_back(Vec3d(force_[g]));
      c.torque.push_back(Vec3d(torque_[g]));
      c.inverseInertia.push_back(Vec3d(invInertia_[g]));
      c.orientation.push_back(Vec4d(quat_[g]));
      c.mass.push_back(double(mass_[g]));
      c.boundingRadius.push_back(double(boundingRadius_[g]));
      c.stillTime.push_back(double(stillTime_[g]));
      c.asleep.push_back(asleep_[g]);
    }
    for (size_t s = 0; s < bodyOffset_.size(); ++s) {
      c.bodyOffset.push_back(Vec3d(bodyOffset_[s]));
      c.radius.push_back(double(radius_[s]));
    }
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

  // ---- Backend ----------------------------------------------------------------
  void step(std::int64_t n) override {
    for (std::int64_t s = 0; s < n && !diag_.failed; ++s) {
      for (int k = 0; k < substeps_ && !diag_.failed; ++k) integrationStep();
      ++steps_;
    }
  }
  double time() const override { return double(steps_) * double(dt_) * substeps_; }
  std::int64_t stepCount() const override { return steps_; }
  int grainCount() const override { return int(pos_.size()); }
  int sphereCount() const override { return int(spherePos_.size()); }
  const Diagnostic& diagnostic() const override { return diag_; }
  std::string name() const override { return sizeof(Real) == 4 ? "cpu-float" : "cpu-double"; }
  std::string device() const override {
    return "CPU, " + std::to_string(threads_) + " OpenMP thread(s), pair stage " + (batchedPairApplies() ? pairStageIsa_ : "scalar");
  }
  RunStats stats() const override {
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
    if (timeStages_) {
      for (int k = 0; k < kStageCount; ++k) s.stageWallS.emplace_back(kStageNames[k], stageWallS_[k]);
      s.pairStageThreadBusyS = pairThreadBusyS_;
    }
    return s;
  }

  EnergySample sample() override {
    EnergySample e;
    e.timeS = time();
    const real3 g = gravity_;
    for (size_t i = 0; i < pos_.size(); ++i) {
      const double m = mass_[i];
      e.potentialJ += -m * (double(g.x) * pos_[i].x + double(g.y) * pos_[i].y + double(g.z) * pos_[i].z);
      const double k[3] = {0.5 * m * double(vel_[i].x) * vel_[i].x, 0.5 * m * double(vel_[i].y) * vel_[i].y,
                           0.5 * m * double(vel_[i].z) * vel_[i].z};
      e.kineticJ += k[0] + k[1] + k[2];
      if (region_[i] == kRegionPile &&
          L::outsideImpactZone(pos_[i], Real(impact_.centreXM), Real(impact_.centreYM), Real(impact_.radiusM)))
        e.kineticFlankJ += k[0] + k[1] + k[2];
      for (int a = 0; a < 3; ++a) {
        if (region_[i] == kRegionPile) e.kineticPileJ[a] += k[a];
        if (region_[i] == kRegionStream) e.kineticStreamJ[a] += k[a];
        e.rotationalJ[a] += 0.5 * double(omega_[i][a]) * double(angMom_[i][a]);
      }
      e.grainsPerRegion[region_[i]]++;
    }
    e.maxOverlapRatio = sampleMaxOverlap_;
    sampleMaxOverlap_ = 0;
    return e;
  }

  Snapshot snapshot() override {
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

 private:
  void load(const std::vector<GrainInit>& grains) {
    for (const GrainInit& g : grains) appendGrain(g);
    resizeSphereArrays();
  }

  // The state of a checkpoint (checked by makeCpuBackendFromCheckpoint).
  void restore(const SolverCheckpoint& c) {
    for (size_t g = 0; g < c.grainId.size(); ++g) {
      pos_.push_back(real3(c.position[g]));
      vel_.push_back(real3(c.velocity[g]));
      angMom_.push_back(real3(c.angularMomentum[g]));
      omega_.push_back(real3(c.angularVelocity[g]));
      force_.push_back(real3(c.force[g]));
      torque_.push_back(real3(c.torque[g]));
      invInertia_.push_back(real3(c.inverseInertia[g]));
      quat_.push_back(real4(c.orientation[g]));
      mass_.push_back(Real(c.mass[g]));
      layer_.push_back(c.layer[g]);
      region_.push_back(c.region[g]);
      id_.push_back(c.grainId[g]);
      firstSphere_.push_back(c.firstSphere[g]);
      sphereCountOf_.push_back(c.sphereCount[g]);
      boundingRadius_.push_back(Real(c.boundingRadius[g]));
      stillTime_.push_back(Real(c.stillTime[g]));
      asleep_.push_back(c.asleep[g]);
      for (int k = 0; k < c.sphereCount[g]; ++k) sphereGrain_.push_back(int(g));
    }
    for (size_t s = 0; s < c.radius.size(); ++s) {
      bodyOffset_.push_back(real3(c.bodyOffset[s]));
      radius_.push_back(Real(c.radius[s]));
    }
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
  void restoreLists(const SolverCheckpoint& c) {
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

  // The lists match the sphere numbering (between steps they always do
  // where lists are used, once the first force pass has built them).
  bool listsBuilt() const { return listStart_.size() == spherePos_.size() + 1 && listPos_.size() == spherePos_.size(); }

  // Appends one grain (and its spheres) at the end of the arrays, under a
  // fresh id; the caller re-sizes the per-sphere arrays afterwards.
  void appendGrain(const GrainInit& g) {
    const int gi = int(pos_.size());
    escapeKnown_ = false;
    {
      pos_.push_back(real3(g.positionM));
      vel_.push_back(real3(g.velocityMps));
      quat_.push_back(real4(normalize(g.orientation)));
      const Vec3d& I = g.clump.principalInertiaKgM2;
      const real3 invI(Real(1.0 / I.x), Real(1.0 / I.y), Real(1.0 / I.z));
      invInertia_.push_back(invI);
      // L = R I R^T omega
      const Vec4d q = normalize(g.orientation);
      const Vec3d wb = Law<double>::rotateVectorInverse(q, g.angularVelocityRadps);
      angMom_.push_back(real3(Law<double>::rotateVector(q, Vec3d(wb.x * I.x, wb.y * I.y, wb.z * I.z))));
      omega_.push_back(real3(g.angularVelocityRadps));
      mass_.push_back(Real(g.clump.massKg));
      // Gravity is the whole force on a grain that touches nothing (what
      // velocity-verlet's first half-kick uses before its first force pass).
      force_.push_back(gravity_ * Real(g.clump.massKg));
      torque_.push_back(real3(Real(0)));
      layer_.push_back(g.layer);
      region_.push_back(g.region);
      id_.push_back(nextId_++);
      firstSphere_.push_back(int(bodyOffset_.size()));
      sphereCountOf_.push_back(int(g.clump.childOffsetsM.size()));
      double reach = 0;
      for (const Vec3d& o : g.clump.childOffsetsM) reach = std::max(reach, length(o) + g.clump.sphereRadiusM);
      boundingRadius_.push_back(Real(reach));
      asleep_.push_back(0);
      stillTime_.push_back(Real(0));
      for (const Vec3d& o : g.clump.childOffsetsM) {
        bodyOffset_.push_back(real3(o));
        radius_.push_back(Real(g.clump.sphereRadiusM));
        sphereGrain_.push_back(gi);
      }
    }
  }

  void resizeSphereArrays() {
    const size_t n = bodyOffset_.size();
    spherePos_.assign(n, real3(Real(0)));
    lever_.assign(n, real3(Real(0)));
    sphereSums_.assign(n, ContactSums{});
    sphereKey_.assign(n, 0);
    sphereBucket_.assign(n, 0);
    sorted_.assign(n, 0);
    sortedPos_.assign(n, real4(Real(0)));
    sortedGrain_.assign(n, 0);
    sortedKey_.assign(n, 0);
    size_t table = 64;
    while (table < 4 * n) table <<= 1;
    bucketStart_.assign(table + 1, 0);
    tableMask_ = unsigned(table - 1);
    touchedPile_.assign(pos_.size(), 0);
    wake_.assign(pos_.size(), 0);
    wallCheckPos_.assign(n, real3(Real(0)));
    wallGap_.assign(n, Real(-1));  // unknown: test at once
    listStart_.clear();             // sphere indices changed: lists are rebuilt
    if (pairPath_ && wallSpring_.size() != size_t(kWallParts) * n) {
      wallHeld_.clear();
      wallSpring_.assign(size_t(kWallParts) * n, real3(Real(0)));
      wallRolling_.assign(size_t(kWallParts) * n, real3(Real(0)));
    }
    rebuildAwakeList();
  }

  // The spheres and grains the force loop and the integrator walk: all of
  // them unless some sleep.
  void rebuildAwakeList() {
    awakeSpheres_.clear();
    awakeGrains_.clear();
    for (int g = 0; g < int(pos_.size()); ++g) {
      if (asleep_[g]) continue;
      awakeGrains_.push_back(g);
      for (int s = firstSphere_[g], e = firstSphere_[g] + sphereCountOf_[g]; s < e; ++s) awakeSpheres_.push_back(s);
    }
    awakeGrainCount_ = int(awakeGrains_.size());
  }

  // ---- one integration step ------------------------------------------------------
  void integrationStep() {
    if (!gateOpen_ && time() + double(dt_) * 0.5 >= scene_.fill.gateOpenTimeS) gateOpen_ = true;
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

  // ---- fused passes ------------------------------------------------------------
  // On two threads each stage is a parallel region, and the thread that
  // finishes its half first waits at the region's end; with the short wait
  // `sandpile` allows (GOMP_SPINCOUNT=300, app/main.cpp) it sleeps, and
  // waking it at the next region costs tens of microseconds on this kind of
  // machine. The kick and the sphere update (velocity-verlet), and the
  // reduction to grains, the closing kick or the Euler step, the regions and
  // the watchdog's scan, each read what the one before left for the same
  // grain: as one pass over a chunk of grains (fusedChunk, each thread the
  // chunks of its static part) they do the same arithmetic on the same
  // values, in two regions where there were six (and removeEscaped's scan
  // of the next step is made there too: escapeKnown_), and the chunk's
  // grains are still in cache for the next. Not with sleepers (the awake
  // list skips grains; updateSleep runs in between).
  bool fusedPassesApply() const { return fusedPasses_ && !scene_.savings.sleep && awakeGrains_.size() == pos_.size(); }
  // SANDPILE_FUSED_PASSES=0 (for tests): the stages one by one.
  const bool fusedPasses_ = [] {
    const char* v = std::getenv("SANDPILE_FUSED_PASSES");
    return !(v && std::strcmp(v, "0") == 0);
  }();

  // The grains of a fused pass's chunk: eight chunks a thread, so that a
  // static split of a few thousand grains stays even (kKickChunk's 1,024
  // would split the default pour's 5,000 grains 3:2), and a chunk's grains
  // stay in cache from one stage to the next; whole batches of the kick's
  // lanes. (Each grain's arithmetic is its own: the chunks change nothing
  // in the results.)
  int fusedChunk() const {
    const int ng = int(pos_.size()), parts = 8 * std::max(1, threads_);
    return std::max(64, ((ng + parts - 1) / parts + 15) / 16 * 16);
  }

  // The sphere range of grains [begin, end).
  int firstSphereOf(int grain) const { return grain < int(pos_.size()) ? firstSphere_[size_t(grain)] : int(spherePos_.size()); }

  void kickAndUpdateSpheres() {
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
  void reduceIntegrateAndCheck(bool verlet) {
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

  void computeForces(bool spheresUpdated = false, bool reduce = true) {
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

  // ---- stage times (SANDPILE_STAGE_TIMES=1; RunStats::stageWallS) ------------------
  enum Stage {
    kStageRemoveEscaped,
    kStageInsertDue,
    kStageKickAndDrift,
    kStageUpdateSpheres,
    kStageListsStale,
    kStageBuildGrid,
    kStageBuildNeighbourLists,
    kStagePairStage,
    kStageSphereContacts,
    kStageReduceToGrains,
    kStageIntegrate,
    kStageUpdateRegions,
    kStageUpdateSleep,
    kStageWatchdog,
    kStageKickAndUpdateSpheres,
    kStageReduceAndIntegrate,
    kStageCount
  };
  static constexpr const char* kStageNames[kStageCount] = {
      "removeEscaped", "insertDue", "kickAndDrift", "updateSpheres", "listsStale", "buildGrid", "buildNeighbourLists", "pairStage",
      "sphereContacts", "reduceToGrains", "integrate", "updateRegions", "updateSleep", "watchdog",
      "kickAndUpdateSpheres", "reduceAndIntegrate"};
  static bool stageTimesRequested() {
    const char* v = std::getenv("SANDPILE_STAGE_TIMES");
    return v && std::strcmp(v, "1") == 0;
  }
  template <class F>
  void timed(Stage stage, F&& run) {
    if (!timeStages_) {
      run();
      return;
    }
    const double start = omp_get_wtime();
    run();
    stageWallS_[stage] += omp_get_wtime() - start;
  }

  // Verlet lists hold every partner within reach + skin; they stay exact
  // until some sphere has moved half the skin since they were built (two
  // spheres closing in then cover at most the whole skin).
  // (updateSpheres, which computeForces runs just before, tests each
  // sphere as it moves it: movedHalfSkin_.)
  bool listsStale() const {
    if (listStart_.size() != spherePos_.size() + 1 || listPos_.size() != spherePos_.size()) return true;
    return movedHalfSkin_;
  }

  // Stage (when the lists are stale): each sphere's partners within reach +
  // skin from the grid, in grid order, as one CSR array. One scan: each
  // chunk of spheres fills its own buffer (reused from build to build), and
  // the buffers are laid end to end in sphere order.
  void buildNeighbourLists() {
    harvestHistory();
    const int n = int(spherePos_.size());
    const int chunks = (n + kListChunk - 1) / kListChunk;
    if (int(chunkPartners_.size()) < chunks) chunkPartners_.resize(size_t(chunks));
    listStart_.assign(size_t(n) + 1, 0);
    pairCost_.resize(size_t(n));
    unsigned* count = listStart_.data() + 1;
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 1)
    for (int chunk = 0; chunk < chunks; ++chunk) {
      std::vector<int>& out = chunkPartners_[size_t(chunk)];
      out.clear();
      for (int s = chunk * kListChunk, e = std::min(n, s + kListChunk); s < e; ++s) {
        const real3 xi = spherePos_[s];
        const int gi = sphereGrain_[s];
        const Real ri = radius_[s];
        const size_t before = out.size();
        unsigned touching = 0;
        forEachGridNeighbour(xi, [&](unsigned k) {
          if (sortedGrain_[k] == gi) return;
          const int sj = int(sorted_[k]);
          if (sj <= s) return;  // each pair once, in the list of its lower-numbered sphere
          const real4 pj = sortedPos_[k];
          const real3 d(pj.x - xi.x, pj.y - xi.y, pj.z - xi.z);
          const Real near = ri + pj.w + skin_, reach = ri + pj.w;
          const Real dist2 = dot(d, d);
          if (dist2 < near * near) {
            out.push_back(sj);
            touching += dist2 < reach * reach ? 1u : 0u;
          }
        });
        count[s] = unsigned(out.size() - before);
        pairCost_[size_t(s)] = 1u + count[s] + kTouchingPairCost * touching;
      }
    }
    for (int s = 0; s < n; ++s) listStart_[size_t(s) + 1] += listStart_[size_t(s)];
    listPartner_.resize(listStart_[size_t(n)]);
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (int chunk = 0; chunk < chunks; ++chunk) {
      const std::vector<int>& in = chunkPartners_[size_t(chunk)];
      std::copy(in.begin(), in.end(), listPartner_.begin() + std::ptrdiff_t(listStart_[size_t(chunk) * kListChunk]));
    }
    // The owner of each listed pair, for the batched stage (its lanes span
    // owners), and the room each pair-stage chunk needs for its spilled
    // partner sides (its listed pairs whose partner lies past the chunk).
    pairOwner_.resize(listPartner_.size());
    choosePairChunks();
    const int pairChunks = int(pairChunkStart_.size()) - 1;
    spillStart_.assign(size_t(pairChunks) + 1, 0);
    spillReach_.assign(size_t(pairChunks), -1);
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (int c = 0; c < pairChunks; ++c) {
      const int end = pairChunkStart_[size_t(c) + 1];
      unsigned past = 0;
      int reach = -1;
      for (int s = pairChunkStart_[size_t(c)]; s < end; ++s)
        for (unsigned k = listStart_[size_t(s)]; k < listStart_[size_t(s) + 1]; ++k) {
          pairOwner_[k] = s;
          past += listPartner_[k] >= end ? 1u : 0u;
          reach = std::max(reach, listPartner_[k]);
        }
      spillStart_[size_t(c) + 1] = past;
      spillReach_[size_t(c)] = past ? reach : -1;
    }
    for (int c = 0; c < pairChunks; ++c) spillStart_[size_t(c) + 1] += spillStart_[size_t(c)];
    spillRows_.resize(spillStart_.back());
    spillTarget_.resize(spillStart_.back());
    pairChunks_.resize(size_t(pairChunks));
    planSpillJoins(pairChunks);
    if (pairPath_) restoreHistory();
    if (pairPath_) pairHeld_.assign(listPartner_.size(), std::uint8_t(1));  // any history may be non-zero until the batched stage looks
    listPos_ = spherePos_;
    listGateOpen_ = gateOpen_;
    buildWallCandidates();
    ++listBuilds_;
  }

  // Which chunks wait for which before their spilled rows join
  // (pairChunkDone).
  void planSpillJoins(int chunks) {
    spillJoins_.plan(pairChunkStart_, spillReach_);
    if (joinPendingSize_ < chunks) {
      joinPending_ = std::make_unique<std::atomic<int>[]>(size_t(chunks));
      joinPendingSize_ = chunks;
    }
  }

  // A chunk's pairs are done: each chunk it feeds (itself included) has one
  // thing less to wait for, and the thread that does the last one joins
  // that chunk's spilled rows, chunk after chunk in chunk order (the
  // acquire-release count makes every row it reads visible to it). So each
  // sum takes its own chunk's pairs, then the earlier chunks' rows in chunk
  // order, whatever thread does the join; and the joins run while other
  // chunks are still running, on the thread that has just written the rows
  // or the sums, instead of in a stage of their own after a barrier (on two
  // threads the first one waited there for the second, and slept).
  void pairChunkDone(int c) {
    const SpillJoinPlan& plan = spillJoins_;
    for (int q = plan.feedsStart[size_t(c)]; q < plan.feedsStart[size_t(c) + 1]; ++q) {
      const int t = plan.feeds[size_t(q)];
      if (joinPending_[size_t(t)].fetch_sub(1, std::memory_order_acq_rel) != 1) continue;
      const int lo = pairChunkStart_[size_t(t)], hi = pairChunkStart_[size_t(t) + 1];
      for (int f = plan.joinFromStart[size_t(t)]; f < plan.joinFromStart[size_t(t) + 1]; ++f)
        simd::joinSpills(pairChunks_[size_t(plan.joinFrom[size_t(f)])], sphereSums_.data(), lo, hi);
    }
  }

  // The pair stage's chunks of owners (cutPairChunks). The cost of an owner
  // is 1 + its listed pairs + kTouchingPairCost per pair that touches as
  // the lists are built: the law runs on the touching ones only, and the
  // bottom of a pile has more of them (on the dense bench pile the first
  // eighth of the spheres had 18 % more contacts than the last, and the pair
  // stage's first thread ran 7-30 % longer than the second with chunks of
  // equal owners).
  void choosePairChunks() { pairChunkStart_ = cutPairChunks(pairCost_, pairChunkOwners_, kMaxPairChunks); }

  // With wall culling: the spheres that may touch a wall before the lists
  // go stale, the only ones sphereContacts visits (LAMMPS' neighbour lists
  // for fix wall/gran, in effect). Until then no sphere moves more than half
  // the skin from where it is now, and a wall's overlap changes no faster
  // than the sphere moves (the floor's and the funnel's are a distance), so
  // a sphere whose overlap with every wall is below minus half the skin
  // cannot touch one. The gate's overlap jumps at its rim, so its test is a
  // box around the disc. A sphere left out forgets its wall histories now,
  // as sphereContacts would have at this step (it touches no wall here) and
  // at every step to the next build.
  void buildWallCandidates() {
    wallCandidatesValid_ = false;
    if (!wallCandidatesApply()) return;
    const int n = int(spherePos_.size());
    if (pairPath_ && wallHeld_.size() != size_t(n)) wallHeld_.assign(size_t(n), std::uint8_t((1u << kWallParts) - 1));
    wallCandidate_.resize(size_t(n));
    const Real margin = Real(0.5) * skin_ * Real(1.01);  // a hair over half the skin: rounding never lets a contact through
    const bool gateClosed = !gateOpen_, rollingHistory = rollingHistory_, pairPath = pairPath_;
    const Real gateZ = Real(scene_.funnel.outletHeightM);
    const Real gateR = Real(scene_.funnel.outletRadiusM + scene_.funnel.wallThicknessM) + margin;
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (int s = 0; s < n; ++s) {
      const real3 xi = spherePos_[s];
      const Real ri = radius_[s];
      bool near = L::floorContact(xi, ri).overlap > -margin;
      if (funnel_.enabled) near = near || L::funnelContact(funnel_, xi, ri).overlap > -margin;
      if (gateClosed) {
        const Real dx = xi.x - funnel_.centreX, dy = xi.y - funnel_.centreY;
        near = near || (dx * dx + dy * dy <= gateR * gateR && xi.z >= gateZ - margin && xi.z - gateZ < ri + margin);
      }
      wallCandidate_[size_t(s)] = near ? 1 : 0;
      if (near || !pairPath) continue;
      std::uint8_t held = wallHeld_[size_t(s)];
      for (int part = 0; part < kWallParts; ++part) forgetWall(s, part, held, rollingHistory);
      wallHeld_[size_t(s)] = held;
    }
    wallCandidates_.clear();
    for (int s = 0; s < n; ++s)
      if (wallCandidate_[size_t(s)]) wallCandidates_.push_back(s);
    wallCandidatesValid_ = true;
  }
  // An open wall contact forgets its history: sphere s's slot of wall part
  // `part`, if `held` (the sphere's wallHeld_ bits, updated) says it may be
  // non-zero.
  void forgetWall(int s, int part, std::uint8_t& held, bool rollingHistory) {
    if (!(held & (1u << part))) return;
    const size_t slot = size_t(s) * kWallParts + size_t(part);
    simd::forgetHistory(wallSpring_[slot]);
    if (rollingHistory) simd::forgetHistory(wallRolling_[slot]);
    held = std::uint8_t(held & ~(1u << part));
  }

  // (Sleepers leave and join the awake list between builds: not with sleep.)
  bool wallCandidatesApply() const { return useLists_ && scene_.savings.wallCulling && !scene_.savings.sleep; }

  // ---- persistent contacts ----------------------------------------------------------
  // A sphere's stable identity: grain id and child index.
  std::uint32_t sphereUid(int s) const {
    const int g = sphereGrain_[s];
    return std::uint32_t(id_[g]) * 4u + std::uint32_t(s - firstSphere_[g]);
  }
  // The pair key orders the two identities, and the history is stored as
  // seen from the lower one (sign -1 when the list owner is the higher).
  static std::uint64_t pairKey(std::uint32_t a, std::uint32_t b) {
    return a < b ? (std::uint64_t(a) << 32) | b : (std::uint64_t(b) << 32) | a;
  }

  struct CarriedContact {
    std::uint64_t key;
    real3 spring, rollingSpring;
    bool operator<(const CarriedContact& o) const { return key < o.key; }
  };

  // The pairs' histories by stable key (sorted), seen from the lower
  // identity: of the lists as they stand, or of the parked ones. Every
  // entry whose springs are not both +0 bit for bit is kept (a -0 or a
  // spring too small to square is a value too), so restoring them by key
  // gives each entry its bits back (times the sign twice: exact).
  std::vector<CarriedContact> keyedHistories() const {
    std::vector<CarriedContact> out;
    if (carriedPending_) {
      // parked, not yet taken back: the keyed form of the parked lists
      if (carriedReady_) return carried_;
      for (size_t s = 0; s < parkedUid_.size(); ++s)
        for (unsigned k = parkedStart_[s], e = parkedStart_[s + 1]; k < e; ++k)
          addKeyed(out, parkedUid_[s], parkedUid_[size_t(parkedPartner_[k])], parkedSpring_[k].v, parkedRolling_[k].v);
    } else if (listsBuilt() && pairSpring_.size() == listPartner_.size()) {
      for (size_t s = 0; s + 1 < listStart_.size(); ++s)
        for (unsigned k = listStart_[s], e = listStart_[s + 1]; k < e; ++k)
          addKeyed(out, sphereUid(int(s)), sphereUid(listPartner_[k]), pairSpring_[k].v, pairRolling_[k].v);
    }
    std::sort(out.begin(), out.end());
    return out;
  }
  static void addKeyed(std::vector<CarriedContact>& out, std::uint32_t a, std::uint32_t b, const real3& spring,
                       const real3& rollingSpring) {
    static constexpr real3 kZero{};
    if (std::memcmp(&spring, &kZero, sizeof kZero) == 0 && std::memcmp(&rollingSpring, &kZero, sizeof kZero) == 0) return;
    const Real sign = a < b ? Real(1) : Real(-1);
    out.push_back({pairKey(a, b), spring * sign, rollingSpring * sign});
  }

  // Before the lists are rebuilt or the spheres renumbered, the lists and
  // their histories are parked as they are, with each sphere's stable
  // identity. The next build takes them back directly when the numbering of
  // the parked spheres has not changed (a rebuild for the skin, appended
  // grains): a short scan of the sphere's old list. After a renumbering (or
  // for a checkpoint) they are keyed by identity instead (ensureCarried).
  void harvestHistory() {
    if (!history_ || carriedPending_) return;
    carried_.clear();
    carriedPending_ = true;
    carriedReady_ = false;
    parkedUid_.clear();
    parkedSphereOf_.clear();
    parkedSphereOfValid_ = false;
    const int n = int(spherePos_.size());
    if (listStart_.size() != size_t(n) + 1 || pairSpring_.size() != listPartner_.size()) {
      carriedReady_ = true;  // nothing to carry
      return;
    }
    std::swap(parkedStart_, listStart_);
    std::swap(parkedPartner_, listPartner_);
    std::swap(parkedSpring_, pairSpring_);
    std::swap(parkedRolling_, pairRolling_);
    listStart_.clear();  // the lists are gone until the next build
    parkedUid_.resize(size_t(n));
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (int s = 0; s < n; ++s) parkedUid_[size_t(s)] = sphereUid(s);
  }

  // The parked histories that are not zero, by stable key (sorted).
  void ensureCarried() {
    if (carriedReady_) return;
    carriedReady_ = true;
    carried_.clear();
    const int n = int(parkedUid_.size());
    for (int s = 0; s < n; ++s) {
      const std::uint32_t a = parkedUid_[size_t(s)];
      for (unsigned k = parkedStart_[size_t(s)], e = parkedStart_[size_t(s) + 1]; k < e; ++k) {
        const real3 spring = parkedSpring_[k].v, rollingSpring = parkedRolling_[k].v;
        if (dot(spring, spring) == Real(0) && dot(rollingSpring, rollingSpring) == Real(0)) continue;
        const std::uint32_t b = parkedUid_[size_t(parkedPartner_[k])];
        const Real sign = a < b ? Real(1) : Real(-1);
        carried_.push_back({pairKey(a, b), spring * sign, rollingSpring * sign});
      }
    }
    std::sort(carried_.begin(), carried_.end());
  }

  // True when every parked sphere still has its index (only appends since).
  bool parkedNumberingHolds() {
    const int parked = int(parkedUid_.size());
    if (carriedReady_ || parked == 0 || parked > int(spherePos_.size())) return false;
    int moved = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : moved)
    for (int s = 0; s < parked; ++s)
      if (sphereUid(s) != parkedUid_[size_t(s)]) moved = 1;
    return moved == 0;
  }

  // Gives each entry of the new lists its pair's parked history (zero for a
  // pair that was not in contact).
  void restoreHistory() {
    const size_t m = listPartner_.size();
    pairSpring_.assign(m, HistoryVector{});
    pairRolling_.assign(m, HistoryVector{});
    if (!history_ || !carriedPending_) {
      carriedPending_ = false;
      return;
    }
    const int n = int(spherePos_.size());
    if (parkedNumberingHolds()) {
      const int parked = int(parkedUid_.size());
      restoreFromParked([parked](int s) { return s < parked ? s : -1; }, false);
    } else if (parkedSphereOfValid_ && !carriedReady_ && !keyedHistoryOnly_) {
      const int mapped = int(parkedSphereOf_.size());
      restoreFromParked([this, mapped](int s) { return s < mapped ? parkedSphereOf_[size_t(s)] : -1; }, true);
    } else {
      ensureCarried();
      if (!carried_.empty()) {
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 256)
        for (int s = 0; s < n; ++s) {
          const std::uint32_t a = sphereUid(s);
          for (unsigned k = listStart_[size_t(s)], e = listStart_[size_t(s) + 1]; k < e; ++k) {
            const std::uint32_t b = sphereUid(listPartner_[k]);
            const CarriedContact probe{pairKey(a, b), real3(Real(0)), real3(Real(0))};
            const auto it = std::lower_bound(carried_.begin(), carried_.end(), probe);
            if (it == carried_.end() || it->key != probe.key) continue;
            const Real sign = a < b ? Real(1) : Real(-1);
            pairSpring_[k].v = it->spring * sign;
            pairRolling_[k].v = it->rollingSpring * sign;
          }
        }
      }
    }
    carried_.clear();
    parkedUid_.clear();
    parkedSphereOf_.clear();
    parkedSphereOfValid_ = false;
    carriedPending_ = false;
    carriedReady_ = false;
  }

  // Each entry of the new lists takes its pair's parked history: the list
  // of the pair's parked owner (the lower of its two spheres' indices in the
  // parked lists, by parkedOf; -1 for a sphere appended since) is scanned
  // for the other, a short scan. Without a renumbering (parkedOf the
  // identity) the history is copied as it is. After one (permuteGrains,
  // parkedSphereOf_), this takes the place of sorting every parked history
  // by the pair's stable key and a binary search per entry (ensureCarried;
  // serial, and a third of a rebuild's time on a dense pile, which renumbers
  // every 200 steps), and gives the same values bit for bit: the keyed way
  // stores a history as seen from the lower identity and gives it back as
  // seen from the new owner, which multiplies it by +1 or -1 twice (exact):
  // +1 when the new owner was the parked owner, -1 when it was the partner;
  // and it carries only the histories that are not zero by that test, the
  // others stay +0.
  template <class ParkedOf>
  void restoreFromParked(ParkedOf parkedOf, bool renumbered) {
    const int n = int(spherePos_.size());
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 256)
    for (int s = 0; s < n; ++s) {
      const int a = parkedOf(s);
      if (a < 0) continue;
      for (unsigned k = listStart_[size_t(s)], e = listStart_[size_t(s) + 1]; k < e; ++k) {
        const int b = parkedOf(listPartner_[k]);
        if (b < 0) continue;
        const int owner = std::min(a, b), partner = std::max(a, b);
        for (unsigned q = parkedStart_[size_t(owner)], qe = parkedStart_[size_t(owner) + 1]; q < qe; ++q) {
          if (parkedPartner_[q] != partner) continue;
          if (!renumbered) {
            pairSpring_[k] = parkedSpring_[q];
            pairRolling_[k] = parkedRolling_[q];
            break;
          }
          const real3 spring = parkedSpring_[q].v, rollingSpring = parkedRolling_[q].v;
          if (!(dot(spring, spring) == Real(0) && dot(rollingSpring, rollingSpring) == Real(0))) {
            const Real sign = a < b ? Real(1) : Real(-1);
            pairSpring_[k].v = spring * sign;
            pairRolling_[k].v = rollingSpring * sign;
          }
          break;
        }
      }
    }
  }

  void clearHistory() {
    std::fill(pairSpring_.begin(), pairSpring_.end(), HistoryVector{});
    std::fill(pairRolling_.begin(), pairRolling_.end(), HistoryVector{});
    std::fill(wallSpring_.begin(), wallSpring_.end(), real3(Real(0)));
    std::fill(wallRolling_.begin(), wallRolling_.end(), real3(Real(0)));
    wallHeld_.clear();
  }

  // Stage (with Verlet lists): the grain-grain law once per listed pair,
  // both sides at once (Newton's third law): each touching pair adds the
  // owner's side (the lower-numbered sphere) and the partner's (-F, its
  // torque about the partner's centre) into the two spheres' sums, in pair
  // order, awake spheres only (a sleeper keeps its last forces for the
  // frames). The owners go in chunks of equal cost (simd::PairChunk,
  // choosePairChunks): a partner past its owner's chunk gets its side as a
  // spilled row, joined once the chunks it waits for are done, in chunk
  // order (pairChunkDone), so the sums do not depend on the thread count. The
  // partners' kinematics come packed, one record per sphere
  // (updateSpheres), so a partner costs one cache-line read. Pairs of two
  // sleepers are skipped; a sleeper next to a moving sphere is woken.
  void pairForces() {
    const int chunks = int(pairChunks_.size());
    for (int c = 0; c < chunks; ++c) {
      simd::PairChunk<Real>& chunk = pairChunks_[size_t(c)];
      chunk.ownerBegin = pairChunkStart_[size_t(c)];
      chunk.ownerEnd = pairChunkStart_[size_t(c) + 1];
      chunk.spillRows = spillRows_.data() + spillStart_[size_t(c)];
      chunk.spillTarget = spillTarget_.data() + spillStart_[size_t(c)];
    }
    // Each chunk waits for the chunks that spill into it and for itself
    // (pairChunkDone).
    for (int t = 0; t < chunks; ++t) joinPending_[size_t(t)].store(spillJoins_.waitsFor(t), std::memory_order_relaxed);
    // The batched stage computes the same thing (bit for bit) where it
    // applies: one damping coefficient, no sleepers (it has no wake test).
    timed(kStagePairStage, [&] {
      if (batchedPairApplies()) {
        pairForcesBatched();
      } else {
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 1)
        for (int c = 0; c < chunks; ++c) {
          pairChunkScalar(pairChunks_[size_t(c)]);
          pairChunkDone(c);
        }
      }
    });
    long contacts = 0;
    for (int c = 0; c < chunks; ++c) contacts += pairChunks_[size_t(c)].contacts;
    pairContacts_ = contacts;
  }

  // The scalar loop over one chunk of owners (what the batched stage does,
  // plus sleepers and a damping coefficient per pair).
  void pairChunkScalar(simd::PairChunk<Real>& chunk) {
    const int ownerBegin = chunk.ownerBegin, ownerEnd = chunk.ownerEnd;
    const bool rolling = rolling_, pairPath = pairPath_;
    const Real wake2 = sleepSpeed_ * sleepSpeed_;
    const Real wakeMargin = wakeMargin_;
    const Real dt = dt_;
    const PairLaw lawGG = laws_[kGrainGrain];
    const bool uniformMass = uniformMass_;
    const Real uniformDamping = uniformDamping_;
    const SphereState* state = sphereState_.data();
    const unsigned* listStart = listStart_.data();
    const int* listPartner = listPartner_.data();
    const unsigned pairCount = unsigned(listPartner_.size());
    HistoryVector* pairSpring = pairSpring_.data();
    HistoryVector* pairRolling = pairRolling_.data();
    ContactSums* sums = sphereSums_.data();
    unsigned spills = 0;
    long contacts = 0;
    for (int s = ownerBegin; s < ownerEnd; ++s)
      if (state[s].spin.w == Real(0)) sums[s] = ContactSums{};
    for (int s = ownerBegin; s < ownerEnd; ++s) {
      const SphereState& si = state[s];
      const real3 xi(si.position.x, si.position.y, si.position.z);
      const Real ri = si.position.w;
      const real3 Xi(si.centre.x, si.centre.y, si.centre.z);
      const real3 Vi(si.velocity.x, si.velocity.y, si.velocity.z);
      const real3 Wi(si.spin.x, si.spin.y, si.spin.z);
      const Real mi = si.velocity.w;
      const bool iAsleep = si.spin.w != Real(0);
      const Real iPile = si.centre.w != Real(0) ? Real(1) : Real(0);
      for (unsigned k = listStart[s], e = listStart[s + 1]; k < e; ++k) {
        // The partners' records are scattered: ask for the ones a few pairs
        // ahead now, so they are in cache when their turn comes (the loop
        // waited a quarter of its time on these loads).
        if (k + kPrefetchPairs < pairCount) {
          const char* ahead = reinterpret_cast<const char*>(state + listPartner[k + kPrefetchPairs]);
          __builtin_prefetch(ahead);
          if constexpr (sizeof(SphereState) > 64) __builtin_prefetch(ahead + 64);
        }
        const int sj = listPartner[k];
        const SphereState& sjs = state[sj];
        const bool jAsleep = sjs.spin.w != Real(0);
        if (iAsleep && jAsleep) continue;  // a resting pair keeps its history
        const real3 d(sjs.position.x - xi.x, sjs.position.y - xi.y, sjs.position.z - xi.z);
        const Real rj = sjs.position.w;
        const Real reach = ri + rj;
        const Real dist2 = dot(d, d);
        if (iAsleep != jAsleep) wakeTest(s, sj, iAsleep, reach + wakeMargin, dist2, wake2);
        if (dist2 >= reach * reach) {
          if (pairPath) {  // an open contact forgets its history
            simd::forgetHistory(pairSpring[k]);
            simd::forgetHistory(pairRolling[k]);
          }
          continue;
        }
        const Real dist = std::sqrt(dist2);
        const real3 normal = dist > Real(0) ? d / dist : real3(Real(0), Real(0), Real(1));  // s < sj
        const Real overlap = reach - dist;
        const real3 c = xi + normal * (ri - Real(0.5) * overlap);
        const real3 Xj(sjs.centre.x, sjs.centre.y, sjs.centre.z);
        const real3 Wj(sjs.spin.x, sjs.spin.y, sjs.spin.z);
        const real3 vci = Vi + cross(Wi, c - Xi);
        const real3 vcj = real3(sjs.velocity.x, sjs.velocity.y, sjs.velocity.z) + cross(Wj, c - Xj);
        const Real mj = sjs.velocity.w;
        const Real damping = uniformMass ? uniformDamping : L::dampingFor(lawGG, mi * mj / (mi + mj));
        real3 F, couple(Real(0));
        if (pairPath) {
          typename L::ContactHistory h;
          h.spring = pairSpring[k].v;
          h.rollingSpring = pairRolling[k].v;
          const typename L::ContactResult r = L::contactWithHistory(lawGG, damping, normal, overlap, vcj - vci, Wi - Wj, h, dt);
          F = r.force;
          couple = r.couple;
          pairSpring[k].v = r.history.spring;
          pairRolling[k].v = r.history.rollingSpring;
        } else {
          F = L::contactForce(lawGG, damping, normal, overlap, vcj - vci);
        }
        const Real pairRatio = overlap / std::min(ri, rj);
        // Each side's torque and rolling couple are added together before
        // they join the sphere's sum (the batched stage's order).
        if (!iAsleep) {
          const real3 torque = rolling ? cross(c - Xi, F) + couple : cross(c - Xi, F);
          simd::addSide(sums[s], ContactSums{F, pairRatio, torque, sjs.centre.w != Real(0) ? Real(1) : Real(0)});
          ++contacts;
        }
        if (!jAsleep) {
          const real3 Fj = F * Real(-1);
          const real3 torque = rolling ? cross(c - Xj, Fj) + couple * Real(-1) : cross(c - Xj, Fj);
          const ContactSums side{Fj, pairRatio, torque, iPile};
          if (sj < ownerEnd) {
            simd::addSide(sums[sj], side);
          } else {
            chunk.spillRows[spills] = side;
            chunk.spillTarget[spills++] = sj;
          }
          ++contacts;
        }
      }
    }
    chunk.spills = spills;
    chunk.contacts = contacts;
  }

  // (The batched stage addresses records and histories by int offsets in
  // reals, 16 a sphere and 4 a listed pair: below 2^27 spheres and 2^29
  // listed pairs, a hundred million spheres; beyond, the scalar loop.)
  bool batchedPairApplies() const {
    return batchedPairStage_ && uniformMass_ && !scene_.savings.sleep && spherePos_.size() < (size_t(1) << 27) &&
           listPartner_.size() < (size_t(1) << 29);
  }

  void pairForcesBatched() {
    simd::PairStageArgs<Real> args;
    args.state = sphereState_.data();
    args.listStart = listStart_.data();
    args.listPartner = listPartner_.data();
    args.pairOwner = pairOwner_.data();
    args.pairSpring = pairSpring_.data();
    args.pairRolling = pairRolling_.data();
    args.pairHeld = pairHeld_.data();
    args.sums = sphereSums_.data();
    args.law = laws_[kGrainGrain];
    args.damping = uniformDamping_;
    args.dt = dt_;
    args.history = pairPath_;
    args.rolling = rolling_;
    args.rollingHistory = rollingHistory_;
    const simd::PairStage<Real> stage = batchedPairStage_;
    const int chunks = int(pairChunks_.size());
    // Static: each thread takes about the owners it takes in the per-sphere
    // passes around it (updateSpheres, sphereContacts; the chunks of equal
    // cost move the split a few % of the spheres), whose records and sums
    // are then still in its core's L2; handing chunks out as threads
    // came for them measured 7 % slower on two threads (dense pile), and
    // letting a thread done with its own chunks take the others' last
    // ones (tried in session 12) did not pay either.
    if (timeStages_) pairThreadBusyS_.resize(size_t(threads_), 0.0);
#pragma omp parallel num_threads(threads_)
    {
      const double start = timeStages_ ? omp_get_wtime() : 0.0;
#pragma omp for schedule(static) nowait
      for (int c = 0; c < chunks; ++c) {
        stage(args, pairChunks_[size_t(c)]);
        pairChunkDone(c);
      }
      if (timeStages_) pairThreadBusyS_[size_t(omp_get_thread_num())] += omp_get_wtime() - start;
    }
  }

  // A sleeper (s or sj) is woken when the moving one of the pair comes
  // within the wake margin of it (arriving, pushing or leaving).
  void wakeTest(int s, int sj, bool iAsleep, Real near, Real dist2, Real wake2) {
    if (!(dist2 < near * near)) return;
    const int gi = sphereGrain_[s], gj = sphereGrain_[sj];
    const int mover = iAsleep ? gj : gi;
    const real3 at = iAsleep ? spherePos_[sj] : spherePos_[s];
    const real3 rel = vel_[mover] + cross(omega_[mover], at - pos_[mover]);
    if (dot(rel, rel) > wake2) {
#pragma omp atomic write
      wake_[iAsleep ? gi : gj] = std::uint8_t(1);
    }
  }

  // Stage: world positions and levers of the child spheres from grain poses;
  // with lists, also the packed record of the kinematics pairForces reads of
  // both spheres of a pair (its grain's velocity, spin, centre and mass;
  // sleep and pile flags), so that a partner is one cache-line read instead
  // of seven scattered ones.
  void updateSpheres() {
    const int n = int(spherePos_.size());
    const SphereUpdate update = sphereUpdate();
    int stale = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(| : stale)
    for (int s = 0; s < n; ++s) stale |= updateSphere(update, s) ? 1 : 0;
    movedHalfSkin_ = stale != 0;
  }

  struct SphereUpdate {
    bool pack, sleeping, testStale;
    Real limit2;
  };
  SphereUpdate sphereUpdate() {
    const int n = int(spherePos_.size());
    SphereUpdate u;
    u.pack = useLists_;
    if (u.pack) sphereState_.resize(size_t(n));
    u.sleeping = scene_.savings.sleep;
    // listsStale's test, made as each sphere's new position is (one pass
    // over the spheres and one parallel stage fewer), where it applies.
    u.testStale = useLists_ && listStart_.size() == size_t(n) + 1 && listPos_.size() == size_t(n);
    u.limit2 = Real(0.25) * skin_ * skin_;
    return u;
  }
  // Sphere s's position and lever, and its packed record; true if it has
  // moved more than half the skin since the lists were built.
  bool updateSphere(const SphereUpdate& u, int s) {
    const int g = sphereGrain_[s];
    // A sphere at its grain's centre (a one-sphere grain: its offset is
    // +0, bit for bit) has the lever +0 whatever the orientation, which is
    // what the rotation computes for it (its terms are products of +0);
    // skipping the rotation gives the same bits (the drop of a sphere
    // pile's updateSpheres: ~0.07 ms a step of 40,000).
    static constexpr real3 kCentre{};
    lever_[s] = std::memcmp(&bodyOffset_[s], &kCentre, sizeof kCentre) == 0 ? kCentre : L::rotateVector(quat_[g], bodyOffset_[s]);
    spherePos_[s] = pos_[g] + lever_[s];
    bool stale = false;
    if (u.testStale) {
      const real3 d = spherePos_[s] - listPos_[s];
      stale = dot(d, d) > u.limit2;
    }
    if (!u.pack) return stale;
    SphereState& st = sphereState_[size_t(s)];
    st.position = real4(spherePos_[s], radius_[s]);
    st.velocity = real4(vel_[g], mass_[g]);
    st.spin = real4(omega_[g], u.sleeping && asleep_[g] ? Real(1) : Real(0));
    st.centre = real4(pos_[g], region_[g] == kRegionPile ? Real(1) : Real(0));
    return stale;
  }

  int cellCoord(Real x, Real o) const {
    const Real c = std::floor((x - o) / cellSize_);
    return int(std::clamp(c, Real(-1e6), Real(1e6)));
  }

  // Every sorted-array slot k whose sphere lies in the 27 cells around x, in
  // grid order. Cells cx-1..cx+1 of a row are buckets b0..b0+2 (wrapping at
  // the table end): one run of the sorted arrays per row, scanned in order.
  template <class Visit>
  void forEachGridNeighbour(const real3& x, Visit&& visit) const {
    const int cx = cellCoord(x.x, origin_.x), cy = cellCoord(x.y, origin_.y), cz = cellCoord(x.z, origin_.z);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        const unsigned rowKey = L::cellKey(0, cy + dy, cz + dz);
        const unsigned b0 = L::hashCell(cx - 1, cy + dy, cz + dz) & tableMask_;
        const unsigned runs = b0 + 2 <= tableMask_ ? 1u : 2u;
        for (unsigned run = 0; run < runs; ++run) {
          const unsigned first = run == 0 ? bucketStart_[b0] : bucketStart_[0];
          const unsigned last = runs == 1 ? bucketStart_[b0 + 3] : (run == 0 ? bucketStart_[tableMask_ + 1] : bucketStart_[(b0 + 3) & tableMask_]);
          for (unsigned k = first; k < last; ++k)
            if (L::keyInRun(sortedKey_[k], rowKey, cx)) visit(k);
        }
      }
  }

  // Stage: counting sort of spheres into hashed grid buckets (stable, serial:
  // a few ns per sphere, far below the contact stage).
  void buildGrid() {
    const int n = int(spherePos_.size());
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (int s = 0; s < n; ++s) {
      const real3& p = spherePos_[s];
      const int ix = cellCoord(p.x, origin_.x), iy = cellCoord(p.y, origin_.y), iz = cellCoord(p.z, origin_.z);
      sphereKey_[s] = L::cellKey(ix, iy, iz);
      sphereBucket_[s] = L::hashCell(ix, iy, iz) & tableMask_;
    }
    // The histogram and the slot assignment stay serial: they are a few
    // increments per sphere, and their order makes the sort stable.
    std::fill(bucketStart_.begin(), bucketStart_.end(), 0u);
    for (int s = 0; s < n; ++s) bucketStart_[sphereBucket_[s] + 1]++;
    for (size_t b = 1; b < bucketStart_.size(); ++b) bucketStart_[b] += bucketStart_[b - 1];
    cursor_.assign(bucketStart_.begin(), bucketStart_.end() - 1);
    for (int s = 0; s < n; ++s) sorted_[cursor_[sphereBucket_[s]]++] = s;
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (int k = 0; k < n; ++k) {
      const int s = int(sorted_[k]);
      sortedPos_[k] = real4(spherePos_[s], radius_[s]);
      sortedGrain_[k] = sphereGrain_[s];
      sortedKey_[k] = sphereKey_[s];
    }
  }

  // Stage: everything that acts on each sphere: other grains' spheres, then
  // floor, funnel and gate. Writes only sphere s's own slots.
  void sphereContacts() {
    // With wall culling and lists, only the spheres near a wall (the rest
    // have their pair sums as they stand, and skip the funnel's test).
    const bool candidatesOnly = wallCandidatesValid_ && wallCandidatesApply();
    const std::vector<int>& visit = candidatesOnly ? wallCandidates_ : awakeSpheres_;
    const int n = int(visit.size());
    const bool sleeping = scene_.savings.sleep;
    const bool culling = scene_.savings.wallCulling && funnel_.enabled;
    const bool pairPath = pairPath_, rollingHistory = rollingHistory_;
    if (pairPath && wallHeld_.size() != spherePos_.size()) wallHeld_.assign(spherePos_.size(), std::uint8_t((1u << kWallParts) - 1));
    const Real dt = dt_;
    const Real wake2 = sleepSpeed_ * sleepSpeed_;
    long contacts = 0, skipped = candidatesOnly && funnel_.enabled ? long(awakeSpheres_.size() - visit.size()) : 0;
    const PairLaw lawGG = laws_[kGrainGrain], lawGW = laws_[kGrainFunnel], lawGF = laws_[kGrainFloor];
    const bool gateClosed = !gateOpen_;
    const Real gateZ = Real(scene_.funnel.outletHeightM);
    const Real gateR = Real(scene_.funnel.outletRadiusM + scene_.funnel.wallThicknessM);
    // (static, for the cache: see pairForcesBatched)
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(+ : contacts, skipped)
    for (int a = 0; a < n; ++a) {
      const int s = visit[a];
      // The wall springs of a sphere a few ahead that touches a wall: they
      // are read once a step and scattered over the sphere array, so without
      // this each wall contact waited on a miss.
      if (pairPath && a + kWallPrefetchSpheres < n) {
        const int ahead = visit[a + kWallPrefetchSpheres];
        const unsigned aheadHeld = wallHeld_[size_t(ahead)];
        if (aheadHeld) __builtin_prefetch(&wallSpring_[size_t(ahead) * kWallParts + size_t(std::countr_zero(aheadHeld))]);
      }
      const int gi = sphereGrain_[s];
      const real3 xi = spherePos_[s];
      const Real ri = radius_[s];
      real3 f(Real(0)), t(Real(0));
      int pile = 0;
      Real ratio = 0;
      long localContacts = 0;
      if (useLists_) {
        // Pair forces, both sides, summed by pairForces (its contacts are
        // counted there).
        const ContactSums& sums = sphereSums_[s];
        f = sums.force;
        ratio = sums.overlapRatio;
        t = sums.torque;
        pile = sums.touchesPile != Real(0) ? 1 : 0;
      } else {
        const real3 Xi = pos_[gi], Vi = vel_[gi], Wi = omega_[gi];
        const Real mi = mass_[gi];
        // One partner sphere sj (of grain gj, centre and radius pj): the
        // grain-grain law, and the wake test of a sleeping partner.
        const auto partner = [&](const real4& pj, int gj, int sj) {
          const real3 d(pj.x - xi.x, pj.y - xi.y, pj.z - xi.z);
          const Real reach = ri + pj.w;
          const Real dist2 = dot(d, d);
          if (sleeping && asleep_[gj]) wakeTest(s, sj, false, reach + wakeMargin_, dist2, wake2);  // this sphere is awake
          if (dist2 >= reach * reach) return;
          const Real dist = std::sqrt(dist2);
          // Coincident centres: any normal will do, as long as i and j
          // use opposite ones (ordered by sphere index).
          const real3 normal = dist > Real(0) ? d / dist : real3(Real(0), Real(0), s < sj ? Real(1) : Real(-1));
          const Real overlap = reach - dist;
          const real3 c = xi + normal * (ri - Real(0.5) * overlap);
          const real3 vci = Vi + cross(Wi, c - Xi);
          const real3 vcj = vel_[gj] + cross(omega_[gj], c - pos_[gj]);
          const Real mj = mass_[gj];
          const Real damping = L::dampingFor(lawGG, mi * mj / (mi + mj));
          const real3 F = L::contactForce(lawGG, damping, normal, overlap, vcj - vci);
          f += F;
          t += cross(c - Xi, F);
          pile |= region_[gj] == kRegionPile ? 1 : 0;
          ratio = std::max(ratio, overlap / std::min(ri, pj.w));
          ++localContacts;
        };
        forEachGridNeighbour(xi, [&](unsigned k) {
          const int gj = sortedGrain_[k];
          if (gj != gi) partner(sortedPos_[k], gj, int(sorted_[k]));
        });
      }
      contacts += localContacts;
      std::uint8_t held = pairPath ? wallHeld_[size_t(s)] : std::uint8_t(0);
      // Most spheres of a pile are away from every wall and have nothing of
      // a wall to forget: their sums are pairForces' as they stand, and
      // their grain's pose and velocities are not read (the wall tests
      // below, the same ones, would find nothing to do). The floor by its
      // overlap; the funnel only where culling shows it out of reach; the
      // gate only open.
      if (useLists_ && !gateClosed && !(held & ((1u << kWallFloor) | (1u << kWallGate))) && !(L::floorContact(xi, ri).overlap > Real(0))) {
        bool funnelOutOfReach = !funnel_.enabled;
        if (culling && wallGap_[s] > Real(0)) {
          const real3 moved = xi - wallCheckPos_[s];
          funnelOutOfReach = dot(moved, moved) < wallGap_[s] * wallGap_[s];
        }
        if (funnelOutOfReach) {
          if (funnel_.enabled) ++skipped;
          continue;
        }
      }
      // The grain's pose and velocities: with lists, from the sphere's packed
      // record (the same values, copied by updateSpheres this step), one
      // line in sphere order instead of four arrays by grain.
      real3 Xi, Vi, Wi;
      Real mi;
      if (useLists_) {
        const SphereState& st = sphereState_[size_t(s)];
        Xi = real3(st.centre.x, st.centre.y, st.centre.z);
        Vi = real3(st.velocity.x, st.velocity.y, st.velocity.z);
        Wi = real3(st.spin.x, st.spin.y, st.spin.z);
        mi = st.velocity.w;
      } else {
        Xi = pos_[gi];
        Vi = vel_[gi];
        Wi = omega_[gi];
        mi = mass_[gi];
      }
      // Walls (static, so the partner's velocity is zero).
      const auto forgetWall = [&](int part) { this->forgetWall(s, part, held, rollingHistory); };
      // A wall contact (apart from the test, which `wall` below makes
      // inline: nine in ten of the three tests per sphere find no contact).
      const auto wallContact = [&](const typename L::WallHit& hit, const PairLaw& law, int kind, int part) {
        const size_t slot = size_t(s) * kWallParts + size_t(part);
        const real3 normal = -hit.normal;  // sphere -> wall
        // (dampingFor calls pow for a grain's mass against the law's reference)
        const Real damping = uniformMass_ ? uniformWallDamping_[kind] : L::dampingFor(law, mi);
        const real3 c = xi + normal * (ri - Real(0.5) * hit.overlap);
        const real3 vci = Vi + cross(Wi, c - Xi);
        real3 F;
        if (pairPath) {
          typename L::ContactHistory h;
          h.spring = wallSpring_[slot];
          // Without an epsd law every rolling spring stays +0: not read, not written.
          h.rollingSpring = rollingHistory ? wallRolling_[slot] : real3(Real(0));
          const typename L::ContactResult r = L::contactWithHistory(law, damping, normal, hit.overlap, -vci, Wi, h, dt);
          F = r.force;
          t += r.couple;
          wallSpring_[slot] = r.history.spring;
          if (rollingHistory) wallRolling_[slot] = r.history.rollingSpring;
          held = std::uint8_t(held | (1u << part));
        } else {
          F = L::contactForce(law, damping, normal, hit.overlap, -vci);
        }
        f += F;
        t += cross(c - Xi, F);
        ratio = std::max(ratio, hit.overlap / ri);
        ++contacts;
      };
      const auto wall = [&](const typename L::WallHit& hit, const PairLaw& law, int kind, int part) {
        if (!(hit.overlap > Real(0))) {
          forgetWall(part);
          return false;
        }
        wallContact(hit, law, kind, part);
        return true;
      };
      if (wall(L::floorContact(xi, ri), lawGF, kGrainFloor, kWallFloor)) pile = 1;
      if (culling) {
        // The funnel is fixed: a sphere that has moved less than the gap it
        // had when last tested cannot have reached it.
        const real3 moved = xi - wallCheckPos_[s];
        if (wallGap_[s] > Real(0) && dot(moved, moved) < wallGap_[s] * wallGap_[s]) {
          ++skipped;
        } else {
          const typename L::WallHit hit = L::funnelContact(funnel_, xi, ri);
          wall(hit, lawGW, kGrainFunnel, kWallFunnel);
          wallCheckPos_[s] = xi;
          wallGap_[s] = -hit.overlap * Real(0.999);  // a hair under the gap: rounding never lets a contact through
        }
      } else if (funnel_.enabled) {
        wall(L::funnelContact(funnel_, xi, ri), lawGW, kGrainFunnel, kWallFunnel);
      }
      if (gateClosed) {
        wall(L::gateContact(xi, ri, funnel_.centreX, funnel_.centreY, gateZ, gateR), lawGW, kGrainFunnel, kWallGate);
      } else {
        forgetWall(kWallGate);  // the gate has gone
      }
      if (pairPath) wallHeld_[size_t(s)] = held;
      sphereSums_[s] = ContactSums{f, ratio, t, pile ? Real(1) : Real(0)};
    }
    if (useLists_) contacts += pairContacts_;  // both sides of the pairs (their overlap ratios are in sphereSums_ already)
    contactSum_ += contacts;
    funnelSkipped_ += skipped;
  }

  // Stage: sum the children's forces and torques per grain, add gravity.
  // The largest overlap ratio of the step (pairs and walls: each sphere's
  // sums hold its own) is taken here too, where every awake sphere's sums
  // are read anyway (sphereContacts visits only the spheres near a wall).
  void reduceToGrains() {
    const int ng = int(awakeGrains_.size());
    Real maxRatio = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : maxRatio)
    for (int a = 0; a < ng; ++a) maxRatio = std::max(maxRatio, reduceGrain(awakeGrains_[a]));
    takeStepMaxOverlap(maxRatio);
  }
  // Grain g's force (gravity first, then its spheres' sums), torque and
  // pile contact; returns its spheres' largest overlap ratio.
  Real reduceGrain(int g) {
    real3 f = gravity_ * mass_[g], t(Real(0));
    int pile = 0;
    Real maxRatio = 0;
    for (int s = firstSphere_[g], e = firstSphere_[g] + sphereCountOf_[g]; s < e; ++s) {
      f += sphereSums_[s].force;
      t += sphereSums_[s].torque;
      pile |= sphereSums_[s].touchesPile != Real(0) ? 1 : 0;
      maxRatio = std::max(maxRatio, sphereSums_[s].overlapRatio);
    }
    force_[g] = f;
    torque_[g] = t;
    touchedPile_[g] = std::uint8_t(pile);
    return maxRatio;
  }
  void takeStepMaxOverlap(Real maxRatio) {
    stepMaxOverlap_ = double(maxRatio);
    sampleMaxOverlap_ = std::max(sampleMaxOverlap_, stepMaxOverlap_);
    runMaxOverlap_ = std::max(runMaxOverlap_, stepMaxOverlap_);
  }

  // velocity-verlet first half: kick by the previous forces, drift. The
  // batched kick (solver/simd/kick_kernel.h) runs the grains several at a
  // time in SIMD lanes where it applies and hands the others back to
  // kickGrain: the same result bit for bit.
  void kickAndDrift() {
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
  void runBatchedKick(simd::KickStage<Real> stage, void (*scalarKick)(void*, int)) {
    const int ng = int(awakeGrains_.size());
    simd::KickArgs<Real> args = kickArgs();
    args.scalarKick = scalarKick;
    const int chunks = (ng + kKickChunk - 1) / kKickChunk;
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (int c = 0; c < chunks; ++c) stage(args, c * kKickChunk, std::min(ng, (c + 1) * kKickChunk));
  }

  // The grain arrays for the batched kicks (the scalar kick is set by each).
  simd::KickArgs<Real> kickArgs() {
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

  void kickGrain(int g) {
    const Real h = Real(0.5) * dt_;
    vel_[g] += force_[g] * (h / mass_[g]);
    pos_[g] += vel_[g] * dt_;
    angMom_[g] += torque_[g] * h;
    const real3 w = L::angularVelocityFromMomentum(quat_[g], invInertia_[g], angMom_[g]);
    quat_[g] = L::integrateOrientation(quat_[g], w, dt_);
    omega_[g] = L::angularVelocityFromMomentum(quat_[g], invInertia_[g], angMom_[g]);
  }

  // velocity-verlet second half: the kick by the new forces.
  void closingKickGrain(int g) {
    const Real h = Real(0.5) * dt_;
    const real3 a = force_[g] / mass_[g];
    vel_[g] += a * h;
    angMom_[g] += torque_[g] * h;
    omega_[g] = L::angularVelocityFromMomentum(quat_[g], invInertia_[g], angMom_[g]);
  }

  // Stage: advance velocities and poses with the chosen scheme.
  void integrate(bool verlet) {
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
  // One grain's (forward or symplectic) Euler step.
  void eulerGrain(int g, Integrator scheme, Real dt) {
    const real3 a = force_[g] / mass_[g];
    if (scheme == Integrator::Euler) {
      // Forward Euler: positions move with the old velocities.
      pos_[g] += vel_[g] * dt;
      quat_[g] = L::integrateOrientation(quat_[g], omega_[g], dt);
      vel_[g] += a * dt;
      angMom_[g] += torque_[g] * dt;
    } else {
      // Symplectic Euler: kick, then drift with the new velocities.
      vel_[g] += a * dt;
      pos_[g] += vel_[g] * dt;
      angMom_[g] += torque_[g] * dt;
      const real3 w = L::angularVelocityFromMomentum(quat_[g], invInertia_[g], angMom_[g]);
      quat_[g] = L::integrateOrientation(quat_[g], w, dt);
    }
    omega_[g] = L::angularVelocityFromMomentum(quat_[g], invInertia_[g], angMom_[g]);
  }

  // Stage: funnel -> stream by position; pile is sticky and set by contact
  // with the floor or with a pile grain.
  void updateRegions() {
    const int ng = int(pos_.size());
    const RegionUpdate regions = regionUpdate();
#pragma omp parallel for num_threads(threads_) schedule(static) if (ng > kParallelGrainPass)
    for (int g = 0; g < ng; ++g) updateRegion(regions, g);
  }
  struct RegionUpdate {
    bool funnelScene;
    Real outletZ;
  };
  RegionUpdate regionUpdate() const {
    return {scene_.funnel.enabled && !scene_.hasExplicitGrains, Real(scene_.funnel.outletHeightM)};
  }
  void updateRegion(const RegionUpdate& r, int g) {
    if (region_[g] == kRegionPile) return;
    if (touchedPile_[g]) {
      region_[g] = kRegionPile;
      return;
    }
    if (region_[g] == kRegionFunnel && r.funnelScene && pos_[g].z < r.outletZ) region_[g] = kRegionStream;
  }

  // Stage: sleeping sets. Pile grains that stayed slow for sleep_time_s fall
  // asleep (velocity and spin set to zero: they become fixed obstacles);
  // sleepers flagged by a moving neighbour in sphereContacts wake. The set
  // changes rarely, so the awake lists are rebuilt only when it does.
  void updateSleep() {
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
        changed = true;
      }
    }
    if (changed) rebuildAwakeList();
  }

  // Non-zero if a component is an infinity or a NaN: x - x is +0 for
  // every finite x and a NaN for the others, so the or of its bits is 0
  // while all are finite; no branch (isfinite's tests, a branch each, cost
  // the float watchdog half again as much). GCC keeps x - x: without
  // -ffinite-math-only it may not fold it to 0.
  using Bits = std::conditional_t<sizeof(Real) == 8, std::uint64_t, std::uint32_t>;
  static Bits nonFiniteBits(const real3& v) {
    const Real zeroIfFinite[3] = {v.x - v.x, v.y - v.y, v.z - v.z};
    Bits bits[3];
    std::memcpy(bits, zeroIfFinite, sizeof bits);
    return bits[0] | bits[1] | bits[2];
  }

  // Stage: stop on NaN/Inf or an overlap beyond the allowed fraction of a radius.
  void watchdog() {
    const int ng = int(pos_.size());
    Bits anyBad = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(| : anyBad) if (ng > kParallelGrainPass)
    for (int g = 0; g < ng; ++g) anyBad |= nonFiniteBits(pos_[g]) | nonFiniteBits(vel_[g]) | nonFiniteBits(angMom_[g]);
    judge(anyBad);
  }
  // The watchdog's verdict, given the or of the grains' non-finite bits.
  void judge(Bits anyBad) {
    const int ng = int(pos_.size());
    const auto bad = [](const real3& v) { return !std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z); };
    int firstBad = ng;  // the lowest index, so the diagnostic does not depend on the thread count
    if (anyBad)
      for (int g = 0; g < ng && firstBad == ng; ++g)
        if (bad(pos_[g]) || bad(vel_[g]) || bad(angMom_[g])) firstBad = g;
    if (firstBad < ng) {
      const int g = firstBad;
      fail(g, bad(pos_[g]) ? "position" : bad(vel_[g]) ? "velocity" : "angular momentum", std::numeric_limits<double>::quiet_NaN());
    }
    if (!diag_.failed && stepMaxOverlap_ > scene_.integration.maxOverlapRatio) {
      int worst = 0;
      for (size_t s = 0; s < sphereSums_.size(); ++s)
        if (sphereSums_[s].overlapRatio > sphereSums_[worst].overlapRatio) worst = int(s);
      fail(sphereGrain_[worst], "overlap/radius (limit integration.max_overlap_ratio = " +
                                    std::to_string(scene_.integration.maxOverlapRatio) + ")",
           double(sphereSums_[worst].overlapRatio));
    }
  }

  void fail(int g, const std::string& quantity, double value) {
    diag_.failed = true;
    diag_.step = steps_ + 1;
    diag_.grainId = id_[g];
    diag_.quantity = quantity;
    diag_.value = value;
  }

  // A centre outside [lo, hi] (a NaN is not: the watchdog names it).
  static bool outsideBox(const real3& p, const real3& lo, const real3& hi) {
    return p.x < lo.x || p.y < lo.y || p.z < lo.z || p.x > hi.x || p.y > hi.y || p.z > hi.z;
  }
  // The same test without a branch: 1 if outside.
  static int outsideBoxBits(const real3& p, const real3& lo, const real3& hi) {
    return int(p.x < lo.x) | int(p.y < lo.y) | int(p.z < lo.z) | int(p.x > hi.x) | int(p.y > hi.y) | int(p.z > hi.z);
  }
  // Whether some grain's centre is outside [lo, hi]. In float the centres
  // are read as one flat array of reals, kGrainsABlock grains a block
  // against the box's bounds repeated x, y, z as they lie, so that the
  // compiler makes vector compares of the block: 0.067 -> 0.031 ms a step on
  // the dense pile, where the grain by grain test takes six compares and
  // branches a grain (which never miss). In double the block's compares
  // (two a vector in the baseline build) measured slower, 0.076 -> 0.126
  // ms, so doubles go grain by grain.
  static constexpr int kGrainsABlock = 16;
  bool anyOutside(const real3& lo, const real3& hi) const {
    static_assert(sizeof(real3) == 3 * sizeof(Real), "centres packed as x, y, z");
    const int ng = int(pos_.size());
    int any = 0;
    if constexpr (sizeof(Real) == 4) {
      const int blocks = ng / kGrainsABlock;
      constexpr int kReals = 3 * kGrainsABlock;
      Real low[kReals], high[kReals];
      for (int j = 0; j < kReals; ++j) {
        low[j] = j % 3 == 0 ? lo.x : j % 3 == 1 ? lo.y : lo.z;
        high[j] = j % 3 == 0 ? hi.x : j % 3 == 1 ? hi.y : hi.z;
      }
      const Real* centres = &pos_.data()->x;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(| : any) if (ng > kParallelGrainPass)
      for (int b = 0; b < blocks; ++b) {
        const Real* block = centres + size_t(b) * kReals;
        int out = 0;
        for (int j = 0; j < kReals; ++j) out |= int(block[j] < low[j]) | int(block[j] > high[j]);
        any |= out;
      }
      for (int g = blocks * kGrainsABlock; g < ng; ++g) any |= int(outsideBox(pos_[size_t(g)], lo, hi));
    } else {
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(| : any) if (ng > kParallelGrainPass)
      for (int g = 0; g < ng; ++g)
        if (outsideBox(pos_[size_t(g)], lo, hi)) any = 1;
    }
    return any != 0;
  }

  // Stage: grains whose centre left the domain box are removed and counted.
  void removeEscaped() {
    const real3 lo(scene_.domain.minM), hi(scene_.domain.maxM);
    const int ng = int(pos_.size());
    std::vector<int> keep;
    const bool any = escapeKnown_ ? escapeAny_ : anyOutside(lo, hi);
    escapeKnown_ = false;
    if (any) {
      for (int g = 0; g < ng; ++g) {
        if (outsideBox(pos_[g], lo, hi)) ++removed_;
        else keep.push_back(g);
      }
      permuteGrains(keep);
      return;
    }
    // Every so often, renumber grains along the grid so that neighbours in
    // space are neighbours in memory (the contact stage reads partners'
    // grain data at random otherwise). Results do not depend on the order.
    // (Halves west and east of the median x, each from the floor up, were
    // tried in session 12: they balance two threads' pair work, but gave
    // +2 % on one thread and nothing measurable on two, and the GPU
    // backend renumbers as this does, its tests grain for grain.)
    if (++stepsSinceReorder_ >= kReorderInterval) {
      stepsSinceReorder_ = 0;
      std::vector<std::pair<unsigned, int>> order(ng);
      for (int g = 0; g < ng; ++g) {
        const int ix = cellCoord(pos_[g].x, origin_.x), iy = cellCoord(pos_[g].y, origin_.y), iz = cellCoord(pos_[g].z, origin_.z);
        order[g] = {(unsigned(iz) << 20) ^ (unsigned(iy) << 10) ^ unsigned(ix), g};
      }
      std::stable_sort(order.begin(), order.end());
      for (int g = 0; g < ng; ++g) keep.push_back(order[g].second);
      permuteGrains(keep);
    }
  }

  // Stage (fill.mode continuous): every queued grain that is due goes in,
  // in pour order, by the shared rule of solver/insertion.h (a centre drawn
  // in the insertion region whose bounding sphere overlaps no sphere; the
  // funnel wall is kept away by the region itself; a grain that finds no
  // room waits to the next batch with the grains behind it, counted; none is
  // ever placed overlapping). Serial and drawn from its own seeded stream:
  // the same for every thread count, and the GPU backend draws the same way.
  void insertDue() {
    // Batched insertion (fill.insertion_interval_s): only every so many steps.
    if (!insertionBatchStep(substepCount_, insertionEverySteps_)) return;
    const double now = insertionStepTime(substepCount_, double(dt_));
    const double dueBy = insertionDueBy(substepCount_, double(dt_));
    if (nextQueued_ >= queue_.size() || queue_[nextQueued_].dueTimeS > dueBy) return;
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

  // Rebuilds the grain and sphere arrays in the order given (a subset drops grains).
  void permuteGrains(const std::vector<int>& order) {
    const bool parkedAlready = carriedPending_;
    harvestHistory();  // while the lists still match the old numbering
    // Where each new sphere's parked record is (restoreFromParked):
    // through the mapping of an earlier renumbering since the parking, or
    // straight when the lists were parked just now.
    if (carriedPending_ && !carriedReady_ && (!parkedAlready || parkedSphereOfValid_)) {
      std::vector<int> parkedOf;
      const int mapped = int(parkedSphereOf_.size());
      for (int g : order)
        for (int k = 0; k < sphereCountOf_[size_t(g)]; ++k) {
          const int old = firstSphere_[size_t(g)] + k;
          parkedOf.push_back(!parkedAlready ? old : old < mapped ? parkedSphereOf_[size_t(old)] : -1);
        }
      parkedSphereOf_.swap(parkedOf);
      parkedSphereOfValid_ = true;
    } else {
      parkedSphereOf_.clear();
      parkedSphereOfValid_ = false;
    }
    const auto gather = [&](auto& v) {
      std::remove_reference_t<decltype(v)> out;
      out.reserve(order.size());
      for (int g : order) out.push_back(v[g]);
      v.swap(out);
    };
    std::vector<real3> offsets;
    std::vector<Real> radii;
    std::vector<int> owner, first, count;
    std::vector<real3> wallSpring, wallRolling;
    for (size_t w = 0; w < order.size(); ++w) {
      const int g = order[w];
      first.push_back(int(offsets.size()));
      count.push_back(sphereCountOf_[g]);
      for (int k = 0; k < sphereCountOf_[g]; ++k) {
        const int s = firstSphere_[g] + k;
        offsets.push_back(bodyOffset_[s]);
        radii.push_back(radius_[s]);
        owner.push_back(int(w));
        if (pairPath_)
          for (int part = 0; part < kWallParts; ++part) {
            wallSpring.push_back(wallSpring_[size_t(s) * kWallParts + size_t(part)]);
            wallRolling.push_back(wallRolling_[size_t(s) * kWallParts + size_t(part)]);
          }
      }
    }
    wallSpring_.swap(wallSpring);
    wallRolling_.swap(wallRolling);
    wallHeld_.clear();
    gather(pos_); gather(vel_); gather(quat_); gather(invInertia_); gather(angMom_); gather(omega_);
    gather(mass_); gather(force_); gather(torque_); gather(layer_); gather(region_); gather(id_);
    gather(boundingRadius_); gather(asleep_); gather(stillTime_);
    firstSphere_.swap(first);
    sphereCountOf_.swap(count);
    bodyOffset_.swap(offsets);
    radius_.swap(radii);
    sphereGrain_.swap(owner);
    resizeSphereArrays();
  }

  Scene scene_;
  int threads_;
  PairLaw laws_[kPairKinds];
  Real dt_;
  int substeps_ = 1;
  real3 gravity_;
  ImpactZone impact_;  // the stream's landing zone, left out of kinetic_flank
  FunnelShape funnel_;
  bool gateOpen_ = true;
  Real cellSize_;
  real3 origin_;

  // grains (one entry per grain)
  std::vector<real3> pos_, vel_, angMom_, omega_, force_, torque_, invInertia_;
  std::vector<real4> quat_;
  std::vector<Real> mass_;
  std::vector<int> layer_, region_, id_, firstSphere_, sphereCountOf_;
  std::vector<std::uint8_t> touchedPile_ = {};
  // sleeping sets (savings.sleep)
  std::vector<Real> boundingRadius_, stillTime_;
  std::vector<std::uint8_t> asleep_, wake_;
  std::vector<int> awakeSpheres_, awakeGrains_;
  int awakeGrainCount_ = 0;
  Real sleepSpeed_ = 0, wakeMargin_ = 0;
  // Verlet neighbour lists (savings.neighbour_skin_ratio > 0)
  bool useLists_ = false;
  Real skin_ = 0;
  std::vector<unsigned> listStart_;
  std::vector<int> listPartner_;
  using HistoryVector = simd::HistoryVector<Real>;  // a pair's spring, padded to four reals
  std::vector<int> pairOwner_;  // list entry -> its owner (the lower-numbered sphere)
  using SphereState = simd::SphereState<Real>;
  using ContactSums = simd::ContactSums<Real>;  // a sphere's force, torque, overlap ratio and pile flag
  using SumRows = simd::SumRows<Real>;
  // The pair stage's chunks of owners and their spilled partner sides
  // (simd::PairChunk): chunk c's room starts at spillStart_[c].
  std::vector<simd::PairChunk<Real>> pairChunks_;
  std::vector<int> pairChunkStart_;  // the first owner of each pair-stage chunk, then n (choosePairChunks)
  SpillJoinPlan spillJoins_;  // which chunks' rows join which (planSpillJoins)
  std::unique_ptr<std::atomic<int>[]> joinPending_;
  int joinPendingSize_ = 0;
  std::vector<unsigned> pairCost_;  // per owner: its cost in the pair stage, as the lists were built
  std::vector<unsigned> spillStart_;
  std::vector<int> spillReach_;  // per chunk: the highest partner of its listed pairs, -1 if none lies past the chunk
  std::vector<ContactSums> spillRows_;
  std::vector<int> spillTarget_;
  std::vector<SphereState> sphereState_;
  bool uniformMass_ = false;  // every grain of the run (queued ones too) has the same mass
  Real uniformDamping_ = 0;   // then: the grain-grain damping coefficient of every pair
  Real uniformWallDamping_[kPairKinds] = {};  // and of every wall contact, per law (the floor's and funnel's)
  long pairContacts_ = 0;
  // persistent contacts (history beside the list entries; wall contacts per
  // sphere and wall part) and the couples of rolling resistance
  static constexpr int kWallFloor = 0, kWallFunnel = 1, kWallGate = 2, kWallParts = 3;
  bool history_ = false, rolling_ = false, rollingHistory_ = false, pairPath_ = false, carriedPending_ = false, carriedReady_ = false;
  // lists parked by harvestHistory until the next build takes their histories
  std::vector<unsigned> parkedStart_;
  std::vector<int> parkedPartner_;
  std::vector<HistoryVector> parkedSpring_, parkedRolling_;
  std::vector<std::uint32_t> parkedUid_;
  std::vector<int> parkedSphereOf_;  // after a renumbering: each sphere's index in the parked lists (-1: none)
  bool parkedSphereOfValid_ = false;
  static constexpr int kListChunk = 256;
  // The batched pair stage of this CPU (nullptr: the scalar loop).
  const char* pairStageIsa_ = "scalar";
  simd::PairStage<Real> batchedPairStage_ = simd::bestPairStage<Real>(&pairStageIsa_);
  simd::KickStage<Real> batchedKick_ = simd::bestKickStage<Real>();
  simd::KickStage<Real> batchedClosingKick_ = simd::bestClosingKickStage<Real>();
  static constexpr int kKickChunk = 1024;  // grains a task of the batched kick
  // The least owners of a pair-stage chunk on average (simd::PairChunk,
  // choosePairChunks). Longer than the span of a sphere's partners in sphere
  // order (up to an xy-slab of the grid, ~2,000 spheres on the dense bench
  // pile), or most partner sides spill (2,048 measured 0.93x on two
  // threads, 8,192 1.00x; docs/performance.md, session 11).
  static constexpr int kPairChunkOwners = 4096;
  static constexpr int kMaxPairChunks = 1024;
  // A touching pair's cost in choosePairChunks, against 1 for a listed pair
  // (whose distance alone is computed).
  static constexpr unsigned kTouchingPairCost = 3;
  // SANDPILE_PAIR_CHUNK (for tests and benchmarks, like SANDPILE_SIMD):
  // another least chunk length, 1 to 2^20 owners (a short one makes most
  // partner sides spill, which is what the tests want to see).
  static int pairChunkOwnersFromEnvironment() {
    const char* v = std::getenv("SANDPILE_PAIR_CHUNK");
    if (!v || !*v) return kPairChunkOwners;
    char* end = nullptr;
    const long owners = std::strtol(v, &end, 10);
    if (*end == '\0' && owners >= 1 && owners <= (1L << 20)) return int(owners);
    std::fprintf(stderr, "sandpile: SANDPILE_PAIR_CHUNK=%s ignored (allowed: an integer from 1 to 1048576); %d owners a chunk\n", v,
                 kPairChunkOwners);
    return kPairChunkOwners;
  }
  const int pairChunkOwners_ = pairChunkOwnersFromEnvironment();
  // SANDPILE_KEYED_HISTORY=1 (for tests): after a renumbering, restore the
  // histories by the pairs' stable keys (the checkpoint's way) instead of
  // through the renumbering (restoreFromParked).
  const bool keyedHistoryOnly_ = [] {
    const char* v = std::getenv("SANDPILE_KEYED_HISTORY");
    return v && std::strcmp(v, "1") == 0;
  }();
  static constexpr int kWallPrefetchSpheres = 8;  // sphereContacts: how far ahead the wall springs are fetched
  static constexpr unsigned kPrefetchPairs = 6;  // pairForces reads partners' records this far ahead
  // Light per-grain passes go parallel only above this many grains: below,
  // waking the second thread costs more than the pass.
  static constexpr int kParallelGrainPass = 32768;
  std::vector<std::vector<int>> chunkPartners_;  // buildNeighbourLists' per-chunk buffers
  std::vector<HistoryVector> pairSpring_, pairRolling_;  // beside the list entries
  std::vector<std::uint8_t> pairHeld_;  // per list entry: 0 once the batched stage knows its histories are +0
  std::vector<real3> wallSpring_, wallRolling_;
  // Per sphere, bit `part`: its wall history of that part may be non-zero
  // (sphereContacts keeps it; cleared, it is all set again, to be safe). An
  // open wall contact with the bit clear has nothing to forget: the slots of
  // the spheres away from the walls are not read at all.
  std::vector<std::uint8_t> wallHeld_;
  // The spheres that may touch a wall until the lists go stale (buildWallCandidates).
  std::vector<int> wallCandidates_;
  std::vector<std::uint8_t> wallCandidate_;
  bool wallCandidatesValid_ = false;
  std::vector<CarriedContact> carried_;
  std::vector<real3> listPos_;
  bool listGateOpen_ = true;  // the gate as the lists were built (their wall candidates)
  bool movedHalfSkin_ = false;  // updateSpheres' test: some sphere has moved half the skin since the lists were built
  std::int64_t listBuilds_ = 0, wakeUps_ = 0;
  // wall culling (savings.wall_culling): where each sphere's funnel gap was measured
  std::vector<real3> wallCheckPos_;
  std::vector<Real> wallGap_;
  // spheres (one entry per child sphere)
  std::vector<real3> bodyOffset_, spherePos_, lever_;
  std::vector<Real> radius_;
  std::vector<int> sphereGrain_;
  std::vector<ContactSums> sphereSums_;  // what each sphere's contacts sum to (its force for the frames)
  // grid
  std::vector<unsigned> sphereKey_, sphereBucket_, bucketStart_, cursor_, sorted_, sortedKey_;
  std::vector<real4> sortedPos_;
  std::vector<int> sortedGrain_;
  unsigned tableMask_ = 0;
  int stepsSinceReorder_ = 0;
  const bool timeStages_ = stageTimesRequested();
  double stageWallS_[kStageCount] = {};
  std::vector<double> pairThreadBusyS_;
  // continuous fill: the grains still to pour (in order) and where they go
  std::vector<GrainInit> queue_;
  size_t nextQueued_ = 0;
  InsertionRegion insertion_;
  std::mt19937_64 insertionRng_;
  int nextId_ = 0;                    // ids are history keys: never reused
  std::int64_t insertionWaits_ = 0;
  std::int64_t insertionEverySteps_ = 1;  // fill.insertion_interval_s in integration steps
  double lastInsertionS_ = -1;

  std::int64_t steps_ = 0, substepCount_ = 0, sphereSteps_ = 0, contactSum_ = 0, awakeSphereSteps_ = 0, funnelSkipped_ = 0;
  int removed_ = 0;
  // Whether some centre is outside the domain box (escapeAny_), as the
  // fused kick found it at the end of its drift (kickAndUpdateSpheres): the
  // next step's removeEscaped takes it instead of a pass over the grains of
  // its own (a parallel region: 0.05 ms a step on two threads). Only the
  // drift moves a centre between the two (the closing kick changes
  // velocities); with an Euler scheme the fused end of the step drifts and
  // tests. Appending a grain, or a step without the fused pass
  // (removeEscaped clears it), forgets it.
  bool escapeKnown_ = false, escapeAny_ = false;
  double stepMaxOverlap_ = 0, sampleMaxOverlap_ = 0, runMaxOverlap_ = 0;
  Diagnostic diag_;
};

}  // namespace

std::unique_ptr<Backend> makeCpuBackend(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model,
                                        Precision precision, int threads) {
  if (precision == Precision::Float) return std::make_unique<CpuSolver<float>>(scene, grains, model, threads);
  return std::make_unique<CpuSolver<double>>(scene, grains, model, threads);
}

std::unique_ptr<Backend> makeCpuBackendFromCheckpoint(const Scene& scene, const std::vector<GrainInit>& grains,
                                                      const ResolvedModel& model, const SolverCheckpoint& c, int threads,
                                                      std::string& error) {
  size_t queued = 0;
  for (const GrainInit& g : grains) queued += g.queued ? 1 : 0;
  if (c.backend != "cpu-double" && c.backend != "cpu-float") {
    error = "the checkpoint was written by the " + c.backend + " backend; only CPU checkpoints can be resumed";
    return nullptr;
  }
  if (c.insertedGrains < 0 || size_t(c.insertedGrains) > queued) {
    error = "the checkpoint has " + std::to_string(c.insertedGrains) + " grains inserted, the scene queues only " +
            std::to_string(queued) + ": it belongs to another scene";
    return nullptr;
  }
  if (c.pairKey.size() && !(modelHasHistory(model))) {
    error = "the checkpoint holds contact history but the scene's contact law keeps none: it belongs to another scene";
    return nullptr;
  }
  if (c.backend == "cpu-float") return std::make_unique<CpuSolver<float>>(scene, grains, model, threads, &c);
  return std::make_unique<CpuSolver<double>>(scene, grains, model, threads, &c);
}

}  // namespace sp
