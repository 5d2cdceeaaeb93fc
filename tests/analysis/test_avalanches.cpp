#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "analysis/avalanches.h"
#include "analysis/phase_plots.h"

using namespace sp::analysis;

TEST(Avalanches, SyntheticBurstsAreFoundWithTheirTimesAndSizes) {
  const double dt = 1e-4;
  const std::size_t n = 20000;
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0, 1);
  std::vector<double> t(n), e(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = static_cast<double>(i) * dt;
    e[i] = 1e-6 + 1e-8 * g(rng);
  }
  struct Burst {
    std::size_t start, length;
    double amp;
  };
  const Burst bursts[] = {{1000, 50, 1e-4}, {4000, 200, 3e-5}, {9000, 100, 1e-3}, {15000, 400, 5e-5}, {18500, 30, 2e-4}};
  for (const auto& b : bursts)
    for (std::size_t i = 0; i < b.length; ++i)
      e[b.start + i] += b.amp * std::sin(std::numbers::pi * (static_cast<double>(i) + 0.5) / static_cast<double>(b.length));
  const AvalancheResult r = detectAvalanches(t, e);
  ASSERT_EQ(r.events.size(), 5u);
  EXPECT_NEAR(r.median, 1e-6, 1e-9);
  EXPECT_NEAR(r.sigma, 1e-8, 1e-9);  // 1.4826 MAD is the noise's sigma
  for (std::size_t k = 0; k < 5; ++k) {
    const auto& a = r.events[k];
    const auto& b = bursts[k];
    std::printf("burst %zu: start %.4f s (true %.4f), duration %.4f s (true %.4f), peak %.3g J, release %.3g J\n", k,
                a.tStart, static_cast<double>(b.start) * dt, a.duration, static_cast<double>(b.length) * dt, a.peak,
                a.release);
    EXPECT_NEAR(a.tStart, static_cast<double>(b.start) * dt, 0.05 * static_cast<double>(b.length) * dt + 2 * dt);
    EXPECT_NEAR(a.duration, static_cast<double>(b.length) * dt, 0.1 * static_cast<double>(b.length) * dt + 2 * dt);
    EXPECT_NEAR(a.peak, b.amp + 1e-6, 0.05 * b.amp);
    // released energy: the rise from the baseline to the peak (plus the noise's ups)
    EXPECT_NEAR(a.release, b.amp, 0.15 * b.amp + 2e-6);
    // excess ≈ integral of the half sine: amp * length * dt * 2/pi
    EXPECT_NEAR(a.excess, b.amp * static_cast<double>(b.length) * dt * 2 / std::numbers::pi, 0.1 * b.amp * static_cast<double>(b.length) * dt);
  }
  // the largest release of any run is the largest burst's
  EXPECT_NEAR(r.maxRelease, r.events[2].release, 1e-12);
  // a floor above every burst keeps none, and still says how far they came
  AvalancheOptions high;
  high.minRelease = 2e-3;
  const AvalancheResult none = detectAvalanches(t, e, high);
  EXPECT_TRUE(none.events.empty());
  EXPECT_NEAR(none.maxRelease, r.events[2].release, 1e-12);
  EXPECT_GT(none.maxPeakSigmas, 1000.0);
}

TEST(Avalanches, MergeGapJoinsNearbyRuns) {
  std::vector<double> t(100), e(100, 0.0);
  for (std::size_t i = 0; i < 100; ++i) t[i] = static_cast<double>(i);
  for (std::size_t i = 0; i < 100; ++i) e[i] = 0.01 * static_cast<double>(i % 3);  // baseline jitter
  for (std::size_t i = 20; i < 25; ++i) e[i] = 5;
  for (std::size_t i = 27; i < 32; ++i) e[i] = 5;
  AvalancheOptions o;
  EXPECT_EQ(detectAvalanches(t, e, o).events.size(), 2u);
  o.mergeGap = 2;
  const auto r = detectAvalanches(t, e, o);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].begin, 20u);
  EXPECT_EQ(r.events[0].end, 32u);
}

TEST(Avalanches, ConstantSeriesIsAClearError) {
  std::vector<double> t = {0, 1, 2, 3}, e(4, 2.0);
  try {
    detectAvalanches(t, e);
    FAIL();
  } catch (const AnalysisError& ex) {
    EXPECT_NE(std::string(ex.what()).find("constant"), std::string::npos);
  }
  EXPECT_THROW(detectAvalanches(std::vector<double>{0, 1}, std::vector<double>{1, 2}), AnalysisError);
}

TEST(PhasePlots, DifferencesAndStats) {
  const std::vector<double> e = {0, 1, 4, 9, 16};
  const PhaseData p = phaseData(e);
  ASSERT_EQ(p.dEk.size(), 4u);
  EXPECT_EQ(p.dEk, (std::vector<double>{1, 3, 5, 7}));
  ASSERT_EQ(p.d2Ek.size(), 3u);
  EXPECT_EQ(p.d2Ek, (std::vector<double>{2, 2, 2}));
  EXPECT_EQ(p.dEk2, (std::vector<double>{1, 3, 5}));
  const PhaseStats s = phaseStats(e);
  EXPECT_DOUBLE_EQ(s.dEkMaxAbs, 7);
  EXPECT_DOUBLE_EQ(s.d2EkStd, 0);
  EXPECT_EQ(phaseData(e, 2).ek.size(), 2u);
  EXPECT_THROW(phaseStats(std::vector<double>{1, 2}), AnalysisError);
}

TEST(Avalanches, RunningBaselineFollowsASlowLevel) {
  // a level that rises tenfold (the stream feeding a growing pile) with
  // bursts on top: a whole-series threshold sees one long event, a running
  // baseline sees the bursts
  const double dt = 1e-4;
  const std::size_t n = 20000;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 1);
  std::vector<double> t(n), e(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = static_cast<double>(i) * dt;
    const double level = 1e-7 * (1 + 9 * static_cast<double>(i) / static_cast<double>(n));
    e[i] = level * (1 + 0.02 * g(rng));
  }
  const std::size_t starts[] = {3000, 8000, 13000, 18000};
  for (std::size_t s : starts)
    for (std::size_t i = 0; i < 40; ++i) e[s + i] += 5e-7 * std::sin(std::numbers::pi * (static_cast<double>(i) + 0.5) / 40.0);
  const AvalancheResult global = detectAvalanches(t, e);
  EXPECT_LT(global.events.size(), 3u);  // the upper half of the ramp is one event
  AvalancheOptions o;
  o.window = 501;
  const AvalancheResult running = detectAvalanches(t, e, o);
  ASSERT_EQ(running.events.size(), 4u);
  ASSERT_EQ(running.thresholdSeries.size(), n);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(static_cast<double>(running.events[k].begin), static_cast<double>(starts[k]), 6.0);
  EXPECT_GT(running.thresholdSeries.back(), 5 * running.thresholdSeries.front());
}
