#pragma once
// Periods I..N of the pour (the paper's Fig. 3): equal parts of the pour by
// default, or given boundary times.
#include <cstddef>
#include <string>
#include <vector>

#include "analysis/stats.h"

namespace sp::analysis {

struct Period {
  std::string label;  // "I", "II", ...
  double tStart = 0, tEnd = 0;
  std::size_t begin = 0, end = 0;  // sample index range [begin, end)
  std::size_t size() const { return end - begin; }
};

struct PourInterval {
  double tStart = 0, tEnd = 0;
  std::string method;  // how it was found
};

// The pour as the pile sees it: from the first grain on the pile (the
// first sample with grains_pile > 0; without that column, the sample before
// grains_funnel first drops below its initial value) to the first sample
// after which funnel and stream are both empty; the whole series when the
// counts are absent or never change. Empty vectors mean "column absent".
// A continuous fill (grains_funnel 0 at the first sample: grains are inserted
// at the funnel's top while the run goes on) starts with the first sample
// holding a grain in the funnel or the stream (or, with grains_pile, the
// first grain on the pile) and ends at the first later sample with funnel and
// stream empty again (the end of the series while the insertion goes on).
PourInterval detectPour(const std::vector<double>& time, const std::vector<double>& grainsFunnel,
                        const std::vector<double>& grainsStream, const std::vector<double>& grainsPile = {});

std::string romanNumeral(int n);

// n equal parts of [tStart, tEnd].
std::vector<Period> equalPeriods(const std::vector<double>& time, int n, double tStart, double tEnd);
// Periods between consecutive boundary times (k times give k-1 periods).
// Throws AnalysisError if fewer than 2 times, or they do not increase.
std::vector<Period> periodsFromTimes(const std::vector<double>& time, const std::vector<double>& boundaries);

}  // namespace sp::analysis
