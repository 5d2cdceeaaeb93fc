#include "analysis/flank_check.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>

#include "analysis/number_format.h"
#include "analysis/stats.h"

namespace sp::analysis {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

bool inPile(const FrameGrains& g, std::size_t i) { return g.region.empty() || g.region[i] == 2; }

GrainPositions pileGrains(const FrameGrains& g) {
  GrainPositions p;
  for (std::size_t i = 0; i < g.x.size(); ++i)
    if (inPile(g, i)) {
      p.x.push_back(g.x[i]);
      p.y.push_back(g.y[i]);
      p.z.push_back(g.z[i]);
    }
  return p;
}

AngleOfRepose geometryOf(const FlankFrame& f) {
  AngleOfRepose a;
  a.apexX = f.apexX;
  a.apexY = f.apexY;
  a.radius = f.radius;
  a.grainSpacing = f.grainSpacing;
  return a;
}

std::vector<double> wedgeAngles(const GrainPositions& p, const FlankFrame& geometry, const FlankOptions& opt) {
  AngleOptions ao = opt.angle;
  ao.region = -1;  // already the pile grains
  return wedgeAnglesDeg(p, geometryOf(geometry), opt.wedges, opt.wedgeWidthDeg * kDeg, ao);
}

void checkFrame(const FrameGrains& g) {
  const std::size_t n = g.x.size();
  if (g.y.size() != n || g.z.size() != n || g.id.size() != n || (!g.region.empty() && g.region.size() != n))
    throw AnalysisError("flank check: the frame at t = " + formatNumber(g.time, 4) + " s has arrays of different lengths");
}
}  // namespace

FlankFrame measureFlankFrame(const FrameGrains& g, const FlankOptions& opt) {
  checkFrame(g);
  FlankFrame f;
  f.time = g.time;
  const GrainPositions p = pileGrains(g);
  f.pileGrains = p.x.size();
  try {
    AngleOptions ao = opt.angle;
    ao.region = -1;  // already the pile grains
    const AngleOfRepose a = fitAngleOfRepose(p, ao);
    if (!(a.angleDeg >= opt.minConeAngleDeg))
      throw AnalysisError("no cone yet: the pile's slope is " + formatNumber(a.angleDeg, 3) + " degrees, below " +
                          formatNumber(opt.minConeAngleDeg, 3));
    f.angleOk = true;
    f.angleDeg = a.angleDeg;
    f.angleStdErrDeg = a.stdErrDeg;
    f.apexX = a.apexX;
    f.apexY = a.apexY;
    f.grainSpacing = a.grainSpacing;
    f.radius = a.radius;
    f.height = a.height;
    if (opt.wedges > 0) f.wedgeAnglesDeg = wedgeAngles(p, f, opt);
  } catch (const std::exception& e) {
    f.angleError = e.what();
  }
  return f;
}

FlankInterval compareFlankFrames(const FrameGrains& a, const FlankFrame& fa, const FrameGrains& b, const FlankFrame& fb,
                                 const FlankOptions& opt) {
  checkFrame(a);
  checkFrame(b);
  FlankInterval iv;
  iv.t0 = a.time;
  iv.t1 = b.time;
  if (!(b.time > a.time)) throw AnalysisError("flank check: frame times must increase (" + formatNumber(a.time, 6) + " s, then " + formatNumber(b.time, 6) + " s)");
  if (fa.angleOk && fb.angleOk) {
    iv.slopeChangeDeg = fb.angleDeg - fa.angleDeg;
    iv.slopeDropLimitDeg = std::max(opt.minSlopeDropDeg, opt.slopeDropSigmas * std::hypot(fa.angleStdErrDeg, fb.angleStdErrDeg));
  }
  const FlankFrame& ref = fa.angleOk ? fa : fb;
  if (!ref.angleOk) return iv;  // no axis and no grain size: the pile is too small to measure
  iv.measured = true;
  const double theta = ref.angleDeg * kDeg;
  const double c = std::cos(theta), s = std::sin(theta);
  iv.moveThreshold = opt.moveThresholdSpacings * ref.grainSpacing;
  if (opt.wedges > 0) {
    const std::vector<double> wa = &ref == &fa ? fa.wedgeAnglesDeg : wedgeAngles(pileGrains(a), ref, opt);
    const std::vector<double> wb = &ref == &fb ? fb.wedgeAnglesDeg : wedgeAngles(pileGrains(b), ref, opt);
    iv.wedgeChangeDeg.assign(opt.wedges, kFlankNaN);
    for (std::size_t w = 0; w < opt.wedges && w < wa.size() && w < wb.size(); ++w) iv.wedgeChangeDeg[w] = wb[w] - wa[w];
  }
  std::unordered_map<long long, std::size_t> where;
  where.reserve(b.id.size());
  for (std::size_t j = 0; j < b.id.size(); ++j) where.emplace(b.id[j], j);
  for (std::size_t i = 0; i < a.id.size(); ++i) {
    if (!inPile(a, i)) continue;
    const auto it = where.find(a.id[i]);
    const double rx = a.x[i] - ref.apexX, ry = a.y[i] - ref.apexY, r = std::hypot(rx, ry);
    if (a.z[i] >= 0 && (it == where.end() || b.z[it->second] < 0)) {
      ++iv.lostGrains;
      if (r > 1e-12) {
        iv.lostCos += rx / r;
        iv.lostSin += ry / r;
      }
    }
    if (it == where.end() || !inPile(b, it->second)) continue;
    const std::size_t j = it->second;
    ++iv.compared;
    const double dx = b.x[j] - a.x[i], dy = b.y[j] - a.y[i], dz = b.z[j] - a.z[i];
    // on the axis every horizontal direction is outward
    const double dr = r > 1e-12 ? (dx * rx + dy * ry) / r : std::hypot(dx, dy);
    if (dr * c - dz * s > iv.moveThreshold) ++iv.movedDown;
  }
  return iv;
}

