#include "ui/simulation.h"

#include <QCoreApplication>
#include <QDir>
#include <QDirIterator>
#include <QFile>
#include <QFileInfo>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <omp.h>

#include "io/run_writer.h"
#include "io/scene_json.h"
#include "solver/fill.h"
#include "solver/run_loop.h"
#ifdef SANDPILE_HAVE_GPU
#include "gpu/gpu_solver.h"
#endif

namespace sp::ui {

/// Lives in the worker thread; every method runs there.
class SimWorker : public QObject {
 public:
  SimWorker(Simulation* owner) : owner_(owner) {}

  std::atomic<bool> running{false};
  std::atomic<bool> snapshotWanted{true};
  /// Set from the GUI thread when the run is dropped (reset, close): a long
  /// Step ends at the next sample instead of finishing first.
  std::atomic<bool> abandon{false};

  ~SimWorker() override { release(); }

  /// Drops the backend while its GL context is still current, then the context.
  void release() {
    loop_.reset();  // holds a reference to the backend
    backend_.reset();
    if (glContext_) {
      glContext_->doneCurrent();
      glContext_.reset();
    }
    glNote_.clear();
    sharedGl_ = false;
  }

  QString setup(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model, BackendKind kind,
                int threads, const QString& scratchDir, int generation, QOpenGLContext* share, QOffscreenSurface* surface) {
    running = false;
    abandon = false;
    generation_ = generation;
    release();
    folder_.reset();
    scene_ = scene;
    model_ = model;
    if (!model.refusal.empty()) return QString::fromStdString("integration.time_step_s: " + model.refusal);
    // fill.mode "continuous" runs on either backend: both insert the queued
    // grains by the same rule (solver/insertion.h; docs/gpu.md "Continuous fill").
    if (kind == BackendKind::Gpu) {
#ifdef SANDPILE_HAVE_GPU
      QString why;
      if (share && surface) backend_ = makeSharedGpu(scene, grains, model, share, surface, why);
      else why = "the viewport has no OpenGL context yet";
      if (backend_) {
        sharedGl_ = true;
        glNote_ = "Qt OpenGL context shared with the viewport (offscreen surface, solver thread)";
      } else {
        std::string error;
        backend_ = makeGpuBackend(scene, grains, model, error);
        if (!backend_)
          return QString::fromStdString("GPU backend: " + error) + "\n(the context shared with the viewport failed too: " +
                 why + ")";
        glNote_ = "headless EGL context of its own, not shared with the viewport: " + why;
      }
#else
      return "GPU backend not built (gpu/ was left out of this build)";
#endif
    } else {
      backend_ = makeCpuBackend(scene, grains, model, Precision::Double, threads > 0 ? threads : omp_get_num_procs());
    }
    colours_.clear();
    for (const Layer& l : scene.fill.layers) colours_.push_back(l.colorRgb);
    if (colours_.empty()) colours_.push_back({0.8, 0.7, 0.4});
    int maxLayer = 0;
    for (const GrainInit& g : grains) maxLayer = std::max(maxLayer, g.layer);
    while (int(colours_.size()) <= maxLayer) colours_.push_back(colours_.back());
    makeLoop();
    std::string error;
    folder_ = io::RunFolder::create(scratchDir.toStdString(), true, error);
    if (!folder_) return QString::fromStdString("scratch run folder: " + error);
    try {
      folder_->writeScene(io::sceneToJson(scene));
      folder_->writeFunnelGeometry(scene);
      const EnergySample s = backend_->sample();
      folder_->appendEnergy(s);
      auto snap = std::make_shared<Snapshot>(backend_->snapshot());
      folder_->writeFrame(*snap, colours_);
      post({s}, snap);
    } catch (const std::exception& e) {
      return QString::fromStdString(e.what());
    }
    return {};
  }

  void startChain() {
    if (!backend_) return;
    running = true;
    if (chainActive_) return;  // the chain still runs: it simply goes on
    chainActive_ = true;
    rateSteps0_ = backend_->stats().sphereSteps;
    rateStart_ = std::chrono::steady_clock::now();
    postStatusOnly();
    QMetaObject::invokeMethod(this, [this] { chunk(); }, Qt::QueuedConnection);
  }

