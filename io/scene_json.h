#pragma once
// Scene files: JSON <-> sp::Scene. Parsing fills in the defaults of the
// struct initialisers in solver/scene.h, and validation lists every problem
// with the key path that holds it (docs/scene-format.md documents each key).
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/scene.h"

namespace sp::io {

/// One problem of a scene: where (`funnel.outlet_radius_m`,
/// `fill.layers[2].color`, or the file name for syntax errors) and what.
struct SceneIssue {
  std::string path;
  std::string message;
};

struct SceneParse {
  Scene scene;
  std::vector<SceneIssue> issues;
  bool ok() const { return issues.empty(); }
};

/// Parses and validates a scene. Missing keys take the struct defaults;
/// unknown keys, wrong types and out-of-range values are issues.
SceneParse parseScene(const nlohmann::json& j);
/// As parseScene; a JSON syntax error becomes one issue with line and column.
SceneParse parseSceneText(const std::string& text, const std::string& sourceName);
/// As parseSceneText on the file's content; a missing file is an issue.
SceneParse parseSceneFile(const std::string& path);

/// Range and consistency checks on a scene built in code (parseScene runs
/// them too). Paths use the JSON key names.
std::vector<SceneIssue> validateScene(const Scene& scene);

/// The fully resolved scene, every key present: parseScene(sceneToJson(s))
/// gives back s exactly.
nlohmann::json sceneToJson(const Scene& scene);

/// "path: message"
std::string formatIssue(const SceneIssue& issue);
/// One formatted issue per line.
std::string formatIssues(const std::vector<SceneIssue>& issues);

/// The built-in default funnel scene, compiled from resources/scenes/default.json.
std::string defaultSceneText();
/// defaultSceneText() parsed; throws std::logic_error if it does not validate.
Scene defaultScene();

/// Enum names as they appear in scene files.
std::string_view toString(NormalModel v);
std::string_view toString(DampingSource v);
std::string_view toString(TangentialModel v);
std::string_view toString(RollingModel v);
std::string_view toString(Integrator v);
std::string_view toString(TimeStepPolicy v);
std::string_view toString(GrainShapeKind v);
std::string_view toString(FillMode v);
std::string_view toString(FillSourceKind v);

}  // namespace sp::io
