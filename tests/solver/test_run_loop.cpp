// The run loop shared by `sandpile run`, `sandpile bench` and the GUI: how
// many steps, samples and frames a scene gets, in normal and sub-stepped
// scenes, and how a watchdog trip and a stop request end it.
#include <gtest/gtest.h>

#include <vector>

#include "scene_builders.h"
#include "solver/run_loop.h"

namespace sp::test {
namespace {

// A backend that only counts: scene steps of `substeps` integration
// substeps each, a watchdog that trips at a chosen step.
class CountingBackend : public Backend {
 public:
  CountingBackend(double timeStepS, int substeps, std::int64_t failAtStep = -1)
      : dt_(timeStepS / substeps), substeps_(substeps), failAt_(failAtStep) {}
  void step(std::int64_t n) override {
    ++stepCalls;
    for (std::int64_t i = 0; i < n; ++i) {
      if (steps_ == failAt_) {
        diag_.failed = true;
        diag_.step = steps_;
        diag_.quantity = "overlap";
        return;
      }
      ++steps_;
      substepsDone += substeps_;
    }
  }
  EnergySample sample() override {
    EnergySample e;
    e.timeS = time();
    return e;
  }
  Snapshot snapshot() override { return {}; }
  const Diagnostic& diagnostic() const override { return diag_; }
  RunStats stats() const override { return {}; }
  double time() const override { return double(steps_) * dt_ * substeps_; }
  std::int64_t stepCount() const override { return steps_; }
  int grainCount() const override { return 1; }
  int sphereCount() const override { return 1; }
  std::string name() const override { return "counting"; }
  std::string device() const override { return "none"; }

  std::int64_t stepCalls = 0, substepsDone = 0;

