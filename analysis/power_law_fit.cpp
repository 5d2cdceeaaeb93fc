#include "analysis/power_law_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace sp::analysis {

namespace {
struct Core {
  double alpha, xmin, ks;
  std::size_t nTail;
};

// sorted: ascending, positive. prefixLog[i] = sum_{j<i} ln sorted[j].
double ksDistance(std::span<const double> tail, double alpha, double xmin) {
  const double m = static_cast<double>(tail.size());
  double d = 0;
  for (std::size_t j = 0; j < tail.size(); ++j) {
    const double F = 1.0 - std::pow(tail[j] / xmin, 1.0 - alpha);
    d = std::max({d, std::abs(static_cast<double>(j + 1) / m - F), std::abs(static_cast<double>(j) / m - F)});
  }
  return d;
}

Core fitSorted(const std::vector<double>& s, const PowerLawOptions& opt) {
  const std::size_t n = s.size();
  std::vector<double> prefix(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + std::log(s[i]);
  auto fitAt = [&](std::size_t k) {
    const std::size_t m = n - k;
    const double sumLog = prefix[n] - prefix[k] - static_cast<double>(m) * std::log(s[k]);
    Core c{std::numeric_limits<double>::quiet_NaN(), s[k], std::numeric_limits<double>::infinity(), m};
    if (sumLog <= 0) return c;
    c.alpha = 1.0 + static_cast<double>(m) / sumLog;
    c.ks = ksDistance(std::span<const double>(s).subspan(k), c.alpha, s[k]);
    return c;
  };
  if (opt.fixXmin) {
    const auto k = static_cast<std::size_t>(std::lower_bound(s.begin(), s.end(), opt.xmin) - s.begin());
    if (n - k < 2) throw AnalysisError("power-law fit: fewer than 2 samples above the given x_min");
    return fitAt(k);
  }
  const double qMax = std::clamp(opt.maxXminQuantile, 0.0, 1.0);
  std::size_t kMax = std::min(n - std::min(n, opt.minTail), static_cast<std::size_t>(qMax * static_cast<double>(n - 1)));
  Core best{std::numeric_limits<double>::quiet_NaN(), 0, std::numeric_limits<double>::infinity(), 0};
  const std::size_t nc = std::max<std::size_t>(1, std::min(opt.maxCandidates, kMax + 1));
  std::size_t lastK = std::numeric_limits<std::size_t>::max();
  for (std::size_t c = 0; c < nc; ++c) {
    std::size_t k = nc == 1 ? 0 : c * kMax / (nc - 1);
    // first occurrence of this value: ties belong to the tail
    k = static_cast<std::size_t>(std::lower_bound(s.begin(), s.end(), s[k]) - s.begin());
    if (k == lastK) continue;
    lastK = k;
    const Core f = fitAt(k);
    if (std::isfinite(f.alpha) && f.ks < best.ks) best = f;
  }
  if (!std::isfinite(best.alpha)) throw AnalysisError("power-law fit: no x_min candidate gave a finite exponent");
  // refine between the neighbouring coarse candidates (at most ~100 more fits)
  if (nc > 1) {
    const std::size_t stepK = std::max<std::size_t>(1, kMax / (nc - 1));
    const std::size_t k0 = best.nTail <= n ? n - best.nTail : 0;
    const std::size_t lo = k0 > stepK ? k0 - stepK : 0, hi = std::min(kMax, k0 + stepK);
    const std::size_t stride = std::max<std::size_t>(1, (hi - lo) / 100);
    for (std::size_t k = lo; k <= hi; k += stride) {
      if (k > 0 && s[k] == s[k - 1]) continue;
      const Core f = fitAt(k);
      if (std::isfinite(f.alpha) && f.ks < best.ks) best = f;
    }
  }
  return best;
}

std::vector<double> cleanSorted(std::span<const double> samples, std::size_t& dropped) {
  std::vector<double> s;
  s.reserve(samples.size());
  for (double v : samples)
    if (std::isfinite(v) && v > 0) s.push_back(v);
  dropped = samples.size() - s.size();
  std::sort(s.begin(), s.end());
  return s;
}
}  // namespace

std::vector<double> blockResample(std::span<const double> x, std::size_t blockLength, std::uint64_t& state) {
  std::mt19937_64 rng(state);
  const std::size_t n = x.size();
  const std::size_t L = std::clamp<std::size_t>(blockLength, 1, std::max<std::size_t>(1, n));
  std::uniform_int_distribution<std::size_t> pick(0, n - L);
  std::vector<double> out;
  out.reserve(n);
  while (out.size() < n) {
    const std::size_t s = pick(rng);
    for (std::size_t i = 0; i < L && out.size() < n; ++i) out.push_back(x[s + i]);
  }
  state = rng();
  return out;
}

PowerLawFit fitPowerLaw(std::span<const double> samples, const PowerLawOptions& opt) {
  PowerLawFit r;
  const std::vector<double> s = cleanSorted(samples, r.nDropped);
  r.nUsed = s.size();
  if (s.size() < std::max<std::size_t>(opt.minTail, 3))
    throw AnalysisError("power-law fit: too few positive samples (" + std::to_string(s.size()) + ", need at least " +
                        std::to_string(std::max<std::size_t>(opt.minTail, 3)) + ")");
  if (s.front() == s.back()) throw AnalysisError("power-law fit: all samples are equal (constant series)");
  const Core c = fitSorted(s, opt);
  r.alpha = c.alpha;
  r.xmin = c.xmin;
  r.ks = c.ks;
  r.nTail = c.nTail;
  r.alphaStdErr = (c.alpha - 1.0) / std::sqrt(static_cast<double>(c.nTail));
  r.beta = 1.0 - r.alpha;
  // bootstrap on the original (time-ordered) samples so blocks keep correlation
  std::vector<double> original;
  original.reserve(samples.size());
  for (double v : samples)
    if (std::isfinite(v) && v > 0) original.push_back(v);
  std::vector<double> alphas, xmins;
  std::uint64_t state = opt.seed;
  for (std::size_t b = 0; b < opt.bootstrap; ++b) {
    std::vector<double> rs = blockResample(original, opt.blockLength, state);
    std::sort(rs.begin(), rs.end());
    if (rs.front() == rs.back()) continue;
    try {
      const Core cb = fitSorted(rs, opt);
      alphas.push_back(cb.alpha);
      xmins.push_back(cb.xmin);
    } catch (const AnalysisError&) {
    }
  }
  r.bootstrapReplicates = alphas.size();
  if (!alphas.empty()) {
    r.alphaCI = percentileInterval(alphas, opt.confidence);
    r.xminCI = percentileInterval(xmins, opt.confidence);
  } else {
    const double z = 1.959964;
    r.alphaCI = {r.alpha - z * r.alphaStdErr, r.alpha + z * r.alphaStdErr};
    r.xminCI = {r.xmin, r.xmin};
  }
  r.betaCI = {1.0 - r.alphaCI.hi, 1.0 - r.alphaCI.lo};
  return r;
}

Ccdf empiricalCcdf(std::span<const double> samples, std::size_t maxPoints, bool positiveOnly) {
  std::vector<double> s;
  s.reserve(samples.size());
  for (double v : samples)
    if (std::isfinite(v) && (!positiveOnly || v > 0)) s.push_back(v);
  std::sort(s.begin(), s.end());
  Ccdf c;
  const std::size_t n = s.size();
  if (n == 0) return c;
  // P(X >= s[i]) = (n - first index of s[i]) / n; ranks from the top are log-spaced
  std::vector<std::size_t> idx;
  if (n <= maxPoints) {
    for (std::size_t i = 0; i < n; ++i) idx.push_back(i);
  } else {
    for (std::size_t j = 0; j < maxPoints; ++j) {
      const double r = std::pow(static_cast<double>(n), static_cast<double>(j) / static_cast<double>(maxPoints - 1));
      const auto top = static_cast<std::size_t>(std::llround(r));  // rank from the top, 1..n
      idx.push_back(n - std::clamp<std::size_t>(top, 1, n));
    }
    std::sort(idx.begin(), idx.end());
    idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
  }
  double lastX = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i : idx) {
    if (s[i] == lastX) continue;
    const auto first = static_cast<std::size_t>(std::lower_bound(s.begin(), s.end(), s[i]) - s.begin());
    c.x.push_back(s[i]);
    c.p.push_back(static_cast<double>(n - first) / static_cast<double>(n));
    lastX = s[i];
  }
  return c;
}

}  // namespace sp::analysis
