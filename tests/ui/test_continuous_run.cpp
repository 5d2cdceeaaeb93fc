// Issue 12 item 1: the GUI's Run dock runs a fill.mode "continuous" scene on
// the CPU and shows the pour (inserted of planned, the last insertion time);
// the preview shows no grains at t = 0; the GPU backend refuses the scene.
#include <gtest/gtest.h>

#include <QComboBox>
#include <QLabel>
#include <QTest>

#include "gui_test_util.h"
#include "ui/run_dock.h"
#include "ui/scene_document.h"
#include "ui/simulation.h"

namespace sp::ui::test {
namespace {

TEST(GuiContinuous, RunDockShowsThePourAsItGoesIn) {
  auto w = makeWindow(sourcePath("tests/ui/scenes/small_pour.json"));
  ASSERT_TRUE(w);
  ASSERT_EQ(w->document()->scene().fill.mode, FillMode::Continuous);
  auto* regions = w->runDock()->findChild<QLabel*>("regions");
  auto* insertion = w->runDock()->findChild<QLabel*>("insertion");
  ASSERT_TRUE(regions && insertion);
  EXPECT_TRUE(regions->text().contains("none at t = 0: 40 to pour")) << regions->text().toStdString();
  EXPECT_TRUE(insertion->text().contains("20000 grains/s")) << insertion->text().toStdString();
  ASSERT_TRUE(w->runDock()->ensureReady());
  Simulation* sim = w->simulation();
  EXPECT_EQ(sim->status().grains, 0);
  sim->stepBlocking(100);  // 1 ms: grains 0..19 due
  QTest::qWait(50);
  EXPECT_NEAR(sim->status().insertedGrains, 20, 1);
  EXPECT_EQ(sim->status().plannedInsertions, 40);
  EXPECT_EQ(sim->status().grains, sim->status().insertedGrains);
  QTRY_VERIFY_WITH_TIMEOUT(insertion->text().contains(" of 40 inserted, last at 0.0009"), 5000);
  sim->stepBlocking(200);  // 3 ms: all in (the last due at 1.95 ms)
  QTRY_VERIFY_WITH_TIMEOUT(insertion->text().startsWith("40 of 40 inserted, last at 0.00195"), 5000);
  EXPECT_TRUE(regions->text().startsWith("40 total")) << regions->text().toStdString();
}

TEST(GuiContinuous, TheGpuBackendRefusesAContinuousScene) {
  auto w = makeWindow(sourcePath("tests/ui/scenes/small_pour.json"));
  ASSERT_TRUE(w);
  QComboBox* backend = w->runDock()->backendChoice();
  if (!backend->model()->index(1, 0).flags().testFlag(Qt::ItemIsEnabled)) GTEST_SKIP() << "no GPU backend in this build";
  backend->setCurrentIndex(1);
  EXPECT_FALSE(w->runDock()->ensureReady());
  auto* message = w->runDock()->findChild<QLabel*>("runMessage");
  ASSERT_TRUE(message);
  EXPECT_TRUE(message->text().contains("the GPU backend does not insert grains yet")) << message->text().toStdString();
}

}  // namespace
}  // namespace sp::ui::test
