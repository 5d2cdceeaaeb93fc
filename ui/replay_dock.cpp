#include "ui/replay_dock.h"

#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSlider>
#include <QTimer>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <optional>

#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>

#include "io/run_reader.h"
#include "io/scene_json.h"
#include "solver/fill.h"
#include "ui/grain_data.h"

namespace sp::ui {

ReplayDock::ReplayDock(QWidget* parent) : QDockWidget("Replay", parent) {
  setObjectName("replayDock");
  auto* body = new QWidget;
  auto* layout = new QVBoxLayout(body);
  info_ = new QLabel("No run folder open (File ▸ Open run folder…).");
  info_->setWordWrap(true);
  layout->addWidget(info_);
  slider_ = new QSlider(Qt::Horizontal);
  slider_->setObjectName("replaySlider");
  slider_->setEnabled(false);
  layout->addWidget(slider_);
  auto* row = new QHBoxLayout;
  play_ = new QPushButton("Play");
  play_->setObjectName("replayPlay");
  play_->setCheckable(true);
  play_->setEnabled(false);
  auto* live = new QPushButton("Back to live run");
  live->setObjectName("replayLive");
  time_ = new QLabel;
  row->addWidget(play_);
  row->addWidget(live);
  row->addWidget(time_, 1);
  layout->addLayout(row);
  layout->addStretch(1);
  setWidget(body);
  timer_ = new QTimer(this);
  timer_->setInterval(100);
  connect(timer_, &QTimer::timeout, this, [this] {
    if (frames_.empty()) return;
    slider_->setValue((slider_->value() + 1) % int(frames_.size()));
  });
  connect(play_, &QPushButton::toggled, this, [this](bool on) {
    if (on) timer_->start();
    else timer_->stop();
  });
  connect(slider_, &QSlider::valueChanged, this, [this](int i) {
    const QString err = showFrame(i);
    if (!err.isEmpty()) {
      play_->setChecked(false);
      emit error("Cannot read the frame", err);
    }
  });
  connect(live, &QPushButton::clicked, this, [this] {
    play_->setChecked(false);
    emit liveRequested();
  });
}

QString ReplayDock::openRun(const QString& dir) {
  // Everything is read and checked before anything changes: on an error the
  // previous replay (or the live run) stays as it was.
  const QDir d(dir);
  if (!QFileInfo(dir).isDir()) return QString("%1: not a folder").arg(dir);
  const QString pvd = d.filePath("sandpile.pvd");
  if (!QFileInfo::exists(pvd))
    return QString("%1 is not a run folder: it has no sandpile.pvd (a run folder, written by sandpile run or File ▸ "
                   "Export run, holds sandpile.pvd, frames/, scene.json and energy.csv)")
        .arg(dir);
  std::vector<io::PvdFrame> listed;
  std::string error;
  if (!io::readPvd(pvd.toStdString(), listed, error)) return QString::fromStdString(error);
  if (listed.empty()) return QString("%1 lists no frames").arg(pvd);
  std::vector<Frame> frames;
  for (const io::PvdFrame& f : listed) frames.push_back({f.timeS, d.filePath(QString::fromStdString(f.file))});
  for (const Frame& fr : frames)
    if (!QFileInfo::exists(fr.path)) return QString("%1 lists %2, which does not exist").arg(pvd, fr.path);
  if (!io::readVtuFrame(frames.front().path.toStdString(), error)) return QString::fromStdString(error);
  const QString scenePath = d.filePath("scene.json");
  std::optional<io::TriangleMesh> geometry;
  double landing = 0;  // no scene.json: unknown, no avalanche size floor
  if (QFileInfo::exists(scenePath)) {
    io::SceneParse parse = io::parseSceneFile(scenePath.toStdString());
    if (!parse.ok()) return QString("%1: %2").arg(scenePath, QString::fromStdString(io::formatIssues(parse.issues)));
    geometry = io::sceneGeometryMesh(parse.scene);
    landing = grainLandingEnergyJ(parse.scene);
  }
  std::vector<EnergySample> energy;
  const QString energyPath = d.filePath("energy.csv");
  if (QFileInfo::exists(energyPath)) {
    const QString err = readEnergyCsv(energyPath, energy);
    if (!err.isEmpty()) return err;
  }
  if (geometry) emit geometryReady(*geometry);
  frames_ = std::move(frames);
  dir_ = dir;
  landingEnergyJ_ = landing;
  emit energyReady(energy);
  info_->setText(QString("%1: %2 frames, %3 s to %4 s").arg(dir).arg(frames_.size()).arg(frames_.front().time).arg(frames_.back().time));
  slider_->blockSignals(true);
  slider_->setRange(0, int(frames_.size()) - 1);
  slider_->setValue(0);
  slider_->blockSignals(false);
  slider_->setEnabled(true);
  play_->setEnabled(true);
  return showFrame(0);
}

QString ReplayDock::readEnergyCsv(const QString& path, std::vector<EnergySample>& out) {
  QFile f(path);
  if (!f.open(QIODevice::ReadOnly | QIODevice::Text)) return QString("%1: cannot open (%2)").arg(path, f.errorString());
  const QStringList header = QString::fromUtf8(f.readLine()).trimmed().split(',');
  const auto col = [&](const char* name) { return int(header.indexOf(QString(name))); };
  const int t = col("time"), p = col("potential"), kx = col("kinetic_pile_x"), ky = col("kinetic_pile_y"), kz = col("kinetic_pile_z");
  const int sx = col("kinetic_stream_x"), sy = col("kinetic_stream_y"), sz = col("kinetic_stream_z");
  const int rx = col("rotational_x"), ry = col("rotational_y"), rz = col("rotational_z"), k = col("kinetic");
  const int kf = col("kinetic_flank");  // absent in folders written before it existed
  if (t < 0 || p < 0 || kx < 0 || ky < 0 || kz < 0)
    return QString("%1: the header lacks time, potential or kinetic_pile_x/y/z").arg(path);
  out.clear();
  int line = 1;
  while (!f.atEnd()) {
    ++line;
    const QString text = QString::fromUtf8(f.readLine()).trimmed();
    if (text.isEmpty() || text.startsWith('#')) continue;
    const QStringList v = text.split(',');
    if (v.size() != header.size()) return QString("%1 line %2: %3 fields, the header has %4").arg(path).arg(line).arg(v.size()).arg(header.size());
    bool ok = true;
    const auto num = [&](int c) {
      if (c < 0) return 0.0;
      bool good = false;
      const double x = v[c].toDouble(&good);
      ok = ok && good && std::isfinite(x);
      return x;
    };
    EnergySample e;
    e.timeS = num(t);
    e.potentialJ = num(p);
    e.kineticJ = num(k);
    e.kineticPileJ[0] = num(kx);
    e.kineticPileJ[1] = num(ky);
    e.kineticPileJ[2] = num(kz);
    e.kineticStreamJ[0] = num(sx);
    e.kineticStreamJ[1] = num(sy);
    e.kineticStreamJ[2] = num(sz);
    e.rotationalJ[0] = num(rx);
    e.rotationalJ[1] = num(ry);
    e.rotationalJ[2] = num(rz);
    // no kinetic_flank column: the whole pile, as analysis::avalancheSignal falls back
    e.kineticFlankJ = kf >= 0 ? num(kf) : e.kineticPileJ[0] + e.kineticPileJ[1] + e.kineticPileJ[2];
    if (!ok) return QString("%1 line %2: a value is not a finite number").arg(path).arg(line);
    out.push_back(e);
  }
  return {};
}

QString ReplayDock::showFrame(int i) {
  if (i < 0 || i >= int(frames_.size())) return QString("no frame %1").arg(i);
  const Frame& fr = frames_[size_t(i)];
  std::string error;  // names the file and the problem: truncated, corrupt, not finite
  const vtkSmartPointer<vtkUnstructuredGrid> grid = io::readVtuFrame(fr.path.toStdString(), error);
  if (!grid) return QString::fromStdString(error);
  time_->setText(QString("t = %1 s (frame %2 of %3)").arg(fr.time, 0, 'f', 4).arg(i + 1).arg(frames_.size()));
  emit frameReady(grainsFromRunFrame(grid), fr.time);
  return {};
}

}  // namespace sp::ui
