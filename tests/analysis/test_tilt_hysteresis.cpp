// The tilt analysis (analysis/tilt_hysteresis.h) on series made by hand:
// events where E_k passes the threshold, merged across short gaps, the tilt
// added between onsets and its interval, and the flank angles of the frames
// before and after each event.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "analysis/stats.h"
#include "analysis/tilt_hysteresis.h"
#include "analysis/tilt_report.h"

namespace sp::analysis {
namespace {

GravityTilt tiltAt(double rate, double start) {
  GravityTilt t;
  t.rateDegPerS = rate;
  t.startS = start;
  t.maxDeg = 30;
  return t;
}

// E_k at rest 1e-15 J, with bursts of 1e-8 J starting at `onsets` and lasting 0.1 s.
void series(const std::vector<double>& onsets, std::vector<double>& t, std::vector<double>& e) {
  for (int i = 0; i <= 100000; ++i) {
    const double ti = 1e-4 * i;
    double ei = 1e-15;
    for (double o : onsets)
      if (ti >= o && ti < o + 0.1) ei = 1e-8;
    t.push_back(ti);
    e.push_back(ei);
  }
}

TEST(TiltHysteresis, TheTiltBetweenOnsetsMeasuresTheGap) {
  std::vector<double> t, e;
  series({2.5, 4.5, 6.6, 8.4}, t, e);  // tilt 1 deg/s from 0.5 s: onsets at 2, 4, 6.1, 7.9 deg
  const TiltHysteresis h = detectTiltEvents(t, e, tiltAt(1.0, 0.5), 1e-10);
  ASSERT_EQ(h.events.size(), 4u);
  EXPECT_NEAR(h.events[0].onsetS, 2.5, 1e-9);
  EXPECT_NEAR(h.events[0].tiltAtOnsetDeg, 2.0, 1e-9);
  EXPECT_NEAR(h.events[2].endS, 6.6 + 0.1 - 1e-4, 1e-9);
  ASSERT_EQ(h.tiltIncrementsDeg.size(), 4u);
  EXPECT_NEAR(h.tiltIncrementsDeg[0], 2.0, 1e-9);
  EXPECT_NEAR(h.tiltIncrementsDeg[3], 1.8, 1e-9);
  // delta from the increments after the first: 2.0, 2.1, 1.8
  EXPECT_EQ(h.delta.n, 3u);
  EXPECT_NEAR(h.delta.mean, (2.0 + 2.1 + 1.8) / 3, 1e-9);
  const double sd = std::sqrt(((2.0 - 1.9667) * (2.0 - 1.9667) + (2.1 - 1.9667) * (2.1 - 1.9667) + (1.8 - 1.9667) * (1.8 - 1.9667)) / 2);
  EXPECT_NEAR(h.delta.high - h.delta.mean, 4.303 * sd / std::sqrt(3.0), 1e-3);
  EXPECT_NEAR(h.events[1].peakKineticJ, 1e-8, 1e-20);
  EXPECT_NEAR(h.events[1].kineticIntegralJs, 1e-8 * (0.1 - 1e-4), 1e-12);
}

TEST(TiltHysteresis, ShortGapsMergeShortBurstsAndTheTimeBeforeTheTiltAreLeftOut) {
  std::vector<double> t, e;
  series({0.2, 3.0, 3.12, 5.0}, t, e);  // 0.2 s: before the tilt; 3.0 and 3.12: 0.02 s apart
  e[60000] = 1e-8;                        // one sample above: shorter than the least duration
  const TiltHysteresis h = detectTiltEvents(t, e, tiltAt(1.0, 0.5), 1e-10);
  ASSERT_EQ(h.events.size(), 2u);
  EXPECT_NEAR(h.events[0].onsetS, 3.0, 1e-9);
  EXPECT_NEAR(h.events[0].endS, 3.22 - 1e-4, 1e-9);
  EXPECT_NEAR(h.events[1].onsetS, 5.0, 1e-9);
}

TEST(TiltHysteresis, TheFramesGiveTheFlankBeforeAndAfterEachEvent) {
  std::vector<double> t, e;
  series({2.5, 4.5, 6.5}, t, e);
  TiltHysteresis h = detectTiltEvents(t, e, tiltAt(1.0, 0.5), 1e-10);
  // a flank that steepens with the tilt from 30 deg and drops to 30 deg after each event
  std::vector<double> ft, fa;
  for (int k = 0; k <= 40; ++k) {
    const double tk = 0.25 * k;
    double last = 0.5;
    for (const TiltEvent& ev : h.events)
      if (tk > ev.endS) last = ev.endS;
    ft.push_back(tk);
    fa.push_back(30.0 + std::max(0.0, tk - std::max(0.5, last)));
  }
  addFlankAngles(h, ft, fa);
  ASSERT_EQ(h.thetaM.n, 3u);
  EXPECT_NEAR(h.events[0].flankBeforeDeg, 31.75, 1e-9);  // the frame at 2.25 s
  EXPECT_NEAR(h.events[0].flankAfterDeg, 30.0 + (2.75 - 2.5999), 1e-3);  // the frame at 2.75 s
  EXPECT_GT(h.flankDrop.mean, 1.0);
  EXPECT_EQ(h.frameTiltDeg.size(), ft.size());
  EXPECT_NEAR(h.frameTiltDeg[8], 1.5, 1e-12);
}

TEST(TiltHysteresis, ARunWithoutATiltIsRefused) {
  std::vector<double> t{0, 1, 2}, e{0, 0, 0};
  EXPECT_THROW(detectTiltEvents(t, e, GravityTilt{}, 1e-10), AnalysisError);
}

}  // namespace
}  // namespace sp::analysis

namespace sp::analysis {
namespace {

// The report says what the frames saw even when no event passed the threshold.
TEST(TiltReport, TheMarkdownSaysTheFlankAndTheEventsAndTheJsonEveryFrame) {
  std::vector<double> t, e;
  series({2.5, 4.5, 6.5}, t, e);
  TiltReport r;
  r.result = detectTiltEvents(t, e, tiltAt(1.0, 0.5), 1e-10);
  addFlankAngles(r.result, std::vector<double>{0.25, 2.25, 2.75, 9.0}, std::vector<double>{28.0, 29.75, 28.5, 33.0});
  const std::string md = tiltReportMarkdown(r);
  EXPECT_NE(md.find("28 deg in the first frame, 33 deg in the last (tilt 8.5 deg), 33 deg at most"), std::string::npos) << md;
  EXPECT_NE(md.find("| events | 3 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 1 | 2.5 |"), std::string::npos) << md;
  const std::string json = tiltReportJson(r);
  EXPECT_NE(json.find("\"flank_deg\": 29.75"), std::string::npos) << json;
  EXPECT_NE(tiltReportSummary(r).find("3 events"), std::string::npos);
}

}  // namespace
}  // namespace sp::analysis
