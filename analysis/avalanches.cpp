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
  std::vector<double> thr(n, r.threshold), base(n, r.median);
  if (opt.window >= 3 && opt.window < n) {
    // running median and MAD at every step-th sample, linear in between
    const std::size_t half = opt.window / 2, step = std::max<std::size_t>(1, opt.window / 10);
    std::vector<std::size_t> at;
    std::vector<double> val, meds, mads;
    for (std::size_t c = 0;; c += step) {
      c = std::min(c, n - 1);
      const std::size_t b = c > half ? c - half : 0, en = std::min(n, c + half + 1);
      const std::span<const double> w = e.subspan(b, en - b);
      const double med = median(std::vector<double>(w.begin(), w.end()));
      const double m = mad(w);
      double sig = 1.4826 * m;
      if (sig <= 0) sig = r.sigma;  // a flat stretch: fall back to the whole-series sigma
      at.push_back(c);
      val.push_back(med + opt.k * sig);
      meds.push_back(med);
      mads.push_back(m);
      if (c == n - 1) break;
    }
    for (std::size_t j = 0; j + 1 < at.size(); ++j)
      for (std::size_t i = at[j]; i <= at[j + 1]; ++i) {
        const double f = static_cast<double>(i - at[j]) / static_cast<double>(at[j + 1] - at[j]);
        thr[i] = val[j] * (1 - f) + val[j + 1] * f;
        base[i] = meds[j] * (1 - f) + meds[j + 1] * f;
      }
    if (at.size() == 1) {
      thr.assign(n, val[0]);
      base.assign(n, meds[0]);
    }
    r.thresholdSeries = thr;
    r.threshold = median(val);
    r.median = median(meds);
    r.mad = median(mads);
  }
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  for (std::size_t i = 0; i < n;) {
    if (e[i] <= thr[i]) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < n && e[j] > thr[j]) ++j;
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
      a.excess += (e[i] - base[i]) * dt;
    }
    r.events.push_back(a);
  }
  return r;
}

}  // namespace sp::analysis
