#pragma once
// Small statistics helpers shared by the analysis algorithms (plain arrays).
#include <cstddef>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace sp::analysis {

// Thrown when an analysis cannot run on the data it was given (too few
// samples, a constant series, ...). The message says what and why.
class AnalysisError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// The outcome of one analysis: a value, or why there is none.
template <class T>
struct Outcome {
  std::optional<T> value;
  std::string error;  // empty when value is set
  bool ok() const { return value.has_value(); }
};

double mean(std::span<const double> x);
double variance(std::span<const double> x);  // unbiased (n-1)
double median(std::vector<double> x);         // by value: sorts a copy
// Median absolute deviation (unscaled); multiply by 1.4826 for a sigma.
double mad(std::span<const double> x);
// Linear-interpolated quantile of SORTED data, q in [0,1].
double quantileSorted(std::span<const double> sorted, double q);

// Two-sided 95 % quantile of Student's t with dof degrees of freedom
// (a table to 30, then the Cornish-Fisher expansion; infinite for 0).
double t95(std::size_t dof);

// A mean with its 95 % Student-t interval (infinite for n < 2).
struct MeanInterval {
  std::size_t n = 0;
  double mean = 0, low = 0, high = 0;
  double halfWidth() const { return 0.5 * (high - low); }
};
MeanInterval meanInterval(std::span<const double> x);
// Several samples' intervals as one over all their values: the pooled sum of
// squares is each sample's own (from its interval) plus n times its mean's
// offset from the pooled mean.
MeanInterval combineMeanIntervals(std::span<const MeanInterval> parts);

struct LineFit {
  double slope = 0, intercept = 0;
  double slopeStdErr = 0, interceptStdErr = 0;
  double r2 = 0;
  std::size_t n = 0;
};
// Ordinary least squares y = intercept + slope * x (needs n >= 3 and x not constant).
LineFit fitLine(std::span<const double> x, std::span<const double> y);

// True when max - min <= tol * max(|max|, |min|, tiny).
bool isConstant(std::span<const double> x, double relTol = 1e-12);

// Percentile interval [lo, hi] of bootstrap replicates for a (1-alpha) CI.
struct Interval {
  double lo = 0, hi = 0;
};
Interval percentileInterval(std::vector<double> replicates, double confidence = 0.95);

}  // namespace sp::analysis

namespace sp::analysis {
// Lag (in samples) at which the autocorrelation of x first falls below 1/e,
// searched up to maxLag (0: n / 10). Used as the block length of the
// bootstrap for correlated samples. Returns 1 for white samples.
std::size_t correlationLength(std::span<const double> x, std::size_t maxLag = 0);
}  // namespace sp::analysis
