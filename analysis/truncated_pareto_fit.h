#pragma once
// Upper-truncated Pareto distribution (the paper's eq. 12, after Hergarten
// 2002), fitted by maximum likelihood:
//   P(X >= x) = ((x/m)^-b - (M/m)^-b) / (1 - (M/m)^-b),   m <= x <= M,
// m = E_k,min, M = E_k,max. b may be of either sign (on a bounded support the
// law is normalisable for every real b; b -> 0 gives ln(M/x)/ln(M/m)).
// The MLE of m and M are the sample extremes; b solves
// mean(ln x/m) = E_b[ln X/m], a monotone equation (exponential family in b).
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "analysis/stats.h"

namespace sp::analysis {

// The paper's closed form (eq. 12): P(X >= x).
double truncatedParetoCcdf(double x, double b, double emin, double emax);

struct TruncatedParetoOptions {
  bool searchLowerCut = false;     // choose E_min by the KS distance (like x_min)
  std::size_t minTail = 20;
  std::size_t maxCandidates = 60;
  double maxCutQuantile = 0.9;
  std::size_t bootstrap = 200;
  std::size_t blockLength = 1;
  double confidence = 0.95;
  std::uint64_t seed = 777;
};

struct TruncatedParetoFit {
  double b = 0;               // the paper's beta in eq. 12
  double bStdErr = 0;         // from the Fisher information
  Interval bCI;               // bootstrap percentile interval
  double emin = 0, emax = 0;  // MLE: extremes of the fitted samples
  Interval eminCI, emaxCI;   // exact one-sided intervals from the law of the sample extremes
  double logLikelihood = 0;
  double ks = 0;
  std::size_t n = 0, nDropped = 0;
  std::size_t bootstrapReplicates = 0;
  // The paper's way: least squares of log10 P (eq. 12) against the empirical
  // CCDF with m, M fixed at the MLE values.
  double bLeastSquares = 0;
};

// Throws AnalysisError when fewer than minTail positive samples, or constant.
TruncatedParetoFit fitTruncatedPareto(std::span<const double> samples, const TruncatedParetoOptions& opt = {});

}  // namespace sp::analysis
