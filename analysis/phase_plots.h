#pragma once
// Phase data of the paper's Fig. 5: E_k against dE_k, and dE_k against d2E_k,
// with first and second differences per sample (J per sampling interval).
#include <cstddef>
#include <span>
#include <vector>

#include "analysis/stats.h"

namespace sp::analysis {

struct PhaseData {
  // Point i of the first plot is (ek[i], dEk[i]) with dEk[i] = E[i+1] - E[i];
  // point i of the second is (dEk[i], d2Ek[i]) with d2Ek[i] = dEk[i+1] - dEk[i].
  std::vector<double> ek, dEk;     // same length
  std::vector<double> dEk2, d2Ek;  // same length
};
// stride > 1 keeps every stride-th point (for plotting); differences are
// always taken between consecutive samples.
PhaseData phaseData(std::span<const double> ek, std::size_t stride = 1);

struct PhaseStats {
  std::size_t n = 0;
  double ekMean = 0, ekMax = 0;
  double dEkStd = 0, dEkMaxAbs = 0;
  double d2EkStd = 0, d2EkMaxAbs = 0;
};
// Throws AnalysisError with fewer than 3 samples.
PhaseStats phaseStats(std::span<const double> ek);

}  // namespace sp::analysis