  void chunk() {
    if (!running || !backend_) {
      chainActive_ = false;
      running = false;
      post({}, takeSnapshot());
      return;
    }
    // One sample interval per chunk: pause, step and export get their turn between chunks.
    const RunEnd end = loop_->advance(loop_->stepsToNextSample());
    std::vector<EnergySample> samples = std::move(pending_);
    pending_.clear();
    const QString reason = stopReason(end);
    if (!reason.isEmpty() || end == RunEnd::StopRequested) {
      running = false;
      chainActive_ = false;
      post(samples, takeSnapshot(), reason);
      return;
    }
    const auto now = std::chrono::steady_clock::now();
    std::shared_ptr<const Snapshot> snap;
    if (snapshotWanted && now - lastSnapshot_ > std::chrono::milliseconds(40)) {
      snap = takeSnapshot();
      lastSnapshot_ = now;
    }
    post(samples, snap);
    QMetaObject::invokeMethod(this, [this] { chunk(); }, Qt::QueuedConnection);
  }

  void stepN(std::int64_t n) {
    if (!backend_ || chainActive_) return;
    rateSteps0_ = backend_->stats().sphereSteps;
    rateStart_ = std::chrono::steady_clock::now();
    const RunEnd end = loop_->advance(n);
    std::vector<EnergySample> samples = std::move(pending_);
    pending_.clear();
    post(samples, takeSnapshot(), stopReason(end));
  }

  QString exportTo(const QString& dir, bool force) {
    if (!backend_ || !folder_) return "there is no run to export (reset the run first)";
    try {
      auto snap = backend_->snapshot();
      if (folder_->frames().empty() || std::abs(folder_->frames().back().first - snap.timeS) > 1e-12)
        folder_->writeFrame(snap, colours_);
      folder_->writeFinalGrains(snap);
      folder_->flushEnergy();
      nlohmann::json info;
      info["program"] = "sandpile-gui";
      info["version"] = SANDPILE_GUI_VERSION;
      info["backend"] = backend_->name();
      info["device"] = backend_->device();
      info["grains"] = backend_->grainCount();
      info["spheres"] = backend_->sphereCount();
      info["time_step_s"] = scene_.integration.timeStepS;
      info["integration_step_s"] = model_.stepS;
      info["substeps"] = model_.substeps;
      info["steps"] = backend_->stepCount();
      info["simulated_time_s"] = backend_->time();
      info["estimated_stable_time_step_s"] = model_.stability.stableStepS;
      info["warnings"] = model_.warnings;
      info["frames"] = folder_->frames().size();
      info["status"] = backend_->diagnostic().failed ? "numerical failure" : "exported from the GUI";
      folder_->writeRunInfo(info);
    } catch (const std::exception& e) {
      return QString::fromStdString(e.what());
    }
    std::string error;
    auto dest = io::RunFolder::create(dir.toStdString(), force, error);
    if (!dest) return QString::fromStdString(error);
    const QDir src(QString::fromStdString(folder_->dir()));
    QDirIterator it(src.path(), QDir::Files, QDirIterator::Subdirectories);
    while (it.hasNext()) {
      const QString from = it.next();
      const QString rel = src.relativeFilePath(from);
      const QString to = QDir(dir).filePath(rel);
      QDir().mkpath(QFileInfo(to).path());
      QFile::remove(to);
      if (!QFile::copy(from, to)) return QString("cannot write %1").arg(to);
    }
    return {};
  }

 private:
#ifdef SANDPILE_HAVE_GPU
  /// The GPU backend in a QOpenGLContext made here (the solver thread) that
  /// shares objects with the viewport's, current on `surface` for as long as
  /// the run exists. Null and `why` when the platform cannot share, or the
  /// shared context has no OpenGL 4.3 compute, or a kernel does not build.
  std::unique_ptr<Backend> makeSharedGpu(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model,
                                         QOpenGLContext* share, QOffscreenSurface* surface, QString& why) {
    auto ctx = std::make_unique<QOpenGLContext>();
    ctx->setFormat(surface->requestedFormat());
    ctx->setShareContext(share);
    if (!ctx->create()) {
      why = "Qt could not create an OpenGL 4.3 core context sharing with the viewport's";
      return nullptr;
    }
    if (ctx->shareContext() != share) {
      why = "the platform refused to share the new context with the viewport's";
      return nullptr;
    }
    if (!ctx->makeCurrent(surface)) {
      why = "the shared context cannot be made current on an offscreen surface";
      return nullptr;
    }
    const QSurfaceFormat f = ctx->format();
    if (f.version() < qMakePair(4, 3)) {
      why = QString("the shared context is OpenGL %1.%2; the kernels need 4.3 compute").arg(f.majorVersion()).arg(f.minorVersion());
      ctx->doneCurrent();
      return nullptr;
    }
    std::string error;
    std::unique_ptr<gpu::GlContext> wrapped = gpu::GlContext::wrapCurrent(error);
    std::unique_ptr<Backend> b;
    if (wrapped) b = gpu::makeGpuBackend(std::shared_ptr<gpu::GlContext>(std::move(wrapped)), scene, grains, model, error);
    if (!b) {
      why = QString::fromStdString(error);
      ctx->doneCurrent();
      return nullptr;
    }
    glContext_ = std::move(ctx);
    return b;
  }
#endif

