// Binary collisions and a drop on the floor: the GPU backend against the CPU
// float backend (same scene, same resolved model).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "gpu_scenes.h"

namespace sp::gputest {
namespace {

struct Collision {
  double peakOverlap = 0, reboundSpeed = 0, duration = 0;
  int steps = 0;
};

Collision collide(Backend& b, bool floor, double r) {
  Collision c;
  bool inContact = false;
  double start = 0;
  for (int i = 0; i < 200000; ++i) {
    b.step(1);
    const Snapshot snap = b.snapshot();
    const double overlap = floor ? r - snap.spherePositionM[0].z
                                 : 2 * r - length(snap.spherePositionM[1] - snap.spherePositionM[0]);
    if (overlap > 0) {
      if (!inContact) start = snap.timeS;
      inContact = true;
      c.peakOverlap = std::max(c.peakOverlap, overlap);
    } else if (inContact) {
      c.duration = snap.timeS - start;
      c.reboundSpeed = floor ? snap.grainVelocityMps[0].z : length(snap.grainVelocityMps[1] - snap.grainVelocityMps[0]);
      c.steps = i + 1;
      return c;
    }
  }
  ADD_FAILURE() << "collision never ended on " << b.name();
  return c;
}

void compare(const Scene& s, bool floor, const char* what) {
  Pair p = buildPair(s);
  ASSERT_TRUE(p.gpu);
  const double r = 0.5 * s.shape.sphereDiameterM;
  const Collision cpu = collide(*p.cpu, floor, r);
  const Collision gpu = collide(*p.gpu, floor, r);
  const double dOverlap = std::abs(gpu.peakOverlap - cpu.peakOverlap) / cpu.peakOverlap;
  const double dRebound = std::abs(gpu.reboundSpeed - cpu.reboundSpeed) / std::abs(cpu.reboundSpeed);
  std::printf("[ gpu ] %s: peak overlap cpu %.9g gpu %.9g (rel %.2g), rebound cpu %.9g gpu %.9g (rel %.2g), steps %d/%d\n",
              what, cpu.peakOverlap, gpu.peakOverlap, dOverlap, cpu.reboundSpeed, gpu.reboundSpeed, dRebound, cpu.steps,
              gpu.steps);
  EXPECT_LT(dOverlap, 1e-5);
  EXPECT_LT(dRebound, 1e-5);
  EXPECT_EQ(cpu.steps, gpu.steps);
  EXPECT_FALSE(p.gpu->diagnostic().failed) << p.gpu->diagnostic().message();
  EXPECT_EQ(p.gpu->name(), "gpu-float");
}

TEST(GpuCollision, ElasticHertzHeadOnMatchesCpu) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = explicitScene(1.0);
  const double r = 125e-6, v = 1.0;
  s.integration.timeStepS = 2e-8;
  s.grains = {sphereAt({-r - 1e-6, 0, 0.5}, {0.5 * v, 0, 0}), sphereAt({r + 1e-6, 0, 0.5}, {-0.5 * v, 0, 0})};
  compare(s, false, "elastic head-on");
}

TEST(GpuCollision, DampedHeadOnMatchesCpu) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = explicitScene(0.5);
  const double r = 125e-6, v = 1.0;
  s.integration.timeStepS = 2e-8;
  s.grains = {sphereAt({-r - 1e-6, 0, 0.5}, {0.5 * v, 0, 0}), sphereAt({r + 1e-6, 0, 0.5}, {-0.5 * v, 0, 0})};
  compare(s, false, "e=0.5 head-on");
}

TEST(GpuCollision, DropOnFloorMatchesCpu) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = explicitScene(0.5);
  s.gravityMps2 = {0, 0, -9.81};
  const double r = 125e-6;
  s.integration.timeStepS = 2e-8;
  s.grains = {sphereAt({0, 0, r + 1e-6}, {0, 0, -0.5})};
  compare(s, true, "drop on floor");
}

TEST(GpuCollision, DropOnFloorVelocityVerletMatchesCpu) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = explicitScene(0.7);
  s.gravityMps2 = {0, 0, -9.81};
  s.integration.scheme = Integrator::VelocityVerlet;
  const double r = 125e-6;
  s.integration.timeStepS = 2e-8;
  s.grains = {sphereAt({0, 0, r + 1e-6}, {0, 0, -0.5}, {0, 300, 0})};
  compare(s, true, "verlet drop on floor, spinning");
}

// The watchdog on the GPU: flags computed every step on the device, read back
// when the host asks; the diagnostic names the same grain, step and quantity
// as the CPU's, and the state stays frozen at the failing step.
TEST(GpuWatchdog, OverlapTripMatchesCpu) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = explicitScene(1.0);
  const double r = 125e-6;
  s.integration.timeStepS = 1e-7;
  s.integration.maxOverlapRatio = 0.05;
  s.grains = {sphereAt({-r - 1e-6, 0, 0.5}, {5, 0, 0}), sphereAt({r + 1e-6, 0, 0.5}, {-5, 0, 0}), sphereAt({0, 0, 0.2})};
  Pair p = buildPair(s);
  ASSERT_TRUE(p.gpu);
  p.cpu->step(1000);
  p.gpu->step(1000);
  const Diagnostic &c = p.cpu->diagnostic(), &g = p.gpu->diagnostic();
  ASSERT_TRUE(c.failed);
  ASSERT_TRUE(g.failed);
  std::printf("[ gpu ] cpu: %s\n[ gpu ] gpu: %s\n", c.message().c_str(), g.message().c_str());
  EXPECT_EQ(g.step, c.step);
  EXPECT_EQ(g.grainId, c.grainId);
  EXPECT_EQ(g.quantity, c.quantity);
  EXPECT_FLOAT_EQ(float(g.value), float(c.value));
  EXPECT_EQ(p.gpu->stepCount(), p.cpu->stepCount());
  const Snapshot sc = p.cpu->snapshot(), sg = p.gpu->snapshot();
  EXPECT_EQ(sg.grainPositionM[0].x, sc.grainPositionM[0].x);
}

TEST(GpuWatchdog, NanTripNamesGrainAndQuantity) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = explicitScene(1.0);
  s.integration.timeStepS = 1e-6;
  s.grains = {sphereAt({0, 0, 0.5}), sphereAt({0.01, 0, 0.5}, {std::nan(""), 0, 0})};
  Pair p = buildPair(s);
  ASSERT_TRUE(p.gpu);
  p.cpu->step(10);
  p.gpu->step(10);
  const Diagnostic &c = p.cpu->diagnostic(), &g = p.gpu->diagnostic();
  ASSERT_TRUE(g.failed);
  std::printf("[ gpu ] gpu: %s\n", g.message().c_str());
  EXPECT_EQ(g.step, c.step);
  EXPECT_EQ(g.grainId, c.grainId);
  EXPECT_EQ(g.quantity, c.quantity);
}

}  // namespace
}  // namespace sp::gputest
