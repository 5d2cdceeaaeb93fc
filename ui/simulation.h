#pragma once
// A live run: the backend lives in a worker QThread so that the UI never
// blocks. The worker drives the run loop of `sandpile run` (solver/run_loop.h:
// the same steps, samples and frames as the CLI for the same scene), one
// sample interval per chunk; pause, step and export are handled between chunks. Energy samples and snapshots come back
// to the GUI thread through queued calls (snapshots at most ~25 per second).
// While it runs, frames are written to a scratch run folder (io::RunFolder,
// the CLI's writer) at the scene's frame interval; exportRun copies it.
#include <QObject>
#include <QString>
#include <QTemporaryDir>
#include <QThread>
#include <atomic>
#include <memory>
#include <vector>

#include "solver/backend.h"

class QOffscreenSurface;
class QOpenGLContext;

namespace sp::ui {

class SimWorker;

enum class BackendKind { Cpu, Gpu };

struct RunStatus {
  double timeS = 0;
  double durationS = 0;
  double stepS = 0;              // integration step (timeStepS / substeps)
  double timeStepS = 0;          // the scene's time step: one of `steps`
  int substeps = 1;              // integration steps per scene time step (policy `substep`)
  std::int64_t steps = 0;        // scene time steps done
  double sphereStepsPerS = 0;    // over the current start..pause stretch
  int grains = 0, spheres = 0;
  int grainsPerRegion[3] = {0, 0, 0};
  // fill.mode "continuous" (plannedInsertions 0 otherwise): the pour so far
  int plannedInsertions = 0, insertedGrains = 0;
  std::int64_t insertionWaitSteps = 0;  // steps in which a due grain found no room
  double lastInsertionTimeS = -1;       // -1: none yet
  bool running = false;
  bool finished = false;         // reached the scene's duration
  QString backend, device;
  /// GPU runs: which OpenGL context the kernels run in ("Qt context shared
  /// with the viewport" or the headless EGL fallback and why); empty for the CPU.
  QString glContext;
  bool sharedGlContext = false;
};

class Simulation : public QObject {
  Q_OBJECT
 public:
  explicit Simulation(QObject* parent = nullptr);
  ~Simulation() override;

  /// Builds a backend for the scene (in the worker thread; waits for it).
  /// Returns an error naming the problem, empty on success.
  QString reset(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model,
                BackendKind kind = BackendKind::Cpu, int threads = 0);
  bool ready() const { return ready_; }
  /// The viewport's context: GPU runs use a context shared with it, made in
  /// the worker thread on an offscreen surface (headless EGL if that fails).
  void setShareContext(QOpenGLContext* context) { shareContext_ = context; }
  QOpenGLContext* shareContext() const { return shareContext_; }

  void start();
  void pause();
  /// n scene time steps, each of model.substeps integration steps, never
  /// past the duration (asynchronous; ignored while running).
  void step(std::int64_t n);
  /// n steps, waiting for them (screenshot mode and tests).
  void stepBlocking(std::int64_t n);
  /// Waits until queued work of the worker is done (tests).
  void sync();

  bool running() const { return status_.running; }
  const RunStatus& status() const { return status_; }
  const std::vector<EnergySample>& samples() const { return samples_; }
  /// The current scene's grain landing energy m g h (solver/fill.h), J.
  double landingEnergyJ() const { return landingEnergyJ_; }
  std::shared_ptr<const Snapshot> snapshot() const { return snapshot_; }

  /// Writes the run so far (scene.json, run.json, energy.csv, sandpile.pvd,
  /// frames/, final_grains.csv, funnel.vtp) to `dir`. An existing non-empty
  /// folder is refused unless `force`. Returns an error or empty.
  QString exportRun(const QString& dir, bool force);

 signals:
  void statusChanged();
  void samplesAdded();
  void snapshotChanged();
  void runningChanged(bool running);
  void stopped(const QString& reason);  // duration reached or watchdog (reason names it)

 private:
  friend class SimWorker;
  void onChunk(int generation, const RunStatus& st, std::vector<EnergySample> samples, std::shared_ptr<const Snapshot> snap,
               const QString& reason);

  QThread thread_;
  SimWorker* worker_ = nullptr;
  RunStatus status_;
  double landingEnergyJ_ = 0;
  std::vector<EnergySample> samples_;
  std::shared_ptr<const Snapshot> snapshot_;
  std::unique_ptr<QTemporaryDir> scratch_;
  bool ready_ = false;
  int generation_ = 0;
  QOpenGLContext* shareContext_ = nullptr;
  std::unique_ptr<QOffscreenSurface> surface_;  // made in the GUI thread, used by the worker
};

}  // namespace sp::ui
