// scene.gravity_tilt: gravity turns about y towards +x at the given rate
// from start_s, up to max_deg; a clump on the floor holds until the tilt
// passes its friction angle, then slides towards +x; a run checkpointed and
// resumed mid-tilt goes on bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "scene_builders.h"

namespace sp::test {
namespace {

TEST(GravityTilt, TurnsGravityTowardsPlusXAtItsRateUpToItsLimit) {
  Scene s;
  s.gravityTilt.rateDegPerS = 2.0;
  s.gravityTilt.startS = 1.0;
  s.gravityTilt.maxDeg = 30.0;
  EXPECT_EQ(s.gravityTilt.angleDegAt(0.5), 0.0);
  EXPECT_DOUBLE_EQ(s.gravityTilt.angleDegAt(6.0), 10.0);
  EXPECT_DOUBLE_EQ(s.gravityTilt.angleDegAt(100.0), 30.0);
  const Vec3d g = gravityAt(s, 6.0);
  EXPECT_NEAR(g.x, 9.81 * std::sin(10.0 * M_PI / 180), 1e-12);
  EXPECT_NEAR(g.y, 0.0, 1e-15);
  EXPECT_NEAR(g.z, -9.81 * std::cos(10.0 * M_PI / 180), 1e-12);
  EXPECT_NEAR(length(g), 9.81, 1e-12);
  const Vec3d g0 = gravityAt(s, 0.5);
  EXPECT_EQ(g0.x, 0.0);
  EXPECT_EQ(g0.z, -9.81);
  s.gravityTilt.rateDegPerS = 0;  // off
  EXPECT_EQ(gravityAt(s, 6.0).x, 0.0);
}

Scene clumpOnTiltingFloor() {
  Scene s = explicitScene(0.3);
  s.gravityMps2 = {0, 0, -9.81};
  s.gravityTilt.rateDegPerS = 10.0;
  s.gravityTilt.startS = 0.02;
  s.gravityTilt.maxDeg = 40.0;
  s.contact.tangential = TangentialModel::Mindlin;
  s.shape.childDistanceSpread = 0.0;
  s.integration.timeStepS = 5e-6;
  s.grainFloor = {0.5, 0.3, 1e-3};  // friction angle 26.6 deg
  s.grains = {faceDownTetrahedron(s.shape)};
  return s;
}

TEST(GravityTilt, AClumpOnTheFloorHoldsBelowItsFrictionAngleAndSlidesTowardsPlusXAbove) {
  const Scene s = clumpOnTiltingFloor();
  Built b = build(s);
  b.backend->step(4000);  // settle 20 ms
  const Vec3d p0 = b.backend->snapshot().grainPositionM[0];
  b.backend->step(400000);  // to t = 2.02 s: tilted 20 deg
  const Vec3d p20 = b.backend->snapshot().grainPositionM[0];
  b.backend->step(300000);  // to t = 3.52 s: tilted 35 deg
  const Vec3d p35 = b.backend->snapshot().grainPositionM[0];
  std::printf("[ tilt ] clump moved %.3g m by 20 deg, %.3g m (x %.3g m) by 35 deg\n", length(p20 - p0), length(p35 - p0), p35.x - p0.x);
  EXPECT_LT(length(p20 - p0), 0.02 * 125e-6) << "held below the friction angle";
  EXPECT_GT(p35.x - p0.x, 10 * 125e-6) << "slid towards +x above it";
  EXPECT_FALSE(b.backend->diagnostic().failed) << b.backend->diagnostic().message();
}

TEST(GravityTilt, ARunResumedMidTiltGoesOnBitForBit) {
  Scene s = pileScene(0.005, DampingSource::Paper);
  s.gravityTilt.rateDegPerS = 10.0;  // fast, so that the 15 ms tilt matters
  s.gravityTilt.startS = 0.005;
  Built run = build(s, Precision::Double, 2);
  run.backend->step(1000);
  SolverCheckpoint c;
  ASSERT_TRUE(run.backend->checkpoint(c));
  std::string error;
  std::unique_ptr<Backend> resumed = makeCpuBackendFromCheckpoint(s, run.grains, run.model, c, 2, error);
  ASSERT_TRUE(resumed) << error;
  EXPECT_EQ(resumed->sample().potentialJ, run.backend->sample().potentialJ) << "the sample's gravity is the tilt's at its time";
  run.backend->step(1000);
  resumed->step(1000);
  const Snapshot x = run.backend->snapshot(), y = resumed->snapshot();
  ASSERT_EQ(x.grainPositionM.size(), y.grainPositionM.size());
  EXPECT_EQ(differingGrainComponents(x, y), 0);
  EXPECT_EQ(run.backend->sample().potentialJ, resumed->sample().potentialJ);
  // and the tilt acts: the same run without it differs
  Scene flat = s;
  flat.gravityTilt.rateDegPerS = 0;
  Built level = build(flat, Precision::Double, 2);
  level.backend->step(2000);
  EXPECT_GT(differingGrainComponents(x, level.backend->snapshot()), 0);
}

}  // namespace
}  // namespace sp::test
