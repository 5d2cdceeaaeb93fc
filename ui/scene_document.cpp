#include "ui/scene_document.h"

#include <algorithm>

#include "io/atomic_file.h"

namespace sp::ui {

SceneDocument::SceneDocument(QObject* parent) : QObject(parent) {
  Scene s = io::defaultScene();
  std::vector<GrainInit> g;
  if (check(s, &g).empty()) {
    scene_ = s;
    grains_ = std::move(g);
    model_ = resolveModel(scene_, grains_);
  }
}

std::vector<io::SceneIssue> SceneDocument::check(const Scene& s, std::vector<GrainInit>* grains) {
  std::vector<io::SceneIssue> issues = io::validateScene(s);
  if (!issues.empty()) return issues;
  FillResult fill = buildInitialGrains(s);
  if (!fill.error.empty()) {
    issues.push_back({"fill.layers", fill.error});
    return issues;
  }
  if (fill.grains.empty()) {
    issues.push_back({"fill.layers", "the scene has no grains"});
    return issues;
  }
  if (grains) *grains = std::move(fill.grains);
  return issues;
}

std::vector<io::SceneIssue> SceneDocument::trySet(const Scene& s) {
  std::vector<GrainInit> g;
  std::vector<io::SceneIssue> issues = check(s, &g);
  if (!issues.empty()) return issues;
  scene_ = s;
  grains_ = std::move(g);
  model_ = resolveModel(scene_, grains_);
  emit changed();
  return issues;
}

QString SceneDocument::load(const QString& path, bool remember) {
  io::SceneParse parse = io::parseSceneFile(path.toStdString());
  if (!parse.ok()) return QString::fromStdString(io::formatIssues(parse.issues));
  std::vector<io::SceneIssue> issues = trySet(parse.scene);
  if (!issues.empty()) return QString::fromStdString(io::formatIssues(issues));
  if (remember) fileName_ = path;
  return {};
}

QString SceneDocument::save(const QString& path) const {
  std::string error;
  if (!io::writeFileAtomically(path.toStdString(), io::sceneToJson(scene_).dump(2) + "\n", error))
    return QString::fromStdString(error);
  return {};
}

std::vector<std::array<double, 3>> SceneDocument::layerColours() const {
  std::vector<std::array<double, 3>> c;
  for (const Layer& l : scene_.fill.layers) c.push_back(l.colorRgb);
  int maxLayer = 0;
  for (const GrainInit& g : grains_) maxLayer = std::max(maxLayer, g.layer);
  for (const ExplicitGrain& g : scene_.grains) maxLayer = std::max(maxLayer, g.layer);
  while (int(c.size()) <= maxLayer) c.push_back({0.8, 0.7, 0.4});
  return c;
}

}  // namespace sp::ui
