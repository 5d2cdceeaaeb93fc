// JSON and markdown text of a Report (schema: docs/analysis-report.md).
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "analysis/number_format.h"
#include "analysis/report.h"

namespace sp::analysis {

namespace {
using Json = nlohmann::ordered_json;

Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }
Json interval(const Interval& i) { return Json::array({number(i.lo), number(i.hi)}); }

template <class T, class F>
Json section(const Outcome<T>& o, F&& body) {
  Json j = Json::object();
  j["status"] = o.ok() ? "ok" : (o.error.rfind("skipped", 0) == 0 ? "skipped" : "error");
  j["message"] = o.error;
  if (o.ok()) body(j, *o.value);
  return j;
}

void powerLawJson(Json& j, const PowerLawFit& f) {
  j["method"] = "continuous power-law MLE, x_min by minimum KS distance (Clauset et al. 2009), moving-block bootstrap CI";
  j["alpha"] = number(f.alpha);
  j["alpha_stderr"] = number(f.alphaStdErr);
  j["alpha_ci"] = interval(f.alphaCI);
  j["beta"] = number(f.beta);
  j["beta_ci"] = interval(f.betaCI);
  j["xmin"] = number(f.xmin);
  j["xmin_ci"] = interval(f.xminCI);
  j["ks"] = number(f.ks);
  j["n_tail"] = f.nTail;
  j["n_used"] = f.nUsed;
  j["n_dropped"] = f.nDropped;
  j["bootstrap_replicates"] = f.bootstrapReplicates;
}

void truncatedJson(Json& j, const TruncatedParetoFit& f) {
  j["method"] = "upper-truncated Pareto MLE (eq. 12), E_min by minimum KS distance, bootstrap CI for beta, exact one-sided CI for the bounds";
  j["beta"] = number(f.b);
  j["beta_stderr"] = number(f.bStdErr);
  j["beta_ci"] = interval(f.bCI);
  j["beta_least_squares"] = number(f.bLeastSquares);
  j["emin"] = number(f.emin);
  j["emin_ci"] = interval(f.eminCI);
  j["emax"] = number(f.emax);
  j["emax_ci"] = interval(f.emaxCI);
  j["log_likelihood"] = number(f.logLikelihood);
  j["ks"] = number(f.ks);
  j["n"] = f.n;
  j["bootstrap_replicates"] = f.bootstrapReplicates;
}

std::string num(double v, int prec = 3) { return formatNumber(v, prec); }
std::string ci(const Interval& i, int prec = 3) { return formatInterval(i, prec); }
}  // namespace

