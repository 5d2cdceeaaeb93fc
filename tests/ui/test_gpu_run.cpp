// The GPU backend in the GUI: the Run panel's GPU choice runs the compute
// kernels in a Qt OpenGL context shared with the viewport's (made in the
// solver thread on an offscreen surface), or, where that context cannot do
// OpenGL 4.3 compute, in the headless EGL context, and says which. Skipped
// only when no OpenGL 4.3 context exists at all.
#include <gtest/gtest.h>

#include <QComboBox>
#include <QDir>
#include <QElapsedTimer>
#include <QLabel>
#include <QTest>
#include <algorithm>
#include <cmath>
#include <iostream>

#include "gui_test_util.h"
#include "ui/run_dock.h"
#include "ui/scene_document.h"
#include "ui/simulation.h"

namespace sp::ui::test {
namespace {

double maxDisplacement(const Snapshot& a, const Snapshot& b) {
  double m = 0;
  for (size_t i = 0; i < std::min(a.spherePositionM.size(), b.spherePositionM.size()); ++i) {
    const Vec3d d = a.spherePositionM[i] - b.spherePositionM[i];
    m = std::max(m, std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z));
  }
  return m;
}

TEST(GuiGpu, GpuBackendRunsInTheGuiAndMovesGrains) {
#ifndef SANDPILE_HAVE_GPU
  GTEST_SKIP() << "gpu/ is not part of this build (SANDPILE_HAVE_GPU undefined)";
#else
  auto w = makeWindow();
  ASSERT_TRUE(w);
  Simulation* sim = w->simulation();
  ASSERT_TRUE(sim->shareContext()) << "the viewport's GL context did not reach the simulation";
  w->runDock()->backendChoice()->setCurrentIndex(1);
  if (!w->runDock()->resetRun()) {
    const QString msg = w->runDock()->message()->text();
    if (msg.contains("4.3")) GTEST_SKIP() << "no OpenGL 4.3 compute context here: " << msg.toStdString();
    FAIL() << msg.toStdString();
  }
  const RunStatus& st = sim->status();
  EXPECT_EQ(st.backend.toStdString(), "gpu-float");
  std::cout << "[ gpu ] device: " << st.device.toStdString() << "\n[ gpu ] context: " << st.glContext.toStdString() << "\n";
  ASSERT_FALSE(st.glContext.isEmpty());
  if (st.sharedGlContext) {
    EXPECT_TRUE(st.glContext.contains("shared with the viewport")) << st.glContext.toStdString();
  } else {
    // The fallback says so, in the Run panel too.
    EXPECT_TRUE(st.glContext.contains("headless EGL")) << st.glContext.toStdString();
    EXPECT_TRUE(w->runDock()->message()->text().contains("headless EGL")) << w->runDock()->message()->text().toStdString();
  }
  EXPECT_EQ(w->runDock()->glContextLabel()->text(), st.glContext);
  ASSERT_TRUE(sim->snapshot());
  const Snapshot before = *sim->snapshot();
  const double dt = w->document()->model().stepS;

  QElapsedTimer timer;
  timer.start();
  sim->stepBlocking(300);
  const double wall = double(timer.nsecsElapsed()) * 1e-9;
  std::cout << "[ gpu ] 300 steps of " << before.spherePositionM.size() << " spheres in " << wall << " s: "
            << 300.0 * double(before.spherePositionM.size()) / wall << " sphere-steps/s\n";
  EXPECT_EQ(sim->status().steps, 300);
  EXPECT_NEAR(sim->status().timeS, 300 * dt, 1e-9);
  ASSERT_TRUE(sim->snapshot());
  EXPECT_GT(maxDisplacement(before, *sim->snapshot()), 1e-6) << "no grain moved in 300 GPU steps";
  EXPECT_EQ(w->viewport()->sphereCount(), int(before.spherePositionM.size()));

  // Live: the worker steps while the GUI's event loop turns; the viewport
  // still renders; snapshots come at display rate at most (every 40 ms, and
  // only after the last one was taken).
  int snapshots = 0;
  QObject::connect(sim, &Simulation::snapshotChanged, w.get(), [&] { ++snapshots; });
  QElapsedTimer live;
  live.start();
  sim->start();
  QTRY_VERIFY_WITH_TIMEOUT(sim->status().steps > 1500, 60000);
  const double liveS = double(live.nsecsElapsed()) * 1e-9;
  sim->pause();
  std::cout << "[ gpu ] live: " << snapshots << " snapshots in " << liveS << " s\n";
  EXPECT_GE(snapshots, 1);
  EXPECT_LE(double(snapshots), liveS / 0.040 + 2) << "more snapshots than the display rate";
  sim->sync();
  const auto steps = sim->status().steps;
  EXPECT_NEAR(sim->status().timeS, double(steps) * dt, 1e-9);
  EXPECT_FALSE(w->viewportImage().isNull());
  EXPECT_GT(sim->samples().size(), 1u);
  QTest::qWait(300);  // the last snapshot drawn, the panels repainted
  QDir().mkpath(outputDir());
  EXPECT_TRUE(w->windowImage().save(outputDir() + "/gpu_run_window.png"));
#endif
}

TEST(GuiGpu, WithoutTheViewportContextTheHeadlessFallbackSaysSo) {
#ifndef SANDPILE_HAVE_GPU
  GTEST_SKIP() << "gpu/ is not part of this build (SANDPILE_HAVE_GPU undefined)";
#else
  auto w = makeWindow();
  ASSERT_TRUE(w);
  w->simulation()->setShareContext(nullptr);  // as if no shared context could be had
  w->runDock()->backendChoice()->setCurrentIndex(1);
  if (!w->runDock()->resetRun()) {
    const QString msg = w->runDock()->message()->text();
    if (msg.contains("4.3")) GTEST_SKIP() << "no OpenGL 4.3 compute context here: " << msg.toStdString();
    FAIL() << msg.toStdString();
  }
  const RunStatus& st = w->simulation()->status();
  EXPECT_FALSE(st.sharedGlContext);
  EXPECT_TRUE(st.glContext.startsWith("headless EGL")) << st.glContext.toStdString();
  EXPECT_TRUE(w->runDock()->message()->text().contains("headless EGL")) << w->runDock()->message()->text().toStdString();
  EXPECT_EQ(w->runDock()->glContextLabel()->text(), st.glContext);
  const double dt = w->document()->model().stepS;
  w->simulation()->stepBlocking(50);
  EXPECT_EQ(w->simulation()->status().steps, 50);
  EXPECT_NEAR(w->simulation()->status().timeS, 50 * dt, 1e-9);
#endif
}

}  // namespace
}  // namespace sp::ui::test
