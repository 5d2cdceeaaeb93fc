// The GUI's live run counts scene time steps (integration.
// time_step_s) like the CLI, so a scene under the `substep` policy runs its
// duration, with the CLI's samples and frames, not substeps times as long.
#include <gtest/gtest.h>

#include <QDir>
#include <QElapsedTimer>
#include <QFile>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QTest>
#include <cstdio>

#ifdef SANDPILE_EXE
#include "../app/cli_runner.h"
#endif
#include "gui_test_util.h"
#include "ui/run_dock.h"
#include "ui/scene_document.h"
#include "ui/simulation.h"

namespace sp::ui::test {
namespace {

QByteArray readAll(const QString& path) {
  QFile f(path);
  return f.open(QIODevice::ReadOnly) ? f.readAll() : QByteArray();
}

int frameCount(const QString& runDir) {
  return int(QDir(runDir + "/frames").entryList({"frame_*.vtu"}, QDir::Files).size());
}

TEST(GuiRun, SubstepSceneRunsItsDurationWithTheCliSamplesAndFrames) {
  const QString scenePath = sourcePath("tests/ui/scenes/small_funnel_substep.json");
  auto w = makeWindow(scenePath);
  ASSERT_TRUE(w);
  ASSERT_GT(w->document()->model().substeps, 1) << "the scene must be sub-stepped for this test";
  const Integration in = w->document()->scene().integration;
  Simulation* sim = w->simulation();
  ASSERT_TRUE(w->runDock()->ensureReady());
  QSignalSpy stopped(sim, &Simulation::stopped);
  QElapsedTimer wall;
  wall.start();
  sim->start();
  QTRY_VERIFY_WITH_TIMEOUT(stopped.count() > 0, 120000);
  std::printf("[ gui ] substep scene (%d x %.3g s): %.4f s simulated in %.2f s wall\n", w->document()->model().substeps,
              w->document()->model().stepS, sim->status().timeS, double(wall.elapsed()) / 1000);
  EXPECT_TRUE(stopped.first().at(0).toString().contains("duration")) << stopped.first().at(0).toString().toStdString();
  EXPECT_FALSE(sim->running());
  EXPECT_TRUE(sim->status().finished);
  EXPECT_NEAR(sim->status().timeS, in.durationS, 1e-9 * in.durationS) << "the run's simulated time is its duration";
  EXPECT_EQ(sim->status().steps, std::llround(in.durationS / in.timeStepS)) << "steps count scene time steps";
  // Step after the end goes no further and says why.
  stopped.clear();
  sim->stepBlocking(10);
  EXPECT_EQ(sim->status().steps, std::llround(in.durationS / in.timeStepS)) << "Step never goes past the duration";
  ASSERT_EQ(stopped.count(), 1);
  EXPECT_TRUE(stopped.first().at(0).toString().contains("duration"));

#ifdef SANDPILE_EXE
  // The CLI on the same scene, and the GUI's run exported: the same energy
  // rows (same backend, same thread-independent CPU results) and frames.
  QTemporaryDir tmp;
  ASSERT_TRUE(tmp.isValid());
  const QString cliDir = tmp.filePath("cli"), guiDir = tmp.filePath("gui");
  const sp::test::Result cli = sp::test::run("run " + scenePath.toStdString() + " --quiet --threads 2 -o " + cliDir.toStdString());
  ASSERT_EQ(cli.code, 0) << cli.output;
  ASSERT_EQ(w->exportRun(guiDir).toStdString(), "");
  const QList<QByteArray> cliRows = readAll(cliDir + "/energy.csv").trimmed().split('\n');
  const QList<QByteArray> guiRows = readAll(guiDir + "/energy.csv").trimmed().split('\n');
  ASSERT_GT(cliRows.size(), 2);
  EXPECT_EQ(int(sim->samples().size()), int(cliRows.size()) - 1) << "samples (energy.csv rows less the header)";
  EXPECT_EQ(guiRows.size(), cliRows.size());
  EXPECT_EQ(guiRows.back().toStdString(), cliRows.back().toStdString()) << "the last energy row";
  EXPECT_EQ(frameCount(guiDir), frameCount(cliDir));
  EXPECT_GT(frameCount(cliDir), 2);
#endif
}

}  // namespace
}  // namespace sp::ui::test