  /// The run loop of `sandpile run` on this backend: it counts scene time
  /// steps, so a sub-stepped scene runs its duration; its hooks write the
  /// scratch folder and collect the samples for the next post.
  void makeLoop() {
    RunLoopHooks hooks;
    hooks.sampleReady = [this](const EnergySample& s) {
      pending_.push_back(s);
      folder_->appendEnergy(s);
    };
    hooks.frameDue = [this] {
      try {
        folder_->writeFrame(backend_->snapshot(), colours_);
      } catch (const std::exception&) {
        // a full scratch disk must not stop the live run; export reports it
      }
    };
    hooks.stopRequested = [this] { return abandon.load(); };
    loop_ = std::make_unique<RunLoop>(*backend_, runSchedule(scene_.integration), std::move(hooks));
  }

  /// What the GUI says when a stretch of the run ended it (empty: it goes on).
  QString stopReason(RunEnd end) const {
    if (end == RunEnd::Watchdog) return QString::fromStdString(loop_->diagnostic().message());
    if (end == RunEnd::Finished) return "reached the scene's duration";
    return {};
  }

  std::shared_ptr<const Snapshot> takeSnapshot() {
    if (!backend_) return nullptr;
    snapshotWanted = false;
    return std::make_shared<Snapshot>(backend_->snapshot());
  }

  RunStatus statusNow() const {
    RunStatus st;
    st.running = running;
    if (!backend_) return st;
    st.timeS = backend_->time();
    st.steps = backend_->stepCount();
    st.durationS = scene_.integration.durationS;
    st.stepS = model_.stepS;
    st.timeStepS = scene_.integration.timeStepS;
    st.substeps = model_.substeps;
    st.grains = backend_->grainCount();
    st.spheres = backend_->sphereCount();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - rateStart_).count();
    const RunStats stats = backend_->stats();
    st.sphereStepsPerS = wall > 0 ? double(stats.sphereSteps - rateSteps0_) / wall : 0;
    st.plannedInsertions = stats.plannedInsertions;
    st.insertedGrains = stats.insertedGrains;
    st.insertionWaitSteps = stats.insertionWaitSteps;
    st.lastInsertionTimeS = stats.lastInsertionTimeS;
    st.finished = loop_ && loop_->finished();
    st.backend = QString::fromStdString(backend_->name());
    st.device = QString::fromStdString(backend_->device());
    st.glContext = glNote_;
    st.sharedGlContext = sharedGl_;
    return st;
  }

  void postStatusOnly() { post({}, nullptr); }

  void post(std::vector<EnergySample> samples, std::shared_ptr<const Snapshot> snap, const QString& reason = {}) {
    RunStatus st = statusNow();
    if (!samples.empty())
      for (int k = 0; k < 3; ++k) st.grainsPerRegion[k] = samples.back().grainsPerRegion[k];
    else
      for (int k = 0; k < 3; ++k) st.grainsPerRegion[k] = lastRegions_[k];
    for (int k = 0; k < 3; ++k) lastRegions_[k] = st.grainsPerRegion[k];
    Simulation* owner = owner_;
    const int gen = generation_;
    QMetaObject::invokeMethod(
        owner, [owner, gen, st, samples = std::move(samples), snap, reason]() mutable {
          owner->onChunk(gen, st, std::move(samples), snap, reason);
        },
        Qt::QueuedConnection);
  }

  Simulation* owner_;
  Scene scene_;
  ResolvedModel model_;
  std::unique_ptr<Backend> backend_;
  std::unique_ptr<RunLoop> loop_;
  std::vector<EnergySample> pending_;  // samples of the current stretch, not yet posted
  std::optional<io::RunFolder> folder_;
  std::vector<std::array<double, 3>> colours_;
  bool chainActive_ = false;
  std::int64_t rateSteps0_ = 0;
  std::chrono::steady_clock::time_point rateStart_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point lastSnapshot_{};
  int lastRegions_[3] = {0, 0, 0};
  int generation_ = 0;
  std::unique_ptr<QOpenGLContext> glContext_;  // the shared context of a GPU run (this thread's)
  QString glNote_;
  bool sharedGl_ = false;
};

