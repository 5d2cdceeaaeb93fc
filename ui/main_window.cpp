#include "ui/main_window.h"

#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QCloseEvent>
#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QMenuBar>
#include <QMessageBox>
#include <QSettings>
#include <QStatusBar>
#include <cstdio>

#include <vtkPolyData.h>

#include "io/funnel_mesh.h"
#include "ui/avalanche_dock.h"
#include "ui/energy_dock.h"
#include "ui/funnel_dock.h"
#include "ui/grain_data.h"
#include "ui/layers_dock.h"
#include "ui/materials_dock.h"
#include "ui/replay_dock.h"
#include "ui/run_dock.h"
#include "ui/scene_document.h"
#include "ui/simulation.h"
#include "ui/spectra_dock.h"
#include "ui/viewport.h"

namespace sp::ui {

MainWindow::MainWindow(const MainWindowOptions& options, QWidget* parent) : QMainWindow(parent), options_(options) {
  setWindowTitle("Sandpile");
  setObjectName("sandpileMainWindow");
  doc_ = new SceneDocument(this);
  sim_ = new Simulation(this);
  viewport_ = new Viewport;
  viewport_->setObjectName("viewport");
  setCentralWidget(viewport_);

  funnel_ = new FunnelDock(doc_, this);
  layers_ = new LayersDock(doc_, this);
  materials_ = new MaterialsDock(doc_, this);
  run_ = new RunDock(doc_, sim_, this);
  energy_ = new EnergyDock(sim_, this);
  spectra_ = new SpectraDock(sim_, this);
  avalanches_ = new AvalancheDock(sim_, this);
  replay_ = new ReplayDock(this);
  setDockOptions(QMainWindow::AnimatedDocks | QMainWindow::AllowTabbedDocks | QMainWindow::AllowNestedDocks);
  restoreDefaultLayout();
  defaultState_ = saveState();

  buildMenus();
  statusBar()->showMessage("Ready. Left drag rotates, middle (or shift + left) pans, wheel or right drag zooms, R resets the view.");

  connect(doc_, &SceneDocument::changed, this, &MainWindow::onSceneChanged);
  connect(sim_, &Simulation::snapshotChanged, this, &MainWindow::showSnapshot);
  connect(sim_, &Simulation::runningChanged, viewport_, &Viewport::setLive);
  connect(viewport_, &Viewport::glReady, run_, &RunDock::setRenderer);
  connect(viewport_, &Viewport::glReady, this, [this] { sim_->setShareContext(viewport_->context()); });
  connect(run_, &RunDock::error, this, &MainWindow::showError);
  connect(replay_, &ReplayDock::error, this, &MainWindow::showError);
  connect(replay_, &ReplayDock::geometryReady, this, [this](const io::TriangleMesh& m) { viewport_->setSceneGeometry(m); });
  connect(replay_, &ReplayDock::frameReady, this, [this](vtkSmartPointer<vtkPolyData> g, double t) {
    if (!replaying_) {
      replaying_ = true;
      if (sim_->running()) run_->pause();
    }
    viewport_->setGrains(g);
    statusBar()->showMessage(QString("Replay: t = %1 s").arg(t, 0, 'f', 4));
  });
  connect(replay_, &ReplayDock::energyReady, this, [this](const std::vector<EnergySample>& e) {
    energy_->setReplay(e);
    spectra_->setReplay(e);
    avalanches_->setReplay(e, replay_->landingEnergyJ());
  });
  connect(replay_, &ReplayDock::liveRequested, this, [this] {
    replaying_ = false;
    energy_->setReplay({});
    spectra_->setReplay({});
    avalanches_->setReplay({});
    viewport_->setSceneGeometry(io::sceneGeometryMesh(doc_->scene()));
    if (sim_->snapshot() && !run_->stale()) showSnapshot();
    else showPreview();
  });

  viewport_->setSceneGeometry(io::sceneGeometryMesh(doc_->scene()));
  showPreview();
  resize(1500, 950);
  if (options_.restoreLayout) {
    QSettings settings;
    restoreGeometry(settings.value("mainWindow/geometry").toByteArray());
    restoreState(settings.value("mainWindow/state").toByteArray());
  }
}

MainWindow::~MainWindow() { sim_->pause(); }

void MainWindow::restoreDefaultLayout() {
  for (QDockWidget* d : std::initializer_list<QDockWidget*>{funnel_, layers_, materials_, run_, energy_, spectra_, avalanches_, replay_}) {
    d->setFloating(false);
    d->show();
  }
  addDockWidget(Qt::LeftDockWidgetArea, funnel_);
  addDockWidget(Qt::LeftDockWidgetArea, layers_);
  addDockWidget(Qt::LeftDockWidgetArea, materials_);
  tabifyDockWidget(funnel_, materials_);
  addDockWidget(Qt::RightDockWidgetArea, run_);
  addDockWidget(Qt::RightDockWidgetArea, replay_);
  addDockWidget(Qt::BottomDockWidgetArea, energy_);
  addDockWidget(Qt::BottomDockWidgetArea, spectra_);
  splitDockWidget(energy_, spectra_, Qt::Horizontal);
  tabifyDockWidget(spectra_, avalanches_);
  spectra_->raise();
  funnel_->raise();
  resizeDocks({funnel_, run_}, {360, 340}, Qt::Horizontal);
  resizeDocks({energy_}, {260}, Qt::Vertical);
}

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu("&File");
  file->addAction("&Open scene…", QKeySequence::Open, this, [this] {
    const QString p = QFileDialog::getOpenFileName(this, "Open scene", {}, "Scene (*.json);;All files (*)");
    if (!p.isEmpty()) openScene(p);
  });
  file->addAction("&Save scene as…", QKeySequence::SaveAs, this, [this] {
    const QString p = QFileDialog::getSaveFileName(this, "Save scene", doc_->fileName(), "Scene (*.json)");
    if (!p.isEmpty()) saveScene(p);
  });
  file->addSeparator();
  file->addAction("&Export run as VTU/PVD…", this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, "Export the run into a folder");
    if (d.isEmpty()) return;
    const bool nonEmpty = !QDir(d).isEmpty();
    if (nonEmpty && QMessageBox::question(this, "Export run",
                                          QString("%1 is not empty. Replace the run files in it (scene.json, run.json, "
                                                  "energy.csv, sandpile.pvd, frames/, funnel.vtp)?")
                                              .arg(d)) != QMessageBox::Yes)
      return;
    exportRun(d, nonEmpty);
  });
  file->addAction("Open &run folder…", this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, "Open a run folder");
    if (!d.isEmpty()) openRunFolder(d);
  });
  file->addSeparator();
  file->addAction("Save &viewport screenshot…", this, [this] {
    const QString p = QFileDialog::getSaveFileName(this, "Save viewport screenshot", "sandpile.png", "PNG (*.png)");
    if (!p.isEmpty() && !viewportImage().save(p)) showError("Cannot save the screenshot", p + ": cannot write the PNG");
  });
  file->addAction("Save &window screenshot…", this, [this] {
    const QString p = QFileDialog::getSaveFileName(this, "Save window screenshot", "sandpile-window.png", "PNG (*.png)");
    if (!p.isEmpty() && !windowImage().save(p)) showError("Cannot save the screenshot", p + ": cannot write the PNG");
  });
  file->addSeparator();
  file->addAction("&Quit", QKeySequence::Quit, this, &QWidget::close);

  QMenu* view = menuBar()->addMenu("&View");
  auto* group = new QActionGroup(this);
  const std::pair<const char*, ColourBy> modes[] = {
      {"Colour by &layer", ColourBy::Layer}, {"Colour by &speed", ColourBy::Speed}, {"Colour by &region", ColourBy::Region}};
  for (const auto& [text, mode] : modes) {
    QAction* a = view->addAction(text);
    a->setCheckable(true);
    a->setChecked(mode == ColourBy::Layer);
    group->addAction(a);
    const ColourBy m = mode;
    connect(a, &QAction::triggered, this, [this, m] { viewport_->setColourBy(m); });
  }
  view->addSeparator();
  view->addAction("Reset &camera", QKeySequence("R"), this, [this] { viewport_->resetCamera(); });
  view->addSeparator();
  for (QDockWidget* d : std::initializer_list<QDockWidget*>{funnel_, layers_, materials_, run_, energy_, spectra_, avalanches_, replay_})
    view->addAction(d->toggleViewAction());
  view->addAction("Restore default &layout", this, [this] { restoreState(defaultState_); });

  QMenu* run = menuBar()->addMenu("&Run");
  run->addAction("&Start", QKeySequence("F5"), run_, &RunDock::start);
  run->addAction("&Pause", QKeySequence("F6"), run_, &RunDock::pause);
  run->addAction("S&tep", QKeySequence("F7"), run_, &RunDock::stepOnce);
  run->addAction("&Reset", QKeySequence("F8"), this, [this] { run_->resetRun(); });

  QMenu* help = menuBar()->addMenu("&Help");
  help->addAction("&About", this, [this] {
    QMessageBox::about(this, "About Sandpile",
                       QString("Sandpile %1: DEM sand-pile simulator.\nViewport: %2").arg(SANDPILE_GUI_VERSION, viewport_->glRenderer()));
  });
}

