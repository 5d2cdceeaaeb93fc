// The avalanche definition that `sandpile analyze` and the Avalanches dock
// share (analysis::detectPourAvalanches), on synthetic pile
// kinetic-energy series with known injected events: noise of the level seen
// in the paper-scale run (about 12 % of the level, correlated over ~3 ms), a
// slow rise of the level as the pile grows, events of different sizes and
// durations, a close pair, a pair that the merge gap joins, and events cut by
// the edges of the pour. The expected start and end of each event are where
// its half-sine crosses the 3-sigma threshold.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/avalanches.h"

using namespace sp::analysis;

namespace {

constexpr double kDt = 1e-4, kPour0 = 0.05, kPour1 = 0.85, kEnd = 0.9;
constexpr double kRelNoise = 0.12, kTauNoise = 3e-3;

double level(double t) { return 5e-7 * (1 + 0.8 * std::clamp((t - kPour0) / (kPour1 - kPour0), 0.0, 1.0)); }
double sigmaAt(double t) { return kRelNoise * level(t); }

struct Bump {
  double t0, duration, ampSigmas;  // a half sine of ampSigmas local sigmas
};

struct Series {
  std::vector<double> t, e;
};

// E_k = 0 before the pour (no pile), level + AR(1) noise + bumps during it,
// a decaying level after it.
Series makeSeries(const std::vector<Bump>& bumps, unsigned seed) {
  Series s;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  const double rho = std::exp(-kDt / kTauNoise);
  double ar = g(rng);
  const auto n = static_cast<std::size_t>(std::llround(kEnd / kDt)) + 1;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * kDt;
    ar = rho * ar + std::sqrt(1 - rho * rho) * g(rng);
    double e = 0;
    if (t >= kPour0 && t <= kPour1) {
      e = level(t) + sigmaAt(t) * ar;
      for (const Bump& b : bumps)
        if (t >= b.t0 && t <= b.t0 + b.duration)
          e += b.ampSigmas * sigmaAt(b.t0 + b.duration / 2) * std::sin(std::numbers::pi * (t - b.t0) / b.duration);
    } else if (t > kPour1) {
      e = level(kPour1) * std::exp(-(t - kPour1) / 0.01);
    }
    s.t.push_back(t);
    s.e.push_back(e);
  }
  return s;
}

// Where a half sine of amplitude a (in sigmas) crosses k sigma.
double crossing(const Bump& b, double k) { return b.duration * std::asin(std::min(1.0, k / b.ampSigmas)) / std::numbers::pi; }

// The noise's own spread moves a crossing by about sigma / slope; allow
// three of those plus two samples.
double crossingTolerance(const Bump& b, double k) {
  const double x = crossing(b, k) / b.duration;
  const double slope = b.ampSigmas * std::numbers::pi / b.duration * std::cos(std::numbers::pi * x);  // sigmas per s
  return 3.0 / slope + 2 * kDt;
}

}  // namespace