std::string reportJson(const Report& r) {
  Json j;
  j["schema"] = "sandpile-analysis-report";
  j["schema_version"] = kReportSchemaVersion;
  j["run_dir"] = r.runDir;
  j["status"] = r.status();
  j["messages"] = r.messages;
  j["input"] = {{"energy_csv",
                 {{"status", r.energyStatus},
                  {"message", r.energyMessage},
                  {"samples", r.samples},
                  {"columns", r.energyColumns},
                  {"t_start", number(r.tStart)},
                  {"t_end", number(r.tEnd)},
                  {"dt", number(r.dt)}}},
                {"final_grains_csv", {{"status", r.grainsStatus}, {"message", r.grainsMessage}, {"grains", r.grains}}}};
  j["pour"] = section(r.pour, [](Json& o, const PourInterval& p) {
    o["t_start"] = number(p.tStart);
    o["t_end"] = number(p.tEnd);
    o["method"] = p.method;
  });
  j["potential"] = section(r.potentialLine, [&](Json& o, const LineFit& f) {
    o["normalised_by"] = r.potentialNormalisedBy;
    o["pour_slope_j_per_s"] = number(f.slope);
    o["pour_slope_stderr_j_per_s"] = number(f.slopeStdErr);
    o["pour_r2"] = number(f.r2);
  });
  Json periods = Json::array();
  for (const auto& p : r.periods) {
    Json q;
    q["label"] = p.period.label;
    q["t_start"] = number(p.period.tStart);
    q["t_end"] = number(p.period.tEnd);
    q["samples"] = p.samples;
    q["samples_fitted"] = p.ek.size();
    q["ep"] = number(p.ep);
    q["bootstrap_block_length"] = p.blockLength;
    q["power_law"] = section(p.powerLaw, powerLawJson);
    q["truncated_pareto"] = section(p.truncatedPareto, truncatedJson);
    q["phase"] = section(p.phase, [](Json& o, const PhaseStats& s) {
      o["n"] = s.n;
      o["ek_mean"] = number(s.ekMean);
      o["ek_max"] = number(s.ekMax);
      o["dek_std"] = number(s.dEkStd);
      o["dek_max_abs"] = number(s.dEkMaxAbs);
      o["d2ek_std"] = number(s.d2EkStd);
      o["d2ek_max_abs"] = number(s.d2EkMaxAbs);
    });
    periods.push_back(q);
  }
  j["periods"] = {{"status", r.periodsError.empty() ? "ok" : "error"},
                  {"message", r.periodsError},
                  {"method", r.periodMethod},
                  {"items", periods}};
  j["power_law_overall"] = section(r.overall, [&](Json& o, const PowerLawFit& f) {
    powerLawJson(o, f);
    o["bootstrap_block_length"] = r.overallBlockLength;
  });
  j["finite_size_scaling"] = section(r.collapse, [&](Json& o, const CollapseFit& c) {
    o["method"] = "D minimising the mean variance over periods of ln(x_P / E_p^D) at log-spaced levels P of P(E_k >= x)";
    o["ep_definition"] = r.epDefinition;
    o["D"] = number(c.D);
    o["D_stderr"] = number(c.dStdErr);
    o["D_ci"] = interval(c.dCI);
    o["spread_at_D"] = number(c.spreadAtD);
    o["spread_at_zero"] = number(c.spreadAtZero);
    o["spread_at_paper_D"] = number(r.spreadAtPaperD);
    o["periods_used"] = c.curves;
    o["p_range"] = Json::array({number(c.pLowUsed), number(c.pHighUsed)});
    o["bootstrap_replicates"] = c.bootstrapReplicates;
  });
  Json spectra = Json::array();
  for (const auto& s : r.spectra) {
    Json q = section(s.slope, [&](Json& o, const SlopeFit& f) {
      o["slope"] = number(f.slope);
      o["slope_stderr"] = number(f.stdErr);
      o["r2"] = number(f.r2);
      o["band_hz"] = Json::array({number(f.fLow), number(f.fHigh)});
      o["log_bins"] = f.bins;
      o["colour"] = f.colour;
    });
    q["name"] = s.name;
    q["column"] = s.column;
    q["group"] = s.group;
    q["paper_colour"] = s.paperColour;
    if (s.spectrum.ok()) {
      q["segment_length"] = s.spectrum.value->segmentLength;
      q["segments"] = s.spectrum.value->segments;
      q["df_hz"] = number(s.spectrum.value->df);
    }
    spectra.push_back(q);
  }
  j["spectra"] = {{"method", "Welch PSD (FFTW), linear detrend and Hann window per segment, 50 % overlap; slope by least "
                             "squares on 30 log-spaced bin averages of log10 PSD; white >= -0.5, pink [-1.5, -0.5), "
                             "brown [-2.5, -1.5)"},
                  {"items", spectra}};
  j["avalanches"] = section(r.avalanches, [&](Json& o, const AvalancheResult& a) {
    o["method"] = r.avalancheMethod;
    o["baseline_window_s"] = number(static_cast<double>(r.avalancheWindow) * r.dt);
    o["merge_gap_s"] = number(r.avalancheMergeGapS);
    o["min_samples"] = r.avalancheMinSamples;  // from min_samples and min_duration_s at this sampling
    o["min_duration_s"] = number(r.avalancheDefinition.minDurationS);
    o["min_release_j"] = number(r.avalancheDefinition.minReleaseJ());
    o["grain_landing_energy_j"] = number(r.avalancheDefinition.grainLandingEnergyJ);
    o["signal"] = r.avalancheFlank ? "kinetic_flank" : "kinetic_pile";
    o["k"] = number(r.avalancheDefinition.k);
    o["median"] = number(a.median);
    o["mad"] = number(a.mad);
    o["threshold"] = number(a.threshold);
    o["count"] = a.events.size();
    o["max_peak_sigmas"] = number(a.maxPeakSigmas);
    o["max_peak_time"] = number(a.maxPeakTime);
    o["max_release"] = number(a.maxRelease);
    Json ev = Json::array();
    for (std::size_t i = 0; i < a.events.size(); ++i) {
      const auto& e = a.events[i];
      Json one = {{"t_start", number(e.tStart)},
                  {"t_end", number(e.tEnd)},
                  {"duration", number(e.duration)},
                  {"peak", number(e.peak)},
                  {"release", number(e.release)},
                  {"increase", number(e.increase)},
                  {"excess", number(e.excess)},
                  {"peak_sigmas", number(e.peakSigmas)}};
      if (i < r.avalancheEffects.size()) {
        const EventEffects& x = r.avalancheEffects[i];
        one["waiting_s"] = number(x.waitingS);
        one["potential_drop"] = number(x.potentialDropJ);
        if (r.avalancheRimColumns) {
          one["grains_lost"] = number(x.grainsLost);
          one["pile_mass_drop_kg"] = number(x.pileMassDropKg);
        }
      }
      ev.push_back(one);
    }
    o["events"] = ev;
    if (r.avalancheRimColumns) o["rim_fall_s"] = number(r.rimFallS);
    o["size_power_law"] = section(r.avalancheSizeFit, powerLawJson);
    o["duration_power_law"] = section(r.avalancheDurationFit, powerLawJson);
  });
  if (r.rimEvents.ok() || !r.rimEvents.error.empty())
    j["mass_loss"] = section(r.rimEvents, [&](Json& o, const RimEventResult& m) {
      o["method"] = "energy.csv's removed_grains: removals at most gap_s apart are one event; size = grains lost over "
                    "the plate's rim; potential_drop = potential_pile just before the event minus its least value until "
                    "gap_s after it; waiting_s = quiet time since the previous event of at least that size";
      o["gap_s"] = number(m.options.gapS);
      o["from_s"] = number(m.options.fromS);
      o["removal_rate_grains_per_s"] = number(m.removalRatePerS);
      o["fit_min_grains"] = r.rimFitMinGrains;
      Json counts = Json::array();
      for (const auto& [n, c] : r.rimCountsByThreshold) counts.push_back({{"min_grains", n}, {"events", c}});
      o["events_by_threshold"] = counts;
      Json gaps = Json::array();
      for (const auto& g : r.rimCountsByGap)
        gaps.push_back({{"gap_s", number(g.gapS)}, {"events", g.all}, {"events_5_grains", g.five}, {"events_10_grains", g.ten}});
      o["events_by_gap"] = gaps;
      Json ev = Json::array();
      for (const RimEvent& e : m.events) {
        Json one = {{"t_start", number(e.tStart)},
                    {"t_end", number(e.tEnd)},
                    {"duration", number(e.duration)},
                    {"waiting_s", number(e.waitingS)},
                    {"grains_lost", e.grainsLost},
                    {"potential_drop", number(e.potentialDropJ)}};
        if (r.frameIntervalS > 0) {  // the frames around it (eventFrames)
          const auto frame = [](long k) {
            char name[40];
            std::snprintf(name, sizeof name, "frames/frame_%06ld.vtu", k);
            return std::string(name);
          };
          const auto [before, after] = eventFrames(e, m.options.gapS, r.frameIntervalS);
          one["frame_before"] = frame(before);
          one["frame_after"] = frame(after);
        }
        const std::size_t i = ev.size();
        if (i < r.rimSlopeBeforeDeg.size()) {
          one["slope_before_deg"] = number(r.rimSlopeBeforeDeg[i]);
          one["slope_after_deg"] = number(r.rimSlopeAfterDeg[i]);
        }
        if (i < r.rimWedgeOfEvent.size() && r.rimWedgeOfEvent[i] >= 0) {
          one["loss_wedge"] = r.rimWedgeOfEvent[i];
          one["wedge_slope_before_deg"] = number(r.rimWedgeBeforeDeg[i]);
          one["wedge_slope_after_deg"] = number(r.rimWedgeAfterDeg[i]);
        }
        ev.push_back(one);
      }
      o["events"] = ev;
      o["size_power_law"] = section(r.rimFits.size, powerLawJson);
      o["size_truncated_pareto"] = section(r.rimFits.truncated, truncatedJson);
      o["potential_drop_power_law"] = section(r.rimFits.potentialDrop, powerLawJson);
      if (!r.rimSlopeBeforeDeg.empty())
        o["slope_drop"] = {{"method", "the flank check's pile slope in frame_before minus frame_after, over the events of at least "
                                      "min_grains; control: every pair of fitted frames the events' median span apart; "
                                      "mean and 95 % Student-t interval"},
                           {"min_grains", r.rimSlopeMinGrains},
                           {"events", r.rimSlopeDrop.n},
                           {"mean_deg", number(r.rimSlopeDrop.mean)},
                           {"ci95_half_width_deg", number(r.rimSlopeDrop.halfWidth())},
                           {"control_mean_deg", number(r.rimSlopeControl.mean)},
                           {"control_ci95_half_width_deg", number(r.rimSlopeControl.halfWidth())},
                           {"control_pairs", r.rimSlopeControl.n},
                           {"wedge",
                            {{"method", "the same in the 90-degree azimuthal wedge (16, wedge w centred at azimuth -180 + 22.5 w deg "
                                        "about the apex axis) nearest the direction the event's lost grains left in (the sum of "
                                        "their azimuths' unit vectors): before (theta_m) is its angle in frame_before, the drop "
                                        "(delta) the sum of its changes over the frame intervals between, each measured with one "
                                        "geometry (axis, foot, surface cells), after (theta_r) before less the drop; control: the "
                                        "same rule on every pair of frames as far apart that overlaps no counted event and saw a "
                                        "grain leave"},
                             {"events", r.rimWedgeDrop.n},
                             {"before_mean_deg", number(r.rimWedgeBefore.mean)},
                             {"before_ci95_half_width_deg", number(r.rimWedgeBefore.halfWidth())},
                             {"after_mean_deg", number(r.rimWedgeAfter.mean)},
                             {"after_ci95_half_width_deg", number(r.rimWedgeAfter.halfWidth())},
                             {"drop_mean_deg", number(r.rimWedgeDrop.mean)},
                             {"drop_ci95_half_width_deg", number(r.rimWedgeDrop.halfWidth())},
                             {"control_mean_deg", number(r.rimWedgeControl.mean)},
                             {"control_ci95_half_width_deg", number(r.rimWedgeControl.halfWidth())},
                             {"control_pairs", r.rimWedgeControl.n}}}};
    });
  j["angle_of_repose"] = section(r.angle, [](Json& o, const AngleOfRepose& a) {
    o["method"] = "line fit of the surface profile (per radial bin, the mean over azimuthal cells of the highest grain centre) over 0.15..0.85 of the radius of the fitted cone's foot";
    o["angle_deg"] = number(a.angleDeg);
    o["angle_stderr_deg"] = number(a.stdErrDeg);
    o["sector_spread_deg"] = number(a.sectorSpreadDeg);
    Json sec = Json::array();
    for (double v : a.sectorAnglesDeg) sec.push_back(number(v));
    o["sector_angles_deg"] = sec;
    o["apex"] = Json::array({number(a.apexX), number(a.apexY)});
    o["height"] = number(a.height);
    o["radius"] = number(a.radius);
    o["fit_r_range"] = Json::array({number(a.fitRMin), number(a.fitRMax)});
    o["grains"] = a.grains;
  });
  if (r.flank.ok() || !r.flank.error.empty()) j["flank_check"] = section(r.flank, [](Json& o, const FlankCheck& f) {
    o["method"] = "per frame the pile's slope angle (angle-of-repose fit); per pair of frames the pile grains (by grain_id) "
                  "that moved down the flank, along the cone's generatrix, by more than one grain spacing; a flank event is "
                  "an interval with that count above its running median over 7 intervals + 3 sigma (sigma = max(1.4826 MAD "
                  "of the differences of consecutive counts / sqrt(2), sqrt(running median))) or a slope drop "
                  "beyond max(0.5 deg, 2 combined standard errors); an energy avalanche is seen when a flank event overlaps it";
    o["frames"] = f.frames.size();
    o["measured_intervals"] = f.measuredIntervals;
    o["moved_median"] = number(f.movedMedian);
    o["moved_sigma"] = number(f.movedSigma);
    o["moved_threshold"] = number(f.movedThreshold);
    o["energy_events"] = f.energyEvents.size();
    o["energy_events_checkable"] = f.checkable;
    o["energy_events_seen"] = f.seen;
    o["flank_events_in_pour"] = f.flankEventsInPour;
    o["flank_events_missed"] = f.missed;
    o["chance_seen"] = number(f.chanceSeen);
    Json fr = Json::array();
    for (const auto& x : f.frames)
      fr.push_back({{"t", number(x.time)},
                    {"pile_grains", x.pileGrains},
                    {"angle_deg", number(x.angleDeg)},
                    {"angle_stderr_deg", number(x.angleStdErrDeg)},
                    {"message", x.angleError}});
    o["frame_list"] = fr;
    Json iv = Json::array();
    for (const auto& x : f.intervals)
      iv.push_back({{"t0", number(x.t0)},
                    {"t1", number(x.t1)},
                    {"measured", x.measured},
                    {"compared", x.compared},
                    {"moved_down", x.movedDown},
                    {"moved_baseline", number(x.movedBaseline)},
                    {"moved_threshold", number(x.movedThreshold)},
                    {"move_threshold_m", number(x.moveThreshold)},
                    {"slope_change_deg", number(x.slopeChangeDeg)},
                    {"slope_drop_limit_deg", number(x.slopeDropLimitDeg)},
                    {"mass_event", x.massEvent},
                    {"slope_drop", x.slopeDrop}});
    o["intervals"] = iv;
    Json ee = Json::array();
    for (const auto& x : f.energyEvents)
      ee.push_back({{"event", x.event},
                    {"t_start", number(x.tStart)},
                    {"t_end", number(x.tEnd)},
                    {"release", number(x.release)},
                    {"checkable", x.checkable},
                    {"seen_on_flank", x.seen},
                    {"moved_down", x.movedDown},
                    {"slope_change_deg", number(x.slopeChangeDeg)}});
    o["energy_event_list"] = ee;
    Json fe = Json::array();
    for (const auto& x : f.flankEvents)
      fe.push_back({{"t_start", number(x.tStart)},
                    {"t_end", number(x.tEnd)},
                    {"moved_down", x.movedDown},
                    {"slope_change_deg", number(x.slopeChangeDeg)},
                    {"mass_event", x.massEvent},
                    {"slope_drop", x.slopeDrop},
                    {"in_pour", x.inPour},
                    {"energy_events", x.energyEvents}});
    o["flank_event_list"] = fe;
  });
  Json cmp = Json::array();
  for (const auto& c : r.comparison)
    cmp.push_back({{"quantity", c.quantity}, {"paper", c.paper}, {"ours", c.ours}, {"verdict", c.verdict}, {"note", c.note}});
  j["paper_comparison"] = cmp;
  Json figs = Json::array();
  for (const auto& f : r.figures) figs.push_back({{"file", f.file}, {"title", f.title}});
  j["figures"] = figs;
  return j.dump(2) + "\n";
}

