#include "analysis/truncated_pareto_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "analysis/power_law_fit.h"

namespace sp::analysis {

namespace {
// u = ln(x/m) on [0, L] has density ∝ exp(-b u). t = b L.
double meanFraction(double t) {  // E[u] / L
  if (std::abs(t) < 1e-4) return 0.5 - t / 12.0 + t * t * t / 720.0;
  return 1.0 / t - 1.0 / std::expm1(t);
}
double varFraction(double t) {  // Var[u] / L^2
  if (std::abs(t) < 1e-3) return 1.0 / 12.0 - t * t / 240.0;
  const double sh = std::sinh(0.5 * t);
  return 1.0 / (t * t) - 1.0 / (4.0 * sh * sh);
}

struct Core {
  double b, m, M, ll, ks;
};

// s sorted ascending, positive, s.front() < s.back()
Core fitSorted(std::span<const double> s) {
  const double m = s.front(), M = s.back();
  const double L = std::log(M / m);
  double ubar = 0;
  for (double v : s) ubar += std::log(v / m);
  ubar /= static_cast<double>(s.size());
  const double target = std::clamp(ubar / L, 1e-9, 1 - 1e-9);
  // meanFraction decreases in t; bisection over t
  double lo = -400, hi = 400;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (meanFraction(mid) > target) lo = mid;
    else hi = mid;
  }
  const double t = 0.5 * (lo + hi);
  const double b = t / L;
  // log-likelihood: sum ln pdf, pdf(u) = b exp(-b u) / (1 - exp(-b L)) / x
  double ll = 0;
  const double n = static_cast<double>(s.size());
  const double logNorm = std::abs(t) < 1e-8 ? -std::log(L) : std::log(std::abs(b) / std::abs(-std::expm1(-t)));
  for (double v : s) ll += logNorm - b * std::log(v / m) - std::log(v);
  double ks = 0;
  for (std::size_t j = 0; j < s.size(); ++j) {
    const double F = 1.0 - truncatedParetoCcdf(s[j], b, m, M);
    ks = std::max({ks, std::abs(static_cast<double>(j + 1) / n - F), std::abs(static_cast<double>(j) / n - F)});
  }
  return {b, m, M, ll, ks};
}

std::vector<double> positiveOnly(std::span<const double> x) {
  std::vector<double> out;
  out.reserve(x.size());
  for (double v : x)
    if (std::isfinite(v) && v > 0) out.push_back(v);
  return out;
}

// lower cut chosen by KS among quantiles of the sorted data
std::size_t chooseCut(std::span<const double> s, const TruncatedParetoOptions& opt) {
  if (!opt.searchLowerCut) return 0;
  const std::size_t n = s.size();
  const std::size_t kMax = std::min(n - std::min(n, opt.minTail),
                                    static_cast<std::size_t>(opt.maxCutQuantile * static_cast<double>(n - 1)));
  const std::size_t nc = std::max<std::size_t>(1, std::min(opt.maxCandidates, kMax + 1));
  std::size_t best = 0;
  double bestKs = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < nc; ++c) {
    std::size_t k = nc == 1 ? 0 : c * kMax / (nc - 1);
    k = static_cast<std::size_t>(std::lower_bound(s.begin(), s.end(), s[k]) - s.begin());
    const auto tail = s.subspan(k);
    if (tail.size() < 3 || tail.front() == tail.back()) continue;
    const Core f = fitSorted(tail);
    if (f.ks < bestKs) {
      bestKs = f.ks;
      best = k;
    }
  }
  return best;
}

double leastSquaresB(std::span<const double> s, double m, double M, double bStart) {
  const Ccdf c = empiricalCcdf(s, 200);
  auto cost = [&](double b) {
    double e = 0;
    for (std::size_t i = 0; i < c.x.size(); ++i) {
      const double model = truncatedParetoCcdf(c.x[i], b, m, M);
      if (model <= 0 || c.p[i] <= 0) continue;
      const double d = std::log10(model) - std::log10(c.p[i]);
      e += d * d;
    }
    return e;
  };
  // golden section on [bStart - 5, bStart + 5]
  double a = bStart - 5, bb = bStart + 5;
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double x1 = bb - g * (bb - a), x2 = a + g * (bb - a);
  double f1 = cost(x1), f2 = cost(x2);
  for (int it = 0; it < 100; ++it) {
    if (f1 < f2) {
      bb = x2; x2 = x1; f2 = f1; x1 = bb - g * (bb - a); f1 = cost(x1);
    } else {
      a = x1; x1 = x2; f1 = f2; x2 = a + g * (bb - a); f2 = cost(x2);
    }
  }
  return 0.5 * (a + bb);
}
}  // namespace

