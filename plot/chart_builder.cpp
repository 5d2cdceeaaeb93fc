#include "plot/chart_builder.h"

#include <QtCharts/QLegendMarker>
#include <QtCharts/QLineSeries>
#include <QtCharts/QLogValueAxis>
#include <QtCharts/QScatterSeries>
#include <QtCharts/QValueAxis>
#include <QtGui/QFont>
#include <QtGui/QPen>
#include <QtWidgets/QGraphicsScene>
#include <QtWidgets/QGraphicsRectItem>
#include <QtWidgets/QGraphicsSimpleTextItem>
#include <algorithm>
#include <cmath>
#include <limits>

namespace sp::plot {

namespace {
struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  bool empty() const { return !(hi >= lo); }
};

QString q(const std::string& s) { return QString::fromStdString(s); }

double niceStep(double range, int targetTicks) {
  const double raw = range / std::max(1, targetTicks);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double nice = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
  return nice * mag;
}

// Qt Charts treats ranges below ~1e-12 as empty (qFuzzyIsNull), so values
// are shown scaled by a power of 1000 when they are very small or large, and
// the axis title says so.
int scaleExponent(const Range& r, bool log) {
  if (r.empty()) return 0;
  const double m = std::max(std::abs(r.lo), std::abs(r.hi));
  if (!(m > 0)) return 0;
  if (!log && m >= 1e-3 && m < 1e6) return 0;
  if (log && r.lo >= 1e-6 && r.hi < 1e9) return 0;
  return 3 * static_cast<int>(std::floor(std::log10(m) / 3.0));
}

QAbstractAxis* makeAxis(const Axis& a, Range r, bool dataNonNegative, int exponent) {
  QFont labelFont;
  labelFont.setPointSizeF(10);
  QFont titleFont;
  titleFont.setPointSizeF(11);
  if (r.empty()) r = a.log ? Range{1, 10} : Range{0, 1};
  double lo = a.min.value_or(r.lo), hi = a.max.value_or(r.hi);
  QAbstractAxis* axis = nullptr;
  if (a.log) {
    auto* la = new QLogValueAxis;
    la->setBase(10.0);
    if (!a.min) lo = std::pow(10.0, std::floor(std::log10(lo) + 1e-9));
    if (!a.max) hi = std::pow(10.0, std::ceil(std::log10(hi) - 1e-9));
    if (hi <= lo) hi = lo * 10;
    const double decades = std::log10(hi / lo);
    la->setLabelFormat(decades > 3 || hi > 1e4 || lo < 1e-3 ? "%.0e" : "%g");
    la->setMinorTickCount(decades <= 8 ? 8 : 0);
    la->setRange(lo, hi);
    axis = la;
  } else {
    auto* va = new QValueAxis;
    if (hi <= lo) {
      const double pad = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
      lo -= pad;
      hi += pad;
    } else {
      const double pad = 0.03 * (hi - lo);
      if (!a.min) lo -= pad;
      if (!a.max) hi += pad;
      if (!a.min && dataNonNegative && lo < 0 && r.lo >= 0) lo = 0;
    }
    va->setRange(lo, hi);
    const double step = niceStep(hi - lo, 7);
    va->setTickType(QValueAxis::TicksDynamic);
    va->setTickAnchor(std::ceil(lo / step) * step);
    va->setTickInterval(step);
    va->setLabelFormat("%.4g");
    va->setMinorTickCount(1);
    axis = va;
  }
  std::string title = a.label;
  if (exponent != 0) title += "   [× 1e" + std::to_string(exponent) + "]";
  axis->setTitleText(q(title));
  axis->setTitleFont(titleFont);
  axis->setLabelsFont(labelFont);
  return axis;
}

QColor colorOf(const Series& s, std::size_t i) { return QColor(q(s.color.empty() ? paletteColor(i) : s.color)); }
}  // namespace

