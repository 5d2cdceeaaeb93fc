#include "analysis/avalanches.h"

#include <algorithm>
#include <cmath>

#include "analysis/number_format.h"
#include "analysis/stats.h"

namespace sp::analysis {

AvalancheResult detectAvalanches(std::span<const double> t, std::span<const double> e, const AvalancheOptions& opt) {
  if (t.size() != e.size()) throw AnalysisError("avalanches: time and energy differ in length");
  if (e.size() < 3) throw AnalysisError("avalanches: need at least 3 samples, got " + std::to_string(e.size()));
  if (isConstant(e)) throw AnalysisError("avalanches: the kinetic energy is constant, there is nothing to detect");
  AvalancheResult r;
  const std::size_t n = e.size();
  std::vector<double> thr(n), base(n);
  std::vector<char> masked(n, 0);  // samples of the previous pass's events: left out of the baseline
  auto unmasked = [&](std::size_t b, std::size_t en) {
    std::vector<double> w;
    w.reserve(en - b);
    for (std::size_t i = b; i < en; ++i)
      if (!masked[i]) w.push_back(e[i]);
    // an event filling the window: use the window as it is
    if (w.size() < std::max<std::size_t>(3, (en - b) / 10)) w.assign(e.begin() + static_cast<std::ptrdiff_t>(b), e.begin() + static_cast<std::ptrdiff_t>(en));
    return w;
  };
  auto baseline = [&] {
    const std::vector<double> all = unmasked(0, n);
    r.median = median(all);
    r.mad = mad(all);
    r.sigma = 1.4826 * r.mad;
    if (r.sigma <= 0) r.sigma = std::sqrt(variance(all));  // more than half the samples equal: fall back to the SD
    if (r.sigma <= 0) r.sigma = std::sqrt(variance(e));
    r.threshold = r.median + opt.k * r.sigma;
    thr.assign(n, r.threshold);
    base.assign(n, r.median);
    r.thresholdSeries.clear();
    if (!(opt.window >= 3 && opt.window < n)) return;
    // running median and MAD at every step-th sample, linear in between
    const std::size_t half = opt.window / 2, step = std::max<std::size_t>(1, opt.window / 10);
    std::vector<std::size_t> at;
    std::vector<double> val, meds, mads;
    for (std::size_t c = 0;; c += step) {
      c = std::min(c, n - 1);
      const std::size_t b = c > half ? c - half : 0, en = std::min(n, c + half + 1);
      const std::vector<double> w = unmasked(b, en);
      const double med = median(w);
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
  };
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  for (std::size_t pass = 0; pass <= opt.clipPasses; ++pass) {
    baseline();
    runs.clear();
    std::fill(masked.begin(), masked.end(), 0);
    for (std::size_t i = 0; i < n;) {
      if (e[i] <= thr[i]) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < n && e[j] > thr[j]) ++j;
      std::fill(masked.begin() + static_cast<std::ptrdiff_t>(i), masked.begin() + static_cast<std::ptrdiff_t>(j), 1);
      runs.emplace_back(i, j);
      i = j;
    }
  }
  // the peak of samples [b, en) above the baseline, in local sigmas (thr = base + k sigma)
  auto peakOf = [&](std::size_t b, std::size_t en) {
    std::size_t ip = b;
    for (std::size_t i = b; i < en; ++i)
      if (e[i] > e[ip]) ip = i;
    const double sigAtPeak = (thr[ip] - base[ip]) / opt.k;
    return std::pair<std::size_t, double>(ip, sigAtPeak > 0 ? (e[ip] - base[ip]) / sigAtPeak : 0.0);
  };
  // confirmed runs (peak above peakK sigma) first, then merging: a run of
  // noise that crosses k sigma but never peakK neither starts an event nor
  // bridges two
  std::vector<std::pair<std::size_t, std::size_t>> merged;
  for (const auto& [b, en] : runs) {
    const auto [ip, sig] = peakOf(b, en);
    if (sig > r.maxPeakSigmas) {
      r.maxPeakSigmas = sig;
      r.maxPeakTime = t[ip];
    }
    r.maxRelease = std::max(r.maxRelease, e[ip] - base[ip]);
    if (opt.peakK > 0 && !(sig > opt.peakK)) continue;
    if (!merged.empty() && b - merged.back().second <= opt.mergeGap) merged.back().second = en;
    else merged.emplace_back(b, en);
  }
  double dtMedian = 0;
  {
    std::vector<double> d;
    for (std::size_t i = 0; i + 1 < t.size(); ++i) d.push_back(t[i + 1] - t[i]);
    dtMedian = median(std::move(d));
  }
  for (const auto& [b, en] : merged) {
    if (en - b < opt.minSamples) continue;
    const auto [ip, peakSigmas] = peakOf(b, en);
    Avalanche a;
    a.begin = b;
    a.end = en;
    a.tStart = t[b];
    a.tEnd = en < n ? t[en] : t[n - 1] + dtMedian;
    a.duration = a.tEnd - a.tStart;
    a.peak = e[ip];
    a.release = e[ip] - base[ip];
    a.peakSigmas = peakSigmas;
    if (a.release < opt.minRelease) continue;
    for (std::size_t i = b; i < en; ++i) {
      const double prev = i > 0 ? e[i - 1] : e[i];
      a.increase += std::max(0.0, e[i] - prev);
      const double dt = i + 1 < n ? t[i + 1] - t[i] : dtMedian;
      a.excess += (e[i] - base[i]) * dt;
    }
    r.events.push_back(a);
  }
  return r;
}

PourAvalanches detectPourAvalanches(std::span<const double> t, std::span<const double> e, double tStart, double tEnd,
                                    const AvalancheDefinition& def) {
  if (t.size() != e.size()) throw AnalysisError("avalanches: time and energy differ in length");
  if (!(def.k > 0) || !(def.peakK >= 0) || !(def.windowS >= 0) || !(def.mergeGapS >= 0) || !(def.minDurationS >= 0) ||
      !(def.grainLandingEnergyJ >= 0) || !(def.minGrainLandings >= 0))
    throw AnalysisError(
        "avalanches: the threshold multiple must be positive, the peak multiple, window, merge gap, minimum duration "
        "grain landing energy and minimum landings non-negative");
  PourAvalanches p;
  p.definition = def;
  std::size_t b = 0, en = t.size();
  while (b < en && t[b] < tStart) ++b;
  while (en > b && t[en - 1] > tEnd) --en;
  if (en - b < 3)
    throw AnalysisError("avalanches: the pour (" + formatNumber(tStart, 4) + " to " + formatNumber(tEnd, 4) + " s) holds " +
                        std::to_string(en - b) + " samples, need at least 3");
  const std::span<const double> ts = t.subspan(b, en - b), es = e.subspan(b, en - b);
  std::vector<double> d;
  d.reserve(ts.size() - 1);
  for (std::size_t i = 0; i + 1 < ts.size(); ++i) {
    if (!(ts[i + 1] > ts[i])) throw AnalysisError("avalanches: the time axis does not increase");
    d.push_back(ts[i + 1] - ts[i]);
  }
  p.dt = median(std::move(d));
  p.offset = b;
  p.tStart = ts.front();
  p.tEnd = ts.back();
  AvalancheOptions o;
  o.k = def.k;
  o.peakK = def.peakK;
  o.clipPasses = def.clipPasses;
  o.minRelease = def.minReleaseJ();
  o.minSamples = std::max<std::size_t>(
      {1, def.minSamples, static_cast<std::size_t>(std::ceil(def.minDurationS / p.dt - 1e-9))});
  if (def.windowS > 0) o.window = static_cast<std::size_t>(std::llround(def.windowS / p.dt)) | 1u;
  // a gap of g samples below the threshold: begin(next) - end(previous) = g
  o.mergeGap = static_cast<std::size_t>(std::floor(def.mergeGapS / p.dt + 1e-9));
  p.window = o.window;
  p.mergeGap = o.mergeGap;
  p.minSamples = o.minSamples;
  p.result = detectAvalanches(ts, es, o);
  return p;
}

AvalancheSignal avalancheSignal(std::vector<double> flankKinetic, std::vector<double> pileKinetic, bool haveFlank) {
  AvalancheSignal s;
  s.flank = haveFlank;
  s.energy = haveFlank ? std::move(flankKinetic) : std::move(pileKinetic);
  s.name = avalancheSignalName(haveFlank);
  return s;
}

std::string avalancheSignalName(bool flank) {
  return flank ? "the flank's kinetic energy (kinetic_flank: pile grains outside the stream's impact zone)"
               : "the pile kinetic energy (this run folder has no kinetic_flank column: written before it existed)";
}

std::string describeAvalancheDefinition(const PourAvalanches& a) {
  const AvalancheDefinition& d = a.definition;
  std::string s = "runs of the signal during the pour above ";
  s += a.window > 0 ? "a running median + " + formatNumber(d.k) + " * 1.4826 * MAD over " +
                          formatNumber(static_cast<double>(a.window) * a.dt) + " s (" + std::to_string(a.window) +
                          " samples)"
                    : "the pour's median + " + formatNumber(d.k) + " * 1.4826 * MAD";
  s += ", whose peak reaches " + formatNumber(d.peakK) + " * 1.4826 * MAD above the median, at least " +
       std::to_string(a.minSamples) + " samples (" + formatNumber(static_cast<double>(a.minSamples) * a.dt) + " s) long; runs separated by at most " +
       std::to_string(a.mergeGap) + " samples (" + formatNumber(static_cast<double>(a.mergeGap) * a.dt) +
       " s) below the threshold are one event";
  if (d.minReleaseJ() > 0)
    s += "; an event releases at least " + formatNumber(d.minReleaseJ()) + " J (" + formatNumber(d.minGrainLandings) +
         " grains' landing energy m g h = " + formatNumber(d.grainLandingEnergyJ) + " J)";
  return s;
}

}  // namespace sp::analysis
