#pragma once
// Replay panel: an existing run folder (sandpile.pvd, frames/*.vtu,
// scene.json) replayed with a time slider. Frames are read with VTK's
// vtkXMLUnstructuredGridReader; the funnel comes from the folder's scene.
#include <QDockWidget>
#include <QString>
#include <vector>

#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include "io/funnel_mesh.h"
#include "solver/backend.h"

class QLabel;
class QPushButton;
class QSlider;
class QTimer;


namespace sp::ui {

class ReplayDock : public QDockWidget {
  Q_OBJECT
 public:
  explicit ReplayDock(QWidget* parent = nullptr);

  /// Opens a run folder; returns an error naming the problem (nothing changes then).
  QString openRun(const QString& dir);
  int frameCount() const { return int(frames_.size()); }
  double frameTime(int i) const { return frames_[size_t(i)].time; }
  /// Reads and shows frame i; returns an error or empty.
  QString showFrame(int i);
  /// Reads an energy.csv (the columns of io/run_writer.h); returns an error naming the line, or empty.
  static QString readEnergyCsv(const QString& path, std::vector<EnergySample>& out);
  bool active() const { return !frames_.empty(); }
  /// The open folder's grain landing energy m g h from its scene.json (J; 0 without one).
  double landingEnergyJ() const { return landingEnergyJ_; }
  QSlider* slider() const { return slider_; }

 signals:
  void geometryReady(const sp::io::TriangleMesh& mesh);
  void frameReady(vtkSmartPointer<vtkPolyData> grains, double timeS);
  void liveRequested();
  /// The folder's energy.csv (empty when it has none).
  void energyReady(const std::vector<sp::EnergySample>& samples);
  void error(const QString& title, const QString& message);

 private:
  struct Frame {
    double time;
    QString path;
  };
  std::vector<Frame> frames_;
  QString dir_;
  double landingEnergyJ_ = 0;
  QLabel* info_;
  QLabel* time_;
  QSlider* slider_;
  QPushButton* play_;
  QTimer* timer_;
};

}  // namespace sp::ui