Simulation::Simulation(QObject* parent) : QObject(parent) {
  worker_ = new SimWorker(this);
  worker_->moveToThread(&thread_);
  connect(&thread_, &QThread::finished, worker_, &QObject::deleteLater);
  thread_.setObjectName("sandpile-solver");
  thread_.start();
}

Simulation::~Simulation() {
  worker_->running = false;
  worker_->abandon = true;
  // The backend and its GL context go in the thread that made them.
  QMetaObject::invokeMethod(worker_, [w = worker_] { w->release(); }, Qt::BlockingQueuedConnection);
  thread_.quit();
  thread_.wait();
}

QString Simulation::reset(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model,
                          BackendKind kind, int threads) {
  worker_->running = false;
  worker_->abandon = true;  // setup clears it
  landingEnergyJ_ = grainLandingEnergyJ(scene);
  scratch_ = std::make_unique<QTemporaryDir>();
  if (!scratch_->isValid()) return "cannot make a temporary folder for the run: " + scratch_->errorString();
  const QString dir = scratch_->filePath("run");
  QString error;
  const int gen = ++generation_;
  if (kind == BackendKind::Gpu && shareContext_ && !surface_) {
    // QOffscreenSurface::create() must run in the GUI thread; the worker uses it.
    QSurfaceFormat f = shareContext_->format();
    f.setVersion(4, 3);
    f.setProfile(QSurfaceFormat::CoreProfile);
    surface_ = std::make_unique<QOffscreenSurface>();
    surface_->setFormat(f);
    surface_->create();
  }
  QOffscreenSurface* surface = surface_ && surface_->isValid() ? surface_.get() : nullptr;
  QMetaObject::invokeMethod(
      worker_, [&] { error = worker_->setup(scene, grains, model, kind, threads, dir, gen, shareContext_, surface); },
      Qt::BlockingQueuedConnection);
  samples_.clear();
  snapshot_.reset();
  status_ = RunStatus{};
  ready_ = error.isEmpty();
  sync();  // deliver the initial sample and snapshot
  emit statusChanged();
  emit runningChanged(false);
  return error;
}

void Simulation::start() {
  if (!ready_ || status_.running) return;
  status_.running = true;
  worker_->running = true;  // a chain still stepping goes on; otherwise startChain begins one
  emit runningChanged(true);
  QMetaObject::invokeMethod(worker_, [w = worker_] { w->startChain(); }, Qt::QueuedConnection);
}

void Simulation::pause() {
  worker_->running = false;
  status_.running = false;
  emit runningChanged(false);
}

void Simulation::step(std::int64_t n) {
  if (!ready_ || status_.running || n <= 0) return;
  QMetaObject::invokeMethod(worker_, [w = worker_, n] { w->stepN(n); }, Qt::QueuedConnection);
}

void Simulation::stepBlocking(std::int64_t n) {
  if (!ready_ || status_.running || n <= 0) return;
  QMetaObject::invokeMethod(worker_, [w = worker_, n] { w->stepN(n); }, Qt::BlockingQueuedConnection);
  sync();
}

void Simulation::sync() {
  QMetaObject::invokeMethod(worker_, [] {}, Qt::BlockingQueuedConnection);
  QCoreApplication::sendPostedEvents(this);
}

QString Simulation::exportRun(const QString& dir, bool force) {
  if (!ready_) return "there is no run to export (reset the run first)";
  QString error;
  QMetaObject::invokeMethod(worker_, [&] { error = worker_->exportTo(dir, force); }, Qt::BlockingQueuedConnection);
  return error;
}

void Simulation::onChunk(int generation, const RunStatus& st, std::vector<EnergySample> samples,
                         std::shared_ptr<const Snapshot> snap, const QString& reason) {
  if (generation != generation_) return;  // from a backend that a reset replaced
  const bool running = status_.running;
  status_ = st;
  status_.running = running && reason.isEmpty();  // start/pause here own the flag
  if (!samples.empty()) {
    samples_.insert(samples_.end(), samples.begin(), samples.end());
    emit samplesAdded();
  }
  if (snap) {
    snapshot_ = std::move(snap);
    worker_->snapshotWanted = true;
    emit snapshotChanged();
  }
  emit statusChanged();
  if (running && !status_.running) {
    worker_->running = false;
    emit runningChanged(false);
  }
  if (!reason.isEmpty()) emit stopped(reason);
}

}  // namespace sp::ui
