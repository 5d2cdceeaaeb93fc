#pragma once
// Run panel: backend choice (CPU; GPU when gpu/ is built), start, pause,
// single step, reset; simulated time, sphere-steps per second, grains per
// region, and a progress bar over the scene's duration. The backend is
// (re)built from the current scene on Reset, or on Start / Step after the
// scene changed.
#include <QDockWidget>

class QComboBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QSpinBox;

namespace sp::ui {

class SceneDocument;
class Simulation;

class RunDock : public QDockWidget {
  Q_OBJECT
 public:
  RunDock(SceneDocument* doc, Simulation* sim, QWidget* parent = nullptr);

  /// Builds the backend if the scene changed since the last reset (Reset,
  /// or Start / Step before any step was taken). Returns false (and shows why) on failure.
  bool ensureReady();
  bool resetRun();
  void start();
  void pause();
  void stepOnce();
  bool stale() const { return stale_; }
  void setRenderer(const QString& renderer);
  QLabel* timeLabel() const { return time_; }
  QLabel* message() const { return message_; }
  QSpinBox* stepCount() const { return stepCount_; }
  QComboBox* backendChoice() const { return backend_; }
  QLabel* glContextLabel() const { return glContext_; }

 signals:
  /// An error the user must see (the main window shows a dialog).
  void error(const QString& title, const QString& message);

 private:
  void refresh();
  /// A run has started (steps taken): Start and Step go on with it even when the scene changed since.
  bool continuing() const;

  SceneDocument* doc_;
  Simulation* sim_;
  QComboBox* backend_;
  QSpinBox* threads_;
  QSpinBox* stepCount_;
  QPushButton *start_, *pause_, *step_, *reset_;
  QLabel *time_, *rate_, *regions_, *insertion_, *renderer_, *message_, *device_, *glContext_;
  QProgressBar* progress_;
  bool stale_ = true;
};

}  // namespace sp::ui
