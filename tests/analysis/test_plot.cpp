#include <gtest/gtest.h>

#include <QtGui/QImage>
#include <cmath>
#include <filesystem>

#include "plot/render_png.h"

using namespace sp::plot;

namespace {
PlotSpec sample(bool log) {
  PlotSpec s;
  s.title = "test plot";
  s.x.label = "x (s)";
  s.y.label = "y (J)";
  s.x.log = s.y.log = log;
  Series a;
  a.name = "line";
  Series b;
  b.name = "points";
  b.style = SeriesStyle::Scatter;
  for (int i = 1; i <= 100; ++i) {
    a.x.push_back(i);
    a.y.push_back(std::pow(i, -1.5));
    b.x.push_back(i);
    b.y.push_back(log ? std::pow(i, -1.0) : -std::pow(i, -1.0));  // negative values: dropped on a log axis
  }
  s.series = {a, b};
  s.verticalLines = {{10, "#555555"}, {50, "#555555"}};
  s.verticalLinesName = "boundaries";
  s.annotations = {{30, 0.5, "II"}};
  return s;
}

std::size_t nonWhite(const QImage& img) {
  std::size_t n = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x)
      if (img.pixelColor(x, y) != QColor(Qt::white)) ++n;
  return n;
}
}  // namespace

TEST(Plot, RendersLinearAndLogPlotsToPng) {
  for (bool log : {false, true}) {
    const auto png = renderPlotPng(sample(log));
    ASSERT_GT(png.size(), 8u);
    EXPECT_EQ(png[1], 'P');
    EXPECT_EQ(png[2], 'N');
    EXPECT_EQ(png[3], 'G');
    QImage img;
    ASSERT_TRUE(img.loadFromData(png.data(), static_cast<int>(png.size()), "PNG"));
    EXPECT_EQ(img.width(), 1000);
    EXPECT_EQ(img.height(), 650);
    const std::size_t ink = nonWhite(img);
    EXPECT_GT(ink, 5000u);                                     // axes, text, data drawn
    EXPECT_LT(ink, static_cast<std::size_t>(0.6 * 1000 * 650));  // but not a filled block
  }
}

TEST(Plot, WritesAFileAndRejectsBadSizes) {
  const auto p = std::filesystem::temp_directory_path() / ("sandpile-plot-test-" + std::to_string(::getpid()) + ".png");
  renderLinePlot(sample(true), p.string());
  EXPECT_GT(std::filesystem::file_size(p), 5000u);
  std::filesystem::remove(p);
  PlotSpec tiny = sample(false);
  tiny.width = 10;
  EXPECT_THROW(renderPlotPng(tiny), std::runtime_error);
  EXPECT_THROW(renderLinePlot(sample(false), "/nonexistent-dir/x.png"), std::runtime_error);
}

TEST(Plot, EmptyAndUnplottableSeries) {
  Series s;
  s.x = {-1, 0, 1, 2, NAN};
  s.y = {1, 1, -1, 4, 1};
  EXPECT_EQ(dropUnplottable(s, true, true), 4u);
  ASSERT_EQ(s.x.size(), 1u);
  PlotSpec e;
  e.title = "empty";
  e.x.log = true;
  EXPECT_NO_THROW(renderPlotPng(e));
}

// Under -DSANDPILE_SANITIZE=ON: fontconfig (loaded by Qt's font database)
// keeps a few hundred bytes to the end of the process; not ours.
extern "C" const char* __lsan_default_suppressions() { return "leak:libfontconfig\n"; }
