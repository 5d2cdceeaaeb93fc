#include "analysis/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sp::analysis {

double mean(std::span<const double> x) {
  if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

double variance(std::span<const double> x) {
  if (x.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  const double m = mean(x);
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return s / static_cast<double>(x.size() - 1);
}

double median(std::vector<double> x) {
  if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t mid = x.size() / 2;
  std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(mid), x.end());
  double m = x[mid];
  if (x.size() % 2 == 0) {
    const double lower = *std::max_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(mid));
    m = 0.5 * (m + lower);
  }
  return m;
}

double mad(std::span<const double> x) {
  const double m = median(std::vector<double>(x.begin(), x.end()));
  std::vector<double> d(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) d[i] = std::abs(x[i] - m);
  return median(std::move(d));
}

double quantileSorted(std::span<const double> sorted, double q) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  q = std::clamp(q, 0.0, 1.0);
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(i + 1, sorted.size() - 1);
  const double f = pos - static_cast<double>(i);
  return sorted[i] * (1 - f) + sorted[j] * f;
}

namespace {
// Two-sided 95 % quantiles of Student's t for 1..30 degrees of freedom.
constexpr double kT95[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                           2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                           2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
}  // namespace

double t95(std::size_t dof) {
  if (dof == 0) return std::numeric_limits<double>::infinity();
  if (dof <= 30) return kT95[dof - 1];
  // the normal quantile and the first two terms of the Cornish-Fisher
  // expansion in 1 / dof (within 1e-4 of the exact quantile beyond 30)
  const double z = 1.959964, z3 = z * z * z, z5 = z3 * z * z, v = double(dof);
  return z + (z3 + z) / (4.0 * v) + (5 * z5 + 16 * z3 + 3 * z) / (96.0 * v * v);
}

MeanInterval meanInterval(std::span<const double> x) {
  MeanInterval m;
  m.n = x.size();
  if (x.empty()) return m;
  m.mean = mean(x);
  const double half = x.size() >= 2 ? t95(x.size() - 1) * std::sqrt(variance(x) / double(x.size())) : std::numeric_limits<double>::infinity();
  m.low = m.mean - half;
  m.high = m.mean + half;
  return m;
}

MeanInterval combineMeanIntervals(std::span<const MeanInterval> parts) {
  MeanInterval c;
  double sum = 0;
  for (const MeanInterval& p : parts) {
    c.n += p.n;
    sum += double(p.n) * p.mean;
  }
  if (c.n == 0) return c;
  c.mean = sum / double(c.n);
  double ss = 0;
  for (const MeanInterval& p : parts) {
    if (p.n >= 2) {  // the sample's standard deviation, back from its half width
      const double sd = p.halfWidth() / t95(p.n - 1) * std::sqrt(double(p.n));
      ss += (double(p.n) - 1) * sd * sd;
    }
    ss += double(p.n) * (p.mean - c.mean) * (p.mean - c.mean);
  }
  const double half = c.n >= 2 ? t95(c.n - 1) * std::sqrt(ss / double(c.n - 1) / double(c.n)) : std::numeric_limits<double>::infinity();
  c.low = c.mean - half;
  c.high = c.mean + half;
  return c;
}

LineFit fitLine(std::span<const double> x, std::span<const double> y) {
  if (x.size() != y.size()) throw AnalysisError("fitLine: x and y differ in length");
  const std::size_t n = x.size();
  if (n < 3) throw AnalysisError("fitLine: needs at least 3 points, got " + std::to_string(n));
  const double mx = mean(x), my = mean(y);
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (sxx <= 0) throw AnalysisError("fitLine: x is constant");
  LineFit f;
  f.n = n;
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  double sse = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = y[i] - f.intercept - f.slope * x[i];
    sse += r * r;
  }
  const double s2 = sse / static_cast<double>(n - 2);
  f.slopeStdErr = std::sqrt(s2 / sxx);
  f.interceptStdErr = std::sqrt(s2 * (1.0 / static_cast<double>(n) + mx * mx / sxx));
  f.r2 = syy > 0 ? 1.0 - sse / syy : 1.0;
  return f;
}

bool isConstant(std::span<const double> x, double relTol) {
  if (x.empty()) return true;
  const auto [mn, mx] = std::minmax_element(x.begin(), x.end());
  const double scale = std::max({std::abs(*mn), std::abs(*mx), 1e-300});
  return (*mx - *mn) <= relTol * scale;
}

Interval percentileInterval(std::vector<double> r, double confidence) {
  r.erase(std::remove_if(r.begin(), r.end(), [](double v) { return !std::isfinite(v); }), r.end());
  if (r.empty()) return {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  std::sort(r.begin(), r.end());
  const double a = (1.0 - confidence) / 2.0;
  return {quantileSorted(r, a), quantileSorted(r, 1.0 - a)};
}

}  // namespace sp::analysis

namespace sp::analysis {
std::size_t correlationLength(std::span<const double> x, std::size_t maxLag) {
  const std::size_t n = x.size();
  if (n < 4) return 1;
  if (maxLag == 0) maxLag = n / 10;
  maxLag = std::min(maxLag, n - 2);
  const double m = mean(x);
  double c0 = 0;
  for (double v : x) c0 += (v - m) * (v - m);
  if (c0 <= 0) return 1;
  for (std::size_t lag = 1; lag <= maxLag; ++lag) {
    double c = 0;
    for (std::size_t i = 0; i + lag < n; ++i) c += (x[i] - m) * (x[i + lag] - m);
    if (c / c0 < std::exp(-1.0)) return lag;
  }
  return std::max<std::size_t>(1, maxLag);
}
}  // namespace sp::analysis
