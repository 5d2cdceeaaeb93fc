#pragma once
// How the report prints numbers and intervals (report.md, paper comparison).
#include <cmath>
#include <cstdio>
#include <string>

#include "analysis/stats.h"

namespace sp::analysis {

/// %g with the given significant digits; "n/a" for NaN or infinity.
inline std::string formatNumber(double v, int prec = 3) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", prec, v);
  return buf;
}

/// "[lo, hi]".
inline std::string formatInterval(const Interval& i, int prec = 3) {
  std::string s("[");  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "[" + std::string
  s += formatNumber(i.lo, prec);
  s += ", ";
  s += formatNumber(i.hi, prec);
  s += "]";
  return s;
}

}  // namespace sp::analysis
