#include "analysis/phase_plots.h"

#include <algorithm>
#include <cmath>

#include "analysis/stats.h"

namespace sp::analysis {

PhaseData phaseData(std::span<const double> e, std::size_t stride) {
  PhaseData p;
  stride = std::max<std::size_t>(1, stride);
  const std::size_t n = e.size();
  for (std::size_t i = 0; i + 1 < n; i += stride) {
    p.ek.push_back(e[i]);
    p.dEk.push_back(e[i + 1] - e[i]);
  }
  for (std::size_t i = 0; i + 2 < n; i += stride) {
    const double d1 = e[i + 1] - e[i], d2 = e[i + 2] - e[i + 1];
    p.dEk2.push_back(d1);
    p.d2Ek.push_back(d2 - d1);
  }
  return p;
}

PhaseStats phaseStats(std::span<const double> e) {
  if (e.size() < 3) throw AnalysisError("phase statistics: need at least 3 samples, got " + std::to_string(e.size()));
  const PhaseData p = phaseData(e);
  PhaseStats s;
  s.n = e.size();
  s.ekMean = mean(e);
  s.ekMax = *std::max_element(e.begin(), e.end());
  s.dEkStd = std::sqrt(variance(p.dEk));
  for (double v : p.dEk) s.dEkMaxAbs = std::max(s.dEkMaxAbs, std::abs(v));
  s.d2EkStd = p.d2Ek.size() >= 2 ? std::sqrt(variance(p.d2Ek)) : 0.0;
  for (double v : p.d2Ek) s.d2EkMaxAbs = std::max(s.d2EkMaxAbs, std::abs(v));
  return s;
}

}  // namespace sp::analysis
