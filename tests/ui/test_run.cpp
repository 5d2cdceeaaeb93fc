// Run control and export: start / pause / step change the simulated time as
// expected (the solver runs in its worker thread); export writes a VTU/PVD
// series that VTK's reader opens, and the replay panel reads it back.
#include <gtest/gtest.h>

#include <QDir>
#include <QDoubleSpinBox>
#include <QTableWidget>
#include <QFile>
#include <QLabel>
#include <QSlider>
#include <QPushButton>
#include <QSpinBox>
#include <QTemporaryDir>
#include <QTest>
#include <cmath>

#include <vtkPointData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridReader.h>

#include "gui_test_util.h"
#include "ui/energy_dock.h"
#include "ui/funnel_dock.h"
#include "ui/layers_dock.h"
#include "ui/replay_dock.h"
#include "ui/run_dock.h"
#include "ui/scene_document.h"
#include "ui/simulation.h"
#include "ui/spectra_dock.h"

namespace sp::ui::test {
namespace {

TEST(GuiRun, StartPauseAndStepChangeTheSimulatedTime) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  // Long enough that the run cannot end before the pause below: the small
  // scene's 0.05 s (5,000 steps) once ran out between two polls of the wait.
  Scene longer = w->document()->scene();
  longer.integration.durationS = 5.0;
  ASSERT_TRUE(w->document()->trySet(longer).empty());
  Simulation* sim = w->simulation();
  auto* step = w->runDock()->findChild<QPushButton*>("step");
  auto* start = w->runDock()->findChild<QPushButton*>("start");
  auto* pause = w->runDock()->findChild<QPushButton*>("pause");
  ASSERT_TRUE(step && start && pause);
  const double dt = w->document()->model().stepS;
  ASSERT_GT(dt, 0);

  QTest::mouseClick(step, Qt::LeftButton);  // builds the backend, then one step
  sim->sync();
  ASSERT_TRUE(sim->ready()) << w->runDock()->message()->text().toStdString();
  EXPECT_EQ(sim->status().steps, 1);
  EXPECT_NEAR(sim->status().timeS, dt, 1e-12 * dt);
  w->runDock()->stepCount()->setValue(25);
  QTest::mouseClick(step, Qt::LeftButton);
  sim->sync();
  EXPECT_EQ(sim->status().steps, 26);
  EXPECT_NEAR(sim->status().timeS, 26 * dt, 1e-9 * dt);

  QTest::mouseClick(start, Qt::LeftButton);
  EXPECT_TRUE(sim->running());
  EXPECT_FALSE(start->isEnabled());
  // The UI stays responsive while the worker steps: the event loop turns and time advances.
  QTRY_VERIFY_WITH_TIMEOUT(sim->status().steps > 200, 20000);
  QTest::mouseClick(pause, Qt::LeftButton);
  EXPECT_FALSE(sim->running());
  sim->sync();
  QTest::qWait(100);
  const auto paused = sim->status().steps;
  const double tPaused = sim->status().timeS;
  EXPECT_NEAR(tPaused, double(paused) * dt, 1e-9 * tPaused);
  QTest::qWait(400);
  sim->sync();
  EXPECT_EQ(sim->status().steps, paused) << "time advanced while paused";
  // Samples arrive for the energy plot at the sample interval.
  EXPECT_GE(sim->samples().size(), size_t(paused / std::llround(w->document()->scene().integration.sampleIntervalS / dt)));
  w->energyDock()->redraw();
  EXPECT_EQ(w->energyDock()->pointCount(), int(sim->samples().size()));
  // A single step after the pause.
  w->runDock()->stepCount()->setValue(1);
  QTest::mouseClick(step, Qt::LeftButton);
  sim->sync();
  EXPECT_EQ(sim->status().steps, paused + 1);
  EXPECT_NEAR(sim->status().timeS, tPaused + dt, 1e-9 * tPaused);
  // Reset goes back to t = 0.
  ASSERT_TRUE(w->runDock()->resetRun());
  EXPECT_EQ(sim->status().steps, 0);
  EXPECT_EQ(sim->status().timeS, 0.0);
  EXPECT_EQ(sim->samples().size(), 1u);
}

TEST(GuiRun, EditingTheSceneDuringARunKeepsItUntilReset) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  Simulation* sim = w->simulation();
  auto* step = w->runDock()->findChild<QPushButton*>("step");
  ASSERT_TRUE(step);
  w->runDock()->stepCount()->setValue(10);
  QTest::mouseClick(step, Qt::LeftButton);
  sim->sync();
  ASSERT_EQ(sim->status().steps, 10);
  const int spheres = w->viewport()->sphereCount();
  Scene s = w->document()->scene();
  s.fill.layers.front().grainCount += 20;
  ASSERT_TRUE(w->document()->trySet(s).empty());
  EXPECT_EQ(w->viewport()->sphereCount(), spheres) << "the live run stays in the viewport";
  QTest::mouseClick(step, Qt::LeftButton);  // goes on with the current run
  sim->sync();
  EXPECT_EQ(sim->status().steps, 20);
  EXPECT_TRUE(w->runDock()->message()->text().contains("Reset")) << w->runDock()->message()->text().toStdString();
  ASSERT_TRUE(w->runDock()->resetRun());  // the edited scene: 20 grains more
  EXPECT_EQ(sim->status().steps, 0);
  EXPECT_EQ(sim->status().grains, int(w->document()->grains().size()));
  EXPECT_EQ(w->viewport()->sphereCount(), spheres + 4 * 20);
}

