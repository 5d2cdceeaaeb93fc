#pragma once
// The scene being edited: one sp::Scene shared by every dock. An edit is
// validated (io::validateScene and the funnel fill) before it replaces the
// scene; a refused edit changes nothing and returns the problems.
#include <QObject>
#include <QString>
#include <vector>

#include "io/scene_json.h"
#include "solver/backend.h"
#include "solver/fill.h"
#include "solver/scene.h"

namespace sp::ui {

class SceneDocument : public QObject {
  Q_OBJECT
 public:
  explicit SceneDocument(QObject* parent = nullptr);

  const Scene& scene() const { return scene_; }
  /// Initial grains of the current scene (the preview) and its resolved model.
  const std::vector<GrainInit>& grains() const { return grains_; }
  const ResolvedModel& model() const { return model_; }

  /// Validates `s`; when it is fine it becomes the scene and changed() is
  /// emitted. Otherwise nothing changes and the problems are returned.
  std::vector<io::SceneIssue> trySet(const Scene& s);
  /// The problems `s` would have (validation, fill), without applying it.
  static std::vector<io::SceneIssue> check(const Scene& s, std::vector<GrainInit>* grains = nullptr);

  /// Loads a scene file; on failure returns the formatted problems and keeps the current scene.
  /// `remember`: it becomes fileName() (false for a run folder's scene.json, which Save must not default to).
  QString load(const QString& path, bool remember = true);
  /// Writes the fully resolved scene as JSON; returns an error message or empty.
  QString save(const QString& path) const;

  const QString& fileName() const { return fileName_; }
  /// Layer colours indexed by layer (grey for layers without one).
  std::vector<std::array<double, 3>> layerColours() const;

 signals:
  void changed();

 private:
  Scene scene_;
  std::vector<GrainInit> grains_;
  ResolvedModel model_;
  QString fileName_;
};

}  // namespace sp::ui
