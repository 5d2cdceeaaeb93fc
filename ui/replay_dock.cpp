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
#include <QXmlStreamReader>
#include <algorithm>

#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridReader.h>

#include "io/scene_json.h"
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
  const QDir d(dir);
  const QString pvd = d.filePath("sandpile.pvd");
  QFile f(pvd);
  if (!f.open(QIODevice::ReadOnly)) return QString("%1: cannot open (%2); is this a run folder?").arg(pvd, f.errorString());
  std::vector<Frame> frames;
  QXmlStreamReader xml(&f);
  while (!xml.atEnd()) {
    xml.readNext();
    if (xml.isStartElement() && xml.name() == QLatin1String("DataSet")) {
      bool ok = false;
      const double t = xml.attributes().value("timestep").toDouble(&ok);
      const QString file = xml.attributes().value("file").toString();
      if (!ok || file.isEmpty()) return QString("%1: a DataSet without timestep or file (line %2)").arg(pvd).arg(xml.lineNumber());
      frames.push_back({t, d.filePath(file)});
    }
  }
  if (xml.hasError()) return QString("%1: %2 at line %3").arg(pvd, xml.errorString()).arg(xml.lineNumber());
  if (frames.empty()) return QString("%1 lists no frames").arg(pvd);
  for (const Frame& fr : frames)
    if (!QFileInfo::exists(fr.path)) return QString("%1 lists %2, which does not exist").arg(pvd, fr.path);
  const QString scenePath = d.filePath("scene.json");
  if (QFileInfo::exists(scenePath)) {
    io::SceneParse parse = io::parseSceneFile(scenePath.toStdString());
    if (!parse.ok()) return QString("%1: %2").arg(scenePath, QString::fromStdString(io::formatIssues(parse.issues)));
    emit geometryReady(io::sceneGeometryMesh(parse.scene));
  }
  std::vector<EnergySample> energy;
  const QString energyPath = d.filePath("energy.csv");
  if (QFileInfo::exists(energyPath)) {
    const QString err = readEnergyCsv(energyPath, energy);
    if (!err.isEmpty()) return err;
  }
  frames_ = std::move(frames);
  dir_ = dir;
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
      ok = ok && good;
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
    if (!ok) return QString("%1 line %2: not a number").arg(path).arg(line);
    out.push_back(e);
  }
  return {};
}

QString ReplayDock::showFrame(int i) {
  if (i < 0 || i >= int(frames_.size())) return QString("no frame %1").arg(i);
  const Frame& fr = frames_[size_t(i)];
  auto reader = vtkSmartPointer<vtkXMLUnstructuredGridReader>::New();
  if (!reader->CanReadFile(fr.path.toUtf8().constData())) return QString("%1 is not a VTK XML unstructured grid").arg(fr.path);
  reader->SetFileName(fr.path.toUtf8().constData());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  if (!grid || reader->GetErrorCode() != 0) return QString("%1: VTK could not read it").arg(fr.path);
  time_->setText(QString("t = %1 s (frame %2 of %3)").arg(fr.time, 0, 'f', 4).arg(i + 1).arg(frames_.size()));
  emit frameReady(grainsFromRunFrame(grid), fr.time);
  return {};
}

}  // namespace sp::ui