std::string reportMarkdown(const Report& r) {
  std::ostringstream m;
  auto fig = [&](const std::string& file) {
    for (const auto& f : r.figures)
      if (f.file == file) m << "\n![" << f.title << "](" << f.file << ")\n";
  };
  m << "# Analysis of `" << r.runDir << "`\n\n";
  m << "Status: **" << r.status() << "**. Written by `sandpile analyze`; every number has its method and "
    << "uncertainty in `report.json` (schema: docs/analysis-report.md).\n\n";
  if (!r.messages.empty()) {
    m << "## Messages\n\n";
    for (const auto& s : r.messages) m << "- " << s << "\n";
    m << "\n";
  }
  m << "## Comparison with the paper\n\n| quantity | paper | this run | verdict | note |\n|---|---|---|---|---|\n";
  for (const auto& c : r.comparison)
    m << "| " << c.quantity << " | " << c.paper << " | " << c.ours << " | " << c.verdict << " | " << c.note << " |\n";
  std::size_t differ = 0;
  for (const auto& c : r.comparison) differ += c.verdict == "differs";
  m << "\n" << differ << " of " << r.comparison.size() << " quantities differ from the paper's values";
  if (differ == 0) {
    m << ".\n";
  } else {
    m << ":\n\n";
    for (const auto& c : r.comparison)
      if (c.verdict == "differs") m << "- " << c.quantity << ": the paper has " << c.paper << ", this run " << c.ours << ".\n";
  }
  std::size_t missing = 0;
  for (const auto& c : r.comparison) missing += c.verdict == "not available";
  if (missing > 0) m << "\n" << missing << " could not be computed from this run (see Messages).\n";

  if (r.energyStatus == "ok") {
    m << "\n## Energy\n\n" << r.samples << " samples from t = " << num(r.tStart) << " s to " << num(r.tEnd)
      << " s, sampling interval " << num(r.dt) << " s.";
    if (r.pour.ok())
      m << " The pour runs from " << num(r.pour.value->tStart) << " s to " << num(r.pour.value->tEnd) << " s ("
        << r.pour.value->method << ").";
    m << " Periods: " << r.periodMethod << ".\n";
    fig("potential_energy.png");
    fig("pile_kinetic_energy.png");
    m << "\n## Frequency-magnitude distribution\n\n";
    if (r.overall.ok()) {
      const auto& f = *r.overall.value;
      m << "Over the pour the cumulative distribution of the pile kinetic energy follows P(E_k ≥ x) ∝ x^β with β = "
        << num(f.beta) << " (95 % CI " << ci(f.betaCI) << ", " << f.nTail << " samples above x_min = " << num(f.xmin)
        << " J, KS distance " << num(f.ks) << "); the paper reports β = -0.78.\n\n";
    } else {
      m << "Overall power law: " << r.overall.error << "\n\n";
    }
    m << "| period | t (s) | samples | E_p (J) | power-law β [CI] | x_min (J) | truncated Pareto β [CI] | E_min (J) | E_max (J) |\n"
      << "|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : r.periods) {
      m << "| " << p.period.label << " | " << num(p.period.tStart) << "–" << num(p.period.tEnd) << " | " << p.samples
        << " | " << num(p.ep) << " | ";
      if (p.powerLaw.ok()) m << num(p.powerLaw.value->beta) << " " << ci(p.powerLaw.value->betaCI) << " | " << num(p.powerLaw.value->xmin);
      else m << "n/a | n/a";
      m << " | ";
      if (p.truncatedPareto.ok())
        m << num(p.truncatedPareto.value->b) << " " << ci(p.truncatedPareto.value->bCI) << " | "
          << num(p.truncatedPareto.value->emin) << " | " << num(p.truncatedPareto.value->emax);
      else m << "n/a | n/a | n/a";
      m << " |\n";
    }
    fig("ccdf_periods.png");
    m << "\n## Finite-size scaling\n\n";
    if (r.collapse.ok()) {
      const auto& c = *r.collapse.value;
      m << "The periods' distributions collapse best against E_k / E_p^D with D = " << num(c.D) << " (95 % CI "
        << ci(c.dCI) << "; paper 0.56). Spread of the collapsed curves: " << num(c.spreadAtD) << " at our D, "
        << num(r.spreadAtPaperD) << " at D = 0.56, " << num(c.spreadAtZero) << " without rescaling. E_p is the "
        << r.epDefinition << ".\n";
    } else {
      m << "Not available: " << r.collapse.error << "\n";
    }
    fig("collapse.png");
    m << "\n## Phase plots\n\n| period | std δE_k (J) | max abs δE_k (J) | std δ²E_k (J) |\n|---|---|---|---|\n";
    for (const auto& p : r.periods)
      if (p.phase.ok())
        m << "| " << p.period.label << " | " << num(p.phase.value->dEkStd) << " | " << num(p.phase.value->dEkMaxAbs)
          << " | " << num(p.phase.value->d2EkStd) << " |\n";
    fig("phase_ek_dek.png");
    fig("phase_dek_d2ek.png");
    m << "\n## Power spectra\n\n| series | slope | colour | paper |\n|---|---|---|---|\n";
    for (const auto& s : r.spectra) {
      m << "| " << s.name << " | ";
      if (s.slope.ok()) m << num(s.slope.value->slope) << " ± " << num(s.slope.value->stdErr, 2) << " | " << s.slope.value->colour;
      else m << "n/a | " << s.slope.error;
      m << " | " << s.paperColour << " |\n";
    }
    fig("spectrum_pile.png");
    fig("spectrum_stream.png");
    fig("spectrum_rotation.png");
    m << "\n## Avalanches\n\n";
    if (r.avalanches.ok()) {
      const auto& a = *r.avalanches.value;
      m << a.events.size() << " avalanches during the pour (" << num(r.pour.ok() ? r.pour.value->tStart : r.tStart)
        << " to " << num(r.pour.ok() ? r.pour.value->tEnd : r.tEnd) << " s): " << r.avalancheMethod;
      if (r.avalancheWindow > 0) m << " (typical threshold " << num(a.threshold) << " J, median " << num(a.median) << " J).";
      else m << " (threshold " << num(a.threshold) << " J, median " << num(a.median) << " J, MAD " << num(a.mad) << " J).";
      if (a.maxPeakSigmas > 0)
        m << " The largest excursion above the baseline reaches " << num(a.maxPeakSigmas, 2) << " sigma (at "
          << num(a.maxPeakTime, 4) << " s; an event needs " << num(r.avalancheDefinition.peakK, 2) << ").";
      if (a.maxPeakSigmas > 0 && r.avalancheDefinition.minReleaseJ() > 0)
        m << " The largest energy any run released above its baseline is " << num(a.maxRelease) << " J; an event needs "
          << num(r.avalancheDefinition.minReleaseJ()) << " J (" << num(r.avalancheDefinition.minGrainLandings, 2)
          << " grain landings).";
      if (r.avalancheSizeFit.ok())
        m << " Released energy: power-law tail β = " << num(r.avalancheSizeFit.value->beta) << " "
          << ci(r.avalancheSizeFit.value->betaCI) << " above " << num(r.avalancheSizeFit.value->xmin) << " J.";
      else m << " Size distribution fit: " << r.avalancheSizeFit.error << ".";
      m << "\n";
      if (!a.events.empty() && r.avalancheEffects.size() == a.events.size()) {
        m << "\n| # | start (s) | duration (s) | waiting before (s) | released (J) | ∫(E_k − baseline) dt (J s) | E_p drop (J) |";
        if (r.avalancheRimColumns) m << " grains over the rim | plate mass drop (kg) |";
        m << "\n|---|---|---|---|---|---|---|" << (r.avalancheRimColumns ? "---|---|" : "") << "\n";
        for (std::size_t i = 0; i < a.events.size(); ++i) {
          const auto& e = a.events[i];
          const EventEffects& x = r.avalancheEffects[i];
          m << "| " << i + 1 << " | " << num(e.tStart, 5) << " | " << num(e.duration, 3) << " | " << num(x.waitingS, 3)
            << " | " << num(e.release) << " | " << num(e.excess) << " | " << num(x.potentialDropJ) << " |";
          if (r.avalancheRimColumns) m << " " << num(x.grainsLost) << " | " << num(x.pileMassDropKg) << " |";
          m << "\n";
        }
        if (r.avalancheRimColumns)
          m << "\nGrains over the rim: removed_grains from the event's start to " << num(r.rimFallS, 3)
            << " s after its end (a grain's fall out of the domain).\n";
      }
    } else {
      m << "Not available: " << r.avalanches.error << "\n";
    }
    fig("avalanche_sizes.png");
    fig("avalanche_durations.png");
    if (r.rimEvents.ok()) {
      const RimEventResult& rim = *r.rimEvents.value;
      m << "\n### Mass lost over the plate's rim\n\n";
      m << "Held's signal: energy.csv's `removed_grains` from " << num(rim.options.fromS, 3)
        << " s on; removals at most " << num(rim.options.gapS, 3) << " s apart are one event. "
        << rim.events.size() << " events, " << num(rim.removalRatePerS, 3) << " grains lost per second. Events by size: ";
      for (std::size_t i = 0; i < r.rimCountsByThreshold.size(); ++i)
        m << (i ? ", " : "") << "≥ " << r.rimCountsByThreshold[i].first << " grains: " << r.rimCountsByThreshold[i].second;
      m << ".";
      if (!r.rimCountsByGap.empty()) {
        m << " With another gap (events, of ≥ 5 grains, of ≥ 10): ";
        for (std::size_t i = 0; i < r.rimCountsByGap.size(); ++i)
          m << (i ? "; " : "") << num(r.rimCountsByGap[i].gapS, 3) << " s: " << r.rimCountsByGap[i].all << ", "
            << r.rimCountsByGap[i].five << ", " << r.rimCountsByGap[i].ten;
        m << ".";
      }
      if (r.rimFits.size.ok())
        m << " Sizes (grains lost, events of ≥ " << r.rimFitMinGrains << "): power-law tail β = " << num(r.rimFits.size.value->beta)
          << " " << ci(r.rimFits.size.value->betaCI) << " above " << num(r.rimFits.size.value->xmin) << " grains ("
          << r.rimFits.size.value->nTail << " events).";
      else m << " Size power law: " << r.rimFits.size.error << ".";
      if (r.rimFits.truncated.ok())
        m << " Upper-truncated Pareto b = " << num(r.rimFits.truncated.value->b) << " " << ci(r.rimFits.truncated.value->bCI)
          << " on [" << num(r.rimFits.truncated.value->emin) << ", " << num(r.rimFits.truncated.value->emax) << "] grains.";
      if (r.rimFits.potentialDrop.ok())
        m << " Pile E_p drop per event: β = " << num(r.rimFits.potentialDrop.value->beta) << " " << ci(r.rimFits.potentialDrop.value->betaCI)
          << " above " << num(r.rimFits.potentialDrop.value->xmin) << " J.";
      const auto pm = [](const MeanInterval& v) { return num(v.mean, 3) + "° ± " + num(v.halfWidth(), 2) + "°"; };
      if (r.rimSlopeDrop.n > 0)
        m << " The pile's slope (flank check) falls by " << pm(r.rimSlopeDrop) << " over the " << r.rimSlopeDrop.n << " events of ≥ "
          << r.rimSlopeMinGrains << " grains (frame before to frame after; between any two frames as far apart: " << pm(r.rimSlopeControl)
          << ", " << r.rimSlopeControl.n << " pairs).";
      if (r.rimWedgeDrop.n > 0)
        m << " In the 90° wedge the lost grains left from, the slope stands at " << pm(r.rimWedgeBefore) << " before the event (θ_m) and "
          << pm(r.rimWedgeAfter) << " after it (θ_r): δ = " << pm(r.rimWedgeDrop) << " over " << r.rimWedgeDrop.n
          << " events (the same rule on quiet pairs of frames: " << pm(r.rimWedgeControl) << ", " << r.rimWedgeControl.n << " pairs).";
      m << "\n";
      fig("plate_mass.png");
      fig("mass_loss_sizes.png");
      fig("mass_loss_kinetic.png");
      fig("mass_loss_waiting.png");
    }
    if (r.flank.ok() || !r.flank.error.empty()) {
      m << "\n### The avalanches against the frames (flank check)\n\n";
      if (r.flank.ok()) {
        const FlankCheck& f = *r.flank.value;
        m << f.frames.size() << " frames, " << f.measuredIntervals
          << " intervals of the pour with a pile large enough to fit its slope. Grains moved down the flank by more than "
             "one grain spacing per interval: median "
          << num(f.movedMedian) << ", spread from consecutive differences " << num(f.movedSigma)
          << " (at least the counting noise √baseline is used)"
          << "; an interval is a flank event above its running median (7 intervals) + 3 sigma (typical threshold "
          << num(f.movedThreshold) << "), or when the slope drops beyond max(0.5°, 2 SE). "
          << f.seen << " of " << f.checkable << " checkable energy avalanches fall in a flank-event interval (by chance: "
          << num(100 * f.chanceSeen, 2) << " % of the intervals are flank events); " << f.missed << " of "
          << f.flankEventsInPour << " flank events in the pour have no energy avalanche (missed by the energy detector).\n\n";
        m << "| interval (s) | pile grains compared | moved down | threshold | slope (°) | slope change (°) | flank event | energy avalanches |\n"
             "|---|---|---|---|---|---|---|---|\n";
        for (std::size_t j = 0; j < f.intervals.size(); ++j) {
          const FlankInterval& iv = f.intervals[j];
          if (!iv.measured) continue;
          std::size_t n = 0;
          for (const auto& e : f.energyEvents)
            for (std::size_t k : e.intervals) n += k == j;
          m << "| " << num(iv.t0, 4) << "–" << num(iv.t1, 4) << " | " << iv.compared << " | " << iv.movedDown << " | "
            << num(iv.movedThreshold, 4) << " | " << num(f.frames[j + 1].angleDeg, 3) << " | " << num(iv.slopeChangeDeg, 2) << " | "
            << (iv.massEvent && iv.slopeDrop ? "grains + slope" : iv.massEvent ? "grains" : iv.slopeDrop ? "slope" : "")
            << " | " << n << " |\n";
        }
        fig("flank_moved.png");
        fig("flank_slope.png");
      } else {
        m << "Not available: " << r.flank.error << "\n";
      }
    }
  }
  m << "\n## Angle of repose\n\n";
  if (r.angle.ok()) {
    const auto& a = *r.angle.value;
    m << "The surface profile of the final pile (" << a.grains << " grains, radius " << num(a.radius) << " m, height "
      << num(a.height) << " m) gives an angle of repose of " << num(a.angleDeg, 4) << "° ± " << num(a.stdErrDeg, 2)
      << "° (standard deviation over " << a.sectorAnglesDeg.size() << " azimuthal sectors " << num(a.sectorSpreadDeg, 2)
      << "°); the paper reports about 34°.\n";
  } else {
    m << "Not available: " << r.angle.error << "\n";
  }
  fig("pile_profile.png");
  return m.str();
}

}  // namespace sp::analysis
