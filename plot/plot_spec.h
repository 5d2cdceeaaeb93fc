#pragma once
// A plot described as plain data (no Qt in this header): the analysis builds
// these, chart_builder turns them into a QChart, render_png into a PNG.
#include <optional>
#include <string>
#include <vector>

namespace sp::plot {

enum class SeriesStyle { Line, DashedLine, Scatter };

struct Series {
  std::string name;             // legend text
  std::vector<double> x, y;
  SeriesStyle style = SeriesStyle::Line;
  std::string color;            // "#rrggbb"; empty: the palette colour of its index
  double width = 2.0;           // line width (px)
  double markerSize = 6.0;      // scatter marker diameter (px)
  bool inLegend = true;
};

struct VerticalLine {
  double x = 0;
  std::string color = "#555555";
};

struct Annotation {  // text at a point in data coordinates
  double x = 0, y = 0;
  std::string text;
};

struct Axis {
  std::string label;  // with the unit, e.g. "time (s)"
  bool log = false;
  std::optional<double> min, max;
};

enum class LegendPosition { Right, Bottom, Top, Hidden };

struct PlotSpec {
  std::string title;
  Axis x, y;
  std::vector<Series> series;
  std::vector<VerticalLine> verticalLines;  // e.g. period boundaries
  std::string verticalLinesName;            // legend text for them (empty: none)
  std::vector<Annotation> annotations;
  LegendPosition legend = LegendPosition::Right;
  int width = 1000, height = 650;           // pixels
};

// The palette (colour-blind friendly, Okabe-Ito then tab10 extras).
const std::vector<std::string>& palette();
std::string paletteColor(std::size_t i);

// Drops points that a log axis cannot show (x <= 0 on a log x axis, y <= 0 on
// a log y axis) or that are not finite. Returns the number dropped.
std::size_t dropUnplottable(Series& s, bool logX, bool logY);

}  // namespace sp::plot