 private:
  double dt_;
  int substeps_;
  std::int64_t failAt_;
  std::int64_t steps_ = 0;
  Diagnostic diag_;
};

Integration integration(double timeStepS, double sampleS, double frameS, double durationS) {
  Integration in;
  in.timeStepS = timeStepS;
  in.sampleIntervalS = sampleS;
  in.frameIntervalS = frameS;
  in.durationS = durationS;
  return in;
}

// What the hooks saw.
struct Record {
  std::vector<double> sampleTimes;
  std::vector<double> frameTimes;
  int progressCalls = 0;
  RunLoopHooks hooks(Backend& b) {
    RunLoopHooks h;
    h.sampleReady = [this](const EnergySample& e) { sampleTimes.push_back(e.timeS); };
    h.frameDue = [this, &b] { frameTimes.push_back(b.time()); };
    h.progress = [this] { ++progressCalls; };
    return h;
  }
};

TEST(RunLoop, ScheduleCountsSceneSteps) {
  const RunSchedule s = runSchedule(integration(10e-6, 100e-6, 2e-3, 0.05));
  EXPECT_EQ(s.stepsPerSample, 10);
  EXPECT_EQ(s.samplesPerFrame, 20);
  EXPECT_EQ(s.totalSteps, 5000);
  EXPECT_EQ(s.sampleCount(), 500);
  EXPECT_DOUBLE_EQ(s.sampleIntervalS(), 100e-6);
  EXPECT_DOUBLE_EQ(s.frameIntervalS(), 2e-3);
}

TEST(RunLoop, NormalSceneStepsSamplesAndFrames) {
  const RunSchedule s = runSchedule(integration(10e-6, 100e-6, 2e-3, 0.05));
  CountingBackend b(10e-6, 1);
  Record r;
  RunLoop loop(b, s, r.hooks(b));
  EXPECT_EQ(loop.run(), RunEnd::Finished);
  EXPECT_EQ(b.stepCount(), 5000);
  EXPECT_EQ(r.sampleTimes.size(), 500u);
  EXPECT_EQ(r.frameTimes.size(), 25u);  // every 2 ms, the last one at the end
  EXPECT_NEAR(r.frameTimes.back(), 0.05, 1e-12);
  EXPECT_EQ(r.progressCalls, 500);
  EXPECT_EQ(b.stepCalls, 500) << "one Backend::step call per sample interval, no per-step overhead";
  EXPECT_NEAR(b.time(), 0.05, 1e-12);
  EXPECT_TRUE(loop.finished());
  EXPECT_EQ(loop.samplesTaken(), 500);
  EXPECT_EQ(loop.framesDue(), 25);
}

TEST(RunLoop, SubstepSceneRunsItsDurationNotSubstepsTimesIt) {
  // integration.time_step_s 40 us in 4 substeps of 10 us: the loop counts
  // scene steps; the backend does the substeps.
  const RunSchedule s = runSchedule(integration(40e-6, 400e-6, 4e-3, 0.02));
  CountingBackend b(40e-6, 4);
  Record r;
  RunLoop loop(b, s, r.hooks(b));
  EXPECT_EQ(loop.run(), RunEnd::Finished);
  EXPECT_EQ(b.stepCount(), 500);
  EXPECT_EQ(b.substepsDone, 2000);
  EXPECT_NEAR(b.time(), 0.02, 1e-12);
  EXPECT_EQ(r.sampleTimes.size(), 50u);
  EXPECT_NEAR(r.sampleTimes.front(), 400e-6, 1e-15);
  EXPECT_EQ(r.frameTimes.size(), 5u);
}

TEST(RunLoop, RealSubsteppedSceneEndsAtItsDuration) {
  // Two spheres meeting at 10 m/s, sub-stepped by the policy.
  Scene sc = explicitScene(0.5);
  sc.integration.policy = TimeStepPolicy::Substep;
  sc.integration.timeStepS = 10e-6;
  sc.integration.sampleIntervalS = 100e-6;
  sc.integration.frameIntervalS = 500e-6;
  sc.integration.durationS = 2e-3;
  sc.grains = {sphereAt({-0.0005, 0, 0.005}, {5, 0, 0}), sphereAt({0.0005, 0, 0.005}, {-5, 0, 0})};
  Built b = build(sc);
  ASSERT_GT(b.model.substeps, 1) << "the scene must be sub-stepped for this test";
  ASSERT_TRUE(b.model.refusal.empty());
  Record r;
  RunLoop loop(*b.backend, runSchedule(sc.integration), r.hooks(*b.backend));
  EXPECT_EQ(loop.run(), RunEnd::Finished) << b.backend->diagnostic().message();
  EXPECT_EQ(b.backend->stepCount(), 200);
  EXPECT_NEAR(b.backend->time(), 2e-3, 1e-15);
  EXPECT_EQ(r.sampleTimes.size(), 20u);
  EXPECT_NEAR(r.sampleTimes.back(), 2e-3, 1e-15);
  EXPECT_EQ(r.frameTimes.size(), 4u);
}

TEST(RunLoop, DurationOffTheSampleGridGetsALastShortSampleAndFrame) {
  const RunSchedule s = runSchedule(integration(10e-6, 100e-6, 1e-3, 1.05e-3));  // 105 steps
  CountingBackend b(10e-6, 1);
  Record r;
  RunLoop loop(b, s, r.hooks(b));
  EXPECT_EQ(loop.run(), RunEnd::Finished);
  EXPECT_EQ(b.stepCount(), 105);
  ASSERT_EQ(r.sampleTimes.size(), 11u);
  EXPECT_NEAR(r.sampleTimes.back(), 1.05e-3, 1e-15);
  ASSERT_EQ(r.frameTimes.size(), 2u);  // at 1 ms and at the end
  EXPECT_NEAR(r.frameTimes[1], 1.05e-3, 1e-15);
}

TEST(RunLoop, WatchdogStopsTheRunAndKeepsWhatWasDelivered) {
  const RunSchedule s = runSchedule(integration(10e-6, 100e-6, 1e-3, 0.05));
  CountingBackend b(10e-6, 1, /*failAtStep=*/1234);
  Record r;
  RunLoop loop(b, s, r.hooks(b));
  EXPECT_EQ(loop.run(), RunEnd::Watchdog);
  EXPECT_TRUE(loop.diagnostic().failed);
  EXPECT_EQ(loop.diagnostic().step, 1234);
  EXPECT_EQ(b.stepCount(), 1234);
  // 123 full samples, then the sample and frame of the state that tripped it.
  ASSERT_EQ(r.sampleTimes.size(), 124u);
  EXPECT_NEAR(r.sampleTimes.back(), 1234 * 10e-6, 1e-12);
  ASSERT_EQ(r.frameTimes.size(), 13u);  // 12 at every ms, and the stop
  EXPECT_NEAR(r.frameTimes.back(), 1234 * 10e-6, 1e-12);
  EXPECT_EQ(r.progressCalls, 123) << "no progress after the stop";
  // A stopped run does not go on.
  EXPECT_EQ(loop.advance(100), RunEnd::Watchdog);
  EXPECT_EQ(b.stepCount(), 1234);
  EXPECT_EQ(r.sampleTimes.size(), 124u);
}

TEST(RunLoop, StopRequestEndsBetweenSamplesAndTheRunResumes) {
  const RunSchedule s = runSchedule(integration(10e-6, 100e-6, 1e-3, 0.01));
  CountingBackend b(10e-6, 1);
  Record r;
  RunLoopHooks h = r.hooks(b);
  bool stop = false;
  h.stopRequested = [&] { return stop; };
  h.progress = [&] { stop = r.sampleTimes.size() == 7; };
  RunLoop loop(b, s, h);
  EXPECT_EQ(loop.run(), RunEnd::StopRequested);
  EXPECT_EQ(b.stepCount(), 70);
  EXPECT_EQ(r.sampleTimes.size(), 7u);
  stop = false;
  EXPECT_EQ(loop.run(), RunEnd::Finished);
  EXPECT_EQ(b.stepCount(), 1000);
  EXPECT_EQ(r.sampleTimes.size(), 100u);
  EXPECT_EQ(r.frameTimes.size(), 10u);
}

TEST(RunLoop, ShortStretchesKeepTheSampleGridOfAnUninterruptedRun) {
  // The GUI's Step button: 1, 25, 3 steps, then the live run to the end.
  const RunSchedule s = runSchedule(integration(10e-6, 100e-6, 1e-3, 0.005));
  CountingBackend whole(10e-6, 1), pieces(10e-6, 1);
  Record rw, rp;
  RunLoop a(whole, s, rw.hooks(whole)), b(pieces, s, rp.hooks(pieces));
  a.run();
  EXPECT_EQ(b.advance(1), RunEnd::StepsDone);
  EXPECT_EQ(rp.sampleTimes.size(), 0u) << "no sample before the sample interval";
  EXPECT_EQ(b.stepsToNextSample(), 9);
  EXPECT_EQ(b.advance(25), RunEnd::StepsDone);
  EXPECT_EQ(pieces.stepCount(), 26);
  EXPECT_EQ(b.advance(3), RunEnd::StepsDone);
  while (b.advance(b.stepsToNextSample()) == RunEnd::StepsDone) {
  }
  EXPECT_TRUE(b.finished());
  EXPECT_EQ(b.advance(10), RunEnd::Finished) << "never past the duration";
  EXPECT_EQ(pieces.stepCount(), 500);
  EXPECT_EQ(rp.sampleTimes, rw.sampleTimes);
  EXPECT_EQ(rp.frameTimes, rw.frameTimes);
}

}  // namespace
}  // namespace sp::test
