#include "ui/run_dock.h"

#include <QComboBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QStandardItemModel>
#include <QVBoxLayout>
#include <cmath>

#include "ui/scene_document.h"
#include "ui/simulation.h"

namespace sp::ui {

RunDock::RunDock(SceneDocument* doc, Simulation* sim, QWidget* parent) : QDockWidget("Run", parent), doc_(doc), sim_(sim) {
  setObjectName("runDock");
  auto* body = new QWidget;
  auto* layout = new QVBoxLayout(body);
  auto* form = new QFormLayout;
  backend_ = new QComboBox;
  backend_->setObjectName("backend");
  backend_->addItem("CPU (double, OpenMP)");
#ifdef SANDPILE_HAVE_GPU
  backend_->addItem("GPU (float, OpenGL compute)");
#else
  backend_->addItem("GPU backend not built");
  if (auto* m = qobject_cast<QStandardItemModel*>(backend_->model())) m->item(1)->setEnabled(false);
#endif
  form->addRow("Backend", backend_);
  threads_ = new QSpinBox;
  threads_->setObjectName("threads");
  threads_->setRange(0, 1024);
  threads_->setSpecialValueText("all cores");
  threads_->setToolTip("OpenMP threads of the CPU backend (0: all cores)");
  form->addRow("CPU threads", threads_);
  renderer_ = new QLabel("–");
  renderer_->setWordWrap(true);
  renderer_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  form->addRow("Viewport GL", renderer_);
  device_ = new QLabel("–");
  device_->setWordWrap(true);
  form->addRow("Solver device", device_);
  glContext_ = new QLabel("–");
  glContext_->setObjectName("gpuContext");
  glContext_->setWordWrap(true);
  glContext_->setToolTip("GPU runs: the OpenGL context the compute kernels run in");
  form->addRow("GPU context", glContext_);
  layout->addLayout(form);

  auto* buttons = new QGridLayout;
  start_ = new QPushButton("Start");
  start_->setObjectName("start");
  pause_ = new QPushButton("Pause");
  pause_->setObjectName("pause");
  step_ = new QPushButton("Step");
  step_->setObjectName("step");
  reset_ = new QPushButton("Reset");
  reset_->setObjectName("reset");
  stepCount_ = new QSpinBox;
  stepCount_->setObjectName("stepCount");
  stepCount_->setRange(1, 1000000);
  stepCount_->setValue(1);
  stepCount_->setSuffix(" step(s)");
  stepCount_->setToolTip("integration steps per click on Step");
  buttons->addWidget(start_, 0, 0);
  buttons->addWidget(pause_, 0, 1);
  buttons->addWidget(reset_, 0, 2);
  buttons->addWidget(step_, 1, 0);
  buttons->addWidget(stepCount_, 1, 1, 1, 2);
  layout->addLayout(buttons);

  auto* stats = new QFormLayout;
  time_ = new QLabel;
  time_->setObjectName("simTime");
  rate_ = new QLabel;
  rate_->setObjectName("rate");
  regions_ = new QLabel;
  regions_->setObjectName("regions");
  insertion_ = new QLabel;
  insertion_->setObjectName("insertion");
  insertion_->setWordWrap(true);
  progress_ = new QProgressBar;
  progress_->setObjectName("progress");
  progress_->setRange(0, 1000);
  progress_->setFormat("%p %");
  stats->addRow("Simulated time", time_);
  stats->addRow("Speed", rate_);
  stats->addRow("Grains", regions_);
  stats->addRow("Poured", insertion_);
  stats->addRow("Progress", progress_);
  layout->addLayout(stats);
  message_ = new QLabel;
  message_->setObjectName("runMessage");
  message_->setWordWrap(true);
  layout->addWidget(message_);
  layout->addStretch(1);
  setWidget(body);

  connect(start_, &QPushButton::clicked, this, &RunDock::start);
  connect(pause_, &QPushButton::clicked, this, &RunDock::pause);
  connect(step_, &QPushButton::clicked, this, &RunDock::stepOnce);
  connect(reset_, &QPushButton::clicked, this, [this] { resetRun(); });
  connect(sim_, &Simulation::statusChanged, this, &RunDock::refresh);
  connect(sim_, &Simulation::runningChanged, this, &RunDock::refresh);
  connect(sim_, &Simulation::stopped, this, [this](const QString& reason) { message_->setText("Stopped: " + reason); });
  connect(doc_, &SceneDocument::changed, this, [this] {
    stale_ = true;
    if (sim_->ready() && sim_->status().steps > 0)
      message_->setText("The scene changed: Reset begins a new run with it; Start and Step go on with the current run.");
    refresh();
  });
  connect(backend_, &QComboBox::currentIndexChanged, this, [this] { stale_ = true; });
  connect(threads_, &QSpinBox::valueChanged, this, [this] { stale_ = true; });
  refresh();
}

void RunDock::setRenderer(const QString& renderer) { renderer_->setText(renderer); }

bool RunDock::resetRun() {
  if (sim_->running()) sim_->pause();
  const BackendKind kind = backend_->currentIndex() == 1 ? BackendKind::Gpu : BackendKind::Cpu;
  const QString err = sim_->reset(doc_->scene(), doc_->grains(), doc_->model(), kind, threads_->value());
  if (!err.isEmpty()) {
    message_->setText("Cannot start the run: " + err);
    emit error("Cannot start the run", err);
    stale_ = true;
    refresh();
    return false;
  }
  stale_ = false;
  message_->setText(sim_->status().backend.isEmpty() ? QString() : "Ready: " + sim_->status().backend + " backend.");
  if (kind == BackendKind::Gpu && !sim_->status().sharedGlContext)
    message_->setText(message_->text() + " Runs in a headless EGL context: the context shared with the viewport is not usable here.");
  refresh();
  return true;
}

bool RunDock::ensureReady() {
  if (!stale_ && sim_->ready()) return true;
  return resetRun();
}

bool RunDock::continuing() const { return sim_->ready() && sim_->status().steps > 0; }

void RunDock::start() {
  if (sim_->running()) return;
  if (continuing() && sim_->status().finished) {
    message_->setText("The run reached the scene's duration; Reset to run again.");
    return;
  }
  if (!continuing() && !ensureReady()) return;
  message_->setText("Running…");
  sim_->start();
}

void RunDock::pause() {
  if (!sim_->running()) return;
  sim_->pause();
  message_->setText("Paused.");
}

void RunDock::stepOnce() {
  if (sim_->running()) return;
  if (!continuing() && !ensureReady()) return;
  sim_->step(stepCount_->value());
}

void RunDock::refresh() {
  const RunStatus& st = sim_->status();
  const bool ready = sim_->ready() && (!stale_ || st.steps > 0);
  // Steps count the scene's time step; a sub-stepped scene says how it is split.
  const QString substeps =
      st.substeps > 1 ? QString(" = %1 × %2 µs").arg(st.substeps).arg(st.stepS * 1e6, 0, 'g', 4) : QString();
  time_->setText(ready ? QString("%1 s of %2 s (step %3, Δt %4 µs%5)")
                             .arg(st.timeS, 0, 'f', 5)
                             .arg(st.durationS, 0, 'g', 4)
                             .arg(st.steps)
                             .arg(st.timeStepS * 1e6, 0, 'g', 4)
                             .arg(substeps)
                       : QString("0 s (not started)"));
  rate_->setText(st.sphereStepsPerS > 0 ? QString("%1 sphere-steps/s").arg(st.sphereStepsPerS, 0, 'g', 3) : "–");
  if (ready)
    regions_->setText(QString("%1 total: %2 funnel, %3 stream, %4 pile")
                          .arg(st.grains)
                          .arg(st.grainsPerRegion[0])
                          .arg(st.grainsPerRegion[1])
                          .arg(st.grainsPerRegion[2]));
  else if (doc_->scene().fill.mode == FillMode::Continuous && !doc_->scene().hasExplicitGrains)
    regions_->setText(QString("none at t = 0: %1 to pour").arg(doc_->grains().size()));
  else
    regions_->setText(QString("%1 in the preview").arg(doc_->grains().size()));
  // The continuous fill: how much of the pour went in, when the last grain
  // did, and how often a due grain had to wait for room.
  if (ready && st.plannedInsertions > 0)
    insertion_->setText(QString("%1 of %2 inserted%3%4")
                            .arg(st.insertedGrains)
                            .arg(st.plannedInsertions)
                            .arg(st.insertedGrains > 0 ? QString(", last at %1 s").arg(st.lastInsertionTimeS, 0, 'f', 5) : QString())
                            .arg(st.insertionWaitSteps > 0 ? QString(", %1 steps waited for room").arg(st.insertionWaitSteps) : QString()));
  else if (doc_->scene().fill.mode == FillMode::Continuous && !doc_->scene().hasExplicitGrains)
    insertion_->setText(QString("%1 grains/s from the funnel top").arg(doc_->scene().fill.insertionRateGrainsPerS, 0, 'g', 6));
  else
    insertion_->setText("– (gate fill)");
  progress_->setValue(ready && st.durationS > 0 ? int(std::lround(1000 * std::min(1.0, st.timeS / st.durationS))) : 0);
  device_->setText(st.device.isEmpty() ? QString("–") : st.device);
  glContext_->setText(st.glContext.isEmpty() ? QString("–") : st.glContext);
  const bool running = sim_->running();
  start_->setEnabled(!running);
  pause_->setEnabled(running);
  step_->setEnabled(!running);
  backend_->setEnabled(!running);
  threads_->setEnabled(!running);
}

}  // namespace sp::ui
