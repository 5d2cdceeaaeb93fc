// The savings of scene.savings (docs/speed-vs-error.md): wall culling and
// Verlet lists are exact, so they must reproduce the plain run; sleeping
// sets are an approximation, so they must actually sleep, save work, and
// wake when something lands on them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "scene_builders.h"

namespace sp {
namespace {

// A small funnel fill: grains settle against the closed gate and the cone.
Scene funnelScene(int grains, double gateOpenS) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, grains / 2, 0}, Layer{"b", {0, 0, 1}, grains - grains / 2, 0}};
  s.fill.gateOpenTimeS = gateOpenS;
  s.contact.damping = DampingSource::Restitution;
  s.integration.scheme = Integrator::VelocityVerlet;
  s.savings.wallCulling = false;
  s.savings.neighbourSkinRatio = 0;
  return s;
}

// Largest coordinate difference of the same grain (matched by id: the two
// runs may store grains in different orders, e.g. with other grid cells).
double maxPositionDifference(Backend& a, Backend& b) {
  const Snapshot sa = a.snapshot(), sb = b.snapshot();
  EXPECT_EQ(sa.grainId.size(), sb.grainId.size());
  std::vector<Vec3d> byId(sa.grainId.size() + sb.grainId.size() + 1);
  for (size_t g = 0; g < sa.grainId.size(); ++g) byId.at(size_t(sa.grainId[g])) = sa.grainPositionM[g];
  double d = 0;
  for (size_t g = 0; g < sb.grainId.size(); ++g) {
    const Vec3d diff = byId.at(size_t(sb.grainId[g])) - sb.grainPositionM[g];
    d = std::max({d, std::abs(diff.x), std::abs(diff.y), std::abs(diff.z)});
  }
  return d;
}

TEST(Savings, WallCullingReproducesThePlainRunBitForBitAndSkipsTests) {
  Scene plain = funnelScene(120, 1.0);  // the gate stays shut: grains rest on the cone
  Scene culled = plain;
  culled.savings.wallCulling = true;
  auto a = test::build(plain), b = test::build(culled);
  a.backend->step(1500);
  b.backend->step(1500);
  EXPECT_EQ(maxPositionDifference(*a.backend, *b.backend), 0.0);
  EXPECT_EQ(a.backend->stats().contactsPerStep, b.backend->stats().contactsPerStep);
  // Most spheres are far from the cone most of the time.
  const double spheres = double(b.backend->sphereCount()) * 1500;
  EXPECT_GT(double(b.backend->stats().funnelTestsSkipped), 0.3 * spheres);
  EXPECT_EQ(a.backend->stats().funnelTestsSkipped, 0);
}

// Every grain's velocity and spin too: a wall history kept or forgotten
// one step apart shows in them first.
double maxVelocityDifference(Backend& a, Backend& b) {
  const Snapshot sa = a.snapshot(), sb = b.snapshot();
  double d = 0;
  for (size_t g = 0; g < sa.grainId.size() && g < sb.grainId.size(); ++g) {
    const Vec3d dv = sa.grainVelocityMps[g] - sb.grainVelocityMps[g], dw = sa.grainAngularVelocityRadps[g] - sb.grainAngularVelocityRadps[g];
    d = std::max({d, std::abs(dv.x), std::abs(dv.y), std::abs(dv.z), std::abs(dw.x), std::abs(dw.y), std::abs(dw.z)});
  }
  return d;
}

// With Verlet lists, wall culling visits only the spheres that were within
// half the skin of a wall at the last list build (the others skip every wall
// test and forget their wall springs at the build): the run must be the full
// pass's bit for bit, through the gate's opening, the stream's landing on
// the floor and the funnel, with springs and rolling springs on all walls.
TEST(Savings, WallCandidatesReproduceTheFullWallPassBitForBit) {
  const std::pair<double, Precision> cases[] = {{0.0, Precision::Double}, {0.2, Precision::Double}, {1.0, Precision::Float}};
  for (const auto& [skin, precision] : cases) {
      Scene plain = funnelScene(160, 0.004);
      plain.funnel.outletHeightM = 2e-3;  // a short drop: grains reach the floor within the run
      plain.contact.tangential = TangentialModel::Mindlin;
      plain.contact.rolling = RollingModel::Epsd;
      plain.savings.neighbourSkinRatio = skin;
      Scene culled = plain;
      culled.savings.wallCulling = true;
      auto a = test::build(plain, precision), b = test::build(culled, precision, 2);
      for (int k = 0; k < 6; ++k) {
        a.backend->step(500);
        b.backend->step(500);
        ASSERT_EQ(maxPositionDifference(*a.backend, *b.backend), 0.0) << "skin " << skin << ", after " << 500 * (k + 1) << " steps";
        ASSERT_EQ(maxVelocityDifference(*a.backend, *b.backend), 0.0) << "skin " << skin << ", after " << 500 * (k + 1) << " steps";
      }
      EXPECT_EQ(a.backend->stats().contactsPerStep, b.backend->stats().contactsPerStep);
      EXPECT_EQ(a.backend->stats().maxOverlapRatio, b.backend->stats().maxOverlapRatio);
      // Grains did land on the floor, and most spheres were left out of the wall pass.
      EXPECT_GT(a.backend->sample().grainsPerRegion[kRegionPile], 10);
      EXPECT_GT(double(b.backend->stats().funnelTestsSkipped), 0.3 * double(b.backend->sphereCount()) * 3000);
    }
}

