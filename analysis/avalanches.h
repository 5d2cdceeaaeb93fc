#pragma once
// Avalanche events: intervals where the pile's kinetic energy rises above a
// robust baseline, threshold = median + k * 1.4826 * MAD (a sigma for
// Gaussian noise), either of the whole series or running (median and MAD of
// a centred window, so that a slowly changing level, e.g. the stream feeding
// a growing pile, does not count as one long event). Each event has a duration, a peak, the kinetic energy
// released (sum of the increases inside the event, J) and the excess
// (time integral of E_k - median over the event, J s).
#include <cstddef>
#include <span>
#include <vector>

#include "analysis/stats.h"

namespace sp::analysis {

struct AvalancheOptions {
  double k = 3.0;              // threshold multiple of the scaled MAD
  std::size_t minSamples = 2;  // shorter runs above threshold are ignored
  std::size_t mergeGap = 0;    // runs separated by <= this many samples merge
  std::size_t window = 0;      // running baseline over this many samples (0: whole series)
};

struct Avalanche {
  std::size_t begin = 0, end = 0;  // samples [begin, end)
  double tStart = 0, tEnd = 0, duration = 0;
  double peak = 0, release = 0, excess = 0;
};

struct AvalancheResult {
  // whole-series values; with a running baseline, the medians over the series
  double median = 0, mad = 0, sigma = 0, threshold = 0;
  std::vector<double> thresholdSeries;  // per sample (running baseline only)
  std::vector<Avalanche> events;
};

// Throws AnalysisError on mismatched lengths, fewer than 3 samples, or a
// constant series.
AvalancheResult detectAvalanches(std::span<const double> time, std::span<const double> ek,
                                 const AvalancheOptions& opt = {});

}  // namespace sp::analysis
