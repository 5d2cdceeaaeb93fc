// Screenshot regression: `sandpile-gui --screenshot` on the small scene after
// a fixed number of steps, the viewport alone and the whole window, compared
// with tests/baselines/ (ui/image_compare.h: per-pixel threshold, one-pixel
// shift allowed, a fraction of differing pixels tolerated). A failing
// comparison writes NAME.diff.png beside the test's output image.
#include <gtest/gtest.h>

#include <QDir>
#include <QFile>
#include <QImage>
#include <QProcess>

#include "gui_test_util.h"
#include "ui/image_compare.h"

namespace sp::ui::test {
namespace {

constexpr int kSteps = 1500;

void checkScreenshot(const QString& name, bool viewportOnly, double maxFraction) {
  QDir().mkpath(outputDir());
  const QString out = outputDir() + "/" + name + ".png";
  QFile::remove(out);
  QStringList args{"--screenshot", out, "--steps", QString::number(kSteps), "--size", "1400x900"};
  if (viewportOnly) args << "--viewport-only";
  args << smallScene();
  QProcess p;
  p.setProcessChannelMode(QProcess::MergedChannels);
  p.start(SANDPILE_GUI_EXE, args);
  ASSERT_TRUE(p.waitForStarted(10000)) << SANDPILE_GUI_EXE;
  ASSERT_TRUE(p.waitForFinished(120000)) << "sandpile-gui did not finish";
  const QString log = QString::fromLocal8Bit(p.readAll());
  ASSERT_EQ(p.exitStatus(), QProcess::NormalExit) << log.toStdString();
  ASSERT_EQ(p.exitCode(), 0) << log.toStdString();
  EXPECT_TRUE(log.contains(QString("after %1 steps").arg(kSteps))) << log.toStdString();
  const QImage image(out);
  ASSERT_FALSE(image.isNull()) << out.toStdString();
  const QString baselinePath = sourcePath("tests/baselines/" + name + ".png");
  const QImage baseline(baselinePath);
  ASSERT_FALSE(baseline.isNull()) << "no baseline " << baselinePath.toStdString() << "; look at " << out.toStdString()
                                  << " and, if it is right, copy it there";
  const ImageComparison c = compareImages(image, baseline, 24, 1);
  if (!c.matches(maxFraction)) {
    const QString diff = outputDir() + "/" + name + ".diff.png";
    if (!c.diff.isNull()) c.diff.save(diff);
    FAIL() << name.toStdString() << ": " << c.summary().toStdString() << " (allowed " << 100 * maxFraction
           << " %); image " << out.toStdString() << ", diff " << diff.toStdString();
  }
  SUCCEED() << c.summary().toStdString();
}

TEST(GuiScreenshots, ViewportAfterFixedSteps) { checkScreenshot("gui_viewport_small", true, 0.01); }

TEST(GuiScreenshots, WholeWindowAfterFixedSteps) { checkScreenshot("gui_window_small", false, 0.03); }

TEST(GuiScreenshots, ImageComparisonFindsADifference) {
  QImage a(64, 64, QImage::Format_RGB32);
  a.fill(qRgb(200, 200, 200));
  QImage b = a;
  EXPECT_TRUE(compareImages(a, b).matches(0.0));
  for (int y = 10; y < 30; ++y)
    for (int x = 10; x < 30; ++x) b.setPixel(x, y, qRgb(20, 40, 200));
  const ImageComparison c = compareImages(b, a);
  EXPECT_FALSE(c.matches(0.01));
  EXPECT_EQ(c.differing, 400);
  EXPECT_EQ(c.diff.pixel(15, 15), qRgb(255, 0, 0));
  // A one-pixel shift of an edge is tolerated.
  QImage s(64, 64, QImage::Format_RGB32);
  s.fill(qRgb(200, 200, 200));
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 32; ++x) s.setPixel(x, y, qRgb(0, 0, 0));
  QImage t(64, 64, QImage::Format_RGB32);
  t.fill(qRgb(200, 200, 200));
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 33; ++x) t.setPixel(x, y, qRgb(0, 0, 0));
  EXPECT_TRUE(compareImages(s, t).matches(0.0));
  EXPECT_FALSE(compareImages(s, QImage(32, 32, QImage::Format_RGB32)).sameSize);
}

}  // namespace
}  // namespace sp::ui::test