// Fast spheres thrown at the floor move more than half the skin in a step,
// so they leave a floor contact between two list builds with a spring to
// forget: the build must forget it as the wall pass would have.
TEST(Savings, WallCandidatesForgetTheFloorSpringsOfFastSpheres) {
  Scene plain = test::explicitScene(0.5);
  plain.gravityMps2 = {0, 0, -3000};  // strong: a bounce comes back within ~100 steps, onto a stale spring if one is left
  plain.grainFloor = {0.6, 0.5, 1e-3};
  plain.contact.tangential = TangentialModel::Mindlin;
  plain.contact.rolling = RollingModel::Epsd;
  plain.savings.neighbourSkinRatio = 0.1;
  plain.savings.wallCulling = false;
  for (int i = 0; i < 24; ++i) {
    const double x = -6e-3 + 5e-4 * i, vx = (i % 5 - 2) * 0.7, vz = -2.0 - 0.25 * (i % 7);
    plain.grains.push_back(test::sphereAt({x, 0.3e-3 * (i % 3), 0.2e-3 + 0.05e-3 * (i % 4)}, {vx, 0.3 * (i % 2), vz}, {0, 40.0 * (i % 3), 0}));
  }
  Scene culled = plain;
  culled.savings.wallCulling = true;
  auto a = test::build(plain), b = test::build(culled);
  for (int k = 0; k < 20; ++k) {
    a.backend->step(50);
    b.backend->step(50);
    ASSERT_EQ(maxPositionDifference(*a.backend, *b.backend), 0.0) << "after " << 50 * (k + 1) << " steps";
    ASSERT_EQ(maxVelocityDifference(*a.backend, *b.backend), 0.0) << "after " << 50 * (k + 1) << " steps";
  }
  EXPECT_EQ(a.backend->stats().contactsPerStep, b.backend->stats().contactsPerStep);
  EXPECT_GT(a.backend->stats().contactsPerStep, 0.03);  // they did hit the floor (a few steps each)
  EXPECT_GT(b.backend->stats().neighbourListBuilds, 20);
}

TEST(Savings, VerletListsFindTheSameContactsAsTheGridEveryStep) {
  Scene plain = funnelScene(150, 0.0);  // pouring at once: grains move fast, lists are rebuilt often
  for (double skin : {0.2, 1.0}) {
    Scene listed = plain;
    listed.savings.neighbourSkinRatio = skin;
    auto a = test::build(plain), b = test::build(listed);
    a.backend->step(400);
    b.backend->step(400);
    // Only the order of the force sums differs: rounding, not physics.
    EXPECT_LT(maxPositionDifference(*a.backend, *b.backend), 1e-12) << "skin " << skin;
    EXPECT_NEAR(a.backend->stats().contactsPerStep, b.backend->stats().contactsPerStep,
                1e-6 * a.backend->stats().contactsPerStep);
    EXPECT_GT(b.backend->stats().neighbourListBuilds, 1);
    EXPECT_LT(b.backend->stats().neighbourListBuilds, 400) << "lists rebuilt every step: the skin saves nothing";
    // Lists are built per sphere in grid order: the thread count changes nothing.
    auto c = test::build(listed, Precision::Double, 2);
    c.backend->step(400);
    EXPECT_EQ(maxPositionDifference(*b.backend, *c.backend), 0.0) << "skin " << skin;
  }
}

TEST(Savings, VerletListsFollowGrainsThatAreRemovedAndReordered) {
  // The gate stays shut and the box cuts through the fill, so the top
  // grains are removed at the first step; settling in the closed funnel is
  // not chaotic enough to amplify rounding past the bound.
  Scene s = funnelScene(200, 1.0);
  s.savings.neighbourSkinRatio = 1.0;
  s.domain.maxM.z = 0.021;
  Scene plain = s;
  plain.savings.neighbourSkinRatio = 0;
  auto a = test::build(plain), b = test::build(s);
  a.backend->step(1000);  // past several reorderings (every 200 steps)
  b.backend->step(1000);
  EXPECT_FALSE(b.backend->diagnostic().failed);
  EXPECT_GT(b.backend->stats().removedGrains, 10);
  EXPECT_LT(b.backend->grainCount(), 200);
  EXPECT_EQ(a.backend->grainCount(), b.backend->grainCount());
  EXPECT_LT(maxPositionDifference(*a.backend, *b.backend), 1e-9);
}

