// Checkpoint and resume on the CPU: a run resumed from a checkpoint
// (through the checkpoint.bin encoding) goes on bit-identically to the run
// that wrote it, in double and float, for 1 and 2 threads, with per-contact
// history, sleeping sets and the continuous fill; and taking checkpoints
// changes nothing in the run that takes them.
#include <gtest/gtest.h>

#include <cstring>

#include "io/checkpoint_file.h"
#include "scene_builders.h"

namespace sp::test {
namespace {

void expectSameState(Backend& a, Backend& b) {
  const Snapshot x = a.snapshot(), y = b.snapshot();
  ASSERT_EQ(x.grainId, y.grainId);
  ASSERT_EQ(x.spherePositionM.size(), y.spherePositionM.size());
  for (size_t g = 0; g < x.grainPositionM.size(); ++g) {
    ASSERT_EQ(std::memcmp(&x.grainPositionM[g], &y.grainPositionM[g], sizeof(Vec3d)), 0) << "grain " << x.grainId[g];
    ASSERT_EQ(std::memcmp(&x.grainVelocityMps[g], &y.grainVelocityMps[g], sizeof(Vec3d)), 0) << "grain " << x.grainId[g];
    ASSERT_EQ(std::memcmp(&x.grainAngularVelocityRadps[g], &y.grainAngularVelocityRadps[g], sizeof(Vec3d)), 0);
    ASSERT_EQ(std::memcmp(&x.grainOrientation[g], &y.grainOrientation[g], sizeof(Vec4d)), 0);
  }
  for (size_t s = 0; s < x.sphereForceN.size(); ++s)
    ASSERT_EQ(std::memcmp(&x.sphereForceN[s], &y.sphereForceN[s], sizeof(Vec3d)), 0) << "sphere " << s;
  const EnergySample ea = a.sample(), eb = b.sample();
  EXPECT_EQ(ea.potentialJ, eb.potentialJ);
  EXPECT_EQ(ea.kineticJ, eb.kineticJ);
  EXPECT_EQ(ea.maxOverlapRatio, eb.maxOverlapRatio);
  const RunStats sa = a.stats(), sb = b.stats();
  EXPECT_EQ(sa.steps, sb.steps);
  EXPECT_EQ(sa.sphereSteps, sb.sphereSteps);
  EXPECT_EQ(sa.removedGrains, sb.removedGrains);
  EXPECT_EQ(sa.neighbourListBuilds, sb.neighbourListBuilds);
  EXPECT_EQ(sa.insertedGrains, sb.insertedGrains);
}

// Runs `before` steps, checkpoints, then goes on `after` steps; a second
// backend made from the encoded checkpoint goes on the same `after` steps.
void resumeMatches(const Scene& s, Precision p, int threads, int before, int after, size_t minLoadedContacts = 20) {
  Built run = build(s, p, threads);
  run.backend->step(before);
  SolverCheckpoint c;
  ASSERT_TRUE(run.backend->checkpoint(c));
  EXPECT_GE(c.pairKey.size(), minLoadedContacts) << "loaded springs to carry";
  std::string error;
  const std::optional<SolverCheckpoint> decoded = io::decodeCheckpoint(io::encodeCheckpoint(c), error);
  ASSERT_TRUE(decoded) << error;
  std::unique_ptr<Backend> resumed = makeCpuBackendFromCheckpoint(s, run.grains, run.model, *decoded, threads, error);
  ASSERT_TRUE(resumed) << error;
  EXPECT_EQ(resumed->stepCount(), before);
  EXPECT_EQ(resumed->time(), run.backend->time());
  EXPECT_EQ(resumed->name(), run.backend->name());
  run.backend->step(after);
  resumed->step(after);
  expectSameState(*run.backend, *resumed);
}

TEST(Checkpoint, ResumedPileWithHistoryIsBitIdenticalDouble) {
  // The grains fall onto the gate (~90 contacts with loaded springs at
  // 12.5 ms), the gate opens at 12 ms; then renumberings and list rebuilds.
  resumeMatches(pileScene(), Precision::Double, 1, 1250, 600);
}

TEST(Checkpoint, ResumedPileIsBitIdenticalFloatTwoThreads) { resumeMatches(pileScene(), Precision::Float, 2, 1333, 400); }

TEST(Checkpoint, ResumedRunWithVelocityVerletAndSleepingIsBitIdentical) {
  Scene s = pileScene();
  s.integration.scheme = Integrator::VelocityVerlet;
  s.savings.sleep = true;
  resumeMatches(s, Precision::Double, 2, 1401, 400);
}

TEST(Checkpoint, ResumedContinuousFillIsBitIdentical) {
  Scene s = pileScene();
  s.fill.mode = FillMode::Continuous;
  s.fill.insertionRateGrainsPerS = 25000;
  Built probe = build(s);
  probe.backend->step(1000);
  ASSERT_GT(probe.backend->stats().insertedGrains, 200);
  ASSERT_LT(probe.backend->stats().insertedGrains, 300) << "still inserting when the checkpoint is taken";
  resumeMatches(s, Precision::Double, 1, 1000, 400, 0);  // falling grains: few contacts yet
}

// Three runs of `steps` steps: one never checkpointed, one checkpointed
// every `every` steps that goes on, and a chain stopped there and resumed
// from its encoded checkpoint each time. Taking a checkpoint must change
// nothing (so a run's frame interval does not change its results) and each
// resume must go on as if never stopped; all three end bit for bit the
// same, with the same count of list builds (no rebuild for a checkpoint).
void checkpointsChangeNothing(const Scene& s, Precision p, int threads, int steps, int every) {
  // (two plain ones: expectSameState's sample starts each one's next max overlap afresh)
  Built plain = build(s, p, threads), plain2 = build(s, p, threads), taking = build(s, p, threads);
  std::unique_ptr<Backend> chain = makeCpuBackend(s, plain.grains, plain.model, p, threads);
  int resumes = 0;
  for (int done = 0; done < steps; done += every) {
    plain.backend->step(every);
    plain2.backend->step(every);
    taking.backend->step(every);
    SolverCheckpoint c;
    ASSERT_TRUE(taking.backend->checkpoint(c));
    chain->step(every);
    if (done + every >= steps) break;  // (a backend just restored has no sphere forces to show yet)
    ASSERT_TRUE(chain->checkpoint(c));
    std::string error;
    const std::optional<SolverCheckpoint> decoded = io::decodeCheckpoint(io::encodeCheckpoint(c), error);
    ASSERT_TRUE(decoded) << error;
    chain = makeCpuBackendFromCheckpoint(s, plain.grains, plain.model, *decoded, threads, error);
    ASSERT_TRUE(chain) << error;
    ++resumes;
  }
  EXPECT_GT(plain.backend->stats().neighbourListBuilds, 3) << "the lists must be rebuilt between checkpoints";
  {
    SCOPED_TRACE("checkpointed and gone on");
    expectSameState(*plain.backend, *taking.backend);
  }
  {
    SCOPED_TRACE("stopped and resumed at each checkpoint");
    expectSameState(*plain2.backend, *chain);
  }
  EXPECT_EQ(resumes, (steps + every - 1) / every - 1);
}

TEST(Checkpoint, TakingCheckpointsChangesNothingDouble) { checkpointsChangeNothing(pileScene(), Precision::Double, 1, 1800, 61); }

TEST(Checkpoint, TakingCheckpointsChangesNothingFloatTwoThreads) {
  checkpointsChangeNothing(pileScene(), Precision::Float, 2, 1600, 47);
}

TEST(Checkpoint, TakingCheckpointsChangesNothingWithVelocityVerletAndSleeping) {
  Scene s = pileScene();
  s.integration.scheme = Integrator::VelocityVerlet;
  s.savings.sleep = true;
  checkpointsChangeNothing(s, Precision::Double, 2, 1600, 83);
}

TEST(Checkpoint, TakingCheckpointsChangesNothingInAContinuousFill) {
  Scene s = pileScene();
  s.fill.mode = FillMode::Continuous;
  s.fill.insertionRateGrainsPerS = 25000;
  checkpointsChangeNothing(s, Precision::Double, 1, 1500, 53);
}

TEST(Checkpoint, ACheckpointOfAnotherSceneIsRefused) {
  Scene s = pileScene();
  s.fill.mode = FillMode::Continuous;
  s.fill.insertionRateGrainsPerS = 40000;
  Built run = build(s);
  run.backend->step(300);
  SolverCheckpoint c;
  ASSERT_TRUE(run.backend->checkpoint(c));
  Scene other = pileScene();
  other.fill.layers = {Layer{"a", {1, 0, 0}, 20}};
  other.fill.mode = FillMode::Continuous;
  other.fill.insertionRateGrainsPerS = 40000;
  Built o = build(other);
  std::string error;
  EXPECT_FALSE(makeCpuBackendFromCheckpoint(other, o.grains, o.model, c, 1, error));
  EXPECT_NE(error.find("another scene"), std::string::npos) << error;
  c.backend = "gpu-float";
  EXPECT_FALSE(makeCpuBackendFromCheckpoint(s, run.grains, run.model, c, 1, error));
}

}  // namespace
}  // namespace sp::test
