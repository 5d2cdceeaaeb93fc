// End to end on the io side: the two-spheres example scene through the CPU
// backend into a run folder that VTK reads back.
#include <gtest/gtest.h>
#include <unistd.h>

#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <filesystem>
#include <fstream>

#include "io/run_writer.h"
#include "io/scene_json.h"
#include "solver/backend.h"

namespace fs = std::filesystem;
using namespace sp;
using namespace sp::io;

TEST(RunPipeline, TwoSpheresScene) {
  const SceneParse p = parseSceneFile(std::string(SANDPILE_SOURCE_DIR) + "/resources/scenes/two-spheres.json");
  ASSERT_TRUE(p.ok()) << formatIssues(p.issues);
  const Scene& scene = p.scene;
  const FillResult fill = buildInitialGrains(scene);
  ASSERT_TRUE(fill.error.empty()) << fill.error;
  const ResolvedModel model = resolveModel(scene, fill.grains);
  ASSERT_TRUE(model.refusal.empty()) << model.refusal;
  auto backend = makeCpuBackend(scene, fill.grains, model, Precision::Double, 1);

  const fs::path d = fs::temp_directory_path() / ("sandpile_io_pipeline_" + std::to_string(::getpid()));
  fs::remove_all(d);
  std::string error;
  auto run = RunFolder::create(d.string(), false, error);
  ASSERT_TRUE(run) << error;
  run->writeScene(sceneToJson(scene));
  run->writeFunnelGeometry(scene);
  const auto colors = layerColors(scene);
  const std::int64_t perFrame = std::llround(scene.integration.frameIntervalS / model.stepS);
  const int frames = int(std::llround(scene.integration.durationS / scene.integration.frameIntervalS));
  run->writeFrame(backend->snapshot(), colors);
  for (int f = 0; f < frames; ++f) {
    backend->step(perFrame);
    run->appendEnergy(backend->sample());
    run->writeFrame(backend->snapshot(), colors, {true, true});
  }
  run->flushEnergy();
  run->writeFinalGrains(backend->snapshot());
  EXPECT_FALSE(backend->diagnostic().failed) << backend->diagnostic().message();
  ASSERT_EQ(run->frames().size(), size_t(frames + 1));

  vtkNew<vtkXMLUnstructuredGridReader> reader;
  reader->SetFileName(run->path(run->frames().back().second).c_str());
  reader->Update();
  vtkUnstructuredGrid* g = reader->GetOutput();
  EXPECT_EQ(g->GetNumberOfPoints(), backend->sphereCount());
  EXPECT_NE(g->GetPointData()->GetArray("force"), nullptr);
  // The spheres met and rebounded: the left one (layer 0) now moves left.
  EXPECT_LT(g->GetPointData()->GetArray("velocity")->GetComponent(0, 0), 0.0);
  EXPECT_EQ(g->GetPointData()->GetArray("color")->GetComponent(1, 2), 0xb4);
  for (const char* f : {"scene.json", "funnel.vtp", "energy.csv", "sandpile.pvd", "final_grains.csv"})
    EXPECT_TRUE(fs::exists(d / f)) << f;
  fs::remove_all(d);
}
