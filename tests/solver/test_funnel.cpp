// Funnel walls (inner surface, outer surface, rim), the gate and the fill.
#include <gtest/gtest.h>

#include <cmath>

#include "scene_builders.h"
#include "solver/contact_law.h"
#include "solver/kernel_params.h"

namespace sp::test {
namespace {

using LawD = Law<double>;

LawD::FunnelShape shapeOf(const Funnel& f) { return funnelShapeFor<double>(f); }

TEST(FunnelWall, InnerOuterAndRimNormals) {
  Funnel f;
  const LawD::FunnelShape shape = shapeOf(f);
  const double r = 125e-6, theta = std::atan2(f.topRadiusM - f.outletRadiusM, f.coneHeightM);
  const double zMid = f.outletHeightM + 0.5 * f.coneHeightM;
  const double rInner = 0.5 * (f.outletRadiusM + f.topRadiusM);
  // Inner surface: a sphere just inside, touching it.
  {
    const double d = 0.9 * r;  // centre 0.9 r from the surface along the inward normal
    const Vec3d p{rInner - d * std::cos(theta), 0, zMid + d * std::sin(theta)};
    const LawD::WallHit h = LawD::funnelContact(shape, p, r);
    EXPECT_NEAR(h.overlap, 0.1 * r, 1e-9);
    EXPECT_NEAR(h.normal.x, -std::cos(theta), 1e-9);  // towards the axis...
    EXPECT_NEAR(h.normal.z, std::sin(theta), 1e-9);   // ...and up
  }
  // Outer surface: on the far side of the wall thickness, normal pointing away from the axis and down.
  {
    const double d = f.wallThicknessM + 0.9 * r;
    const Vec3d p{0, rInner + d * std::cos(theta), zMid - d * std::sin(theta)};
    const LawD::WallHit h = LawD::funnelContact(shape, p, r);
    EXPECT_NEAR(h.overlap, 0.1 * r, 1e-9);
    EXPECT_NEAR(h.normal.y, std::cos(theta), 1e-9);
    EXPECT_NEAR(h.normal.z, -std::sin(theta), 1e-9);
  }
  // Rim: straight below the rounded lower end, normal pointing down.
  {
    const Vec3d p{shape.lowerR, 0, shape.lowerZ - shape.halfThickness - 0.9 * r};
    const LawD::WallHit h = LawD::funnelContact(shape, p, r);
    EXPECT_NEAR(h.overlap, 0.1 * r, 1e-9);
    EXPECT_NEAR(h.normal.z, -1.0, 1e-9);
  }
  // Far away: no contact.
  EXPECT_LT(LawD::funnelContact(shape, Vec3d{0, 0, zMid}, r).overlap, 0.0);
}

TEST(FunnelWall, SphereBouncesOffInnerSurface) {
  Scene s = explicitScene(0.9);
  s.funnel.enabled = true;
  s.integration.timeStepS = 1e-6;
  const Funnel& f = s.funnel;
  const double zMid = f.outletHeightM + 0.5 * f.coneHeightM, rInner = 0.5 * (f.outletRadiusM + f.topRadiusM);
  s.grains = {sphereAt({rInner - 0.5e-3, 0, zMid}, {0.3, 0, 0})};
  Built b = build(s);
  b.backend->step(8000);
  const Vec3d v = b.backend->snapshot().grainVelocityMps[0];
  EXPECT_LT(v.x, -0.05);  // came back towards the axis
  EXPECT_GT(v.z, 0.0);    // the cone's normal also has an upward part
}

TEST(Gate, HoldsTheFillAndReleasesIt) {
  Scene s;
  s.fill.layers = {Layer{"bottom", {1, 0, 0}, 100}, Layer{"top", {0, 0, 1}, 100}};
  s.fill.gateOpenTimeS = 0.03;
  s.integration.policy = TimeStepPolicy::Warn;
  Built b = build(s, Precision::Double, 2);
  ASSERT_EQ(b.grains.size(), 200u);
  for (const GrainInit& g : b.grains) EXPECT_EQ(g.region, kRegionFunnel);
  b.backend->step(2900);  // 29 ms: closed
  Snapshot snap = b.backend->snapshot();
  double lowest = 1;
  for (const Vec3d& p : snap.grainPositionM) lowest = std::min(lowest, p.z);
  EXPECT_GT(lowest, s.funnel.outletHeightM);
  EXPECT_EQ(b.backend->sample().grainsPerRegion[kRegionFunnel], 200);
  b.backend->step(9000);  // 90 ms after opening
  const EnergySample e = b.backend->sample();
  EXPECT_LT(e.grainsPerRegion[kRegionFunnel], 200);
  EXPECT_GT(e.grainsPerRegion[kRegionPile], 0);
  EXPECT_FALSE(b.backend->diagnostic().failed) << b.backend->diagnostic().message();
}

TEST(Fill, LayersAreStackedBottomUpAndReproducible) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 300}, Layer{"b", {0, 1, 0}, 300}, Layer{"c", {0, 0, 1}, 300}};
  const FillResult r1 = buildInitialGrains(s), r2 = buildInitialGrains(s);
  ASSERT_TRUE(r1.error.empty()) << r1.error;
  ASSERT_EQ(r1.grains.size(), 900u);
  double maxZ[3] = {0, 0, 0}, minZ[3] = {1, 1, 1};
  for (size_t i = 0; i < r1.grains.size(); ++i) {
    const GrainInit& g = r1.grains[i];
    maxZ[g.layer] = std::max(maxZ[g.layer], g.positionM.z);
    minZ[g.layer] = std::min(minZ[g.layer], g.positionM.z);
    EXPECT_EQ(g.positionM.x, r2.grains[i].positionM.x);
    EXPECT_EQ(g.orientation.w, r2.grains[i].orientation.w);
  }
  EXPECT_LE(maxZ[0], minZ[1]);
  EXPECT_LE(maxZ[1], minZ[2]);
  // No two grains' bounding spheres overlap.
  for (size_t i = 0; i < r1.grains.size(); ++i)
    for (size_t j = i + 1; j < r1.grains.size(); ++j)
      ASSERT_GE(length(r1.grains[i].positionM - r1.grains[j].positionM),
                boundingRadius(r1.grains[i].clump) + boundingRadius(r1.grains[j].clump));
}

