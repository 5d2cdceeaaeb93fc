#pragma once
// PlotSpec -> QChart, for a QChartView in the GUI or offscreen rendering.
#include <QtCharts/QChart>

#include "plot/plot_spec.h"

namespace sp::plot {

// A new chart (caller owns it) with axes, series, legend and vertical lines.
// Annotations need the chart's final geometry: call addAnnotations after it
// has been laid out (render_png does).
QChart* buildChart(const PlotSpec& spec);
void addAnnotations(QChart* chart, const PlotSpec& spec);

}  // namespace sp::plot
