// scene.plate and fill.source "apex": over the disc a bounded plate is the
// floor bit for bit, beyond it the contact is with the rim edge, and a grain
// that rolls past the rim falls, leaves the domain and is counted; the apex
// source releases each grain at rest drop_height_m above the top of the
// pile as it stands; layers with their own rates are due on their own clocks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "solver/contact_law.h"
#include "solver/kernel_params.h"
#include "scene_builders.h"

namespace sp::test {
namespace {

using L = Law<double>;

TEST(Plate, OverTheDiscItIsTheFloorAndBeyondItTheRimEdge) {
  Plate plate;
  plate.radiusM = 2e-3;
  plate.centreXM = 1e-3;
  const L::PlateShape shape = plateShapeFor<double>(plate);
  const double r = 125e-6;
  // Over the disc: the floor's overlap and normal, exactly.
  const Vec3d over{1e-3 + 1.5e-3, 0.2e-3, 0.9 * r};
  const L::WallHit a = L::plateContact(shape, over, r), f = L::floorContact(over, r);
  EXPECT_EQ(a.overlap, f.overlap);
  EXPECT_EQ(a.normal.z, 1.0);
  // Beyond the rim at the plate's height: the edge, radially.
  const Vec3d beside{1e-3 + 2e-3 + 0.5 * r, 0, 0};
  const L::WallHit b = L::plateContact(shape, beside, r);
  EXPECT_NEAR(b.overlap, 0.5 * r, 1e-15);
  EXPECT_NEAR(b.normal.x, 1.0, 1e-12);
  EXPECT_NEAR(b.normal.z, 0.0, 1e-12);
  // Beyond the rim, diagonally above the edge (3-4-5 over 0.8 r).
  const Vec3d diagonal{1e-3 + 2e-3 + 0.48 * r, 0, 0.64 * r};
  const L::WallHit c = L::plateContact(shape, diagonal, r);
  EXPECT_NEAR(c.overlap, 0.2 * r, 1e-15);
  EXPECT_NEAR(c.normal.x, 0.6, 1e-12);
  EXPECT_NEAR(c.normal.z, 0.8, 1e-12);
  // Beyond the rim and clear of it, or fallen under the disc: no contact.
  EXPECT_LE(L::plateContact(shape, {1e-3 + 2e-3 + 1.1 * r, 0, 0}, r).overlap, 0.0);
  EXPECT_LE(L::plateContact(shape, {1e-3, 0, -0.5 * r}, r).overlap, 0.0);
}

// One sphere on the floor, moving along x, under gravity with friction.
Scene sphereOnTheFloor(double vx, double x0) {
  Scene s = explicitScene(0.5);
  s.gravityMps2 = {0, 0, -9.81};
  s.grainFloor = {0.5, 0.5, 0.0};
  s.domain.minM = {-0.01, -0.01, -0.003};
  s.domain.maxM = {0.01, 0.01, 0.01};
  s.grains = {sphereAt({x0, 0, 0.999 * 0.5 * s.shape.sphereDiameterM}, {vx, 0, 0})};
  return s;
}

TEST(Plate, AGrainOnTheDiscMovesAsOnTheUnboundedFloorBitForBit) {
  Scene floor = sphereOnTheFloor(0.02, 0);
  Scene plate = floor;
  plate.plate.radiusM = 2e-3;
  Built a = build(floor), b = build(plate);
  a.backend->step(4000);  // 40 ms: it slides, rolls and stays well inside the disc
  b.backend->step(4000);
  const Snapshot x = a.backend->snapshot(), y = b.backend->snapshot();
  ASSERT_EQ(y.grainPositionM.size(), 1u);
  EXPECT_LT(y.grainPositionM[0].x, 1.5e-3);
  EXPECT_GT(y.grainPositionM[0].x, 1e-4) << "it moved";
  EXPECT_EQ(differingGrainComponents(x, y), 0);
  EXPECT_EQ(std::memcmp(&x.sphereForceN[0], &y.sphereForceN[0], sizeof(Vec3d)), 0);
}

TEST(Plate, AGrainThatRollsOverTheRimFallsLeavesTheDomainAndIsCounted) {
  Scene plate = sphereOnTheFloor(0.1, 1.8e-3);
  plate.plate.radiusM = 2e-3;
  Built b = build(plate);
  b.backend->step(200);  // 2 ms: on the disc still, or on the rim
  const EnergySample before = b.backend->sample();
  EXPECT_EQ(before.removedGrains, 0);
  EXPECT_GT(before.pileMassKg, 0.0) << "a grain on the plate is pile, above z = 0";
  b.backend->step(6000);  // 60 ms more: 3 mm of free fall take 25 ms
  const EnergySample after = b.backend->sample();
  EXPECT_EQ(b.backend->grainCount(), 0);
  EXPECT_EQ(after.removedGrains, 1);
  EXPECT_EQ(after.pileMassKg, 0.0);
  EXPECT_FALSE(b.backend->diagnostic().failed) << b.backend->diagnostic().message();
  // The same grain on the unbounded floor stays.
  Built a = build(sphereOnTheFloor(0.1, 1.8e-3));
  a.backend->step(6200);
  EXPECT_EQ(a.backend->grainCount(), 1);
  EXPECT_EQ(a.backend->sample().removedGrains, 0);
  EXPECT_DOUBLE_EQ(a.backend->sample().pileMassKg, before.pileMassKg);
}

// A pile fed from an apex source on a 3 mm plate.
Scene apexPile(int grains, double rate) {
  Scene s;
  s.funnel.enabled = false;
  s.fill.mode = FillMode::Continuous;
  s.fill.insertionRateGrainsPerS = rate;
  s.fill.source.kind = FillSourceKind::Apex;
  s.fill.source.dropHeightM = 0.5e-3;
  s.fill.layers = {Layer{"a", {1, 0, 0}, grains}};
  s.plate.radiusM = 3e-3;
  s.domain.minM = {-0.006, -0.006, -0.004};
  s.domain.maxM = {0.006, 0.006, 0.012};
  s.integration.policy = TimeStepPolicy::Warn;
  s.contact.tangential = TangentialModel::Mindlin;
  s.contact.rolling = RollingModel::Epsd;
  s.contact.damping = DampingSource::Restitution;
  return s;
}

TEST(ApexSource, EachGrainIsReleasedAtRestDropHeightAboveThePileAsItStands) {
  // 40 ms apart: each grain has landed (a 0.5 mm drop takes 10 ms) before the next.
  const Scene s = apexPile(30, 25);
  Built b = build(s);
  ASSERT_EQ(b.grains.size(), 30u);
  const InsertionRegion region = insertionRegion(s);
  ASSERT_TRUE(region.error.empty()) << region.error;
  const double bMax = region.grainBoundM;
  const double dt = b.model.stepS;
  Snapshot before = b.backend->snapshot();
  int checked = 0;
  double firstZ = 0, lastZ = 0;
  for (int step = 0; step < 200000 && checked < 30; ++step) {
    // Quickly to just before the next grain is due, then step by step.
    const double due = b.grains[size_t(checked)].dueTimeS;
    if (b.backend->time() + 3 * dt < due) {
      b.backend->step(std::max<std::int64_t>(1, std::int64_t((due - b.backend->time()) / dt) - 2));
      before = b.backend->snapshot();
      continue;
    }
    b.backend->step(1);
    if (b.backend->grainCount() == int(before.grainId.size())) {
      before = b.backend->snapshot();
      continue;
    }
    const Snapshot after = b.backend->snapshot();
    ASSERT_EQ(after.grainId.size(), before.grainId.size() + 1) << "one grain a batch at this rate";
    // The pile's top as it stood when the grain went in: the pile grains
    // within the search radius of the axis, centre plus bounding radius.
    double apex = 0;
    for (size_t g = 0; g < before.grainId.size(); ++g) {
      const Vec3d& p = before.grainPositionM[g];
      if (before.grainRegion[g] == kRegionPile && std::hypot(p.x, p.y) <= region.apexSearchRadiusM)
        apex = std::max(apex, p.z + boundingRadius(b.grains[size_t(before.grainId[g])].clump));
    }
    const int id = checked;
    const auto at = std::find(after.grainId.begin(), after.grainId.end(), id);
    ASSERT_NE(at, after.grainId.end()) << "grain " << id << " is the one that went in";
    const size_t k = size_t(at - after.grainId.begin());
    const Vec3d p = after.grainPositionM[k];
    // One step of free fall from the band: g dt^2 is 1e-9 m.
    EXPECT_GE(p.z, apex + s.fill.source.dropHeightM + bMax - 1e-8) << "grain " << id;
    EXPECT_LE(p.z, apex + s.fill.source.dropHeightM + 2 * bMax + 1e-8) << "grain " << id;
    EXPECT_LT(length(after.grainVelocityMps[k]), 1e-3) << "released at rest";
    EXPECT_EQ(after.grainRegion[k], kRegionStream);
    EXPECT_LE(std::hypot(p.x, p.y), 1e-12) << "radius_m 0: on the axis";
    if (checked == 0) firstZ = p.z;
    lastZ = p.z;
    ++checked;
    before = after;
  }
  EXPECT_EQ(checked, 30);
  EXPECT_GT(lastZ, firstZ + 2 * bMax) << "the source rose with the pile";
  EXPECT_FALSE(b.backend->diagnostic().failed) << b.backend->diagnostic().message();
}

TEST(ApexSource, LayersWithTheirOwnRatesAreDueOnTheirOwnClocks) {
  Scene s = apexPile(0, 50);
  s.fill.layers = {Layer{"build", {1, 0, 0}, 100, 0, 1000}, Layer{"feed", {0, 0, 1}, 10}, Layer{"tail", {0, 1, 0}, 5, 0, 5}};
  const FillResult f = buildInitialGrains(s);
  ASSERT_TRUE(f.error.empty()) << f.error;
  ASSERT_EQ(f.grains.size(), 115u);
  EXPECT_DOUBLE_EQ(f.grains[0].dueTimeS, 0.0);
  EXPECT_DOUBLE_EQ(f.grains[99].dueTimeS, 0.099);
  EXPECT_DOUBLE_EQ(f.grains[100].dueTimeS, 0.1);             // the feed starts when the build layer is fed
  EXPECT_DOUBLE_EQ(f.grains[109].dueTimeS, 0.1 + 9.0 / 50);  // at the fill's rate
  EXPECT_DOUBLE_EQ(f.grains[110].dueTimeS, 0.1 + 10.0 / 50);
  EXPECT_DOUBLE_EQ(f.grains[114].dueTimeS, 0.3 + 4.0 / 5);
  for (const GrainInit& g : f.grains) EXPECT_EQ(g.velocityMps.z, 0.0) << "the apex source releases at rest";
  // Without layer rates the schedule is k / rate, as before.
  s.fill.layers = {Layer{"a", {1, 0, 0}, 30}, Layer{"b", {0, 0, 1}, 7}};
  const FillResult plain = buildInitialGrains(s);
  for (size_t k = 0; k < plain.grains.size(); ++k) EXPECT_EQ(plain.grains[k].dueTimeS, double(k) / 50);
}

TEST(ApexSource, APlateAndAnApexSourceAreRefusedWhereTheyCannotWork) {
  Scene s = apexPile(10, 100);
  s.funnel.enabled = true;
  EXPECT_NE(insertionRegion(s).error.find("funnel.enabled must be false"), std::string::npos);
  s = apexPile(10, 100);
  s.fill.layers = {Layer{"a", {1, 0, 0}, 0, 1e-3}};
  EXPECT_NE(buildInitialGrains(s).error.find("grain_count"), std::string::npos);
}

}  // namespace
}  // namespace sp::test
