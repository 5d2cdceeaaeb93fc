// libFuzzer target: any bytes as a scene file. The parser and validator must
// answer with issues (each with a path and a message), never crash, throw or
// hang; a scene that validates must survive the round trip through its fully
// resolved JSON (scene.json of a run) unchanged (io/scene_json.h promises it).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "io/scene_json.h"

namespace {

[[noreturn]] void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "scene_fuzzer: %s\n%s\n", what, detail.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sp::io;
  const std::string text(reinterpret_cast<const char*>(data), size);
  const SceneParse p = parseSceneText(text, "fuzz.json");
  for (const SceneIssue& i : p.issues) {
    if (i.path.empty() || i.message.empty()) fail("an issue without a path or a message", formatIssue(i));
    (void)formatIssue(i);
  }
  if (!p.ok()) return 0;
  const nlohmann::json resolved = sceneToJson(p.scene);
  const std::string again = resolved.dump(2);
  const SceneParse q = parseSceneText(again, "scene.json");
  if (!q.ok()) fail("the resolved scene does not validate", formatIssues(q.issues) + again);
  if (sceneToJson(q.scene) != resolved) fail("the resolved scene changes on a second round trip", again);
  return 0;
}
