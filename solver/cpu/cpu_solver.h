#pragma once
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
//
// The class is declared here, its stages are defined one file a stage in
// solver/cpu/ (each instantiates its own members for float and double), the
// per-grain and per-sphere kernels that several stages call in their loops
// in solver/cpu/kernels.h (so that they are inlined there).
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

namespace sp::cpu {

// A test's access to the stages one at a time (tests/solver/test_cpu_stages.cpp
// defines it): it builds a stage's inputs and checks what the stage alone
// made of them.
template <class Real>
struct StageProbe;

template <class Real>
class CpuSolver final : public Backend {
  friend struct StageProbe<Real>;
  using L = Law<Real>;
  using real3 = Vec3<Real>;
  using real4 = Vec4<Real>;
  using PairLaw = typename L::PairLaw;
  using FunnelShape = typename L::FunnelShape;
  using PlateShape = typename L::PlateShape;

 public:
  CpuSolver(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model, int threads, const CpuOptions& options,
            const SolverCheckpoint* resume = nullptr);

  bool checkpoint(SolverCheckpoint& c) const override;

  void step(std::int64_t n) override;
  double time() const override { return double(steps_) * double(dt_) * substeps_; }
  std::int64_t stepCount() const override { return steps_; }
  int grainCount() const override { return int(pos_.size()); }
  int sphereCount() const override { return int(spherePos_.size()); }
  const Diagnostic& diagnostic() const override { return diag_; }
  std::string name() const override { return sizeof(Real) == 4 ? "cpu-float" : "cpu-double"; }
  std::string device() const override;
  RunStats stats() const override;

  EnergySample sample() override;

  Snapshot snapshot() override;

 private:
  void load(const std::vector<GrainInit>& grains);
  // Every per-grain array that travels with its grain, beside the
  // checkpoint's array of it: renumbering, checkpoint and restore walk this
  // one list, so a new field cannot be left out of one of them. (The sphere
  // ranges, firstSphere_ and sphereCountOf_, follow from the grains' order.)
  template <class Self, class Visit>
  static void forEachGrainField(Self& self, Visit&& visit) {
    visit(self.pos_, &SolverCheckpoint::position);
    visit(self.vel_, &SolverCheckpoint::velocity);
    visit(self.angMom_, &SolverCheckpoint::angularMomentum);
    visit(self.omega_, &SolverCheckpoint::angularVelocity);
    visit(self.force_, &SolverCheckpoint::force);
    visit(self.torque_, &SolverCheckpoint::torque);
    visit(self.invInertia_, &SolverCheckpoint::inverseInertia);
    visit(self.quat_, &SolverCheckpoint::orientation);
    visit(self.mass_, &SolverCheckpoint::mass);
    visit(self.layer_, &SolverCheckpoint::layer);
    visit(self.region_, &SolverCheckpoint::region);
    visit(self.id_, &SolverCheckpoint::grainId);
    visit(self.boundingRadius_, &SolverCheckpoint::boundingRadius);
    visit(self.stillTime_, &SolverCheckpoint::stillTime);
    visit(self.asleep_, &SolverCheckpoint::asleep);
  }
  // A checkpoint's array from the solver's (doubles for reals), and back.
  template <class To, class From>
  static void convertInto(std::vector<To>& to, const std::vector<From>& from) {
    to.clear();
    to.reserve(from.size());
    for (const From& v : from) to.push_back(To(v));
  }

  void restore(const SolverCheckpoint& c);

  void restoreLists(const SolverCheckpoint& c);

  // The lists match the sphere numbering (between steps they always do
  // where lists are used, once the first force pass has built them).
  bool listsBuilt() const { return listStart_.size() == spherePos_.size() + 1 && listPos_.size() == spherePos_.size(); }

  void appendGrain(const GrainInit& g);

  void resizeSphereArrays();

  void rebuildAwakeList();

  void integrationStep();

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
  // (CpuOptions::fusedPasses false, for tests: the stages one by one.)
  bool fusedPassesApply() const { return options_.fusedPasses && !scene_.savings.sleep && awakeGrains_.size() == pos_.size(); }

  int fusedChunk() const;

  // The sphere range of grains [begin, end).
  int firstSphereOf(int grain) const { return grain < int(pos_.size()) ? firstSphere_[size_t(grain)] : int(spherePos_.size()); }

  void kickAndUpdateSpheres();

  void reduceIntegrateAndCheck(bool verlet);

  void computeForces(bool spheresUpdated = false, bool reduce = true);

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
  template <class F>
  void timed(Stage stage, F&& run) {
    if (!options_.stageTimes) {
      run();
      return;
    }
    const double start = omp_get_wtime();
    run();
    stageWallS_[stage] += omp_get_wtime() - start;
  }

  bool listsStale() const;

  void buildNeighbourLists();

  void planSpillJoins(int chunks);

  void pairChunkDone(int c);

  // The pair stage's chunks of owners (cutPairChunks). The cost of an owner
  // is 1 + its listed pairs + kTouchingPairCost per pair that touches as
  // the lists are built: the law runs on the touching ones only, and the
  // bottom of a pile has more of them (on the dense bench pile the first
  // eighth of the spheres had 18 % more contacts than the last, and the pair
  // stage's first thread ran 7-30 % longer than the second with chunks of
  // equal owners).
  void choosePairChunks() { pairChunkStart_ = cutPairChunks(pairCost_, options_.pairChunkOwners, kMaxPairChunks); }

  void buildWallCandidates();
  void forgetWall(int s, int part, std::uint8_t& held, bool rollingHistory);

  // (Sleepers leave and join the awake list between builds: not with sleep.)
  bool wallCandidatesApply() const { return useLists_ && scene_.savings.wallCulling && !scene_.savings.sleep; }

