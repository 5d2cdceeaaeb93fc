#pragma once
// A PlotSpec shown in a dock's chart view. plot/ is sized for report
// figures; a dock is smaller: small fonts, no minor ticks on log axes.
#include <QtCharts/QChartView>
#include <QtCharts/QLogValueAxis>

#include "plot/chart_builder.h"

namespace sp::ui {

/// Builds the chart for `spec`, puts it in `view` and deletes the previous
/// one; `chart` is the view's chart before and after.
inline void showDockChart(QChartView* view, QChart*& chart, const plot::PlotSpec& spec) {
  QChart* old = chart;
  chart = plot::buildChart(spec);
  chart->setMargins(QMargins(4, 4, 4, 4));
  QFont small;
  small.setPointSizeF(8);
  for (QAbstractAxis* a : chart->axes()) {
    a->setLabelsFont(small);
    a->setTitleFont(small);
    if (auto* la = qobject_cast<QLogValueAxis*>(a)) la->setMinorTickCount(0);
  }
  chart->legend()->setFont(small);
  view->setChart(chart);
  delete old;
}

}  // namespace sp::ui