TEST(GuiRun, ExportWritesASeriesThatVtkReads) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  ASSERT_TRUE(w->runDock()->ensureReady());
  w->simulation()->stepBlocking(600);  // 6 ms: frames every 2 ms
  QTemporaryDir tmp;
  ASSERT_TRUE(tmp.isValid());
  const QString dir = tmp.filePath("export");
  ASSERT_EQ(w->exportRun(dir).toStdString(), "");
  for (const char* f : {"scene.json", "run.json", "energy.csv", "sandpile.pvd", "funnel.vtp", "final_grains.csv"})
    EXPECT_TRUE(QFile::exists(dir + "/" + f)) << f;
  const QStringList frames = QDir(dir + "/frames").entryList({"frame_*.vtu"}, QDir::Files, QDir::Name);
  ASSERT_GE(frames.size(), 3);
  for (const QString& f : {frames.front(), frames.back()}) {
    auto reader = vtkSmartPointer<vtkXMLUnstructuredGridReader>::New();
    const QByteArray path = (dir + "/frames/" + f).toUtf8();
    ASSERT_TRUE(reader->CanReadFile(path.constData())) << path.constData();
    reader->SetFileName(path.constData());
    reader->Update();
    vtkUnstructuredGrid* g = reader->GetOutput();
    EXPECT_EQ(g->GetNumberOfPoints(), w->simulation()->status().spheres);
    for (const char* a : {"radius", "color", "velocity", "layer", "region"})
      EXPECT_TRUE(g->GetPointData()->GetArray(a)) << a;
  }
  // Export refuses a non-empty folder unless forced.
  EXPECT_NE(w->exportRun(dir).toStdString(), "");
  EXPECT_EQ(w->exportRun(dir, true).toStdString(), "");
  // Replay the exported folder with the time slider.
  ASSERT_EQ(w->openRunFolder(dir).toStdString(), "");
  EXPECT_EQ(w->replayDock()->frameCount(), frames.size());
  EXPECT_EQ(w->energyDock()->pointCount(), int(w->simulation()->samples().size())) << "the energy plot shows the folder's energy.csv";
  w->replayDock()->slider()->setValue(w->replayDock()->frameCount() - 1);
  EXPECT_EQ(w->viewport()->sphereCount(), w->simulation()->status().spheres);
  // A folder that is not a run is an error naming the file, not a crash.
  EXPECT_TRUE(w->openRunFolder(tmp.path()).contains("sandpile.pvd"));
}

