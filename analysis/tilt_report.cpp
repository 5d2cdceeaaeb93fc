#include "analysis/tilt_report.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <nlohmann/json.hpp>

#include "analysis/angle_of_repose.h"
#include "analysis/run_frames.h"
#include "analysis/stats.h"
#include "io/run_reader.h"
#include "solver/clump.h"
#include "solver/flow_monitor.h"

namespace sp::analysis {
namespace {

std::string fmt(double v, int digits = 3) {
  if (!std::isfinite(v)) return "–";
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

std::string interval(const MeanInterval& m, int digits = 3) {
  if (m.n == 0) return "–";
  if (m.n == 1) return fmt(m.mean, digits) + " (one value)";
  return fmt(m.mean, digits) + " [" + fmt(m.low, digits) + ", " + fmt(m.high, digits) + "] (n = " + std::to_string(m.n) + ")";
}

nlohmann::json intervalJson(const MeanInterval& m) {
  const auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"n", m.n}, {"mean", m.n ? num(m.mean) : nlohmann::json()}, {"low", m.n >= 2 ? num(m.low) : nlohmann::json()},
          {"high", m.n >= 2 ? num(m.high) : nlohmann::json()}};
}

// The flank that faces +x: sectors 3 and 4 of 8 (azimuths -45 deg to +45 deg).
double downhillFlankDeg(const AngleOfRepose& a) {
  std::vector<double> v;
  for (std::size_t s : {std::size_t(3), std::size_t(4)})
    if (s < a.sectorAnglesDeg.size() && std::isfinite(a.sectorAnglesDeg[s])) v.push_back(a.sectorAnglesDeg[s]);
  return v.empty() ? std::numeric_limits<double>::quiet_NaN() : mean(v);
}

}  // namespace

TiltReport analyseTiltRun(const std::filesystem::path& runDir, const EnergySeries& series, const Scene& scene) {
  TiltReport r;
  std::mt19937_64 rng(scene.seed);
  r.grainMassKg = makeClump(scene.shape, scene.shape.kind, scene.grainMaterial.densityKgPerM3, rng).massKg;
  r.grainSizeM = grainSizeM(scene.shape);
  const double g = std::sqrt(scene.gravityMps2.x * scene.gravityMps2.x + scene.gravityMps2.y * scene.gravityMps2.y +
                             scene.gravityMps2.z * scene.gravityMps2.z);
  const double unit = r.grainMassKg * g * r.grainSizeM;
  const std::vector<double>& t = series.time();
  const std::vector<double>& e = series.column("kinetic");
  r.result = detectTiltEvents(t, e, scene.gravityTilt, unit);
  TiltOptions third, triple;
  third.thresholdJ = unit / 3;
  triple.thresholdJ = unit * 3;
  const TiltHysteresis a = detectTiltEvents(t, e, scene.gravityTilt, unit, third);
  const TiltHysteresis b = detectTiltEvents(t, e, scene.gravityTilt, unit, triple);
  r.eventsAtThirdThreshold = a.events.size();
  r.eventsAtTripleThreshold = b.events.size();
  r.deltaAtThirdThreshold = a.delta;
  r.deltaAtTripleThreshold = b.delta;
  // The frames: the downhill flank's angle to the tilted gravity.
  std::vector<io::PvdFrame> frames;
  std::string error;
  if (!io::readPvd((runDir / "sandpile.pvd").string(), frames, error)) {
    r.result.notes.push_back("no frames (" + error + "): no flank angles");
    return r;
  }
  std::vector<double> ft, fa;
  AngleOptions opt;
  for (const io::PvdFrame& f : frames) {
    const FrameGrains fg = readFrameGrains(runDir / f.file, f.timeS);
    GrainPositions p{fg.x, fg.y, fg.z, fg.region};
    double angle = std::numeric_limits<double>::quiet_NaN();
    try {
      const AngleOfRepose fit = fitAngleOfRepose(p, opt);
      angle = downhillFlankDeg(fit) + scene.gravityTilt.angleDegAt(f.timeS);
      if (!r.thetaStartKnown && f.timeS >= scene.gravityTilt.startS - 1e-12) {
        r.thetaStartDeg = fit.angleDeg;
        r.thetaStartErrDeg = fit.stdErrDeg;
        r.thetaStartKnown = true;
      }
    } catch (const AnalysisError&) {
    }
    ft.push_back(f.timeS);
    fa.push_back(angle);
  }
  addFlankAngles(r.result, ft, fa);
  return r;
}