QChart* buildChart(const PlotSpec& spec) {
  auto* chart = new QChart;
  QFont titleFont;
  titleFont.setPointSizeF(13);
  titleFont.setBold(true);
  chart->setTitle(q(spec.title));
  chart->setTitleFont(titleFont);
  chart->setAnimationOptions(QChart::NoAnimation);
  chart->setBackgroundRoundness(0);
  chart->setMargins(QMargins(8, 8, 16, 8));

  std::vector<Series> series = spec.series;
  Range rx, ry;
  for (auto& s : series) {
    dropUnplottable(s, spec.x.log, spec.y.log);
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      rx.lo = std::min(rx.lo, s.x[i]);
      rx.hi = std::max(rx.hi, s.x[i]);
      ry.lo = std::min(ry.lo, s.y[i]);
      ry.hi = std::max(ry.hi, s.y[i]);
    }
  }
  for (const auto& v : spec.verticalLines)
    if (std::isfinite(v.x) && (!spec.x.log || v.x > 0)) {
      rx.lo = std::min(rx.lo, v.x);
      rx.hi = std::max(rx.hi, v.x);
    }
  // scale very small or large values (see scaleExponent)
  const int ex = scaleExponent(rx, spec.x.log), ey = scaleExponent(ry, spec.y.log);
  const double sx = std::pow(10.0, -ex), sy = std::pow(10.0, -ey);
  for (auto& s : series) {
    for (double& v : s.x) v *= sx;
    for (double& v : s.y) v *= sy;
  }
  Axis axX = spec.x, axY = spec.y;
  if (axX.min) *axX.min *= sx;
  if (axX.max) *axX.max *= sx;
  if (axY.min) *axY.min *= sy;
  if (axY.max) *axY.max *= sy;
  const Range rxs{rx.lo * sx, rx.hi * sx}, rys{ry.lo * sy, ry.hi * sy};
  QAbstractAxis* ax = makeAxis(axX, rxs, rx.lo >= 0, ex);
  QAbstractAxis* ay = makeAxis(axY, rys, ry.lo >= 0, ey);
  chart->setProperty("sandpile_scale_x", sx);
  chart->setProperty("sandpile_scale_y", sy);
  chart->addAxis(ax, Qt::AlignBottom);
  chart->addAxis(ay, Qt::AlignLeft);

  for (std::size_t i = 0; i < series.size(); ++i) {
    const Series& s = series[i];
    QXYSeries* xy = nullptr;
    const QColor c = colorOf(spec.series[i], i);
    if (s.style == SeriesStyle::Scatter) {
      auto* sc = new QScatterSeries;
      sc->setMarkerShape(QScatterSeries::MarkerShapeCircle);
      sc->setMarkerSize(s.markerSize);
      sc->setColor(c);
      sc->setBorderColor(c);
      sc->setPen(QPen(Qt::NoPen));
      xy = sc;
    } else {
      auto* ls = new QLineSeries;
      QPen pen(c);
      pen.setWidthF(s.width);
      if (s.style == SeriesStyle::DashedLine) pen.setStyle(Qt::DashLine);
      ls->setPen(pen);
      xy = ls;
    }
    xy->setName(q(s.name));
    QList<QPointF> pts;
    pts.reserve(static_cast<qsizetype>(s.x.size()));
    for (std::size_t k = 0; k < s.x.size(); ++k) pts.append(QPointF(s.x[k], s.y[k]));
    xy->replace(pts);
    chart->addSeries(xy);
    xy->attachAxis(ax);
    xy->attachAxis(ay);
    if (!s.inLegend || s.name.empty())
      for (auto* m : chart->legend()->markers(xy)) m->setVisible(false);
  }

  // vertical lines span the y axis range
  double y0 = 0, y1 = 1;
  if (auto* la = qobject_cast<QLogValueAxis*>(ay)) {
    y0 = la->min();
    y1 = la->max();
  } else if (auto* va = qobject_cast<QValueAxis*>(ay)) {
    y0 = va->min();
    y1 = va->max();
  }
  bool first = true;
  for (const auto& v : spec.verticalLines) {
    if (!std::isfinite(v.x) || (spec.x.log && v.x <= 0)) continue;
    auto* ls = new QLineSeries;
    QPen pen(QColor(q(v.color)));
    pen.setWidthF(1.5);
    pen.setStyle(Qt::DashLine);
    ls->setPen(pen);
    ls->append(v.x * sx, y0);
    ls->append(v.x * sx, y1);
    ls->setName(q(spec.verticalLinesName));
    chart->addSeries(ls);
    ls->attachAxis(ax);
    ls->attachAxis(ay);
    if (!first || spec.verticalLinesName.empty())
      for (auto* m : chart->legend()->markers(ls)) m->setVisible(false);
    first = false;
  }

  QFont legendFont;
  legendFont.setPointSizeF(10);
  chart->legend()->setFont(legendFont);
  switch (spec.legend) {
    case LegendPosition::Right: chart->legend()->setAlignment(Qt::AlignRight); break;
    case LegendPosition::Bottom: chart->legend()->setAlignment(Qt::AlignBottom); break;
    case LegendPosition::Top: chart->legend()->setAlignment(Qt::AlignTop); break;
    case LegendPosition::Hidden: chart->legend()->hide(); break;
  }
  return chart;
}

void addAnnotations(QChart* chart, const PlotSpec& spec) {
  if (spec.annotations.empty() || chart->series().isEmpty()) return;
  QAbstractSeries* ref = chart->series().front();
  QFont f;
  f.setPointSizeF(11);
  f.setBold(true);
  for (const auto& a : spec.annotations) {
    if (!std::isfinite(a.x) || !std::isfinite(a.y)) continue;
    const double sx = chart->property("sandpile_scale_x").toDouble(), sy = chart->property("sandpile_scale_y").toDouble();
    const QPointF p = chart->mapToPosition(QPointF(a.x * (sx > 0 ? sx : 1), a.y * (sy > 0 ? sy : 1)), ref);
    // text on a white box so grid lines do not run through it
    auto* box = new QGraphicsRectItem(chart);
    box->setPen(Qt::NoPen);
    box->setBrush(QColor(255, 255, 255, 230));
    box->setZValue(100);
    auto* t = new QGraphicsSimpleTextItem(q(a.text), box);
    t->setFont(f);
    t->setBrush(QColor("#333333"));
    const QRectF b = t->boundingRect();
    box->setRect(b.adjusted(-3, -1, 3, 1));
    box->setPos(p.x() - b.width() / 2, p.y());
  }
}

}  // namespace sp::plot
