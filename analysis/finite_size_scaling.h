#pragma once
// Finite-size scaling (the paper's eq. 13): P(E_k, E_p) = E_k^-beta f(E_k / E_p^D).
// D is the exponent that best collapses the periods' cumulative distributions
// when plotted against E_k / E_p^D. The spread is measured horizontally: at
// fixed probability levels P (log-spaced), each period's quantile x_i(P)
// becomes ln x_i(P) - D ln E_p,i after rescaling, and the spread is the mean
// over levels of the variance over periods. That is quadratic in D, so the
// minimiser is the pooled regression slope of ln x_i(P) on ln E_p,i; the
// curves always overlap in P, which a vertical comparison cannot promise.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "analysis/stats.h"

namespace sp::analysis {

struct CollapseCurve {
  std::string label;
  std::vector<double> samples;  // positive magnitudes (E_k) of one period
  double ep = 0;                // the period's size variable E_p (> 0)
};

struct CollapseOptions {
  double pLow = 0.01, pHigh = 0.9;  // probability levels used (P(X >= x))
  std::size_t levels = 40;
  std::size_t minSamples = 20;      // per curve
  std::size_t bootstrap = 200;
  std::size_t blockLength = 1;
  double confidence = 0.95;
  std::uint64_t seed = 4242;
};

struct CollapseFit {
  double D = 0;
  Interval dCI;
  double dStdErr = 0;     // bootstrap standard deviation
  double spreadAtD = 0;   // mean variance of ln(x / E_p^D) at the levels
  double spreadAtZero = 0;
  std::size_t curves = 0;
  std::size_t bootstrapReplicates = 0;
  double pLowUsed = 0, pHighUsed = 0;
};

// Throws AnalysisError with fewer than 2 usable curves or equal E_p values.
CollapseFit fitCollapse(const std::vector<CollapseCurve>& curves, const CollapseOptions& opt = {});
// The spread for a given D (same measure), e.g. to compare with the paper's 0.56.
double collapseSpread(const std::vector<CollapseCurve>& curves, double D, const CollapseOptions& opt = {});

}  // namespace sp::analysis