  std::uint32_t sphereUid(int s) const;
  static std::uint64_t pairKey(std::uint32_t a, std::uint32_t b);

  struct CarriedContact {
    std::uint64_t key;
    real3 spring, rollingSpring;
    bool operator<(const CarriedContact& o) const { return key < o.key; }
  };

  std::vector<CarriedContact> keyedHistories() const;
  static void addKeyed(std::vector<CarriedContact>& out, std::uint32_t a, std::uint32_t b, const real3& spring, const real3& rollingSpring);

  void harvestHistory();

  void ensureCarried();

  bool parkedNumberingHolds();

  void restoreHistory();

  template <class ParkedOf>
  void restoreFromParked(ParkedOf parkedOf, bool renumbered);

  void clearHistory();

  void pairForces();

  void pairChunkScalar(simd::PairChunk<Real>& chunk);

  bool batchedPairApplies() const;

  void pairForcesBatched();

  void wakeTest(int s, int sj, bool iAsleep, Real near, Real dist2, Real wake2);

  void updateSpheres();

  struct SphereUpdate {
    bool pack, sleeping, testStale;
    Real limit2;
  };
  SphereUpdate sphereUpdate();
  bool updateSphere(const SphereUpdate& u, int s);

  int cellCoord(Real x, Real o) const;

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

  void buildGrid();

  void sphereContacts();

  void reduceToGrains();
  Real reduceGrain(int g);
  void takeStepMaxOverlap(Real maxRatio);

  void kickAndDrift();

  void runBatchedKick(simd::KickStage<Real> stage, void (*scalarKick)(void*, int));

  simd::KickArgs<Real> kickArgs();

  void kickGrain(int g);

  void closingKickGrain(int g);

  void integrate(bool verlet);
  void eulerGrain(int g, Integrator scheme, Real dt);

  void updateRegions();
  struct RegionUpdate {
    bool funnelScene;
    Real outletZ;
  };
  RegionUpdate regionUpdate() const;
  void updateRegion(const RegionUpdate& r, int g);

  void updateSleep();

  // Non-zero if a component is an infinity or a NaN: x - x is +0 for
  // every finite x and a NaN for the others, so the or of its bits is 0
  // while all are finite; no branch (isfinite's tests, a branch each, cost
  // the float watchdog half again as much). GCC keeps x - x: without
  // -ffinite-math-only it may not fold it to 0.
  using Bits = std::conditional_t<sizeof(Real) == 8, std::uint64_t, std::uint32_t>;
  static Bits nonFiniteBits(const real3& v);

  void watchdog();
  void judge(Bits anyBad);

  void fail(int g, const std::string& quantity, double value);

  static bool outsideBox(const real3& p, const real3& lo, const real3& hi);
  static int outsideBoxBits(const real3& p, const real3& lo, const real3& hi);
  // Whether some grain's centre is outside [lo, hi]. In float the centres
  // are read as one flat array of reals, kGrainsABlock grains a block
  // against the box's bounds repeated x, y, z as they lie, so that the
  // compiler makes vector compares of the block: 0.067 -> 0.031 ms a step on
  // the dense pile, where the grain by grain test takes six compares and
  // branches a grain (which never miss). In double the block's compares
  // (two a vector in the baseline build) measured slower, 0.076 -> 0.126
  // ms, so doubles go grain by grain.
  static constexpr int kGrainsABlock = 16;
  bool anyOutside(const real3& lo, const real3& hi) const;

  void removeEscaped();

  void insertDue();
  double apexTop() const;

  void permuteGrains(const std::vector<int>& order);

  Scene scene_;
  int threads_;
  CpuOptions options_;  // (solver/backend.h)
  PairLaw laws_[kPairKinds];
  Real dt_;
  int substeps_ = 1;
  real3 gravity_;
  ImpactZone impact_;  // the stream's landing zone, left out of kinetic_flank
  FunnelShape funnel_;
  PlateShape plate_{};          // scene.plate, when bounded
  bool plateBounded_ = false;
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
  Real sleepSpeed_ = 0, wakeSpeed_ = 0, wakeMargin_ = 0;
  // savings.sleep: the sleepers' sphere records stand still, so updateSpheres
  // walks the awake spheres only while sleepersCurrent_ (false after any
  // change of the sphere arrays: then one full pass), and the spheres of
  // the grains that fell asleep since the last pass (fellAsleep_) once more.
  bool sleepersCurrent_ = false;
  std::vector<int> fellAsleep_;
  // Per sphere, 1 while its grain sleeps (with lists): what the pair stage
  // tests before it reads a partner's record, so a pair of sleepers costs a
  // byte, not a cache line.
  std::vector<std::uint8_t> sphereAsleep_;
  // The list owners the pair stage visits while some grains sleep: those
  // awake or with an awake partner, in sphere order (a pair of sleepers
  // does nothing). Taken again when the lists or the awake set change.
  std::vector<int> activeOwners_;
  bool activeOwnersDirty_ = true;
  void findActiveOwners();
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
  // threads, 8,192 1.00x; docs/performance.md).
  static constexpr int kPairChunkOwners = 4096;
  static constexpr int kMaxPairChunks = 1024;
  // A touching pair's cost in choosePairChunks, against 1 for a listed pair
  // (whose distance alone is computed).
  static constexpr unsigned kTouchingPairCost = 3;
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

// Each stage file instantiates the members it defines, for both precisions.
#define SANDPILE_CPU_FOR_EACH_REAL(INSTANTIATE) INSTANTIATE(float) INSTANTIATE(double)

}  // namespace sp::cpu
