#pragma once
// The figures of an analysis report as plot specifications (file name and
// spec); `sandpile analyze` renders them to PNG, the GUI can show the same.
#include <string>
#include <vector>

#include "analysis/report.h"
#include "plot/plot_spec.h"

namespace sp::analysis {

struct Figure {
  std::string file;  // e.g. "ccdf_periods.png"
  sp::plot::PlotSpec spec;
};

// Only figures whose analysis succeeded are returned.
std::vector<Figure> reportFigures(const Report& r);

// Every file name reportFigures can return (so that a rerun can remove the
// figures of a previous run that this run does not make).
const std::vector<std::string>& allFigureFiles();

// Min/max envelope of a long series to at most about maxPoints points, in
// time order, so bursts stay visible.
void envelope(const std::vector<double>& t, const std::vector<double>& y, std::size_t maxPoints,
              std::vector<double>& outT, std::vector<double>& outY);

}  // namespace sp::analysis
