// The slope a mass-loss event releases: the flank check's per-frame slope
// fits read in the frames before and after each event on the plate, for the
// pile as a whole and in the wedge of it that the event's grains left from.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "analysis/report.h"
#include "analysis/stats.h"

namespace sp::analysis {

namespace {

// The wedge (of n, centred at azimuths -pi + 2 pi w / n: wedgeAnglesDeg)
// nearest the direction that the grains lost over intervals first..last-1
// left in (the sum of their azimuths' unit vectors), -1 when none left.
int lossWedge(const std::vector<FlankInterval>& intervals, long first, long last, std::size_t n) {
  double c = 0, s = 0;
  std::size_t lost = 0;
  for (long k = std::max(0L, first); k < last && std::size_t(k) < intervals.size(); ++k) {
    lost += intervals[std::size_t(k)].lostGrains;
    c += intervals[std::size_t(k)].lostCos;
    s += intervals[std::size_t(k)].lostSin;
  }
  if (lost == 0 || n == 0 || (c == 0 && s == 0)) return -1;
  const double phi = std::atan2(s, c);  // -pi .. pi
  const long w = std::lround((phi + std::numbers::pi) / (2 * std::numbers::pi) * double(n));
  return int(w % long(n));
}

struct SlopeReader {
  const std::vector<FlankFrame>& frames;
  const std::vector<FlankInterval>& intervals;
  double whole(long k) const {
    if (k < 0 || std::size_t(k) >= frames.size() || !frames[std::size_t(k)].angleOk) return std::nan("");
    return frames[std::size_t(k)].angleDeg;
  }
  // wedge w's angle in frame k, with that frame's own geometry
  double wedge(long k, int w) const {
    if (w < 0 || !std::isfinite(whole(k))) return std::nan("");
    const std::vector<double>& a = frames[std::size_t(k)].wedgeAnglesDeg;
    return std::size_t(w) < a.size() ? a[std::size_t(w)] : std::nan("");
  }
  // wedge w's change from frame k0 to k1, summed over the intervals between,
  // each measured with one geometry (FlankInterval::wedgeChangeDeg)
  double wedgeChange(long k0, long k1, int w) const {
    if (w < 0 || k0 < 0 || k1 <= k0 || std::size_t(k1) > intervals.size()) return std::nan("");
    double sum = 0;
    for (long k = k0; k < k1; ++k) {
      const std::vector<double>& c = intervals[std::size_t(k)].wedgeChangeDeg;
      if (std::size_t(w) >= c.size()) return std::nan("");
      sum += c[std::size_t(w)];  // NaN stays NaN
    }
    return sum;
  }
  std::size_t wedges() const {
    for (const FlankFrame& f : frames)
      if (!f.wedgeAnglesDeg.empty()) return f.wedgeAnglesDeg.size();
    return 0;
  }
};

}  // namespace

void addRimSlopeChanges(Report& r) {
  if (!r.rimEvents.ok() || !r.flank.ok() || r.frameIntervalS <= 0) return;
  const std::vector<FlankFrame>& frames = r.flank.value->frames;
  const std::vector<FlankInterval>& intervals = r.flank.value->intervals;
  const SlopeReader slope{frames, intervals};
  const std::size_t nWedges = slope.wedges();
  const double dtFrame = r.frameIntervalS;
  const double gap = r.rimEvents.value->options.gapS;
  std::vector<double> drops, wedgeBefore, wedgeAfter, wedgeDrops;
  std::vector<long> spans;
  std::vector<std::pair<long, long>> counted;  // the frame pairs of the counted events
  for (const RimEvent& e : r.rimEvents.value->events) {
    const auto [before, after] = eventFrames(e, gap, dtFrame);  // the frames report.json names
    r.rimSlopeBeforeDeg.push_back(slope.whole(before));
    r.rimSlopeAfterDeg.push_back(slope.whole(after));
    const int wedge = lossWedge(intervals, before, after, nWedges);
    r.rimWedgeOfEvent.push_back(wedge);
    r.rimWedgeBeforeDeg.push_back(slope.wedge(before, wedge));
    r.rimWedgeAfterDeg.push_back(r.rimWedgeBeforeDeg.back() + slope.wedgeChange(before, after, wedge));
    if (e.grainsLost < r.rimSlopeMinGrains) continue;
    counted.emplace_back(before, after);
    if (std::isfinite(r.rimSlopeBeforeDeg.back()) && std::isfinite(r.rimSlopeAfterDeg.back())) {
      drops.push_back(r.rimSlopeBeforeDeg.back() - r.rimSlopeAfterDeg.back());
      spans.push_back(after - before);
    }
    if (std::isfinite(r.rimWedgeBeforeDeg.back()) && std::isfinite(r.rimWedgeAfterDeg.back())) {
      wedgeBefore.push_back(r.rimWedgeBeforeDeg.back());
      wedgeAfter.push_back(r.rimWedgeAfterDeg.back());
      wedgeDrops.push_back(wedgeBefore.back() - wedgeAfter.back());
    }
  }
  r.rimSlopeDrop = meanInterval(drops);
  r.rimWedgeBefore = meanInterval(wedgeBefore);
  r.rimWedgeAfter = meanInterval(wedgeAfter);
  r.rimWedgeDrop = meanInterval(wedgeDrops);
  if (spans.empty()) return;
  // The controls: every pair of fitted frames the events' median span apart,
  // from the start of the counted events on; for the wedge, those of the
  // pairs that overlap no counted event and saw a grain leave, read in the
  // wedge it left from.
  std::sort(spans.begin(), spans.end());
  const long span = spans[spans.size() / 2];
  std::vector<double> control, wedgeControl;
  const long first = long(std::ceil(r.rimEvents.value->options.fromS / dtFrame));
  for (long k = first; k + span < long(frames.size()); ++k) {
    const double a = slope.whole(k), b = slope.whole(k + span);
    if (std::isfinite(a) && std::isfinite(b)) control.push_back(a - b);
    const bool quiet = std::none_of(counted.begin(), counted.end(), [&](const auto& p) { return p.first < k + span && k < p.second; });
    const double change = quiet ? slope.wedgeChange(k, k + span, lossWedge(intervals, k, k + span, nWedges)) : std::nan("");
    if (std::isfinite(change)) wedgeControl.push_back(-change);
  }
  r.rimSlopeControl = meanInterval(control);
  r.rimWedgeControl = meanInterval(wedgeControl);
}

}  // namespace sp::analysis