void MainWindow::showError(const QString& title, const QString& message) {
  std::fprintf(stderr, "sandpile-gui: %s: %s\n", qPrintable(title), qPrintable(message));
  statusBar()->showMessage(title + ": " + message);
  if (options_.errorDialogs) QMessageBox::critical(this, title, message);
}

QString MainWindow::openScene(const QString& path) {
  const QString err = doc_->load(path);
  if (!err.isEmpty()) {
    showError("Cannot open the scene", path + ":\n" + err);
    return err;
  }
  cameraSet_ = false;
  setWindowTitle(QString("Sandpile – %1").arg(QFileInfo(path).fileName()));
  statusBar()->showMessage("Opened " + path);
  return {};
}

QString MainWindow::saveScene(const QString& path) {
  const QString err = doc_->save(path);
  if (!err.isEmpty()) showError("Cannot save the scene", err);
  else statusBar()->showMessage("Saved " + path);
  return err;
}

QString MainWindow::exportRun(const QString& dir, bool force) {
  // The run so far (even if the scene was edited since); a fresh one at t = 0 if none was made.
  if (!sim_->ready() && !run_->ensureReady()) return "the run cannot be set up";
  const QString err = sim_->exportRun(dir, force);
  if (!err.isEmpty()) showError("Cannot export the run", err);
  else statusBar()->showMessage("Exported the run to " + dir);
  return err;
}