TEST(AvalancheDefinition, KnownEventsAreFoundWithTheirTimesAndSizes) {
  const AvalancheDefinition def;
  // {t0, duration, amplitude in sigmas}; expected events in time order
  const std::vector<Bump> bumps = {
      {0.045, 0.010, 15},  // already under way when the pour starts: cut by the start edge
      {0.150, 0.005, 10},  // short
      {0.250, 0.020, 30},  // large
      {0.350, 0.006, 12},  // a close pair: 6 ms apart, longer than the merge gap: two events
      {0.362, 0.006, 12},
      {0.450, 0.008, 20},  // a pair 0.5 ms apart: the dip below 3 sigma (~1.3 ms) is within the merge gap: one event
      {0.4585, 0.008, 20},
      {0.600, 0.040, 8},   // long and small: a 0.2 s baseline does not swallow it
      {0.846, 0.010, 15},  // cut by the end of the pour
  };
  const Series s = makeSeries(bumps, 7);
  const PourAvalanches p = detectPourAvalanches(s.t, s.e, kPour0, kPour1, def);
  EXPECT_NEAR(p.dt, kDt, 1e-12);
  EXPECT_EQ(p.window, 2001u);
  EXPECT_EQ(p.mergeGap, 20u);
  EXPECT_NEAR(p.tStart, kPour0, kDt);
  EXPECT_NEAR(p.tEnd, kPour1, kDt);
  const auto& ev = p.result.events;
  for (const auto& a : ev)
    std::printf("event %.4f-%.4f s, peak %.3g J, release %.3g J, %.1f sigma\n", a.tStart, a.tEnd, a.peak, a.release, a.peakSigmas);
  ASSERT_EQ(ev.size(), 8u);

  struct Expect {
    double tStart, tStartTol, tEnd, tEndTol, release, excess;
  };
  auto expectOf = [&](const Bump& b) {
    const double sig = sigmaAt(b.t0 + b.duration / 2), amp = b.ampSigmas * sig;
    return Expect{b.t0 + crossing(b, def.k), crossingTolerance(b, def.k), b.t0 + b.duration - crossing(b, def.k),
                  crossingTolerance(b, def.k), amp, amp * b.duration * 2 / std::numbers::pi};
  };
  std::vector<Expect> want;
  for (std::size_t i : {0u, 1u, 2u, 3u, 4u}) want.push_back(expectOf(bumps[i]));
  {  // the merged pair: from the first's rise to the second's fall
    Expect a = expectOf(bumps[5]), b = expectOf(bumps[6]);
    want.push_back({a.tStart, a.tStartTol, b.tEnd, b.tEndTol, a.release, a.excess + b.excess});
  }
  want.push_back(expectOf(bumps[7]));
  want.push_back(expectOf(bumps[8]));
  want[0].tStart = p.tStart;  // the pour's first sample
  want[0].tStartTol = 1e-12;
  want[7].tEnd = p.tEnd + kDt;  // the pour's last sample + dt
  want[7].tEndTol = 1e-12;
  // the cut events: their excess is only the part inside the pour
  for (std::size_t k : {0u, 7u}) want[k].excess = NAN;

  for (std::size_t k = 0; k < want.size(); ++k) {
    const Avalanche& a = ev[k];
    const Expect& w = want[k];
    const double sig = sigmaAt(a.tStart);
    EXPECT_NEAR(a.tStart, w.tStart, w.tStartTol) << "event " << k;
    EXPECT_NEAR(a.tEnd, w.tEnd, w.tEndTol) << "event " << k;
    EXPECT_NEAR(a.duration, a.tEnd - a.tStart, 1e-12);
    // the release is the peak above the baseline: the amplitude, give or take the noise at the peak
    EXPECT_NEAR(a.release, w.release, 4 * sig) << "event " << k;
    EXPECT_NEAR(a.peak - a.release, level(a.tStart), 2 * sig) << "event " << k << ": the baseline under the peak";
    EXPECT_GT(a.peakSigmas, def.peakK);
    if (std::isfinite(w.excess)) {
      EXPECT_NEAR(a.excess, w.excess, 0.1 * w.excess + 2 * sig * a.duration) << "event " << k;
    }
    if (k > 0) {  // the sum of the increases holds the rise from the sample before the event to the peak
      EXPECT_GE(a.increase, a.peak - s.e[p.offset + a.begin - 1] - 1e-18) << "event " << k;
    }
  }
}

TEST(AvalancheDefinition, NoiseAloneGivesNoEvents) {
  // the same noise and slow rise without events, ten seeds: nothing. The
  // 3-sigma threshold alone (no peak test) does find events in it: the noise
  // is correlated, so it crosses 3 sigma for runs of several samples (if
  // shorter events than the 3 ms minimum were allowed).
  std::size_t withoutPeakTest = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const Series s = makeSeries({}, seed);
    const PourAvalanches p = detectPourAvalanches(s.t, s.e, kPour0, kPour1);
    EXPECT_EQ(p.result.events.size(), 0u) << "seed " << seed;
    // the running sigma is the noise's
    EXPECT_NEAR(p.result.mad * 1.4826, sigmaAt(0.45), 0.25 * sigmaAt(0.45)) << "seed " << seed;
    AvalancheDefinition threeSigma;
    threeSigma.peakK = 0;
    threeSigma.minDurationS = 0;  // the noise's runs above 3 sigma are shorter than 3 ms: test the peak alone
    withoutPeakTest += detectPourAvalanches(s.t, s.e, kPour0, kPour1, threeSigma).result.events.size();
  }
  EXPECT_GT(withoutPeakTest, 0u);
}

TEST(AvalancheDefinition, TheRunningBaselineFollowsTheGrowingPile) {
  // a level that doubles over the pour (on top of the 1.8 of makeSeries) with
  // an event every 0.1 s of 10 sigma of the local noise: with the whole
  // pour's median and MAD the early events are lost below a threshold set by
  // the late level
  std::vector<Bump> bumps;
  for (double t0 = 0.1; t0 < 0.8; t0 += 0.1) bumps.push_back({t0, 0.008, 10});
  Series s = makeSeries(bumps, 3);
  for (std::size_t i = 0; i < s.t.size(); ++i)
    if (s.t[i] >= kPour0 && s.t[i] <= kPour1) s.e[i] *= 1 + (s.t[i] - kPour0) / (kPour1 - kPour0);
  const PourAvalanches running = detectPourAvalanches(s.t, s.e, kPour0, kPour1);
  ASSERT_EQ(running.result.events.size(), bumps.size());
  for (std::size_t k = 0; k < bumps.size(); ++k)
    EXPECT_NEAR(running.result.events[k].tStart, bumps[k].t0 + crossing(bumps[k], 3), crossingTolerance(bumps[k], 3) + 5e-4);
  AvalancheDefinition whole;
  whole.windowS = 0;
  const PourAvalanches global = detectPourAvalanches(s.t, s.e, kPour0, kPour1, whole);
  EXPECT_LT(global.result.events.size(), bumps.size());
  ASSERT_FALSE(global.result.events.empty());
  EXPECT_GT(global.result.events.front().tStart, 0.3);  // the first events are lost
}

