// The GUI's Run dock runs a fill.mode "continuous" scene on
// the CPU and on the GPU backend and shows the pour (inserted of planned, the
// last insertion time, the waits) as RunStats counts it; the preview shows no
// grains at t = 0.
#include <gtest/gtest.h>

#include <QComboBox>
#include <QDir>
#include <QLabel>
#include <QRegularExpression>
#include <QTest>
#include <iostream>
#include <optional>

#include "gui_test_util.h"
#include "ui/avalanche_dock.h"
#include "ui/energy_dock.h"
#include "ui/run_dock.h"
#include "ui/scene_document.h"
#include "ui/simulation.h"

namespace sp::ui::test {
namespace {

/// The Run dock's "Poured" line, read back: "N of M inserted[, last at T s][, K steps waited for room]".
struct Poured {
  int inserted = -1, planned = -1;
  double lastS = -1;  // -1: no "last at" part
  long long waitSteps = 0;
};

std::optional<Poured> parsePoured(const QString& text) {
  static const QRegularExpression re(
      R"(^(\d+) of (\d+) inserted(?:, last at ([0-9.]+) s)?(?:, (\d+) steps waited for room)?$)");
  const QRegularExpressionMatch m = re.match(text);
  if (!m.hasMatch()) return std::nullopt;
  Poured p;
  p.inserted = m.captured(1).toInt();
  p.planned = m.captured(2).toInt();
  if (m.hasCaptured(3)) p.lastS = m.captured(3).toDouble();
  if (m.hasCaptured(4)) p.waitSteps = m.captured(4).toLongLong();
  return p;
}

/// The label says what the backend's RunStats say (RunStatus copies them).
void expectPouredMatches(const QLabel* insertion, const RunStatus& st) {
  const std::optional<Poured> p = parsePoured(insertion->text());
  ASSERT_TRUE(p) << "not a pour line: " << insertion->text().toStdString();
  EXPECT_EQ(p->inserted, st.insertedGrains) << insertion->text().toStdString();
  EXPECT_EQ(p->planned, st.plannedInsertions) << insertion->text().toStdString();
  EXPECT_EQ(p->waitSteps, st.insertionWaitSteps) << insertion->text().toStdString();
  if (st.insertedGrains > 0)
    EXPECT_NEAR(p->lastS, st.lastInsertionTimeS, 0.51e-5) << insertion->text().toStdString();  // printed to 1e-5 s
  else
    EXPECT_EQ(p->lastS, -1) << insertion->text().toStdString();
}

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
  // The pour starts empty (E_p(0) = 0): the Energy panel's potential energy
  // is normalised by its peak, so it rises to 1 instead of lying flat at 0.
  w->energyDock()->redraw();
  const QVector<QPointF> pot = w->energyDock()->potentialPoints();
  ASSERT_GT(pot.size(), 2);
  double peak = 0;
  for (const QPointF& p : pot) peak = std::max(peak, p.y());
  EXPECT_NEAR(peak, 1.0, 1e-12);
  EXPECT_EQ(pot.front().y(), 0.0);  // nothing poured yet at t = 0
}

// The same scene on the GPU backend (Mesa llvmpipe under Xvfb here): it
// pours by the CPU's insertion rule, so the counts at 1 ms and the last
// insertion time are the CPU test's; the Run dock's line follows RunStats.
TEST(GuiContinuous, TheGpuBackendPoursAContinuousSceneAndTheRunDockCountsIt) {
#ifndef SANDPILE_HAVE_GPU
  GTEST_SKIP() << "gpu/ is not part of this build (SANDPILE_HAVE_GPU undefined)";
#else
  auto w = makeWindow(sourcePath("tests/ui/scenes/small_pour.json"));
  ASSERT_TRUE(w);
  ASSERT_EQ(w->document()->scene().fill.mode, FillMode::Continuous);
  auto* regions = w->runDock()->findChild<QLabel*>("regions");
  auto* insertion = w->runDock()->findChild<QLabel*>("insertion");
  ASSERT_TRUE(regions && insertion);
  EXPECT_EQ(insertion->text().toStdString(), "20000 grains/s from the funnel top");
  Simulation* sim = w->simulation();
  w->runDock()->backendChoice()->setCurrentIndex(1);
  if (!w->runDock()->resetRun()) {
    const QString msg = w->runDock()->message()->text();
    if (msg.contains("4.3")) GTEST_SKIP() << "no OpenGL 4.3 compute context here: " << msg.toStdString();
    FAIL() << msg.toStdString();
  }
  EXPECT_EQ(sim->status().backend.toStdString(), "gpu-float");
  std::cout << "[ gpu ] device: " << sim->status().device.toStdString()
            << "\n[ gpu ] context: " << sim->status().glContext.toStdString() << "\n";
  EXPECT_EQ(sim->status().grains, 0);
  EXPECT_EQ(sim->status().plannedInsertions, 40);
  EXPECT_EQ(sim->status().insertedGrains, 0);
  QTRY_COMPARE_WITH_TIMEOUT(insertion->text(), QString("0 of 40 inserted"), 5000);

  sim->stepBlocking(100);  // 1 ms: grains 0..19 due
  QTRY_COMPARE_WITH_TIMEOUT(sim->status().steps, std::int64_t(100), 5000);
  QTRY_VERIFY_WITH_TIMEOUT(insertion->text() != "0 of 40 inserted", 5000);
  {
    const RunStatus& st = sim->status();
    EXPECT_GT(st.insertedGrains, 0);
    EXPECT_NEAR(st.insertedGrains, 20, 1);
    EXPECT_EQ(st.grains, st.insertedGrains);
    EXPECT_EQ(st.spheres, 4 * st.insertedGrains);
    EXPECT_EQ(st.insertionWaitSteps, 0);
    EXPECT_TRUE(insertion->text().contains(" of 40 inserted, last at 0.0009")) << insertion->text().toStdString();
    expectPouredMatches(insertion, st);
    ASSERT_TRUE(sim->snapshot());
    EXPECT_EQ(sim->snapshot()->spherePositionM.size(), size_t(4 * st.insertedGrains));
    QTRY_COMPARE_WITH_TIMEOUT(w->viewport()->sphereCount(), 4 * st.insertedGrains, 5000);
  }
  QTest::qWait(300);  // the panels repainted
  QDir().mkpath(outputDir());
  EXPECT_TRUE(w->windowImage().save(outputDir() + "/gpu_pour_window.png"));

  // Live to the scene's end (5 ms): the rest goes in while the event loop
  // turns; the last grain was due at 1.95 ms.
  QElapsedTimer live;
  live.start();
  sim->start();
  QTRY_VERIFY_WITH_TIMEOUT(!sim->running(), 45000);
  sim->sync();
  QTest::qWait(100);
  std::cout << "[ gpu ] live pour to " << sim->status().timeS << " s in " << double(live.nsecsElapsed()) * 1e-9 << " s\n";
  const RunStatus& st = sim->status();
  EXPECT_EQ(st.steps, 500);
  EXPECT_EQ(st.insertedGrains, 40);
  EXPECT_EQ(st.grains, 40);
  EXPECT_NEAR(st.lastInsertionTimeS, 0.00195, 1e-9);
  QTRY_VERIFY_WITH_TIMEOUT(insertion->text().startsWith("40 of 40 inserted, last at 0.00195"), 5000);
  expectPouredMatches(insertion, st);
  EXPECT_TRUE(regions->text().startsWith("40 total")) << regions->text().toStdString();
#endif
}

// A pile fed from above its apex on a 1.5 mm plate: as grains fall over the
// rim, the Avalanches panel says how many mass-loss events there have been
// so far and the Energy panel marks each one on its E_p line.
TEST(GuiContinuous, APlatePileMarksItsMassLossEventsAsTheyHappen) {
  auto w = makeWindow(sourcePath("tests/ui/scenes/small_plate.json"));
  ASSERT_TRUE(w);
  ASSERT_TRUE(w->document()->scene().plate.bounded());
  ASSERT_TRUE(w->runDock()->ensureReady());
  Simulation* sim = w->simulation();
  QLabel* live = w->avalancheDock()->live();
  w->avalancheDock()->updateLive();
  EXPECT_TRUE(live->isHidden()) << "nothing has fallen yet";
  sim->stepBlocking(70000);  // 0.7 s: the plate is covered and grains go over its rim
  QTest::qWait(50);
  const LiveMassLoss loss = liveMassLoss(sim->samples());
  ASSERT_TRUE(loss.plate) << "no grain fell over the rim in 0.7 s";
  ASSERT_GE(loss.eventStarts.size(), 1u);
  w->avalancheDock()->updateLive();
  EXPECT_FALSE(live->isHidden());
  EXPECT_TRUE(live->text().startsWith(QString("Mass lost over the plate's rim: %1 events").arg(loss.eventStarts.size())))
      << live->text().toStdString();
  w->energyDock()->redraw();
  EXPECT_EQ(w->energyDock()->massLossMarks(), int(loss.eventStarts.size()));
}

}  // namespace
}  // namespace sp::ui::test
