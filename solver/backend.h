#pragma once
// The interface every backend (CPU reference, GPU) offers the run loop, the
// app and the tests: step, sample, snapshot.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "solver/checkpoint.h"
#include "solver/contact_model.h"
#include "solver/fill.h"
#include "solver/scene.h"

namespace sp {

/// One row of energy.csv (design.md section 3). Energies in J.
struct EnergySample {
  double timeS = 0;
  double potentialJ = 0;         // sum m g z of grain centres (z above the floor)
  double potentialPileJ = 0;     // the same over the pile grains: a growing pile's own E_p
  double kineticJ = 0;           // translational, all grains
  double kineticPileJ[3] = {0, 0, 0};
  double kineticFlankJ = 0;      // translational, pile grains outside the impact zone (fill.h, ImpactZone)
  double kineticStreamJ[3] = {0, 0, 0};
  double rotationalJ[3] = {0, 0, 0};  // 1/2 omega_a L_a per world axis, all grains
  int grainsPerRegion[3] = {0, 0, 0};
  double maxOverlapRatio = 0;    // largest overlap / radius over the last sample interval
  /// Mass of the pile grains whose centre is above the floor plane z = 0:
  /// on a bounded plate, the mass the plate carries (Held's signal) [kg].
  double pileMassKg = 0;
  int removedGrains = 0;         // grains that have left the domain since t = 0
};

/// Everything a frame writer needs, in double, one entry per sphere / grain.
struct Snapshot {
  double timeS = 0;
  std::int64_t step = 0;
  // spheres
  std::vector<Vec3d> spherePositionM, sphereVelocityMps;
  std::vector<double> sphereRadiusM;
  std::vector<int> sphereGrain;  // index into the grain arrays below
  std::vector<Vec3d> sphereForceN;
  // grains
  std::vector<int> grainId, grainLayer, grainRegion;
  std::vector<Vec3d> grainPositionM, grainVelocityMps, grainAngularVelocityRadps;
  std::vector<Vec4d> grainOrientation;
};

/// A stop of the numerical watchdog: which grain, which step, what quantity.
struct Diagnostic {
  bool failed = false;
  std::int64_t step = 0;
  int grainId = -1;
  std::string quantity;
  double value = 0;
  std::string message() const;
};

struct RunStats {
  std::int64_t steps = 0;
  std::int64_t sphereSteps = 0;
  double contactsPerStep = 0;   // mean over the run
  int removedGrains = 0;
  double maxOverlapRatio = 0;   // over the whole run
  std::int64_t awakeSphereSteps = 0;  // sphere-steps that went through the force loop (savings.sleep)
  std::int64_t funnelTestsSkipped = 0;  // funnel wall tests left out (savings.wall_culling)
  int sleepingGrains = 0;       // now
  std::int64_t wakeUps = 0;     // sleeping grains woken so far (savings.sleep)
  std::int64_t contactSlotOverflows = 0;  // GPU: contacts beyond a sphere's history slots (computed without history)
  std::int64_t neighbourListBuilds = 0;  // Verlet-list rebuilds (savings.neighbour_skin_ratio)
  // fill.mode "continuous"
  int plannedInsertions = 0;    // grains the pour inserts in all (the layers' counts)
  int insertedGrains = 0;       // inserted so far
  std::int64_t insertionWaitSteps = 0;  // steps in which a due grain found no room and waited
  double lastInsertionTimeS = -1;       // when the last grain so far went in (-1: none yet)
  // CPU, with CpuOptions::stageTimes (SANDPILE_STAGE_TIMES=1; else empty):
  // wall seconds spent in each named stage of the step so far, in step
  // order, and in the pair stage each thread's own busy seconds (the
  // difference to the stage's wall time is its wait for the slowest thread).
  std::vector<std::pair<std::string, double>> stageWallS;
  std::vector<double> pairStageThreadBusyS;
};

class Backend {
 public:
  virtual ~Backend() = default;
  /// Advances n steps of the integration step. Stops early on a watchdog trip.
  virtual void step(std::int64_t n) = 0;
  virtual EnergySample sample() = 0;
  virtual Snapshot snapshot() = 0;
  virtual const Diagnostic& diagnostic() const = 0;
  virtual RunStats stats() const = 0;
  virtual double time() const = 0;
  virtual std::int64_t stepCount() const = 0;
  virtual int grainCount() const = 0;
  virtual int sphereCount() const = 0;
  virtual std::string name() const = 0;
  virtual std::string device() const = 0;
  /// Everything needed to go on from this step exactly (solver/checkpoint.h);
  /// false when the backend cannot (the GPU backend). It only reads the
  /// state: a run's results do not depend on how often it is checkpointed,
  /// and a run resumed from the checkpoint goes on bit-identically.
  virtual bool checkpoint(SolverCheckpoint& out) const {
    (void)out;
    return false;
  }
};

/// Parameters derived from a scene once, shared by every backend.
struct ResolvedModel {
  PairLawD laws[kPairKinds];
  double reducedMassKg[kPairKinds] = {0, 0, 0};
  double stepS = 0;      // integration step actually used (after sub-stepping)
  int substeps = 1;      // integration steps per scene time step
  StabilityEstimate stability;
  std::vector<std::string> warnings;
  std::string refusal;   // non-empty when the time-step policy refuses the scene
};

/// Most integration substeps per scene time step the `substep` policy takes.
constexpr int kMaxSubsteps = 1000;

/// Resolves the contact laws and applies the time-step policy.
ResolvedModel resolveModel(const Scene& scene, const std::vector<GrainInit>& grains);

/// Largest impact speed a contact of the given pair kind can meet: free fall
/// from the highest grain to the floor plus the fastest explicit grain (twice
/// that for grain-grain: two grains may meet head-on).
double maxImpactSpeed(const Scene& scene, const std::vector<GrainInit>& grains, int pair);

/// How the CPU backend works, for tests and benchmarks: none of these
/// changes a result (each is tested to give the same bits), only which way
/// the same arithmetic is done and what is measured. The instruction set of
/// the batched stages is the environment's SANDPILE_SIMD (docs/performance.md).
struct CpuOptions {
  bool fusedPasses = true;         // where every grain is awake, the per-grain stages as one pass (false: one by one)
  int pairChunkOwners = 4096;      // the least owners of a pair-stage chunk on average, 1 to 2^20 (short: most sides spill)
  bool keyedHistory = false;       // after a renumbering, the histories by the pairs' stable keys (the checkpoint's way)
  bool stageTimes = false;         // RunStats::stageWallS and pairStageThreadBusyS (also SANDPILE_STAGE_TIMES=1)
  /// The defaults, with stageTimes from SANDPILE_STAGE_TIMES=1 (what `sandpile run` and `bench` use).
  static CpuOptions fromEnvironment();
};

std::unique_ptr<Backend> makeCpuBackend(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model,
                                        Precision precision, int threads, const CpuOptions& options = CpuOptions::fromEnvironment());

/// The CPU backend (in the checkpoint's precision) going on from a checkpoint
/// of the same scene; `grains` is the scene's fill (buildInitialGrains: its
/// queued grains are the ones still to insert). nullptr and `error` when the
/// checkpoint cannot belong to this scene.
std::unique_ptr<Backend> makeCpuBackendFromCheckpoint(const Scene& scene, const std::vector<GrainInit>& grains,
                                                      const ResolvedModel& model, const SolverCheckpoint& checkpoint, int threads,
                                                      std::string& error, const CpuOptions& options = CpuOptions::fromEnvironment());

}  // namespace sp
