// A larger scene: the multi-level prefix sum (3 levels), a big bucket table
// and many work groups, against the CPU float backend; and the time-step
// policy's sub-stepping.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "bench/gpu/dense_block.h"
#include "gpu_scenes.h"

namespace sp::gputest {
namespace {

TEST(GpuScale, DenseBlockOf270kSpheresMatchesCpu) {
  SP_REQUIRE_EGL_DISPLAY();
  // 4 n buckets = 2^21 + 1 entries: scanned in three levels.
  bench::DenseBlock b = bench::denseBlock(270000, false);
  auto cpu = makeCpuBackend(b.scene, b.grains, b.model, Precision::Float, 1);
  auto gpu = makeGpu(b.scene, b.grains, b.model);
  ASSERT_TRUE(gpu);
  // Bit for bit for 2 steps; from the third the spheres spin (friction) and
  // sin/cos of the rotation increment may differ by an ulp (docs/gpu.md;
  // measured: 1e-7 relative in positions after 10 steps).
  cpu->step(2);
  gpu->step(2);
  const Snapshot c = cpu->snapshot(), g = gpu->snapshot();
  ASSERT_EQ(c.grainPositionM.size(), g.grainPositionM.size());
  int differing = 0;
  double worstForce = 0;
  for (size_t i = 0; i < c.grainPositionM.size(); ++i) {
    // No reordering happens in 3 steps, so grain i is grain i on both.
    differing += std::memcmp(&c.grainPositionM[i], &g.grainPositionM[i], sizeof(Vec3d)) != 0;
    worstForce = std::max(worstForce, length(c.sphereForceN[i] - g.sphereForceN[i]));
  }
  std::printf("[ gpu ] %zu spheres, 2 steps: %d positions differ, max |dF| %.3g N, contacts/step cpu %.1f gpu %.1f\n",
              c.grainPositionM.size(), differing, worstForce, cpu->stats().contactsPerStep, gpu->stats().contactsPerStep);
  EXPECT_EQ(differing, 0);
  EXPECT_EQ(cpu->stats().contactsPerStep, gpu->stats().contactsPerStep);
  EXPECT_EQ(cpu->stats().sphereSteps, gpu->stats().sphereSteps);
}

TEST(GpuScale, SubsteppingPolicyMatchesCpu) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = explicitScene(0.5);
  s.gravityMps2 = {0, 0, -9.81};
  s.integration.policy = TimeStepPolicy::Substep;
  s.integration.timeStepS = 1e-5;  // above the stable step: sub-stepped
  const double r = 125e-6;
  s.grains = {sphereAt({0, 0, r + 1e-6}, {0, 0, -0.5})};
  Pair p = buildPair(s);
  ASSERT_TRUE(p.gpu);
  ASSERT_GT(p.model.substeps, 1);
  p.cpu->step(200);
  p.gpu->step(200);
  const Snapshot c = p.cpu->snapshot(), g = p.gpu->snapshot();
  std::printf("[ gpu ] %d substeps of %.3g s: z cpu %.9g gpu %.9g, vz cpu %.9g gpu %.9g\n", p.model.substeps, p.model.stepS,
              c.grainPositionM[0].z, g.grainPositionM[0].z, c.grainVelocityMps[0].z, g.grainVelocityMps[0].z);
  EXPECT_EQ(p.gpu->time(), p.cpu->time());
  EXPECT_EQ(c.grainPositionM[0].z, g.grainPositionM[0].z);
  EXPECT_EQ(c.grainVelocityMps[0].z, g.grainVelocityMps[0].z);
  EXPECT_EQ(p.gpu->stats().sphereSteps, p.cpu->stats().sphereSteps);
}

// A grain leaving the domain box is removed (flagged inactive on the GPU) and
// counted; it leaves the snapshot and the energies, as on the CPU.
TEST(GpuScale, EscapedGrainIsRemovedAndCounted) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = explicitScene(1.0);
  s.gravityMps2 = {0, 0, -9.81};
  s.domain.minM = {-0.01, -0.01, -0.001};
  s.domain.maxM = {0.01, 0.01, 0.02};
  s.grains = {sphereAt({0, 0, 0.005}), sphereAt({0.009, 0, 0.005}, {2, 0, 0}), sphereAt({-0.005, 0, 0.005})};
  Pair p = buildPair(s);
  ASSERT_TRUE(p.gpu);
  p.cpu->step(2000);
  p.gpu->step(2000);
  EXPECT_EQ(p.gpu->stats().removedGrains, 1);
  EXPECT_EQ(p.gpu->stats().removedGrains, p.cpu->stats().removedGrains);
  EXPECT_EQ(p.gpu->grainCount(), 2);
  EXPECT_EQ(p.gpu->sphereCount(), 2);
  EXPECT_EQ(p.gpu->stats().sphereSteps, p.cpu->stats().sphereSteps);
  const Snapshot c = p.cpu->snapshot(), g = p.gpu->snapshot();
  ASSERT_EQ(g.grainId.size(), 2u);
  EXPECT_EQ(g.grainId, c.grainId);
  for (size_t i = 0; i < 2; ++i) EXPECT_EQ(g.grainPositionM[i].z, c.grainPositionM[i].z);
  const EnergySample ec = p.cpu->sample(), eg = p.gpu->sample();
  EXPECT_EQ(eg.grainsPerRegion[0] + eg.grainsPerRegion[1] + eg.grainsPerRegion[2], 2);
  EXPECT_NEAR(eg.potentialJ, ec.potentialJ, 1e-12 * std::abs(ec.potentialJ));
}

}  // namespace
}  // namespace sp::gputest
