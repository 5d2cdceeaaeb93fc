#pragma once
// The main window: the VTK viewport in the centre, the panels as movable
// docks (layout saved and restored with QSettings), and the File menu (open
// and save scenes, export the run as VTU/PVD, open a run folder for replay,
// save screenshots). Errors are dialogs that name the problem.
#include <QImage>
#include <QMainWindow>

namespace sp::ui {

class AvalancheDock;
class EnergyDock;
class FunnelDock;
class LayersDock;
class MaterialsDock;
class ReplayDock;
class RunDock;
class SceneDocument;
class Simulation;
class SpectraDock;
class Viewport;

struct MainWindowOptions {
  bool restoreLayout = true;   // QSettings dock layout and window geometry
  bool errorDialogs = true;    // false: errors only go to the status bar and stderr (scripts, tests)
};

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit MainWindow(const MainWindowOptions& options = {}, QWidget* parent = nullptr);
  ~MainWindow() override;

  /// Loads a scene file; returns an error message (and shows it) or empty.
  QString openScene(const QString& path);
  QString saveScene(const QString& path);
  QString exportRun(const QString& dir, bool force = false);
  QString openRunFolder(const QString& dir);

  QImage viewportImage();
  QImage windowImage();

  SceneDocument* document() const { return doc_; }
  Simulation* simulation() const { return sim_; }
  Viewport* viewport() const { return viewport_; }
  FunnelDock* funnelDock() const { return funnel_; }
  LayersDock* layersDock() const { return layers_; }
  MaterialsDock* materialsDock() const { return materials_; }
  RunDock* runDock() const { return run_; }
  EnergyDock* energyDock() const { return energy_; }
  SpectraDock* spectraDock() const { return spectra_; }
  AvalancheDock* avalancheDock() const { return avalanches_; }
  ReplayDock* replayDock() const { return replay_; }

  /// Shows the current scene's initial grains (before a run).
  void showPreview();
  void restoreDefaultLayout();

 protected:
  void closeEvent(QCloseEvent* e) override;

 private:
  void buildMenus();
  void showError(const QString& title, const QString& message);
  void onSceneChanged();
  void showSnapshot();

  MainWindowOptions options_;
  SceneDocument* doc_;
  Simulation* sim_;
  Viewport* viewport_;
  FunnelDock* funnel_;
  LayersDock* layers_;
  MaterialsDock* materials_;
  RunDock* run_;
  EnergyDock* energy_;
  SpectraDock* spectra_;
  AvalancheDock* avalanches_;
  ReplayDock* replay_;
  QByteArray defaultState_;
  bool replaying_ = false;
  bool cameraSet_ = false;
};

}  // namespace sp::ui