TEST(AvalancheDefinition, AGrainLandingIsNotAnAvalanche) {
  // 2 ms at 20 sigma: one grain's landing (0.2-1.8 ms, docs/calibration.md),
  // shorter than the definition's 3 ms; a 10 ms bump of the same height is an event
  const std::vector<Bump> bumps = {{0.300, 0.002, 20}, {0.500, 0.010, 20}};
  const Series s = makeSeries(bumps, 11);
  const PourAvalanches p = detectPourAvalanches(s.t, s.e, kPour0, kPour1);
  EXPECT_EQ(p.minSamples, 30u);
  ASSERT_EQ(p.result.events.size(), 1u);
  EXPECT_NEAR(p.result.events[0].tStart, 0.5, 0.002);
  AvalancheDefinition any;
  any.minDurationS = 0;
  EXPECT_EQ(detectPourAvalanches(s.t, s.e, kPour0, kPour1, any).result.events.size(), 2u);
  AvalancheDefinition bad;
  bad.minDurationS = -1;
  EXPECT_THROW(detectPourAvalanches(s.t, s.e, kPour0, kPour1, bad), AnalysisError);
  EXPECT_NE(describeAvalancheDefinition(p).find("30 samples (0.003 s)"), std::string::npos) << describeAvalancheDefinition(p);
}

TEST(AvalancheDefinition, EventsBelowTheSizeFloorAreDropped) {
  // two 10 ms bumps of 10 and 30 sigma: a floor between their releases keeps the larger only
  const std::vector<Bump> bumps = {{0.300, 0.010, 10}, {0.500, 0.010, 30}};
  const Series s = makeSeries(bumps, 13);
  const PourAvalanches all = detectPourAvalanches(s.t, s.e, kPour0, kPour1);
  ASSERT_EQ(all.result.events.size(), 2u);
  AvalancheDefinition floor;
  floor.grainLandingEnergyJ = 0.5 * (all.result.events[0].release + all.result.events[1].release) / floor.minGrainLandings;
  const PourAvalanches big = detectPourAvalanches(s.t, s.e, kPour0, kPour1, floor);
  ASSERT_EQ(big.result.events.size(), 1u);
  EXPECT_DOUBLE_EQ(big.result.events[0].tStart, all.result.events[1].tStart);
  EXPECT_NE(describeAvalancheDefinition(big).find("grains' landing energy"), std::string::npos);
  EXPECT_EQ(describeAvalancheDefinition(all).find("landing energy"), std::string::npos);
  floor.grainLandingEnergyJ = -1;
  EXPECT_THROW(detectPourAvalanches(s.t, s.e, kPour0, kPour1, floor), AnalysisError);
}

TEST(AvalancheDefinition, TheSignalIsTheFlankWhenTheRunHasIt) {
  const AvalancheSignal flank = avalancheSignal({1, 2, 3}, {4, 5, 6}, true);
  EXPECT_TRUE(flank.flank);
  EXPECT_EQ(flank.energy, (std::vector<double>{1, 2, 3}));
  EXPECT_NE(flank.name.find("kinetic_flank"), std::string::npos);
  const AvalancheSignal old = avalancheSignal({}, {4, 5, 6}, false);
  EXPECT_FALSE(old.flank);
  EXPECT_EQ(old.energy, (std::vector<double>{4, 5, 6}));
  EXPECT_NE(old.name.find("no kinetic_flank column"), std::string::npos);
}

TEST(AvalancheDefinition, BadInputIsAClearError) {
  const Series s = makeSeries({}, 1);
  EXPECT_THROW(detectPourAvalanches(s.t, s.e, 2.0, 3.0), AnalysisError);  // the pour holds no samples
  AvalancheDefinition bad;
  bad.k = 0;
  EXPECT_THROW(detectPourAvalanches(s.t, s.e, kPour0, kPour1, bad), AnalysisError);
  std::vector<double> shortE(s.e.begin(), s.e.end() - 1);
  EXPECT_THROW(detectPourAvalanches(s.t, shortE, kPour0, kPour1), AnalysisError);
  // the description names the numbers in use
  const std::string d = describeAvalancheDefinition(detectPourAvalanches(s.t, s.e, kPour0, kPour1));
  EXPECT_NE(d.find("0.2 s (2001 samples)"), std::string::npos) << d;
  EXPECT_NE(d.find("20 samples (0.002 s)"), std::string::npos) << d;
  EXPECT_NE(d.find("5 * 1.4826"), std::string::npos) << d;
}
