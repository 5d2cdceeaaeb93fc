#pragma once
// Continuous power-law fit of a sample's tail (Clauset, Shalizi & Newman
// 2009): exponent by maximum likelihood, x_min by the Kolmogorov-Smirnov
// distance, confidence interval by (block) bootstrap.
//   pdf  p(x) ∝ x^-alpha,  ccdf P(X >= x) = (x / x_min)^(1 - alpha)  for x >= x_min
// The paper writes the cumulative law as P(E_k) = E_k^beta, so beta = 1 - alpha.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "analysis/stats.h"

namespace sp::analysis {

struct PowerLawOptions {
  std::size_t minTail = 20;          // fewest samples in the fitted tail
  std::size_t maxCandidates = 80;    // x_min candidates (quantiles of the data)
  double maxXminQuantile = 0.95;     // x_min is searched below this quantile
  std::size_t bootstrap = 200;       // bootstrap replicates (0: none)
  std::size_t blockLength = 1;       // moving-block bootstrap for correlated samples
  double confidence = 0.95;
  std::uint64_t seed = 12345;
  bool fixXmin = false;              // true: use xmin below, no KS search
  double xmin = 0;
};

struct PowerLawFit {
  double alpha = 0;          // pdf exponent
  double alphaStdErr = 0;    // (alpha - 1) / sqrt(nTail)
  Interval alphaCI;          // bootstrap percentile interval
  double beta = 0;           // cumulative exponent, 1 - alpha (the paper's beta)
  Interval betaCI;
  double xmin = 0;
  Interval xminCI;
  double ks = 0;             // KS distance of the tail to the fitted law
  std::size_t nTail = 0, nUsed = 0, nDropped = 0;  // dropped: non-positive or non-finite
  std::size_t bootstrapReplicates = 0;
};

// Throws AnalysisError when fewer than minTail positive samples, or all equal.
PowerLawFit fitPowerLaw(std::span<const double> samples, const PowerLawOptions& opt = {});

// Empirical complementary CDF P(X >= x) at (at most maxPoints, log-spaced in
// rank) sorted sample values; non-positive values are dropped when positiveOnly.
struct Ccdf {
  std::vector<double> x, p;
};
Ccdf empiricalCcdf(std::span<const double> samples, std::size_t maxPoints = 400, bool positiveOnly = true);

// Resampling helper shared by the fits: a moving-block bootstrap resample
// of x (block 1 = the ordinary bootstrap).
std::vector<double> blockResample(std::span<const double> x, std::size_t blockLength, std::uint64_t& state);

}  // namespace sp::analysis
