#pragma once
// Offscreen rendering of a PlotSpec to PNG. Creates a QApplication (offscreen
// platform unless QT_QPA_PLATFORM is set) when the process has none.
#include <string>
#include <vector>

#include "plot/plot_spec.h"

namespace sp::plot {

// The PNG bytes of the plot. Throws std::runtime_error when it cannot render.
std::vector<unsigned char> renderPlotPng(const PlotSpec& spec);
// Renders and writes to path atomically (QSaveFile). Throws on failure.
void renderLinePlot(const PlotSpec& spec, const std::string& path);

}  // namespace sp::plot
