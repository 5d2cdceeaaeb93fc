#include "analysis/pooled_events.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "analysis/number_format.h"
#include "analysis/stats.h"

namespace sp::analysis {

PooledEvents poolEvents(std::vector<PooledRun> runs, int fitMinGrains, std::size_t bootstrap, std::uint64_t seed) {
  PooledEvents p;
  p.runs = std::move(runs);
  p.fitMinGrains = fitMinGrains;
  std::vector<RimEvent> kept;
  std::vector<double> waits;
  for (const PooledRun& r : p.runs) {
    const std::vector<std::pair<int, std::size_t>> counts = countsByThreshold(r.events);
    if (p.countsByThreshold.empty()) p.countsByThreshold = counts;
    else
      for (std::size_t k = 0; k < counts.size(); ++k) p.countsByThreshold[k].second += counts[k].second;
    for (const RimEvent& e : eventsOfAtLeast(r.events, fitMinGrains, r.fromS)) {
      kept.push_back(e);
      waits.push_back(e.waitingS);
    }
  }
  if (p.countsByThreshold.empty()) p.countsByThreshold = countsByThreshold({});
  p.events = kept.size();
  if (!waits.empty()) {
    p.meanWaitingS = mean(waits);
    p.medianWaitingS = median(waits);
  }
  p.fits = fitMassLoss(kept, bootstrap, seed + 5000);
  std::vector<double> before, after, drop;
  std::vector<MeanInterval> controls;
  for (const PooledRun& r : p.runs) {
    for (std::size_t i = 0; i < r.wedgeBeforeDeg.size() && i < r.wedgeDropDeg.size(); ++i) {
      before.push_back(r.wedgeBeforeDeg[i]);
      drop.push_back(r.wedgeDropDeg[i]);
      after.push_back(r.wedgeBeforeDeg[i] - r.wedgeDropDeg[i]);
    }
    controls.push_back(r.wedgeControl);
  }
  p.wedgeBefore = meanInterval(before);
  p.wedgeAfter = meanInterval(after);
  p.wedgeDrop = meanInterval(drop);
  p.wedgeControl = combineMeanIntervals(controls);
  return p;
}

namespace {
using Json = nlohmann::ordered_json;
Json interval(const Interval& i) { return Json::array({i.lo, i.hi}); }
}  // namespace

std::string pooledJson(const PooledEvents& p) {
  Json j;
  j["schema"] = "sandpile-pooled-mass-loss";
  j["method"] = "the mass-loss events of each run's own analysis (report.json mass_loss), pooled; fits over the pooled "
                "events of at least fit_min_grains grains, bootstrap intervals over them";
  j["fit_min_grains"] = p.fitMinGrains;
  Json runs = Json::array();
  for (const PooledRun& r : p.runs) {
    runs.push_back({{"dir", r.dir},
                    {"events", r.events.size()},
                    {"events_fitted", eventsOfAtLeast(r.events, p.fitMinGrains, r.fromS).size()},
                    {"removal_rate_grains_per_s", r.removalRatePerS},
                    {"kinetic_avalanches", r.kineticAvalanches}});
  }
  j["runs"] = runs;
  Json counts = Json::array();
  for (const auto& [n, c] : p.countsByThreshold) counts.push_back({{"min_grains", n}, {"events", c}});
  j["events_by_threshold"] = counts;
  j["events_fitted"] = p.events;
  j["waiting_s"] = {{"mean", p.meanWaitingS}, {"median", p.medianWaitingS}};
  const MassLossFits& f = p.fits;
  if (const PowerLawFit* s = f.size.ok() ? &*f.size.value : nullptr)
    j["size_power_law"] = {{"beta", s->beta}, {"beta_ci", interval(s->betaCI)}, {"xmin", s->xmin}, {"n_tail", s->nTail}, {"ks", s->ks}};
  else
    j["size_power_law"] = {{"error", f.size.error}};
  if (const TruncatedParetoFit* t = f.truncated.ok() ? &*f.truncated.value : nullptr)
    j["size_truncated_pareto"] = {{"b", t->b}, {"b_ci", interval(t->bCI)}, {"emin", t->emin}, {"emax", t->emax}, {"n", t->n}, {"ks", t->ks}};
  else
    j["size_truncated_pareto"] = {{"error", f.truncated.error}};
  if (const PowerLawFit* d = f.potentialDrop.ok() ? &*f.potentialDrop.value : nullptr)
    j["potential_drop_power_law"] = {{"beta", d->beta}, {"beta_ci", interval(d->betaCI)}, {"xmin", d->xmin}, {"n_tail", d->nTail}};
  else
    j["potential_drop_power_law"] = {{"error", f.potentialDrop.error}};
  if (p.wedgeDrop.n > 0) {
    const auto mi = [](const MeanInterval& m) { return Json{{"n", m.n}, {"mean_deg", m.mean}, {"ci95_half_width_deg", m.halfWidth()}}; };
    j["slope_drop_wedge"] = {{"method", "each run's events of at least min_grains with a measured wedge (report.json mass_loss events: "
                                        "wedge_slope_before_deg, wedge_slope_after_deg), pooled: theta_m the wedge's angle before, "
                                        "theta_r after, delta their difference; mean and 95 % Student-t interval; the runs' controls "
                                        "recombined from their pairs' means and spreads"},
                             {"min_grains", p.runs.empty() ? 0 : p.runs.front().slopeMinGrains},
                             {"theta_m", mi(p.wedgeBefore)},
                             {"theta_r", mi(p.wedgeAfter)},
                             {"delta", mi(p.wedgeDrop)},
                             {"control", mi(p.wedgeControl)}};
  }
  return j.dump(2) + "\n";
}

std::string pooledMarkdown(const PooledEvents& p) {
  std::ostringstream m;
  m << "# Mass-loss events of " << p.runs.size() << " runs, pooled\n\n";
  m << "Written by `sandpile analyze DIR DIR ...`: each run's mass-loss events over the plate's rim (its own "
       "`analysis/report.json`, `mass_loss`), pooled. Fits over the pooled events of at least "
    << p.fitMinGrains << " grains.\n\n";
  m << "| run | events | of ≥ " << p.fitMinGrains << " grains | grains lost per s | kinetic-energy avalanches |\n|---|---|---|---|---|\n";
  for (const PooledRun& r : p.runs) {
    m << "| `" << r.dir << "` | " << r.events.size() << " | " << eventsOfAtLeast(r.events, p.fitMinGrains, r.fromS).size() << " | " << formatNumber(r.removalRatePerS, 3)
      << " | " << r.kineticAvalanches << " |\n";
  }
  m << "\nPooled events by size: ";
  for (std::size_t i = 0; i < p.countsByThreshold.size(); ++i)
    m << (i ? ", " : "") << "≥ " << p.countsByThreshold[i].first << " grains: " << p.countsByThreshold[i].second;
  m << ". Waiting time between events of ≥ " << p.fitMinGrains << " grains: mean " << formatNumber(p.meanWaitingS, 3)
    << " s, median " << formatNumber(p.medianWaitingS, 3) << " s.\n\n";
  const MassLossFits& f = p.fits;
  if (const PowerLawFit* s = f.size.ok() ? &*f.size.value : nullptr)
    m << "- Sizes (grains lost): power-law tail β = " << formatNumber(s->beta, 3) << " " << formatInterval(s->betaCI, 3) << " above "
      << formatNumber(s->xmin, 3) << " grains (" << s->nTail << " events, KS " << formatNumber(s->ks, 3) << ").\n";
  else
    m << "- Size power law: " << f.size.error << ".\n";
  if (const TruncatedParetoFit* t = f.truncated.ok() ? &*f.truncated.value : nullptr)
    m << "- Upper-truncated Pareto: b = " << formatNumber(t->b, 3) << " " << formatInterval(t->bCI, 3) << " on ["
      << formatNumber(t->emin, 3) << ", " << formatNumber(t->emax, 3) << "] grains (" << t->n << " events).\n";
  else
    m << "- Truncated Pareto: " << f.truncated.error << ".\n";
  if (const PowerLawFit* d = f.potentialDrop.ok() ? &*f.potentialDrop.value : nullptr)
    m << "- Pile E_p drop per event: β = " << formatNumber(d->beta, 3) << " " << formatInterval(d->betaCI, 3) << " above "
      << formatNumber(d->xmin, 3) << " J (" << d->nTail << " events).\n";
  else
    m << "- E_p drop power law: " << f.potentialDrop.error << ".\n";
  if (p.wedgeDrop.n > 0) {
    const auto mi = [](const MeanInterval& v) { return formatNumber(v.mean, 3) + "° ± " + formatNumber(v.halfWidth(), 2) + "°"; };
    m << "- The local slope of the events of ≥ " << (p.runs.empty() ? 0 : p.runs.front().slopeMinGrains)
      << " grains, in the 90° wedge their lost grains left from (" << p.wedgeDrop.n << " events): θ_m " << mi(p.wedgeBefore)
      << " before, θ_r " << mi(p.wedgeAfter) << " after, δ = " << mi(p.wedgeDrop) << " (the same rule on quiet pairs of frames: "
      << mi(p.wedgeControl) << ", " << p.wedgeControl.n << " pairs; 95 % intervals).\n";
  }
  return m.str();
}

}  // namespace sp::analysis
