// The GPU backend in the GUI: the Run panel's GPU choice runs the compute
// kernels in a Qt OpenGL context shared with the viewport's (made in the
// solver thread on an offscreen surface), or, where that context cannot do
// OpenGL 4.3 compute, in the headless EGL context, and says which. Skipped
// only when no OpenGL 4.3 context exists at all.
#include <gtest/gtest.h>

#include <QComboBox>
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

  sim->stepBlocking(300);
  EXPECT_EQ(sim->status().steps, 300);
  EXPECT_NEAR(sim->status().timeS, 300 * dt, 1e-9);
  ASSERT_TRUE(sim->snapshot());
  EXPECT_GT(maxDisplacement(before, *sim->snapshot()), 1e-6) << "no grain moved in 300 GPU steps";
  EXPECT_EQ(w->viewport()->sphereCount(), int(before.spherePositionM.size()));

  // Live: the worker steps while the GUI's event loop turns; the viewport still renders.
  sim->start();
  QTRY_VERIFY_WITH_TIMEOUT(sim->status().steps > 600, 60000);
  sim->pause();
  sim->sync();
  const auto steps = sim->status().steps;
  EXPECT_NEAR(sim->status().timeS, double(steps) * dt, 1e-9);
  EXPECT_FALSE(w->viewportImage().isNull());
  EXPECT_GT(sim->samples().size(), 1u);
#endif
}

}  // namespace
}  // namespace sp::ui::test
