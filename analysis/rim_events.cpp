#include "analysis/rim_events.h"

#include <algorithm>
#include <cmath>

#include "analysis/stats.h"

namespace sp::analysis {

RimEventResult detectRimEvents(std::span<const double> time, std::span<const double> removedGrains,
                               std::span<const double> potentialPile, const RimEventOptions& opt) {
  if (removedGrains.size() != time.size() || (!potentialPile.empty() && potentialPile.size() != time.size()))
    throw AnalysisError("rim events: the time, removed_grains and potential_pile series differ in length");
  for (std::size_t i = 1; i < time.size(); ++i)
    if (!(time[i] > time[i - 1])) throw AnalysisError("rim events: time is not increasing");
  RimEventResult r;
  r.options = opt;
  if (time.size() < 2) return r;
  // Each removal sample: the grains it lost (removed_grains only grows).
  std::vector<RimEvent> all;
  std::vector<std::size_t> firstSample, lastSample;
  for (std::size_t i = 1; i < time.size(); ++i) {
    const double lost = removedGrains[i] - removedGrains[i - 1];
    if (!(lost > 0) || time[i] < opt.fromS) continue;
    if (!all.empty() && time[i] - all.back().tEnd <= opt.gapS) {
      all.back().tEnd = time[i];
      all.back().grainsLost += int(std::lround(lost));
      lastSample.back() = i;
    } else {
      RimEvent e;
      e.tStart = e.tEnd = time[i];
      e.grainsLost = int(std::lround(lost));
      all.push_back(e);
      firstSample.push_back(i);
      lastSample.push_back(i);
    }
  }
  double previousEnd = std::max(opt.fromS, time.front());
  for (std::size_t k = 0; k < all.size(); ++k) {
    RimEvent& e = all[k];
    e.duration = e.tEnd - e.tStart;
    e.waitingS = e.tStart - previousEnd;
    previousEnd = e.tEnd;
    if (!potentialPile.empty()) {
      // From just before the first removal to a gap after the last: the
      // slide that pushed them has run by then.
      const std::size_t from = firstSample[k] - 1;
      std::size_t to = lastSample[k];
      while (to + 1 < time.size() && time[to + 1] <= e.tEnd + opt.gapS) ++to;
      const double least = *std::min_element(potentialPile.begin() + std::ptrdiff_t(from),
                                             potentialPile.begin() + std::ptrdiff_t(to) + 1);
      e.potentialDropJ = potentialPile[from] - least;
    }
  }
  const double span = time.back() - std::max(opt.fromS, time.front());
  double lost = 0;
  for (const RimEvent& e : all) lost += e.grainsLost;
  r.removalRatePerS = span > 0 ? lost / span : 0;
  r.events = eventsOfAtLeast(all, int(opt.minGrains), std::max(opt.fromS, time.front()));
  return r;
}

std::vector<RimEvent> eventsOfAtLeast(const std::vector<RimEvent>& all, int minGrains, double fromS) {
  std::vector<RimEvent> out;
  double previousEnd = fromS;
  for (RimEvent e : all) {
    if (e.grainsLost < minGrains) continue;
    e.waitingS = e.tStart - previousEnd;
    previousEnd = e.tEnd;
    out.push_back(e);
  }
  return out;
}

std::vector<std::pair<int, std::size_t>> countsByThreshold(const std::vector<RimEvent>& all) {
  std::vector<std::pair<int, std::size_t>> counts;
  for (int n : kMassLossThresholds) {
    std::size_t c = 0;
    for (const RimEvent& e : all) c += e.grainsLost >= n ? 1 : 0;
    counts.emplace_back(n, c);
  }
  return counts;
}

namespace {
template <class T, class F>
Outcome<T> fitted(F&& fit) {
  Outcome<T> o;
  try {
    o.value = fit();
  } catch (const std::exception& e) {
    o.error = e.what();
  }
  return o;
}
}  // namespace

MassLossFits fitMassLoss(const std::vector<RimEvent>& events, std::size_t bootstrap, std::uint64_t seed) {
  std::vector<double> sizes, drops;
  for (const RimEvent& e : events) {
    sizes.push_back(e.grainsLost);
    if (e.potentialDropJ > 0) drops.push_back(e.potentialDropJ);
  }
  MassLossFits f;
  PowerLawOptions o;
  o.minTail = 10;
  o.bootstrap = bootstrap;
  o.seed = seed;
  f.size = fitted<PowerLawFit>([&] { return fitPowerLaw(sizes, o); });
  o.seed = seed + 100;
  f.potentialDrop = fitted<PowerLawFit>([&] { return fitPowerLaw(drops, o); });
  TruncatedParetoOptions t;
  t.minTail = 10;
  t.bootstrap = bootstrap;
  t.seed = seed + 200;
  f.truncated = fitted<TruncatedParetoFit>([&] { return fitTruncatedPareto(sizes, t); });
  return f;
}

std::pair<long, long> eventFrames(const RimEvent& e, double gapS, double frameIntervalS) {
  return {std::max(0L, long(std::floor((e.tStart - gapS) / frameIntervalS))), long(std::ceil(e.tEnd / frameIntervalS))};
}

}  // namespace sp::analysis
