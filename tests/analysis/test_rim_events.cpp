// Mass-loss events over a plate's rim: removals closer than the gap are one
// event with the grains of all of them, the potential drop is the pile's
// E_p fall over the event, waiting times are taken between the events kept
// at a size threshold, and the build-up before fromS is left out.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "analysis/pooled_events.h"
#include "analysis/report.h"
#include "analysis/rim_events.h"
#include "analysis/stats.h"

namespace sp::analysis {
namespace {

struct Series {
  std::vector<double> t, removed, potential;
};

// 10 s at 1 ms; removals (time, grains) given; the pile's potential drops
// by 1e-9 J per grain lost and rises by 1e-12 J per ms between.
Series seriesWith(const std::vector<std::pair<double, int>>& removals) {
  Series s;
  double removed = 0, ep = 1e-6;
  for (int i = 0; i <= 10000; ++i) {
    const double t = 1e-3 * i;
    for (const auto& [at, n] : removals)
      if (std::abs(at - t) < 0.5e-3) {
        removed += n;
        ep -= 1e-9 * n;
      }
    ep += 1e-12;
    s.t.push_back(t);
    s.removed.push_back(removed);
    s.potential.push_back(ep);
  }
  return s;
}

TEST(RimEvents, RemovalsCloserThanTheGapAreOneEventWithTheirGrains) {
  const Series s = seriesWith({{0.5, 1}, {2.0, 3}, {2.05, 2}, {2.12, 1}, {4.0, 1}, {7.0, 10}, {7.3, 4}});
  RimEventOptions o;
  o.gapS = 0.1;
  o.fromS = 1.0;  // the removal at 0.5 s is build-up
  const RimEventResult r = detectRimEvents(s.t, s.removed, s.potential, o);
  ASSERT_EQ(r.events.size(), 4u);
  EXPECT_EQ(r.events[0].grainsLost, 6);  // 2.0, 2.05, 2.12: each within 0.1 s of the last
  EXPECT_NEAR(r.events[0].tStart, 2.0, 1e-9);
  EXPECT_NEAR(r.events[0].tEnd, 2.12, 1e-9);
  EXPECT_NEAR(r.events[0].duration, 0.12, 1e-9);
  EXPECT_NEAR(r.events[0].waitingS, 1.0, 1e-9) << "from fromS";
  EXPECT_EQ(r.events[1].grainsLost, 1);
  EXPECT_NEAR(r.events[1].waitingS, 4.0 - 2.12, 1e-9);
  EXPECT_EQ(r.events[2].grainsLost, 10);
  EXPECT_EQ(r.events[3].grainsLost, 4) << "0.3 s later: its own event";
  // The potential drop: 6 grains' 6e-9 J less the rise from the sample before
  // the first removal to the last (121 ms at 1e-12 J).
  EXPECT_NEAR(r.events[0].potentialDropJ, 6e-9 - 121 * 1e-12, 1e-13);
  EXPECT_NEAR(r.removalRatePerS, 21.0 / 9.0, 1e-9);
  // At a threshold of 2 grains the single grain at 4 s is gone and the wait
  // of the 10-grain event runs from the 6-grain one.
  const std::vector<RimEvent> big = eventsOfAtLeast(r.events, 2, 1.0);
  ASSERT_EQ(big.size(), 3u);
  EXPECT_NEAR(big[1].waitingS, 7.0 - 2.12, 1e-9);
  o.minGrains = 5;
  EXPECT_EQ(detectRimEvents(s.t, s.removed, s.potential, o).events.size(), 2u);
}

TEST(RimEvents, MismatchedOrUnorderedSeriesAreRefused) {
  Series s = seriesWith({{1.0, 1}});
  std::vector<double> shorter(s.removed.begin(), s.removed.end() - 1);
  EXPECT_THROW(detectRimEvents(s.t, shorter, {}), AnalysisError);
  s.t[5] = s.t[4];
  EXPECT_THROW(detectRimEvents(s.t, s.removed, {}), AnalysisError);
}

// The slope an event releases: frames every 50 ms whose slope steps down by
// 1.5 deg across each event of 10 grains and more (and rises slowly between,
// with the feed); the drop is measured over those events only, and the
// control (any two frames as far apart) is near zero.
TEST(RimEvents, TheSlopeDropOfTheLargeEventsStandsOutOfTheFramesNoise) {
  Report r;
  r.frameIntervalS = 0.05;
  RimEventResult rim;
  rim.options.gapS = 0.1;
  rim.options.fromS = 1.0;
  FlankCheck flank;
  double slope = 45;
  std::vector<RimEvent> events;
  for (int k = 0; k < 400; ++k) {  // 20 s
    const double t = 0.05 * k;
    if (k > 20 && k % 40 == 0) {  // every 2 s: an event of 12 grains from t to t + 0.05
      RimEvent e;
      e.tStart = t + 0.01;
      e.tEnd = t + 0.06;
      e.grainsLost = 12;
      events.push_back(e);
      RimEvent small = e;  // and a single grain 0.5 s later, which does not count
      small.tStart = small.tEnd = t + 0.5;
      small.grainsLost = 1;
      events.push_back(small);
    }
    FlankFrame f;
    f.time = t;
    f.angleOk = true;
    // the drop shows from the frame after the event's end (k + 2 at the earliest)
    const bool stepHere = k > 22 && (k - 2) % 40 == 0;
    slope += stepHere ? -1.5 : 1.5 / 39.0;
    f.angleDeg = slope;
    // 16 wedges, each 0.5 deg above the pile's slope; the event's grains
    // leave towards +y (wedge 12), whose slope drops by 3 deg in the step's
    // interval while the feed raises every wedge by 0.04 deg in the others;
    // between events one grain a frame leaves, each time from another side
    f.wedgeAnglesDeg.assign(16, slope + 0.5);
    flank.frames.push_back(f);
    if (k > 0) {
      FlankInterval iv;
      iv.wedgeChangeDeg.assign(16, stepHere ? 0.0 : 0.04);
      if (stepHere) {
        iv.wedgeChangeDeg[12] = -3;
        iv.lostGrains = 12;
        iv.lostSin = 12;  // all at azimuth +90 deg
      } else {
        iv.lostGrains = 1;
        iv.lostCos = std::cos(2.4 * k);
        iv.lostSin = std::sin(2.4 * k);
      }
      flank.intervals.push_back(iv);
    }
  }
  rim.events = events;
  r.rimEvents.value = rim;
  r.flank.value = flank;
  addRimSlopeChanges(r);
  ASSERT_EQ(r.rimSlopeBeforeDeg.size(), events.size());
  EXPECT_EQ(r.rimSlopeDrop.n, 9u);
  EXPECT_NEAR(r.rimSlopeDrop.mean, 1.5 - 3 * 1.5 / 39.0, 0.05);  // the step, less the feed's rise over the 3 frames
  EXPECT_LT(std::abs(r.rimSlopeControl.mean), 0.2);
  EXPECT_GT(r.rimSlopeControl.n, 300u);
  // in the wedge the grains left from: the 3 deg drop less 3 intervals of feed
  ASSERT_EQ(r.rimWedgeOfEvent.size(), events.size());
  double before = 0;
  for (std::size_t i = 0; i < events.size(); ++i)
    if (events[i].grainsLost >= 10) {
      EXPECT_EQ(r.rimWedgeOfEvent[i], 12);
      before += r.rimSlopeBeforeDeg[i] + 0.5;
    }
  EXPECT_EQ(r.rimWedgeDrop.n, 9u);
  EXPECT_NEAR(r.rimWedgeDrop.mean, 3 - 3 * 0.04, 1e-9);
  EXPECT_NEAR(r.rimWedgeBefore.mean, before / 9, 1e-9);
  EXPECT_NEAR(r.rimWedgeAfter.mean, r.rimWedgeBefore.mean - r.rimWedgeDrop.mean, 1e-9);
  EXPECT_LT(r.rimWedgeDrop.halfWidth(), 1e-9);
  // quiet pairs: only the feed's rise over 4 intervals, from whichever side
  EXPECT_NEAR(r.rimWedgeControl.mean, -4 * 0.04, 1e-9);
  EXPECT_GT(r.rimWedgeControl.n, 200u);
}

// Intervals combined from (n, mean, interval) equal the interval over all
// the values at once.
TEST(Stats, CombinedMeanIntervalsEqualTheIntervalOfThePooledValues) {
  const std::vector<double> a = {1.0, 2.5, 0.5, 3.0, 2.0}, b = {4.0, 3.5, 5.0}, c = {2.2};
  std::vector<double> all = a;
  all.insert(all.end(), b.begin(), b.end());
  all.insert(all.end(), c.begin(), c.end());
  const std::vector<MeanInterval> parts = {meanInterval(a), meanInterval(b), meanInterval(c)};
  const MeanInterval pooled = combineMeanIntervals(parts), direct = meanInterval(all);
  EXPECT_EQ(pooled.n, 9u);
  EXPECT_NEAR(pooled.mean, direct.mean, 1e-12);
  EXPECT_NEAR(pooled.low, direct.low, 1e-12);
  EXPECT_NEAR(pooled.high, direct.high, 1e-12);
  EXPECT_TRUE(std::isinf(meanInterval(c).halfWidth()));  // one value: no interval
  // Student's t: the table's last entry, then the expansion, falling towards 1.96
  EXPECT_DOUBLE_EQ(t95(30), 2.042);
  EXPECT_NEAR(t95(31), 2.0395, 2e-4);
  EXPECT_NEAR(t95(120), 1.9799, 2e-4);
  EXPECT_GT(t95(1000), 1.96);
}

PooledRun runNamed(std::string dir) {
  PooledRun r;
  r.dir = std::move(dir);
  return r;
}

// An event of `grains` grains at time t (1 s apart), its potential drop 1e-9 J a grain.
RimEvent lost(int grains, double t) {
  RimEvent e;
  e.tStart = e.tEnd = t;
  e.grainsLost = grains;
  e.potentialDropJ = 1e-9 * grains;
  return e;
}

// Pooling adds the runs' events: counts at each threshold are the sums, the
// fits see the events of every run, and too few events are said, not fitted.
TEST(PooledEvents, CountsAreTheSumsAndTheFitsSeeEveryRun) {
  PooledRun a = runNamed("a"), b = runNamed("b");
  for (int k = 0; k < 40; ++k) {
    a.events.push_back(lost(1 + k % 7, k));
    b.events.push_back(lost(1 + (3 * k) % 11, k));
  }
  const PooledEvents p = poolEvents({a, b}, 2, 50);
  std::size_t twoOrMore = 0;
  for (const RimEvent& e : a.events) twoOrMore += e.grainsLost >= 2;
  for (const RimEvent& e : b.events) twoOrMore += e.grainsLost >= 2;
  EXPECT_EQ(p.events, twoOrMore);
  ASSERT_EQ(p.countsByThreshold.front().first, 1);
  EXPECT_EQ(p.countsByThreshold.front().second, 80u);
  ASSERT_TRUE(p.fits.size.ok()) << p.fits.size.error;
  ASSERT_TRUE(p.fits.truncated.ok()) << p.fits.truncated.error;
  EXPECT_LE(p.fits.truncated.value->emax, 11.0);
  EXPECT_GE(p.fits.truncated.value->emin, 2.0);
  EXPECT_NE(pooledMarkdown(p).find("| `b` | 40 |"), std::string::npos) << pooledMarkdown(p);
  EXPECT_EQ(p.wedgeDrop.n, 0u);  // no local slopes given: none pooled, none written
  EXPECT_EQ(pooledJson(p).find("slope_drop_wedge"), std::string::npos);
  // the local slopes: every run's events at once, theta_r = theta_m - delta
  a.slopeMinGrains = b.slopeMinGrains = 10;
  a.wedgeBeforeDeg = {46, 48, 44};
  a.wedgeDropDeg = {2, 4, 0};
  b.wedgeBeforeDeg = {45, 47};
  b.wedgeDropDeg = {1, 3};
  a.wedgeControl = meanInterval(std::vector<double>{0.1, 0.3, 0.2, 0.4});
  b.wedgeControl = meanInterval(std::vector<double>{0.0, 0.2});
  const PooledEvents q = poolEvents({a, b}, 2, 50);
  EXPECT_EQ(q.wedgeDrop.n, 5u);
  EXPECT_DOUBLE_EQ(q.wedgeDrop.mean, 2.0);
  EXPECT_DOUBLE_EQ(q.wedgeBefore.mean, 46.0);
  EXPECT_DOUBLE_EQ(q.wedgeAfter.mean, 44.0);
  EXPECT_NEAR(q.wedgeControl.mean, 0.2, 1e-12);
  EXPECT_EQ(q.wedgeControl.n, 6u);
  EXPECT_NE(pooledJson(q).find("slope_drop_wedge"), std::string::npos);
  EXPECT_NE(pooledMarkdown(q).find("δ = 2"), std::string::npos) << pooledMarkdown(q);
  PooledRun few;
  few.events = {lost(2, 1), lost(3, 2)};
  EXPECT_FALSE(poolEvents({few}).fits.size.error.empty());
}

}  // namespace
}  // namespace sp::analysis
