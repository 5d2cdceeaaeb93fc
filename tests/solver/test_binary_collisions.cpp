// Binary collisions against analytic Hertz values and requested restitution.
#include <gtest/gtest.h>

#include <cmath>

#include "scene_builders.h"

namespace sp::test {
namespace {

struct Collision {
  double peakOverlap = 0, peakForce = 0, duration = 0, reboundSpeed = 0;
};

// Runs a head-on collision of two equal spheres (or a sphere on the floor)
// until they separate, recording the peak overlap, force and contact time.
Collision collide(Scene s, bool floor, double speed, double dt) {
  const double r = 0.5 * s.shape.sphereDiameterM;
  if (floor) {
    s.grains = {sphereAt({0, 0, r + 1e-6}, {0, 0, -speed})};
  } else {
    s.grains = {sphereAt({-r - 1e-6, 0, 0.5}, {0.5 * speed, 0, 0}), sphereAt({r + 1e-6, 0, 0.5}, {-0.5 * speed, 0, 0})};
  }
  s.integration.timeStepS = dt;
  Built b = build(s);
  Collision c;
  bool inContact = false, done = false;
  double start = 0;
  for (int i = 0; i < 10000000 && !done; ++i) {
    b.backend->step(1);
    const Snapshot snap = b.backend->snapshot();
    const double overlap = floor ? r - snap.spherePositionM[0].z
                                 : 2 * r - length(snap.spherePositionM[1] - snap.spherePositionM[0]);
    if (overlap > 0) {
      if (!inContact) start = snap.timeS - 0.5 * dt;
      inContact = true;
      c.peakOverlap = std::max(c.peakOverlap, overlap);
      c.peakForce = std::max(c.peakForce, length(snap.sphereForceN[0]));
    } else if (inContact) {
      c.duration = snap.timeS - 0.5 * dt - start;
      c.reboundSpeed = floor ? snap.grainVelocityMps[0].z : length(snap.grainVelocityMps[1] - snap.grainVelocityMps[0]);
      done = true;
    }
  }
  EXPECT_TRUE(done) << "collision never ended";
  return c;
}

struct Hertz {
  double overlap, force, duration;
};
Hertz analyticHertz(double estar, double rstar, double meff, double v) {
  const double k = 4.0 / 3.0 * estar * std::sqrt(rstar);
  const double overlap = std::pow(5.0 * meff * v * v / (4.0 * k), 0.4);
  return {overlap, k * std::pow(overlap, 1.5), 2.94328 * overlap / v};
}

TEST(BinaryCollision, ElasticHertzSphereSphereMatchesAnalytic) {
  Scene s = explicitScene(1.0);
  const double v = 1.0, r = 125e-6;
  const double m = 2650 * 4.0 / 3.0 * M_PI * r * r * r;
  const double estar = 1e7 / (2 * (1 - 0.09));
  const Hertz h = analyticHertz(estar, r / 2, m / 2, v);
  const Collision c = collide(s, false, v, h.duration / 4000);
  EXPECT_NEAR(c.peakOverlap / h.overlap, 1.0, 0.01);
  EXPECT_NEAR(c.peakForce / h.force, 1.0, 0.01);
  EXPECT_NEAR(c.duration / h.duration, 1.0, 0.01);
  EXPECT_NEAR(c.reboundSpeed / v, 1.0, 0.01);
}

TEST(BinaryCollision, ElasticHertzSphereFloorMatchesAnalytic) {
  Scene s = explicitScene(1.0);
  const double v = 0.5, r = 125e-6;
  const double m = 2650 * 4.0 / 3.0 * M_PI * r * r * r;
  const double estar = 1e7 / (2 * (1 - 0.09));
  const Hertz h = analyticHertz(estar, r, m, v);
  const Collision c = collide(s, true, v, h.duration / 4000);
  EXPECT_NEAR(c.peakOverlap / h.overlap, 1.0, 0.01);
  EXPECT_NEAR(c.peakForce / h.force, 1.0, 0.01);
  EXPECT_NEAR(c.duration / h.duration, 1.0, 0.01);
}

class RestitutionTest : public ::testing::TestWithParam<double> {};

TEST_P(RestitutionTest, ReboundMatchesRequestedAtTwoTimeSteps) {
  const double e = GetParam(), v = 0.8;
  for (bool floor : {false, true}) {
    Scene s = explicitScene(e);
    const double r = 125e-6, m = 2650 * 4.0 / 3.0 * M_PI * r * r * r;
    const Hertz h = analyticHertz(1e7 / (2 * (1 - 0.09)), floor ? r : r / 2, floor ? m : m / 2, v);
    for (double stepsPerContact : {200.0, 1000.0}) {
      const Collision c = collide(s, floor, v, h.duration / stepsPerContact);
      EXPECT_NEAR(c.reboundSpeed / v, e, 0.01 * e) << "floor=" << floor << " steps/contact=" << stepsPerContact;
    }
  }
}
INSTANTIATE_TEST_SUITE_P(Restitution, RestitutionTest, ::testing::Values(0.1, 0.5, 0.9));

TEST(BinaryCollision, PaperDampingGivesRestitutionInUnitInterval) {
  // The paper's k_alpha depends on dt, so its restitution is reported, not matched.
  for (double dt : {1e-6, 1e-7}) {
    Scene s = explicitScene(0.5, DampingSource::Paper);
    const Collision c = collide(s, false, 0.8, dt);
    const double measured = c.reboundSpeed / 0.8;
    std::printf("[ paper damping ] e_n = 0.5 requested, dt = %g s: measured e = %.4f\n", dt, measured);
    EXPECT_GT(measured, 0.0);
    EXPECT_LE(measured, 1.0);
  }
}

}  // namespace
}  // namespace sp::test
