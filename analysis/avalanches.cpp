#include "analysis/avalanches.h"

#include <algorithm>
#include <cmath>

#include "analysis/stats.h"

namespace sp::analysis {

AvalancheResult detectAvalanches(std::span<const double> t, std::span<const double> e, const AvalancheOptions& opt) {
  if (t.size() != e.size()) throw AnalysisError("avalanches: time and energy differ in length");
  if (e.size() < 3) throw AnalysisError("avalanches: need at least 3 samples, got " + std::to_string(e.size()));
  if (isConstant(e)) throw AnalysisError("avalanches: the kinetic energy is constant, there is nothing to detect");
  AvalancheResult r;
  r.median = median(std::vector<double>(e.begin(), e.end()));
  r.mad = mad(e);
  r.sigma = 1.4826 * r.mad;
  if (r.sigma <= 0) r.sigma = std::sqrt(variance(e));  // more than half the samples equal: fall back to the SD
  r.threshold = r.median + opt.k * r.sigma;
  const std::size_t n = e.size();
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  for (std::size_t i = 0; i < n;) {
    if (e[i] <= r.threshold) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < n && e[j] > r.threshold) ++j;
    if (!runs.empty() && i - runs.back().second <= opt.mergeGap) runs.back().second = j;
    else runs.emplace_back(i, j);
    i = j;
  }
  double dtMedian = 0;
  {
    std::vector<double> d;
    for (std::size_t i = 0; i + 1 < t.size(); ++i) d.push_back(t[i + 1] - t[i]);
    dtMedian = median(std::move(d));
  }
  for (const auto& [b, en] : runs) {
    if (en - b < opt.minSamples) continue;
    Avalanche a;
    a.begin = b;
    a.end = en;
    a.tStart = t[b];
    a.tEnd = en < n ? t[en] : t[n - 1] + dtMedian;
    a.duration = a.tEnd - a.tStart;
    for (std::size_t i = b; i < en; ++i) {
      a.peak = std::max(a.peak, e[i]);
      const double prev = i > 0 ? e[i - 1] : e[i];
      a.release += std::max(0.0, e[i] - prev);
      const double dt = i + 1 < n ? t[i + 1] - t[i] : dtMedian;
      a.excess += (e[i] - r.median) * dt;
    }
    r.events.push_back(a);
  }
  return r;
}

}  // namespace sp::analysis
