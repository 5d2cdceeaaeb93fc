// Hard cases the solver must survive or refuse with a diagnostic (part of
// issue 6's suite: the cheap ones; the 1e6-step ones are not here yet).
#include <gtest/gtest.h>

#include <cmath>

#include "scene_builders.h"

namespace sp::test {
namespace {

bool allFinite(const Snapshot& s) {
  for (const Vec3d& p : s.grainPositionM)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  for (const Vec3d& v : s.grainVelocityMps)
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) return false;
  return true;
}

TEST(HardCases, CoincidentSphereCentresStopWithAnOverlapDiagnosticAndNoNaN) {
  Scene s = explicitScene(0.5);
  s.integration.timeStepS = 1e-7;
  s.integration.maxOverlapRatio = 1.0;  // the largest the scene format allows
  s.grains = {sphereAt({0, 0, 0.01}), sphereAt({0, 0, 0.01})};
  Built b = build(s);
  b.backend->step(100);
  const Diagnostic& d = b.backend->diagnostic();
  ASSERT_TRUE(d.failed);
  EXPECT_EQ(d.step, 1);
  EXPECT_NE(d.quantity.find("overlap"), std::string::npos);
  EXPECT_NEAR(d.value, 2.0, 1e-3);  // full overlap: 2 R / R
  const Snapshot first = b.backend->snapshot();
  ASSERT_TRUE(allFinite(first));
  // The fallback normal is opposite for the two: equal and opposite pushes.
  EXPECT_NEAR(first.grainVelocityMps[0].z + first.grainVelocityMps[1].z, 0.0, 1e-12);
  EXPECT_GT(std::abs(first.grainVelocityMps[0].z), 0.0);
}

TEST(HardCases, GrainExactlyOnTheFloorStaysThere) {
  Scene s = explicitScene(0.5);
  s.gravityMps2 = {0, 0, -9.81};
  s.integration.timeStepS = 1e-6;
  s.grains = {sphereAt({0, 0, 125e-6})};  // touching, zero overlap
  Built b = build(s);
  b.backend->step(50000);
  const Snapshot snap = b.backend->snapshot();
  ASSERT_TRUE(allFinite(snap));
  // Resting overlap of a Hertz contact under its own weight: (m g / k)^(2/3).
  const double m = 2650 * 4.0 / 3.0 * M_PI * std::pow(125e-6, 3);
  const double k = b.model.laws[kGrainFloor].elasticStiffness;
  const double rest = std::pow(m * 9.81 / k, 2.0 / 3.0);
  EXPECT_NEAR(125e-6 - snap.grainPositionM[0].z, rest, 0.05 * rest);
  EXPECT_LT(std::abs(snap.grainVelocityMps[0].z), 1e-5);
}

TEST(HardCases, GrainBalancedOnTheFunnelRimFallsOffWithoutNaN) {
  Scene s = explicitScene(0.5);
  s.funnel.enabled = true;
  s.gravityMps2 = {0, 0, -9.81};
  s.integration.timeStepS = 1e-6;
  // On top of the wall's upper rim, a little outside its centre line.
  const Funnel& f = s.funnel;
  const double rimR = f.topRadiusM + 0.5 * f.wallThicknessM, rimZ = f.outletHeightM + f.coneHeightM;
  s.grains = {sphereAt({rimR + 20e-6, 0, rimZ + 0.5 * f.wallThicknessM + 125e-6})};
  Built b = build(s);
  b.backend->step(100000);  // 0.1 s
  const Snapshot snap = b.backend->snapshot();
  ASSERT_TRUE(allFinite(snap));
  EXPECT_FALSE(b.backend->diagnostic().failed) << b.backend->diagnostic().message();
  EXPECT_LT(snap.grainPositionM[0].z, rimZ);  // rolled off the rim
}

TEST(HardCases, TenMetresPerSecondDropIsDetectedBeforeTheFirstStep) {
  Scene s = explicitScene(0.5);
  s.gravityMps2 = {0, 0, -9.81};
  s.integration.policy = TimeStepPolicy::Refuse;
  s.integration.timeStepS = 10e-6;
  s.grains = {sphereAt({0, 0, 0.005}, {0, 0, -10.0})};
  const std::vector<GrainInit> grains = buildInitialGrains(s).grains;
  const ResolvedModel m = resolveModel(s, grains);
  EXPECT_GE(m.stability.maxImpactSpeedMps, 10.0);
  EXPECT_FALSE(m.refusal.empty());
  s.integration.policy = TimeStepPolicy::Substep;
  Built b = build(s);
  EXPECT_GT(b.model.substeps, 1);
  b.backend->step(200);  // through the impact, sub-stepped
  EXPECT_FALSE(b.backend->diagnostic().failed) << b.backend->diagnostic().message();
  EXPECT_GT(b.backend->snapshot().grainVelocityMps[0].z, 0.0);  // bounced
}

TEST(HardCases, QuartzAtTenMicrosecondsIsRefused) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 50}};
  for (auto* mat : {&s.grainMaterial, &s.floorMaterial, &s.funnelMaterial}) mat->youngsModulusPa = 70e9;
  const std::vector<GrainInit> grains = buildInitialGrains(s).grains;
  const ResolvedModel m = resolveModel(s, grains);
  EXPECT_FALSE(m.refusal.empty());
  EXPECT_LT(m.stability.stableStepS, 1e-6);
}

}  // namespace
}  // namespace sp::test
