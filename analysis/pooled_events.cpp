#include "analysis/pooled_events.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>

#include "analysis/number_format.h"
#include "analysis/stats.h"

namespace sp::analysis {

PooledEvents poolEvents(std::vector<PooledRun> runs, int fitMinGrains, std::size_t bootstrap, std::uint64_t seed) {
  PooledEvents p;
  p.runs = std::move(runs);
  p.fitMinGrains = fitMinGrains;
  std::vector<double> sizes, energies, waits;
  for (int n : {1, 2, 3, 5, 10, 20}) {
    std::size_t c = 0;
    for (const PooledRun& r : p.runs) c += std::size_t(std::count_if(r.grainsLost.begin(), r.grainsLost.end(), [n](int g) { return g >= n; }));
    p.countsByThreshold.emplace_back(n, c);
  }
  for (const PooledRun& r : p.runs) {
    for (std::size_t i = 0; i < r.grainsLost.size(); ++i) {
      if (r.grainsLost[i] < fitMinGrains) continue;
      sizes.push_back(r.grainsLost[i]);
      if (i < r.potentialDropJ.size() && r.potentialDropJ[i] > 0) energies.push_back(r.potentialDropJ[i]);
    }
    waits.insert(waits.end(), r.waitingS.begin(), r.waitingS.end());
  }
  p.events = sizes.size();
  if (!waits.empty()) {
    double sum = 0;
    for (double w : waits) sum += w;
    p.meanWaitingS = sum / double(waits.size());
    std::vector<double> sorted = waits;
    std::sort(sorted.begin(), sorted.end());
    p.medianWaitingS = sorted[sorted.size() / 2];
  }
  PowerLawOptions o;
  o.minTail = 10;
  o.bootstrap = bootstrap;
  o.seed = seed + 5000;
  try {
    p.sizeFit = fitPowerLaw(sizes, o);
  } catch (const std::exception& e) {
    p.sizeFitError = e.what();
  }
  o.seed = seed + 5100;
  try {
    p.energyFit = fitPowerLaw(energies, o);
  } catch (const std::exception& e) {
    p.energyFitError = e.what();
  }
  TruncatedParetoOptions t;
  t.minTail = 10;
  t.bootstrap = bootstrap;
  t.seed = seed + 5200;
  try {
    p.truncated = fitTruncatedPareto(sizes, t);
  } catch (const std::exception& e) {
    p.truncatedError = e.what();
  }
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
    std::size_t kept = std::size_t(std::count_if(r.grainsLost.begin(), r.grainsLost.end(), [&](int g) { return g >= p.fitMinGrains; }));
    runs.push_back({{"dir", r.dir},
                    {"events", r.grainsLost.size()},
                    {"events_fitted", kept},
                    {"removal_rate_grains_per_s", r.removalRatePerS},
                    {"kinetic_avalanches", r.kineticAvalanches}});
  }
  j["runs"] = runs;
  Json counts = Json::array();
  for (const auto& [n, c] : p.countsByThreshold) counts.push_back({{"min_grains", n}, {"events", c}});
  j["events_by_threshold"] = counts;
  j["events_fitted"] = p.events;
  j["waiting_s"] = {{"mean", p.meanWaitingS}, {"median", p.medianWaitingS}};
  if (p.sizeFitError.empty())
    j["size_power_law"] = {{"beta", p.sizeFit.beta}, {"beta_ci", interval(p.sizeFit.betaCI)}, {"xmin", p.sizeFit.xmin},
                           {"n_tail", p.sizeFit.nTail}, {"ks", p.sizeFit.ks}};
  else
    j["size_power_law"] = {{"error", p.sizeFitError}};
  if (p.truncatedError.empty())
    j["size_truncated_pareto"] = {{"b", p.truncated.b}, {"b_ci", interval(p.truncated.bCI)}, {"emin", p.truncated.emin},
                                  {"emax", p.truncated.emax}, {"n", p.truncated.n}, {"ks", p.truncated.ks}};
  else
    j["size_truncated_pareto"] = {{"error", p.truncatedError}};
  if (p.energyFitError.empty())
    j["potential_drop_power_law"] = {{"beta", p.energyFit.beta}, {"beta_ci", interval(p.energyFit.betaCI)},
                                     {"xmin", p.energyFit.xmin}, {"n_tail", p.energyFit.nTail}};
  else
    j["potential_drop_power_law"] = {{"error", p.energyFitError}};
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
    const auto kept = std::count_if(r.grainsLost.begin(), r.grainsLost.end(), [&](int g) { return g >= p.fitMinGrains; });
    m << "| `" << r.dir << "` | " << r.grainsLost.size() << " | " << kept << " | " << formatNumber(r.removalRatePerS, 3)
      << " | " << r.kineticAvalanches << " |\n";
  }
  m << "\nPooled events by size: ";
  for (std::size_t i = 0; i < p.countsByThreshold.size(); ++i)
    m << (i ? ", " : "") << "≥ " << p.countsByThreshold[i].first << " grains: " << p.countsByThreshold[i].second;
  m << ". Waiting time between events of ≥ " << p.fitMinGrains << " grains: mean " << formatNumber(p.meanWaitingS, 3)
    << " s, median " << formatNumber(p.medianWaitingS, 3) << " s.\n\n";
  if (p.sizeFitError.empty())
    m << "- Sizes (grains lost): power-law tail β = " << formatNumber(p.sizeFit.beta, 3) << " " << formatInterval(p.sizeFit.betaCI, 3)
      << " above " << formatNumber(p.sizeFit.xmin, 3) << " grains (" << p.sizeFit.nTail << " events, KS "
      << formatNumber(p.sizeFit.ks, 3) << ").\n";
  else
    m << "- Size power law: " << p.sizeFitError << ".\n";
  if (p.truncatedError.empty())
    m << "- Upper-truncated Pareto: b = " << formatNumber(p.truncated.b, 3) << " " << formatInterval(p.truncated.bCI, 3) << " on ["
      << formatNumber(p.truncated.emin, 3) << ", " << formatNumber(p.truncated.emax, 3) << "] grains (" << p.truncated.n << " events).\n";
  else
    m << "- Truncated Pareto: " << p.truncatedError << ".\n";
  if (p.energyFitError.empty())
    m << "- Pile E_p drop per event: β = " << formatNumber(p.energyFit.beta, 3) << " " << formatInterval(p.energyFit.betaCI, 3)
      << " above " << formatNumber(p.energyFit.xmin, 3) << " J (" << p.energyFit.nTail << " events).\n";
  else
    m << "- E_p drop power law: " << p.energyFitError << ".\n";
  return m.str();
}

}  // namespace sp::analysis
