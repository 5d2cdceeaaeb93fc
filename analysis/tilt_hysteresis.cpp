#include "analysis/tilt_hysteresis.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "analysis/stats.h"

namespace sp::analysis {

TiltHysteresis detectTiltEvents(std::span<const double> t, std::span<const double> e, const GravityTilt& tilt,
                                double grainWeightTimesSizeJ, const TiltOptions& o) {
  if (!tilt.enabled()) throw AnalysisError("the run's scene does not tilt gravity (gravity_tilt.rate_deg_per_s is 0)");
  if (t.size() != e.size() || t.size() < 3) throw AnalysisError("the energy series is too short for the tilt analysis");
  TiltHysteresis h;
  h.tilt = tilt;
  h.thresholdJ = o.thresholdJ > 0 ? o.thresholdJ : grainWeightTimesSizeJ;
  if (!(h.thresholdJ > 0)) throw AnalysisError("no threshold for the tilt events (give one: the grains' weight is unknown)");
  // Intervals above the threshold after the tilt starts, merged across
  // short gaps, kept when long enough.
  std::vector<TiltEvent> raw;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!(t[i] > tilt.startS) || !(e[i] > h.thresholdJ)) continue;
    std::size_t j = i;
    TiltEvent ev;
    ev.onsetS = t[i];
    while (j < t.size() && e[j] > h.thresholdJ) {
      ev.peakKineticJ = std::max(ev.peakKineticJ, e[j]);
      if (j > i) ev.kineticIntegralJs += 0.5 * (e[j] + e[j - 1]) * (t[j] - t[j - 1]);
      ++j;
    }
    ev.endS = t[j - 1];
    if (!raw.empty() && ev.onsetS - raw.back().endS < o.mergeGapS) {
      TiltEvent& last = raw.back();
      last.endS = ev.endS;
      last.peakKineticJ = std::max(last.peakKineticJ, ev.peakKineticJ);
      last.kineticIntegralJs += ev.kineticIntegralJs;
    } else {
      raw.push_back(ev);
    }
    i = j;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double previous = tilt.startS;
  for (TiltEvent& ev : raw) {
    if (ev.endS - ev.onsetS < o.minDurationS) continue;
    ev.tiltAtOnsetDeg = tilt.angleDegAt(ev.onsetS);
    ev.flankBeforeDeg = ev.flankAfterDeg = nan;
    h.tiltIncrementsDeg.push_back(tilt.angleDegAt(ev.onsetS) - tilt.angleDegAt(previous));
    previous = ev.onsetS;
    h.events.push_back(ev);
  }
  if (h.tiltIncrementsDeg.size() >= 2)
    h.delta = meanInterval(std::span<const double>(h.tiltIncrementsDeg).subspan(1));
  if (!h.events.empty() && tilt.angleDegAt(h.events.back().onsetS) >= tilt.maxDeg)
    h.notes.push_back("the last event began after the tilt had reached max_deg");
  if (h.events.size() < 3) h.notes.push_back("fewer than 3 events: no interval of delta from the increments");
  return h;
}

void addFlankAngles(TiltHysteresis& h, std::span<const double> ft, std::span<const double> angle) {
  h.frameTimeS.assign(ft.begin(), ft.end());
  h.frameFlankDeg.assign(angle.begin(), angle.end());
  h.frameTiltDeg.clear();
  for (double t : ft) h.frameTiltDeg.push_back(h.tilt.angleDegAt(t));
  std::vector<double> before, after, drop;
  for (TiltEvent& ev : h.events) {
    double b = std::numeric_limits<double>::quiet_NaN(), a = b;
    for (std::size_t k = 0; k < ft.size(); ++k) {
      if (ft[k] < ev.onsetS && std::isfinite(angle[k])) b = angle[k];
      if (ft[k] > ev.endS && std::isfinite(angle[k])) {
        a = angle[k];
        break;
      }
    }
    ev.flankBeforeDeg = b;
    ev.flankAfterDeg = a;
    if (std::isfinite(b)) before.push_back(b);
    if (std::isfinite(a)) after.push_back(a);
    if (std::isfinite(a) && std::isfinite(b)) drop.push_back(b - a);
  }
  h.thetaM = meanInterval(before);
  h.thetaR = meanInterval(after);
  h.flankDrop = meanInterval(drop);
}

}  // namespace sp::analysis