QString MainWindow::openRunFolder(const QString& dir) {
  const QString err = replay_->openRun(dir);
  if (!err.isEmpty()) {
    showError("Cannot open the run folder", err);
    return err;
  }
  replay_->show();
  replay_->raise();
  viewport_->resetCamera();
  // The panels show what was run: the folder's scene.json becomes the scene
  // being edited (Reset runs it again). The replay keeps showing the frames.
  const QString scenePath = QDir(dir).filePath("scene.json");
  if (QFileInfo::exists(scenePath)) {
    const QString serr = doc_->load(scenePath, false);
    if (!serr.isEmpty()) {
      showError("The run's scene was not loaded into the panels", scenePath + ":\n" + serr);
    } else {
      cameraSet_ = false;
      setWindowTitle(QString("Sandpile – replay of %1").arg(QDir(dir).dirName()));
      statusBar()->showMessage(QString("Replaying %1; the panels show its scene (scene.json): Reset runs it again.").arg(dir));
    }
  }
  return {};
}

QImage MainWindow::viewportImage() { return viewport_->grabFramebuffer(); }

QImage MainWindow::windowImage() { return grab().toImage(); }

void MainWindow::onSceneChanged() {
  if (replaying_) return;
  viewport_->setSceneGeometry(io::sceneGeometryMesh(doc_->scene()));
  // Before a run starts the viewport follows the edited scene.
  if (!sim_->running() && (!sim_->ready() || sim_->status().steps == 0)) showPreview();
}

void MainWindow::showPreview() {
  viewport_->setGrains(grainsFromInit(doc_->grains(), doc_->layerColours()));
  if (!cameraSet_) {
    viewport_->resetCamera();
    cameraSet_ = true;
  }
}

void MainWindow::showSnapshot() {
  if (replaying_) return;
  auto snap = sim_->snapshot();
  if (!snap) return;
  viewport_->setGrains(grainsFromSnapshot(*snap, doc_->layerColours()));
}

void MainWindow::closeEvent(QCloseEvent* e) {
  sim_->pause();
  if (options_.restoreLayout) {
    QSettings settings;
    settings.setValue("mainWindow/geometry", saveGeometry());
    settings.setValue("mainWindow/state", saveState());
  }
  QMainWindow::closeEvent(e);
}

}  // namespace sp::ui