FlankCheck classifyFlank(std::vector<FlankFrame> frames, std::vector<FlankInterval> intervals,
                         std::span<const Avalanche> events, double pourStart, double pourEnd, const FlankOptions& opt) {
  if (frames.size() < 2 || intervals.size() + 1 != frames.size())
    throw AnalysisError("flank check: need at least 2 frames (got " + std::to_string(frames.size()) + ")");
  FlankCheck fc;
  fc.frames = std::move(frames);
  fc.intervals = std::move(intervals);
  auto overlapsPour = [&](const FlankInterval& iv) { return iv.t0 < pourEnd && iv.t1 > pourStart; };
  // the moved count's baseline: a running median over the measured
  // intervals of the pour (it grows with the pile's surface), the spread
  // from the residuals, at least the counting noise sqrt(baseline)
  std::vector<std::size_t> idx;
  for (std::size_t j = 0; j < fc.intervals.size(); ++j)
    if (fc.intervals[j].measured && overlapsPour(fc.intervals[j])) idx.push_back(j);
  fc.measuredIntervals = idx.size();
  if (idx.size() < 3)
    throw AnalysisError("flank check: " + std::to_string(idx.size()) +
                        " frame intervals of the pour have a pile large enough to fit its angle (need at least 3; " +
                        std::to_string(fc.frames.size()) + " frames)");
  const std::size_t half = opt.baselineIntervals / 2;
  std::vector<double> counts, local(idx.size()), thr(idx.size());
  for (std::size_t j : idx) counts.push_back(static_cast<double>(fc.intervals[j].movedDown));
  // two passes: the first flags against the counting noise sqrt(baseline)
  // alone; the second leaves those intervals out of the running median and
  // takes the spread from the differences of consecutive unflagged counts,
  // 1.4826 MAD / sqrt(2) (blind to a smooth trend; three slides in seven
  // intervals would raise a spread taken with them)
  std::vector<char> flagged(idx.size(), 0);
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t q = 0; q < idx.size(); ++q) {
      const std::size_t b = q > half ? q - half : 0, en = std::min(idx.size(), q + half + 1);
      std::vector<double> w;
      for (std::size_t u = b; u < en; ++u)
        if (!flagged[u]) w.push_back(counts[u]);
      if (w.size() < 3) w.assign(counts.begin() + static_cast<std::ptrdiff_t>(b), counts.begin() + static_cast<std::ptrdiff_t>(en));
      local[q] = median(w);
    }
    fc.movedSigma = 0;
    if (pass > 0) {
      std::vector<double> diffs;
      std::size_t prev = idx.size();
      for (std::size_t q = 0; q < idx.size(); ++q) {
        if (flagged[q]) continue;
        if (prev < idx.size()) diffs.push_back(counts[q] - counts[prev]);
        prev = q;
      }
      if (diffs.size() >= 3) fc.movedSigma = 1.4826 * mad(diffs) / std::sqrt(2.0);
    }
    for (std::size_t q = 0; q < idx.size(); ++q) {
      thr[q] = local[q] + opt.k * std::max(fc.movedSigma, std::sqrt(std::max(local[q], 1.0)));
      flagged[q] = counts[q] > thr[q];
    }
  }
  fc.movedMedian = median(counts);
  std::vector<double> thresholds;
  for (std::size_t q = 0; q < idx.size(); ++q) {
    FlankInterval& iv = fc.intervals[idx[q]];
    iv.movedBaseline = local[q];
    iv.movedThreshold = thr[q];
    thresholds.push_back(thr[q]);
  }
  fc.movedThreshold = median(thresholds);
  std::size_t flankIntervalsInPour = 0;
  for (FlankInterval& iv : fc.intervals) {
    iv.massEvent = iv.measured && overlapsPour(iv) && static_cast<double>(iv.movedDown) > iv.movedThreshold;
    iv.slopeDrop = std::isfinite(iv.slopeChangeDeg) && iv.slopeChangeDeg < -iv.slopeDropLimitDeg;
    if (iv.measured && overlapsPour(iv) && iv.event()) ++flankIntervalsInPour;
  }
  fc.chanceSeen = static_cast<double>(flankIntervalsInPour) / static_cast<double>(fc.measuredIntervals);
  // flank events: runs of consecutive flank intervals
  for (std::size_t j = 0; j < fc.intervals.size(); ++j) {
    const FlankInterval& iv = fc.intervals[j];
    if (!iv.event()) continue;
    if (!fc.flankEvents.empty() && fc.flankEvents.back().last + 1 == j) {
      FlankEvent& e = fc.flankEvents.back();
      e.last = j;
      e.tEnd = iv.t1;
    } else {
      FlankEvent e;
      e.first = e.last = j;
      e.tStart = iv.t0;
      e.tEnd = iv.t1;
      fc.flankEvents.push_back(e);
    }
    FlankEvent& e = fc.flankEvents.back();
    e.movedDown += iv.movedDown;
    if (std::isfinite(iv.slopeChangeDeg)) e.slopeChangeDeg += iv.slopeChangeDeg;
    e.slopeDrop = e.slopeDrop || iv.slopeDrop;
    e.massEvent = e.massEvent || iv.massEvent;
    e.inPour = e.inPour || overlapsPour(iv);
  }
  // energy avalanches against the intervals
  for (std::size_t k = 0; k < events.size(); ++k) {
    const Avalanche& a = events[k];
    EnergyEventOnFlank x;
    x.event = k;
    x.tStart = a.tStart;
    x.tEnd = a.tEnd;
    x.release = a.release;
    for (std::size_t j = 0; j < fc.intervals.size(); ++j) {
      const FlankInterval& iv = fc.intervals[j];
      if (!iv.measured || !(a.tStart < iv.t1 && a.tEnd > iv.t0)) continue;
      x.intervals.push_back(j);
      x.movedDown = std::max(x.movedDown, iv.movedDown);
      if (std::isfinite(iv.slopeChangeDeg) && !(iv.slopeChangeDeg >= x.slopeChangeDeg)) x.slopeChangeDeg = iv.slopeChangeDeg;
      x.seen = x.seen || iv.event();
    }
    x.checkable = !x.intervals.empty();
    if (x.checkable) ++fc.checkable;
    if (x.seen) ++fc.seen;
    for (FlankEvent& e : fc.flankEvents)
      if (a.tStart < e.tEnd && a.tEnd > e.tStart) e.energyEvents.push_back(k);
    fc.energyEvents.push_back(std::move(x));
  }
  for (const FlankEvent& e : fc.flankEvents)
    if (e.inPour) {
      ++fc.flankEventsInPour;
      if (e.energyEvents.empty()) ++fc.missed;
    }
  return fc;
}

FlankCheck checkFlank(const std::vector<FrameGrains>& frames, std::span<const Avalanche> events, double pourStart,
                      double pourEnd, const FlankOptions& opt) {
  std::vector<FlankFrame> ff;
  std::vector<FlankInterval> iv;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    ff.push_back(measureFlankFrame(frames[i], opt));
    if (i > 0) iv.push_back(compareFlankFrames(frames[i - 1], ff[i - 1], frames[i], ff[i], opt));
  }
  return classifyFlank(std::move(ff), std::move(iv), events, pourStart, pourEnd, opt);
}

}  // namespace sp::analysis
