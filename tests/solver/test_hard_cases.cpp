// Hard cases the solver must survive or refuse with a diagnostic (part of
// The suite: the cheap ones; the 1e6-step ones are in
// test_hard_cases_long.cpp, all of them in docs/hard-cases.md).
#include <gtest/gtest.h>

#include <cmath>

#include "scene_builders.h"
#include "solver/flow_monitor.h"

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

// A funnel whose outlet (radius 0.5 mm) is under one grain size (0.57 mm,
// the bounding diameter of a tetrahedral clump) wide in radius: 100 grains
// pour into it when the gate opens at 10 ms and wedge between the wall and
// each other. The same scene runs in tests/app (the CLI reports the jam).
Scene narrowOutletScene() {
  Scene s;
  s.name = "narrow-outlet";
  s.funnel.outletRadiusM = 0.5e-3;
  s.funnel.topRadiusM = 4e-3;
  s.funnel.coneHeightM = 6e-3;
  s.funnel.outletHeightM = 5e-3;
  s.fill.layers = {Layer{"a", {0.8, 0.7, 0.4}, 100}};
  s.fill.gateOpenTimeS = 0.01;
  s.integration.policy = TimeStepPolicy::Warn;
  return s;
}

TEST(HardCases, GrainsWedgedInANarrowOutletStayFiniteWithinTheOverlapLimitAndComeToRest) {
  const Scene s = narrowOutletScene();
  Built b = build(s);
  const int n = b.backend->grainCount();
  double weight = 0;
  for (const GrainInit& g : b.grains) weight += g.clump.massKg * 9.81;
  FlowMonitor monitor(s);
  std::optional<FlowEvent> jam;
  double peakKinetic = 0, lateKinetic = 0, maxForce = 0, maxOverlap = 0;
  const int samples = 2000;  // 0.2 s at 100 us
  for (int i = 0; i < samples; ++i) {
    b.backend->step(10);
    const EnergySample e = b.backend->sample();
    const double kin = e.kineticJ + e.rotationalJ[0] + e.rotationalJ[1] + e.rotationalJ[2];
    ASSERT_TRUE(std::isfinite(kin) && std::isfinite(e.potentialJ)) << "t = " << e.timeS;
    peakKinetic = std::max(peakKinetic, kin);
    if (i >= samples - 100) lateKinetic = std::max(lateKinetic, kin);  // last 10 ms
    maxOverlap = std::max(maxOverlap, e.maxOverlapRatio);
    if (auto ev = monitor.observe(e)) jam = ev;
    if (i % 50 == 0 || i == samples - 1) {
      const Snapshot snap = b.backend->snapshot();
      ASSERT_TRUE(allFinite(snap));
      for (const Vec3d& f : snap.sphereForceN) {
        ASSERT_TRUE(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.z));
        maxForce = std::max(maxForce, length(f));
      }
    }
    ASSERT_FALSE(b.backend->diagnostic().failed) << b.backend->diagnostic().message();
  }
  const EnergySample last = b.backend->sample();
  std::printf("[ wedged ] %d grains, %d left in the funnel; max sphere force %.3g N (%.3g of the total weight), "
              "max overlap/R %.3g, kinetic peak %.3g J, last 10 ms %.3g J; jam reported at t = %.3g s\n",
              n, last.grainsPerRegion[kRegionFunnel], maxForce, maxForce / weight, maxOverlap, peakKinetic, lateKinetic,
              jam ? jam->timeS : -1.0);
  // It did jam: most grains are still in the funnel, and the monitor says so.
  EXPECT_GT(last.grainsPerRegion[kRegionFunnel], n / 2);
  ASSERT_TRUE(jam);
  EXPECT_EQ(jam->grainsInFunnel, last.grainsPerRegion[kRegionFunnel]);
  // Forces finite and bounded: no sphere carries more than the weight of all
  // grains (an arch carries the column above it; wall friction takes part).
  EXPECT_LT(maxForce, weight);
  // Overlap well below the watchdog's limit (0.5 of a radius): under 0.1.
  EXPECT_LT(maxOverlap, 0.2 * s.integration.maxOverlapRatio);
  EXPECT_LT(b.backend->stats().maxOverlapRatio, 0.2 * s.integration.maxOverlapRatio);
  // Kinetic energy decays: the last 10 ms below 2e-3 of the peak (what is
  // left is the wedged grains creeping along the wall, the friction law's
  // F / k_t, at about 2 mm/s rms).
  EXPECT_LT(lateKinetic, 2e-3 * peakKinetic);
}

}  // namespace
}  // namespace sp::test
