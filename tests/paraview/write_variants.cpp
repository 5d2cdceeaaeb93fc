// Test helper for tests/paraview: runs a scene on the CPU backend (1 thread)
// and writes the same frames in three layouts, so that pvbatch can compare
// them (the CLI flags --partitions / --per-grain belong to app/):
//   OUT/serial   per-sphere frame_NNNNNN.vtu (as `sandpile run`, default options)
//   OUT/parts    frame_NNNNNN.pvtu with P spatial pieces (FrameOptions::partitions)
//   OUT/grains   per-grain frame_NNNNNN.vtu (FrameOptions::perGrain)
// Usage: pv_write_variants SCENE.json OUT [DURATION_S] [PARTITIONS]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "io/run_writer.h"
#include "io/scene_json.h"
#include "solver/backend.h"
#include "solver/fill.h"

using namespace sp;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: pv_write_variants SCENE.json OUT [DURATION_S] [PARTITIONS]\n";
    return 2;
  }
  io::SceneParse p = io::parseSceneFile(argv[1]);
  if (!p.ok()) {
    std::cerr << io::formatIssues(p.issues) << "\n";
    return 2;
  }
  Scene scene = p.scene;
  if (argc > 3) scene.integration.durationS = std::atof(argv[3]);
  const int partitions = argc > 4 ? std::atoi(argv[4]) : 4;
  const FillResult fill = buildInitialGrains(scene);
  if (!fill.error.empty()) { std::cerr << fill.error << "\n"; return 2; }
  const ResolvedModel model = resolveModel(scene, fill.grains);
  if (!model.refusal.empty()) { std::cerr << model.refusal << "\n"; return 2; }
  auto backend = makeCpuBackend(scene, fill.grains, model, Precision::Double, 1);

  const std::string out = argv[2];
  const char* names[3] = {"serial", "parts", "grains"};
  io::FrameOptions opts[3];
  opts[1].partitions = partitions;
  opts[2].perGrain = true;
  std::vector<io::RunFolder> folders;
  for (const char* n : names) {
    std::string error;
    auto f = io::RunFolder::create(out + "/" + n, true, error);
    if (!f) { std::cerr << error << "\n"; return 1; }
    f->writeScene(io::sceneToJson(scene));
    f->writeFunnelGeometry(scene);
    folders.push_back(std::move(*f));
  }
  const auto colors = io::layerColors(scene);
  const auto write = [&] {
    const Snapshot s = backend->snapshot();
    for (int k = 0; k < 3; ++k) folders[size_t(k)].writeFrame(s, colors, opts[k]);
  };
  const std::int64_t perFrame = std::max<std::int64_t>(1, std::llround(scene.integration.frameIntervalS / model.stepS));
  const int frames = int(std::llround(scene.integration.durationS / scene.integration.frameIntervalS));
  write();
  for (int f = 0; f < frames; ++f) {
    backend->step(perFrame);
    write();
    if (backend->diagnostic().failed) { std::cerr << backend->diagnostic().message() << "\n"; return 3; }
  }
  std::cout << "grains " << backend->grainCount() << " spheres " << backend->sphereCount() << " frames "
            << frames + 1 << "\n";
  return 0;
}