// A few grains dropped on the floor, and one more far above that lands on
// them long after they have fallen asleep.
Scene sleepyPile(bool sleep) {
  Scene s;
  s.funnel.enabled = false;
  s.hasExplicitGrains = true;
  s.fill.layers = {Layer{"pile", {1, 1, 1}, 0, 0}};
  s.contact.damping = DampingSource::Restitution;
  s.integration.scheme = Integrator::VelocityVerlet;
  s.integration.policy = TimeStepPolicy::Warn;
  s.grainGrain.restitutionCoefficient = 0.2;  // settles in about 0.1 s
  s.grainFloor.restitutionCoefficient = 0.2;
  s.domain.maxM.z = 0.1;
  s.savings.sleep = sleep;
  s.savings.sleepTimeS = 2e-3;
  s.savings.wallCulling = false;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 5; ++i) {
        ExplicitGrain g;
        g.shape = GrainShapeKind::Tetrahedron;
        g.positionM = {(i - 2) * 0.65e-3, (j - 2) * 0.65e-3, 0.35e-3 + k * 0.65e-3};
        s.grains.push_back(g);
      }
  ExplicitGrain drop;
  drop.shape = GrainShapeKind::Tetrahedron;
  drop.positionM = {0.1e-3, 0.05e-3, 60e-3};  // lands at about t = 110 ms, 1.1 m/s
  s.grains.push_back(drop);
  return s;
}

TEST(Savings, RestingGrainsSleepAndALandingGrainWakesThem) {
  auto b = test::build(sleepyPile(true));
  ASSERT_TRUE(b.model.refusal.empty()) << b.model.refusal;
  b.backend->step(10500);  // 105 ms: the pile has settled, the dropped grain still falls
  const RunStats settled = b.backend->stats();
  EXPECT_GE(settled.sleepingGrains, 38) << "of 50 resting grains";
  int fewest = settled.sleepingGrains;
  for (int k = 0; k < 12; ++k) {  // 105-117 ms: the impact
    b.backend->step(100);
    fewest = std::min(fewest, b.backend->stats().sleepingGrains);
  }
  EXPECT_LE(fewest, settled.sleepingGrains - 4) << "the impact woke too few grains";
  b.backend->step(15000);  // everything settles again
  const RunStats after = b.backend->stats();
  EXPECT_FALSE(b.backend->diagnostic().failed);
  EXPECT_LT(double(after.awakeSphereSteps), 0.7 * double(after.sphereSteps));
  // The dropped grain did not pass through sleeping grains or the floor.
  const Snapshot snap = b.backend->snapshot();
  const auto it = std::find(snap.grainId.begin(), snap.grainId.end(), 50);
  ASSERT_NE(it, snap.grainId.end());
  const double z = snap.grainPositionM[size_t(it - snap.grainId.begin())].z;
  EXPECT_GT(z, 0.125e-3);  // on the pile or beside it on the floor, not through either
  EXPECT_GE(after.sleepingGrains, 45);
}

// savings.wake_speed_mps above the sleep speed: the settling pile wakes
// itself less often, and the landing grain (1.1 m/s) still wakes the grains
// it hits.
TEST(Savings, AWakeSpeedAboveTheSleepSpeedWakesLessButAnImpactStillWakes) {
  Scene hysteresis = sleepyPile(true);
  hysteresis.savings.wakeSpeedMps = 5e-3;
  auto a = test::build(sleepyPile(true)), b = test::build(hysteresis);
  a.backend->step(10500);
  b.backend->step(10500);
  EXPECT_LT(b.backend->stats().wakeUps, a.backend->stats().wakeUps) << "the creep of a settling pile wakes fewer sleepers";
  const int settled = b.backend->stats().sleepingGrains;
  int fewest = settled;
  for (int k = 0; k < 12; ++k) {
    b.backend->step(100);
    fewest = std::min(fewest, b.backend->stats().sleepingGrains);
  }
  EXPECT_LE(fewest, settled - 4) << "the impact woke too few grains";
  EXPECT_FALSE(b.backend->diagnostic().failed);
}

TEST(Savings, SleepingPileMatchesTheAwakePileWithinAFewPercentOfItsPotentialEnergy) {
  auto on = test::build(sleepyPile(true)), off = test::build(sleepyPile(false));
  on.backend->step(25000);
  off.backend->step(25000);
  const double ea = on.backend->sample().potentialJ, eb = off.backend->sample().potentialJ;
  EXPECT_NEAR(ea, eb, 0.05 * eb);
}

}  // namespace
}  // namespace sp
