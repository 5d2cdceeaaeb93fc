#include "analysis/periods.h"

#include <algorithm>

#include "analysis/stats.h"

namespace sp::analysis {

PourInterval detectPour(const std::vector<double>& time, const std::vector<double>& funnel,
                        const std::vector<double>& stream, const std::vector<double>& pile) {
  PourInterval p;
  if (time.empty()) throw AnalysisError("pour detection: empty time series");
  p.tStart = time.front();
  p.tEnd = time.back();
  p.method = "whole series";
  if (funnel.size() != time.size() || funnel.empty()) return p;
  const bool haveStream = stream.size() == time.size();
  std::size_t s = 0;
  const bool continuous = funnel.front() <= 0;
  if (continuous) {
    // continuous fill: the funnel starts empty and grains are inserted at its
    // top; the pour starts when the first grain is in the funnel or the stream
    while (s < funnel.size() && funnel[s] <= 0 && (!haveStream || stream[s] <= 0)) ++s;
    if (s == funnel.size()) return p;  // nothing was ever inserted
    ++s;                               // the end is searched from the sample after
  } else {
    while (s < funnel.size() && funnel[s] >= funnel.front()) ++s;
    if (s == funnel.size()) return p;  // the funnel never empties a grain
  }
  std::size_t e = time.size() - 1;
  for (std::size_t i = s; i < time.size(); ++i) {
    if (funnel[i] <= 0 && (!haveStream || stream[i] <= 0)) {
      e = i;
      break;
    }
  }
  p.tStart = time[s > 0 ? s - 1 : 0];
  p.tEnd = time[e];
  p.method = continuous ? "continuous fill: from the first grain inserted to funnel and stream empty again (grains_funnel, grains_stream)"
                        : "from the funnel starting to empty to funnel and stream empty (grains_funnel, grains_stream)";
  if (pile.size() == time.size()) {
    std::size_t f = 0;
    while (f < pile.size() && pile[f] <= 0) ++f;
    if (f < pile.size() && time[f] > p.tStart && time[f] < p.tEnd) {
      p.tStart = time[f];
      p.method = continuous ? "continuous fill: from the first grain on the pile to funnel and stream empty again (grains_pile, grains_funnel, grains_stream)"
                            : "from the first grain on the pile to funnel and stream empty (grains_pile, grains_funnel, grains_stream)";
    }
  }
  if (p.tEnd <= p.tStart) {
    p.tStart = time.front();
    p.tEnd = time.back();
    p.method = "whole series";
  }
  return p;
}

std::string romanNumeral(int n) {
  static const std::pair<int, const char*> table[] = {{1000, "M"}, {900, "CM"}, {500, "D"}, {400, "CD"},
                                                      {100, "C"},  {90, "XC"},  {50, "L"},  {40, "XL"},
                                                      {10, "X"},   {9, "IX"},   {5, "V"},   {4, "IV"},
                                                      {1, "I"}};
  std::string s;
  for (const auto& [v, r] : table)
    while (n >= v) {
      s += r;
      n -= v;
    }
  return s;
}

std::vector<Period> periodsFromTimes(const std::vector<double>& time, const std::vector<double>& b) {
  if (b.size() < 2) throw AnalysisError("periods: need at least 2 boundary times, got " + std::to_string(b.size()));
  for (std::size_t i = 1; i < b.size(); ++i)
    if (!(b[i] > b[i - 1])) throw AnalysisError("periods: boundary times must increase strictly");
  std::vector<Period> out;
  for (std::size_t i = 0; i + 1 < b.size(); ++i) {
    Period p;
    p.label = romanNumeral(static_cast<int>(i + 1));
    p.tStart = b[i];
    p.tEnd = b[i + 1];
    p.begin = static_cast<std::size_t>(std::lower_bound(time.begin(), time.end(), p.tStart) - time.begin());
    // the last period includes its end sample
    const bool last = i + 2 == b.size();
    p.end = static_cast<std::size_t>(
        (last ? std::upper_bound(time.begin(), time.end(), p.tEnd) : std::lower_bound(time.begin(), time.end(), p.tEnd)) -
        time.begin());
    out.push_back(p);
  }
  return out;
}

std::vector<Period> equalPeriods(const std::vector<double>& time, int n, double tStart, double tEnd) {
  if (n < 1) throw AnalysisError("periods: the number of periods must be at least 1, got " + std::to_string(n));
  if (!(tEnd > tStart)) throw AnalysisError("periods: the pour interval is empty");
  std::vector<double> b(static_cast<std::size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) b[static_cast<std::size_t>(i)] = tStart + (tEnd - tStart) * i / n;
  return periodsFromTimes(time, b);
}

}  // namespace sp::analysis