double truncatedParetoCcdf(double x, double b, double emin, double emax) {
  if (x <= emin) return 1.0;
  if (x >= emax) return 0.0;
  const double L = std::log(emax / emin), u = std::log(x / emin);
  if (std::abs(b * L) < 1e-9) return (L - u) / L;
  // ((x/m)^-b - (M/m)^-b) / (1 - (M/m)^-b), in a form stable for either sign
  return (std::exp(-b * u) - std::exp(-b * L)) / (-std::expm1(-b * L));
}

TruncatedParetoFit fitTruncatedPareto(std::span<const double> samples, const TruncatedParetoOptions& opt) {
  TruncatedParetoFit r;
  std::vector<double> original = positiveOnly(samples);
  r.nDropped = samples.size() - original.size();
  if (original.size() < std::max<std::size_t>(opt.minTail, 3))
    throw AnalysisError("truncated Pareto fit: too few positive samples (" + std::to_string(original.size()) +
                        ", need at least " + std::to_string(std::max<std::size_t>(opt.minTail, 3)) + ")");
  std::vector<double> s = original;
  std::sort(s.begin(), s.end());
  if (s.front() == s.back()) throw AnalysisError("truncated Pareto fit: all samples are equal (constant series)");
  const std::size_t k = chooseCut(s, opt);
  const std::span<const double> tail = std::span<const double>(s).subspan(k);
  const Core c = fitSorted(tail);
  r.b = c.b;
  r.emin = c.m;
  r.emax = c.M;
  r.logLikelihood = c.ll;
  r.ks = c.ks;
  r.n = tail.size();
  const double L = std::log(c.M / c.m);
  const double var = varFraction(c.b * L) * L * L;
  r.bStdErr = 1.0 / std::sqrt(static_cast<double>(r.n) * var);
  r.bLeastSquares = leastSquaresB(tail, c.m, c.M, c.b);
  std::vector<double> bs;
  std::uint64_t state = opt.seed;
  for (std::size_t i = 0; i < opt.bootstrap; ++i) {
    std::vector<double> rs = blockResample(original, opt.blockLength, state);
    std::sort(rs.begin(), rs.end());
    const std::size_t kb = chooseCut(rs, opt);
    const auto t = std::span<const double>(rs).subspan(kb);
    if (t.size() < 3 || t.front() == t.back()) continue;
    const Core cb = fitSorted(t);
    bs.push_back(cb.b);
  }
  r.bootstrapReplicates = bs.size();
  const double z = 1.959964;
  r.bCI = bs.empty() ? Interval{r.b - z * r.bStdErr, r.b + z * r.bStdErr} : percentileInterval(bs, opt.confidence);
  // The bootstrap cannot put an extreme beyond the sample's own, so the
  // bounds get exact one-sided intervals from the law of the sample extremes
  // (with beta at its estimate): the true E_min is the m at which all n
  // samples lie above m_hat with probability 1 - confidence,
  // S(m_hat; m)^n = 1 - confidence; likewise F(M_hat; M)^n for E_max. An
  // upper bound the data cannot limit is +inf (null in JSON).
  const double n = static_cast<double>(r.n);
  const double alpha = 1.0 - opt.confidence;
  {
    auto pAllAbove = [&](double m) { return std::pow(truncatedParetoCcdf(r.emin, r.b, m, r.emax), n); };
    double lo = std::log(r.emin) - std::log(1e6), hi = std::log(r.emin);
    if (pAllAbove(std::exp(lo)) > alpha) r.eminCI = {0.0, r.emin};
    else {
      for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        (pAllAbove(std::exp(mid)) > alpha ? hi : lo) = mid;
      }
      r.eminCI = {std::exp(0.5 * (lo + hi)), r.emin};
    }
  }
  {
    auto pAllBelow = [&](double M) { return std::pow(1.0 - truncatedParetoCcdf(r.emax, r.b, r.emin, M), n); };
    double lo = std::log(r.emax), hi = std::log(r.emax) + std::log(1e6);
    if (pAllBelow(std::exp(hi)) > alpha) r.emaxCI = {r.emax, std::numeric_limits<double>::infinity()};
    else {
      for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        (pAllBelow(std::exp(mid)) > alpha ? lo : hi) = mid;
      }
      r.emaxCI = {r.emax, std::exp(0.5 * (lo + hi))};
    }
  }
  return r;
}

}  // namespace sp::analysis