TEST(Fill, TooManyGrainsForTheFunnelNamesTheLayer) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 1000000}};
  const FillResult r = buildInitialGrains(s);
  EXPECT_TRUE(r.grains.empty());
  EXPECT_NE(r.error.find("fill.layers[0]"), std::string::npos);
}

TEST(TimeStepPolicy, RefuseWarnAndSubstep) {
  Scene s = explicitScene(0.5);
  s.grains = {sphereAt({0, 0, 0.01}, {0, 0, -3.0})};
  s.integration.timeStepS = 1e-4;  // far above a 250 um grain's contact time
  s.integration.policy = TimeStepPolicy::Refuse;
  std::vector<GrainInit> g = buildInitialGrains(s).grains;
  ResolvedModel refuse = resolveModel(s, g);
  EXPECT_FALSE(refuse.refusal.empty());
  EXPECT_NE(refuse.refusal.find("time_step_s"), std::string::npos);
  s.integration.policy = TimeStepPolicy::Warn;
  ResolvedModel warn = resolveModel(s, g);
  EXPECT_TRUE(warn.refusal.empty());
  EXPECT_EQ(warn.warnings.size(), 1u);
  s.integration.policy = TimeStepPolicy::Substep;
  ResolvedModel sub = resolveModel(s, g);
  EXPECT_GT(sub.substeps, 1);
  EXPECT_LE(sub.stepS, sub.stability.stableStepS * 1.0000001);
}

}  // namespace
}  // namespace sp::test
