// The outlet-jam monitor on synthetic grain-count series (no solver run).
#include <gtest/gtest.h>

#include "solver/flow_monitor.h"

namespace sp {
namespace {

Scene gateScene(double gateOpenS, double outletRadiusM) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 100}};
  s.fill.gateOpenTimeS = gateOpenS;
  s.funnel.outletRadiusM = outletRadiusM;
  return s;
}

EnergySample at(double t, int funnel, int stream = 0, int pile = 0) {
  EnergySample e;
  e.timeS = t;
  e.grainsPerRegion[kRegionFunnel] = funnel;
  e.grainsPerRegion[kRegionStream] = stream;
  e.grainsPerRegion[kRegionPile] = pile;
  return e;
}

// Feeds funnel(t) every 100 us from 0 to tEnd; returns the first event.
template <class F>
std::optional<FlowEvent> feed(FlowMonitor& m, double tEnd, F funnel) {
  std::optional<FlowEvent> first;
  for (int i = 0; i * 1e-4 <= tEnd + 1e-12; ++i) {
    const double t = i * 1e-4;
    if (auto e = m.observe(at(t, funnel(t)))) {
      EXPECT_FALSE(first) << "reported twice";
      if (!first) first = e;
    }
  }
  return first;
}

TEST(FlowMonitor, GrainSizeIsTheBoundingDiameter) {
  GrainShape shape;
  shape.kind = GrainShapeKind::Sphere;
  EXPECT_DOUBLE_EQ(grainSizeM(shape), 250e-6);
  shape.kind = GrainShapeKind::Tetrahedron;
  EXPECT_NEAR(grainSizeM(shape), 2 * (0.6124 * 250e-6 * 1.05 + 125e-6), 1e-12);
}

TEST(FlowMonitor, FlowingOutletIsNeverReported) {
  FlowMonitor m(gateScene(0.02, 2.5e-3));
  // One grain leaves every 10 ms: slower than one per sample, inside the window.
  EXPECT_FALSE(feed(m, 0.5, [](double t) { return t < 0.02 ? 100 : std::max(0, 100 - int((t - 0.02) / 0.01)); }));
  EXPECT_FALSE(m.reported());
}

TEST(FlowMonitor, ClosedGateIsNotAJam) {
  FlowMonitor m(gateScene(1.0, 2.5e-3));
  EXPECT_FALSE(feed(m, 0.5, [](double) { return 100; }));
}

TEST(FlowMonitor, StuckOutletIsReportedOnceAfterTheWindowNamingCountTimeAndWidth) {
  FlowMonitor m(gateScene(0.02, 0.5e-3));
  // Flows for 30 ms after the gate opens, then 70 grains stay.
  const auto e = feed(m, 0.3, [](double t) { return t < 0.02 ? 100 : std::max(70, 100 - int((t - 0.02) / 1e-3)); });
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, "outlet_jammed");
  EXPECT_EQ(e->grainsInFunnel, 70);
  EXPECT_NEAR(e->sinceS, 0.05, 1e-9);                    // the last grain left at t = 50 ms
  EXPECT_NEAR(e->timeS, 0.05 + kOutletJamWindowS, 1e-9);  // reported one window later
  EXPECT_NEAR(e->outletRadiusInGrainSizes, 0.5e-3 / grainSizeM(GrainShape{}), 1e-12);
  EXPECT_NE(e->message.find("outlet jammed: 70 grains in the funnel, none has left it since t = 0.05 s"), std::string::npos) << e->message;
  EXPECT_NE(e->message.find("outlet radius 0.0005 m is 0.87 grain sizes"), std::string::npos) << e->message;
}

TEST(FlowMonitor, JammedFromTheStartCountsFromTheGateOpening) {
  FlowMonitor m(gateScene(0.02, 0.5e-3));
  const auto e = feed(m, 0.2, [](double) { return 100; });
  ASSERT_TRUE(e);
  EXPECT_NEAR(e->sinceS, 0.02, 1e-12);
  EXPECT_NEAR(e->timeS, 0.02 + kOutletJamWindowS, 1e-9);
}

TEST(FlowMonitor, EmptyFunnelIsNotAJamAndExplicitScenesAreNotWatched) {
  FlowMonitor m(gateScene(0.0, 2.5e-3));
  EXPECT_FALSE(feed(m, 0.3, [](double t) { return t < 0.01 ? 5 : 0; }));
  Scene s = gateScene(0.0, 2.5e-3);
  s.hasExplicitGrains = true;
  FlowMonitor off(s);
  EXPECT_FALSE(off.active());
  EXPECT_FALSE(feed(off, 0.3, [](double) { return 5; }));
}

TEST(FlowMonitor, ShorterWindowReportsSooner) {
  FlowMonitor m(gateScene(0.0, 0.5e-3), 0.01);
  const auto e = feed(m, 0.1, [](double) { return 10; });
  ASSERT_TRUE(e);
  EXPECT_NEAR(e->timeS, 0.01, 1e-9);
}

}  // namespace
}  // namespace sp
