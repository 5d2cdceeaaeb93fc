// Avalanches panel: P(E_k >= x) per period with the upper-truncated Pareto
// fit (analysis/truncated_pareto_fit.h), on synthetic series with a known
// exponent: pile E_k samples drawn from eq. 12 with beta = 0.8, and isolated
// avalanche bursts whose released energies follow the same law.
#include <gtest/gtest.h>

#include <QAbstractSeries>
#include <QChart>
#include <QComboBox>
#include <QDir>
#include <QLabel>
#include <QSettings>
#include <QSpinBox>
#include <cmath>
#include <random>
#include <vector>

#include "gui_test_util.h"
#include "ui/avalanche_dock.h"
#ifdef SANDPILE_HAVE_ANALYSIS
#include "analysis/avalanches.h"
#include "analysis/periods.h"
#endif
#include "ui/run_dock.h"
#include "ui/simulation.h"

namespace sp::ui::test {
namespace {

constexpr double kB = 0.8, kMin = 1e-7, kMax = 1e-4, kDt = 1e-4;

// Inverse of eq. 12: P(X >= x) = ((x/m)^-b - r^-b) / (1 - r^-b), r = M/m.
double drawTruncatedPareto(std::mt19937_64& rng) {
  const double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  const double rb = std::pow(kMax / kMin, -kB);
  return kMin * std::pow(rb + u * (1.0 - rb), -1.0 / kB);
}

EnergySample sampleAt(std::size_t i, double ek) {
  EnergySample e;
  e.timeS = double(i) * kDt;
  e.potentialJ = 1.0;
  e.kineticPileJ[0] = 0.2 * ek;
  e.kineticPileJ[1] = 0.3 * ek;
  e.kineticPileJ[2] = 0.5 * ek;
  e.kineticFlankJ = ek;  // the avalanche definition's signal (no impact zone here)
  e.grainsPerRegion[2] = 100;  // counts that never change: the whole series is the pour
  return e;
}

std::vector<EnergySample> paretoSamples(std::size_t n) {
  std::mt19937_64 rng(42);
  std::vector<EnergySample> s;
  for (std::size_t i = 0; i < n; ++i) s.push_back(sampleAt(i, drawTruncatedPareto(rng)));
  return s;
}

// A quiet pile (1e-8 J, 5 % noise) with a 6 ms avalanche (60 samples,
// longer than the definition's 5 ms) every 200 samples: a jump to A (drawn
// from eq. 12) falling linearly to A/2. Released energy ~ A.
std::vector<EnergySample> burstSamples(std::size_t bursts) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<EnergySample> s;
  for (std::size_t k = 0; k < bursts; ++k) {
    const double a = drawTruncatedPareto(rng) * 100.0;  // 1e-5 .. 1e-2 J, far above the quiet level
    for (std::size_t j = 0; j < 200; ++j) {
      double ek = 1e-8 * (1.0 + noise(rng));
      if (j >= 20 && j < 80) ek = a * (1.0 - 0.5 * double(j - 20) / 60.0);
      s.push_back(sampleAt(s.size(), ek));
    }
  }
  return s;
}

#ifdef SANDPILE_HAVE_ANALYSIS
TEST(GuiAvalanches, FitsTheKnownExponentOfEachPeriod) {
  const auto d = computeAvalancheDistribution(paretoSamples(6000), AvalancheMagnitude::PileKineticSamples, 4);
  ASSERT_TRUE(d.error.empty()) << d.error;
  ASSERT_EQ(d.periods.size(), 4u);
  for (const auto& p : d.periods) {
    ASSERT_TRUE(p.ok) << p.label << ": " << p.error;
    EXPECT_NEAR(p.b, kB, std::max(4 * p.bStdErr, 0.12)) << p.label;
    EXPECT_GT(p.bStdErr, 0.0);
    EXPECT_LT(p.bStdErr, 0.1);
    EXPECT_GE(p.emin, kMin);
    EXPECT_LE(p.emax, kMax);
    EXPECT_NEAR(double(p.magnitudes), 1500.0, 2.0);
    // The empirical CCDF: starts at 1, never rises, ends at 1/n.
    ASSERT_GT(p.ccdfX.size(), 50u);
    EXPECT_DOUBLE_EQ(p.ccdfP.front(), 1.0);
    for (std::size_t i = 1; i < p.ccdfP.size(); ++i) {
      EXPECT_LE(p.ccdfP[i], p.ccdfP[i - 1]);
      EXPECT_GE(p.ccdfX[i], p.ccdfX[i - 1]);
    }
    // Against eq. 12 with the true parameters at the median of the points.
    const std::size_t mid = p.ccdfX.size() / 2;
    const double x = p.ccdfX[mid], rb = std::pow(kMax / kMin, -kB);
    const double expected = (std::pow(x / kMin, -kB) - rb) / (1.0 - rb);
    EXPECT_NEAR(p.ccdfP[mid], expected, 0.05) << p.label << " at x = " << x;
  }
}

TEST(GuiAvalanches, DetectedAvalancheReleasesFollowTheLaw) {
  const auto d = computeAvalancheDistribution(burstSamples(400), AvalancheMagnitude::EventRelease, 2);
  ASSERT_TRUE(d.error.empty()) << d.error;
  EXPECT_EQ(d.events, 400u);
  ASSERT_EQ(d.periods.size(), 2u);
  std::size_t inPeriods = 0;
  for (const auto& p : d.periods) {
    inPeriods += p.magnitudes;
    ASSERT_TRUE(p.ok) << p.label << ": " << p.error;
    EXPECT_NEAR(p.b, kB, std::max(4 * p.bStdErr, 0.2)) << p.label;
  }
  EXPECT_EQ(inPeriods, 400u);
}

TEST(GuiAvalanches, TheDockCountsTheEventsSandpileAnalyzeCounts) {
  // one definition: the dock's events are detectPourAvalanches's
  // with the default AvalancheDefinition over the same pour, as in report.cpp
  const auto s = burstSamples(60);
  std::vector<double> t, ek, funnel, stream, pile;
  for (const EnergySample& e : s) {
    t.push_back(e.timeS);
    ek.push_back(e.kineticFlankJ);
    funnel.push_back(e.grainsPerRegion[0]);
    stream.push_back(e.grainsPerRegion[1]);
    pile.push_back(e.grainsPerRegion[2]);
  }
  const analysis::PourInterval pour = analysis::detectPour(t, funnel, stream, pile);
  const analysis::PourAvalanches a = analysis::detectPourAvalanches(t, ek, pour.tStart, pour.tEnd);
  const auto d = computeAvalancheDistribution(s, AvalancheMagnitude::EventRelease, 1);
  ASSERT_TRUE(d.error.empty()) << d.error;
  ASSERT_EQ(d.events, a.result.events.size());
  EXPECT_EQ(d.events, 60u);
  ASSERT_EQ(d.eventStarts.size(), d.events);
  for (std::size_t k = 0; k < d.events; ++k) {
    EXPECT_DOUBLE_EQ(d.eventStarts[k], a.result.events[k].tStart);
    EXPECT_DOUBLE_EQ(d.eventEnds[k], a.result.events[k].tEnd);
  }
  EXPECT_DOUBLE_EQ(d.threshold, a.result.threshold);
  EXPECT_EQ(d.definition, "signal: " + analysis::avalancheSignalName(true) + "; " + analysis::describeAvalancheDefinition(a));
}

TEST(GuiAvalanches, TooFewAvalanchesSaySo) {
  const auto d = computeAvalancheDistribution(burstSamples(12), AvalancheMagnitude::EventRelease, 4);
  ASSERT_TRUE(d.error.empty()) << d.error;
  EXPECT_EQ(d.events, 12u);
  EXPECT_EQ(d.fitted(), 0);
  for (const auto& p : d.periods) EXPECT_NE(p.error.find("too few avalanche events"), std::string::npos) << p.error;
  EXPECT_FALSE(computeAvalancheDistribution({}, AvalancheMagnitude::PileKineticSamples, 4).error.empty());
}

TEST(GuiAvalanches, PanelPlotsAndShowsTheExponent) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  AvalancheDock* dock = w->avalancheDock();
  ASSERT_TRUE(dock);
  EXPECT_EQ(dock->objectName(), "avalancheDock");
  // The live run has too few samples: a clear message, not a crash.
  ASSERT_TRUE(w->runDock()->ensureReady());
  w->simulation()->stepBlocking(50);
  EXPECT_FALSE(dock->compute());
  EXPECT_TRUE(dock->result()->text().contains("Too few avalanches")) << dock->result()->text().toStdString();
  // A replayed series with known avalanches.
  dock->setReplay(paretoSamples(6000));
  dock->periods()->setValue(4);
  dock->magnitude()->setCurrentIndex(0);
  ASSERT_TRUE(dock->compute()) << dock->result()->text().toStdString();
  EXPECT_EQ(dock->last().fitted(), 4);
  const QString text = dock->result()->text();
  for (const char* label : {"I (", "II (", "III (", "IV ("}) EXPECT_TRUE(text.contains(label)) << label;
  EXPECT_TRUE(text.contains("β = 0.8") || text.contains("β = 0.7")) << text.toStdString();
  EXPECT_TRUE(text.contains("±"));
  // 4 periods: data points and the fitted eq. 12 each.
  EXPECT_EQ(dock->chart()->series().size(), 8);
  // The dock takes part in the saved layout.
  const QByteArray state = w->saveState();
  dock->hide();
  EXPECT_TRUE(w->restoreState(state));
  EXPECT_FALSE(dock->isHidden());
  w->avalancheDock()->show();
  w->avalancheDock()->raise();
  QTest::qWait(200);
  QDir().mkpath(outputDir());
  EXPECT_TRUE(w->windowImage().save(outputDir() + "/avalanches_panel.png"));
}
#endif

}  // namespace
}  // namespace sp::ui::test