std::string tiltReportJson(const TiltReport& r) {
  const TiltHysteresis& h = r.result;
  const auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json j;
  j["tilt"] = {{"rate_deg_per_s", h.tilt.rateDegPerS}, {"start_s", h.tilt.startS}, {"max_deg", h.tilt.maxDeg}};
  j["threshold_j"] = h.thresholdJ;
  j["threshold_definition"] = "one grain's weight times its size (m g d)";
  j["grain_mass_kg"] = r.grainMassKg;
  j["grain_size_m"] = r.grainSizeM;
  j["theta_start_deg"] = r.thetaStartKnown ? nlohmann::json(r.thetaStartDeg) : nlohmann::json();
  j["theta_start_err_deg"] = r.thetaStartKnown ? nlohmann::json(r.thetaStartErrDeg) : nlohmann::json();
  j["tilt_increments_deg"] = h.tiltIncrementsDeg;
  j["delta_deg"] = intervalJson(h.delta);
  j["theta_m_deg"] = intervalJson(h.thetaM);
  j["theta_r_deg"] = intervalJson(h.thetaR);
  j["flank_drop_deg"] = intervalJson(h.flankDrop);
  j["threshold_sensitivity"] = {{"third", {{"events", r.eventsAtThirdThreshold}, {"delta_deg", intervalJson(r.deltaAtThirdThreshold)}}},
                                {"triple", {{"events", r.eventsAtTripleThreshold}, {"delta_deg", intervalJson(r.deltaAtTripleThreshold)}}}};
  nlohmann::json events = nlohmann::json::array();
  for (const TiltEvent& ev : h.events)
    events.push_back({{"onset_s", ev.onsetS}, {"end_s", ev.endS}, {"tilt_at_onset_deg", ev.tiltAtOnsetDeg},
                      {"peak_kinetic_j", ev.peakKineticJ}, {"kinetic_integral_j_s", ev.kineticIntegralJs},
                      {"flank_before_deg", num(ev.flankBeforeDeg)}, {"flank_after_deg", num(ev.flankAfterDeg)}});
  j["events"] = events;
  nlohmann::json frames = nlohmann::json::array();
  for (std::size_t k = 0; k < h.frameTimeS.size(); ++k)
    frames.push_back({{"time_s", h.frameTimeS[k]}, {"tilt_deg", h.frameTiltDeg[k]}, {"flank_deg", num(h.frameFlankDeg[k])}});
  j["frames"] = frames;
  j["notes"] = h.notes;
  return j.dump(2) + "\n";
}

std::string tiltReportMarkdown(const TiltReport& r) {
  const TiltHysteresis& h = r.result;
  std::string md = "# Tilt hysteresis\n\n";
  md += "Gravity tilts at " + fmt(h.tilt.rateDegPerS) + " deg/s from t = " + fmt(h.tilt.startS) + " s (up to " + fmt(h.tilt.maxDeg) +
        " deg), steepening the flank that faces +x. An event is E_k above " + fmt(h.thresholdJ) +
        " J (one grain's weight times its size); the tilt added between two onsets is delta = theta_m - theta_r.\n\n";
  if (r.thetaStartKnown)
    md += "The pile's angle of repose at the tilt's start: " + fmt(r.thetaStartDeg) + " ± " + fmt(r.thetaStartErrDeg, 2) + " deg.\n\n";
  {
    // The downhill flank over the tilt, from the frames.
    double first = std::numeric_limits<double>::quiet_NaN(), last = first, most = -1e300, tiltLast = 0;
    for (std::size_t k = 0; k < h.frameTimeS.size(); ++k) {
      const double a = h.frameFlankDeg[k];
      if (!std::isfinite(a)) continue;
      if (!std::isfinite(first)) first = a;
      last = a;
      tiltLast = h.frameTiltDeg[k];
      most = std::max(most, a);
    }
    if (std::isfinite(first))
      md += "The flank facing +x, to the tilted gravity: " + fmt(first) + " deg in the first frame, " + fmt(last) + " deg in the last (tilt " +
            fmt(tiltLast) + " deg), " + fmt(most) + " deg at most; every frame is in tilt.json.\n\n";
  }
  md += "| quantity | value (95 % interval) |\n|---|---|\n";
  md += "| events | " + std::to_string(h.events.size()) + " |\n";
  md += "| first onset: tilt from the start (theta_m - theta_0) | " +
        (h.tiltIncrementsDeg.empty() ? std::string("–") : fmt(h.tiltIncrementsDeg[0])) + " deg |\n";
  md += "| delta from the tilt between onsets | " + interval(h.delta) + " deg |\n";
  md += "| theta_m: downhill flank before an event (frames) | " + interval(h.thetaM) + " deg |\n";
  md += "| theta_r: downhill flank after an event (frames) | " + interval(h.thetaR) + " deg |\n";
  md += "| flank drop in an event (frames) | " + interval(h.flankDrop) + " deg |\n";
  md += "| at a third of the threshold | " + std::to_string(r.eventsAtThirdThreshold) + " events, delta " +
        interval(r.deltaAtThirdThreshold) + " deg |\n";
  md += "| at three times the threshold | " + std::to_string(r.eventsAtTripleThreshold) + " events, delta " +
        interval(r.deltaAtTripleThreshold) + " deg |\n\n";
  md += "| event | onset (s) | end (s) | tilt at onset (deg) | peak E_k (J) | flank before (deg) | flank after (deg) |\n";
  md += "|---|---|---|---|---|---|---|\n";
  for (std::size_t k = 0; k < h.events.size(); ++k) {
    const TiltEvent& ev = h.events[k];
    md += "| " + std::to_string(k + 1) + " | " + fmt(ev.onsetS, 4) + " | " + fmt(ev.endS, 4) + " | " + fmt(ev.tiltAtOnsetDeg) + " | " +
          fmt(ev.peakKineticJ) + " | " + fmt(ev.flankBeforeDeg) + " | " + fmt(ev.flankAfterDeg) + " |\n";
  }
  for (const std::string& n : h.notes) md += "\nNote: " + n + ".\n";
  return md;
}

std::string tiltReportSummary(const TiltReport& r) {
  const TiltHysteresis& h = r.result;
  return "tilt hysteresis: " + std::to_string(h.events.size()) + " events, delta " + interval(h.delta) + " deg, theta_m " +
         interval(h.thetaM) + " deg, theta_r " + interval(h.thetaR) + " deg (analysis/tilt.md)";
}

}  // namespace sp::analysis