TEST(GuiRun, OpeningARunFolderLoadsItsSceneIntoThePanels) {
  // A run of the small test scene (3 layers of 100 grains, 1.5 mm outlet) ...
  QTemporaryDir tmp;
  ASSERT_TRUE(tmp.isValid());
  const QString dir = tmp.filePath("small-run");
  Scene runScene;
  {
    auto w = makeWindow();
    ASSERT_TRUE(w);
    ASSERT_TRUE(w->runDock()->ensureReady());
    w->simulation()->stepBlocking(200);
    ASSERT_EQ(w->exportRun(dir).toStdString(), "");
    runScene = w->document()->scene();
  }
  // ... opened in a window that has the default scene (5000 grains, 2.5 mm outlet).
  auto w = makeWindow(QString());
  ASSERT_TRUE(w);
  auto* outlet = w->funnelDock()->findChild<QDoubleSpinBox*>("outletRadius");
  ASSERT_TRUE(outlet);
  ASSERT_GT(std::abs(outlet->value() - runScene.funnel.outletRadiusM * 1e3), 0.1) << "the scenes must differ";
  ASSERT_NE(w->document()->scene().name, runScene.name);
  ASSERT_EQ(w->openRunFolder(dir).toStdString(), "");
  EXPECT_EQ(w->document()->scene().name, runScene.name);
  EXPECT_NEAR(outlet->value(), runScene.funnel.outletRadiusM * 1e3, 1e-9) << "Funnel panel: the run's outlet radius";
  auto* table = w->layersDock()->findChild<QTableWidget*>();
  ASSERT_TRUE(table);
  ASSERT_EQ(table->rowCount(), int(runScene.fill.layers.size()));
  EXPECT_EQ(table->item(0, 0)->text().toStdString(), runScene.fill.layers[0].name) << "Layers panel: the run's layers";
  EXPECT_EQ(w->document()->grains().size(), size_t(300));
  EXPECT_TRUE(w->document()->fileName().isEmpty() || !w->document()->fileName().startsWith(dir))
      << "Save must not default to the run folder's scene.json";
  // The viewport keeps the replayed frame; Reset runs the replayed scene again.
  EXPECT_EQ(w->viewport()->sphereCount(), 1200);
  QTest::qWait(200);
  QDir().mkpath(outputDir());
  EXPECT_TRUE(w->windowImage().save(outputDir() + "/replay_scene_window.png"));
  ASSERT_TRUE(w->runDock()->resetRun());
  EXPECT_EQ(w->simulation()->status().grains, 300);
}

TEST(GuiRun, SpectraOfTheRun) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  ASSERT_TRUE(w->runDock()->ensureReady());
  w->simulation()->stepBlocking(20);
  EXPECT_FALSE(w->spectraDock()->compute());  // too few samples: says so
  EXPECT_FALSE(w->spectraDock()->result()->text().isEmpty());
#ifdef SANDPILE_HAVE_ANALYSIS
  w->simulation()->stepBlocking(1400);  // 140 samples at 100 us
  const bool ok = w->spectraDock()->compute();
  EXPECT_TRUE(ok || w->spectraDock()->result()->text().contains("No spectrum")) << w->spectraDock()->result()->text().toStdString();
#endif
}

TEST(GuiRun, BadFilesAreErrorsNotCrashes) {
  auto w = makeWindow();
  ASSERT_TRUE(w);
  QTemporaryDir tmp;
  const QString bad = tmp.filePath("bad.json");
  QFile f(bad);
  ASSERT_TRUE(f.open(QIODevice::WriteOnly));
  f.write("{\"funnel\": {\"outlet_radius_m\": -1}");
  f.close();
  const std::string name = w->document()->scene().name;
  EXPECT_NE(w->openScene(bad).toStdString(), "");
  EXPECT_NE(w->openScene(tmp.filePath("missing.json")).toStdString(), "");
  EXPECT_EQ(w->document()->scene().name, name);
  // Save and reopen round trip.
  const QString good = tmp.filePath("saved.json");
  ASSERT_EQ(w->saveScene(good).toStdString(), "");
  EXPECT_EQ(w->openScene(good).toStdString(), "");
}

}  // namespace
}  // namespace sp::ui::test
