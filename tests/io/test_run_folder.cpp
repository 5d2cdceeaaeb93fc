// Run folders: refusal without --force, energy.csv, frames read back with
// VTK's XML readers, the PVD collection, final_grains.csv, funnel.vtp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <vtkCellData.h>
#include <vtkCellTypes.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "io/run_writer.h"
#include "io/scene_json.h"

namespace fs = std::filesystem;
using namespace sp;
using namespace sp::io;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("sandpile_io_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

/// Two grains: a tetrahedral clump of 4 spheres (layer 1) and a single sphere (layer 0).
Snapshot makeSnapshot(double t) {
  Snapshot s;
  s.timeS = t;
  s.step = std::int64_t(t * 1e5);
  s.grainId = {7, 9};
  s.grainLayer = {1, 0};
  s.grainRegion = {0, 2};
  s.grainPositionM = {{0.001, 0.002, 0.03 - t}, {0.1 + 0.2, 0, 1e-4}};
  s.grainVelocityMps = {{0, 0, -1}, {0, 0, 0}};
  s.grainAngularVelocityRadps = {{1, 2, 3}, {0, 0, 0.5}};
  s.grainOrientation = {{0, 0, 0, 1}, {0.5, 0.5, 0.5, 0.5}};
  for (int k = 0; k < 4; ++k) {
    s.spherePositionM.push_back({0.001 + 1e-4 * k, 0.002, 0.03 - t});
    s.sphereVelocityMps.push_back({0.0, 3.0, -4.0});
    s.sphereRadiusM.push_back(125e-6);
    s.sphereGrain.push_back(0);
    s.sphereForceN.push_back({0, 0, -1e-6 * k});
  }
  s.spherePositionM.push_back({0.3, 0, 1e-4});
  s.sphereVelocityMps.push_back({0, 0, 0});
  s.sphereRadiusM.push_back(2e-4);
  s.sphereGrain.push_back(1);
  s.sphereForceN.push_back({0, 0, 0});
  return s;
}

const std::vector<std::array<double, 3>> kColors = {{1, 0, 0}, {0, 0.5, 1}};

size_t temporaries(const fs::path& d) {
  size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(d))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) ++n;
  return n;
}

}  // namespace

TEST(RunFolder, CreatesFramesFolder) {
  const fs::path d = scratch("create");
  std::string error;
  auto run = RunFolder::create(d.string(), false, error);
  ASSERT_TRUE(run) << error;
  EXPECT_TRUE(fs::is_directory(d / "frames"));
  // An existing empty folder is fine without force.
  fs::remove_all(d);
  fs::create_directories(d);
  EXPECT_TRUE(RunFolder::create(d.string(), false, error)) << error;
  fs::remove_all(d);
}

TEST(RunFolder, RefusesNonEmptyWithoutForce) {
  const fs::path d = scratch("refuse");
  std::string error;
  {
    auto run = RunFolder::create(d.string(), false, error);
    ASSERT_TRUE(run) << error;
    run->writeScene(sceneToJson(defaultScene()));
    run->writeFrame(makeSnapshot(0), kColors);
  }
  { std::ofstream(d / "notes.txt") << "mine"; }
  error.clear();
  EXPECT_FALSE(RunFolder::create(d.string(), false, error));
  EXPECT_NE(error.find(d.string()), std::string::npos) << error;
  EXPECT_NE(error.find("--force"), std::string::npos) << error;
  EXPECT_TRUE(fs::exists(d / "scene.json"));

  auto run = RunFolder::create(d.string(), true, error);
  ASSERT_TRUE(run) << error;
  EXPECT_FALSE(fs::exists(d / "scene.json"));
  EXPECT_FALSE(fs::exists(d / "sandpile.pvd"));
  EXPECT_FALSE(fs::exists(d / "frames" / "frame_000000.vtu"));
  EXPECT_TRUE(fs::is_directory(d / "frames"));
  EXPECT_EQ(slurp(d / "notes.txt"), "mine") << "files that are not run output are left alone";
  fs::remove_all(d);
}

TEST(RunFolder, RefusesAFile) {
  const fs::path d = scratch("file");
  { std::ofstream(d.string()) << "x"; }
  std::string error;
  EXPECT_FALSE(RunFolder::create(d.string(), true, error));
  EXPECT_NE(error.find("not a folder"), std::string::npos) << error;
  fs::remove(d);
}

TEST(RunFolder, SceneAndRunInfo) {
  const fs::path d = scratch("json");
  std::string error;
  auto run = RunFolder::create(d.string(), false, error);
  ASSERT_TRUE(run) << error;
  const Scene s = defaultScene();
  run->writeScene(sceneToJson(s));
  run->writeRunInfo({{"backend", "cpu"}, {"steps", 12}});
  const SceneParse back = parseSceneFile((d / "scene.json").string());
  ASSERT_TRUE(back.ok()) << formatIssues(back.issues);
  EXPECT_EQ(sceneToJson(back.scene), sceneToJson(s));
  EXPECT_EQ(nlohmann::json::parse(slurp(d / "run.json"))["steps"], 12);
  EXPECT_EQ(temporaries(d), 0u);
  fs::remove_all(d);
}

TEST(RunFolder, EnergyCsv) {
  const fs::path d = scratch("energy");
  std::string error;
  auto run = RunFolder::create(d.string(), false, error);
  ASSERT_TRUE(run) << error;
  for (int i = 0; i < 3; ++i) {
    EnergySample e;
    e.timeS = 1e-4 * i;
    e.potentialJ = 0.1 + 0.2;
    e.kineticJ = 1.0 / 3.0;
    e.kineticPileJ[2] = 1e-300;
    e.rotationalJ[0] = -0.0;
    e.grainsPerRegion[0] = 10 - i;
    e.grainsPerRegion[2] = i;
    e.maxOverlapRatio = 0.015625;
    e.kineticFlankJ = 0.25 * i;
    e.pileMassKg = 1e-6 * i;
    e.removedGrains = 3 * i;
    e.potentialPileJ = 0.125 * i;
    run->appendEnergy(e);
    run->flushEnergy();
  }
  const auto rows = lines(slurp(d / "energy.csv"));
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0], energyCsvHeader());
  EXPECT_EQ(rows[0],
            "time,potential,kinetic,kinetic_pile_x,kinetic_pile_y,kinetic_pile_z,kinetic_stream_x,kinetic_stream_y,"
            "kinetic_stream_z,rotational_x,rotational_y,rotational_z,grains_funnel,grains_stream,grains_pile,"
            "max_overlap_ratio,kinetic_flank,pile_mass,removed_grains,potential_pile");
  std::vector<std::string> cells;
  std::istringstream row(rows[3]);
  for (std::string c; std::getline(row, c, ',');) cells.push_back(c);
  ASSERT_EQ(cells.size(), 20u);
  EXPECT_EQ(std::stod(cells[0]), 2e-4);
  EXPECT_EQ(std::stod(cells[1]), 0.1 + 0.2) << "full precision";
  EXPECT_EQ(std::stod(cells[2]), 1.0 / 3.0);
  EXPECT_EQ(std::stod(cells[5]), 1e-300);
  EXPECT_EQ(cells[12], "8");
  EXPECT_EQ(cells[14], "2");
  EXPECT_EQ(std::stod(cells[15]), 0.015625);
  EXPECT_EQ(std::stod(cells[16]), 0.5);
  EXPECT_EQ(std::stod(cells[17]), 2e-6);
  EXPECT_EQ(cells[18], "6");
  EXPECT_EQ(std::stod(cells[19]), 0.25);
  fs::remove_all(d);
}

TEST(RunFolder, FramesReadBackWithVtk) {
  const fs::path d = scratch("frames");
  std::string error;
  auto run = RunFolder::create(d.string(), false, error);
  ASSERT_TRUE(run) << error;
  const std::vector<double> times = {0.0, 0.01, 0.02 + 1e-12};
  for (size_t f = 0; f < times.size(); ++f) {
    FrameOptions opt;
    opt.force = opt.orientation = (f == 2);
    run->writeFrame(makeSnapshot(times[f]), kColors, opt);
  }
  EXPECT_EQ(temporaries(d), 0u);
  for (size_t f = 0; f < times.size(); ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06zu.vtu", f);
    const fs::path file = d / "frames" / name;
    ASSERT_TRUE(fs::exists(file)) << file;
    const std::string head = slurp(file).substr(0, 400);
    EXPECT_NE(head.find("vtkZLibDataCompressor"), std::string::npos) << "compressed";
    EXPECT_NE(slurp(file).find("<AppendedData encoding=\"raw\">"), std::string::npos) << "binary, appended";

    vtkNew<vtkXMLUnstructuredGridReader> reader;
    reader->SetFileName(file.c_str());
    reader->Update();
    vtkUnstructuredGrid* g = reader->GetOutput();
    ASSERT_EQ(g->GetNumberOfPoints(), 5);
    ASSERT_EQ(g->GetNumberOfCells(), 5);
    for (vtkIdType c = 0; c < 5; ++c) EXPECT_EQ(g->GetCellType(c), VTK_VERTEX);
    EXPECT_NEAR(g->GetPoint(0)[2], 0.03 - times[f], 1e-15);
    vtkPointData* pd = g->GetPointData();
    struct Expect { const char* name; int components; int type; };
    std::vector<Expect> expected = {{"grain_id", 1, VTK_INT},     {"layer", 1, VTK_INT},
                                    {"color", 3, VTK_UNSIGNED_CHAR}, {"radius", 1, VTK_DOUBLE},
                                    {"velocity", 3, VTK_DOUBLE},   {"angular_velocity", 3, VTK_DOUBLE},
                                    {"speed", 1, VTK_DOUBLE},      {"region", 1, VTK_INT}};
    if (f == 2) {
      expected.push_back({"force", 3, VTK_DOUBLE});
      expected.push_back({"orientation", 4, VTK_DOUBLE});
    }
    EXPECT_EQ(pd->GetNumberOfArrays(), int(expected.size()));
    for (const Expect& e : expected) {
      vtkDataArray* a = pd->GetArray(e.name);
      ASSERT_NE(a, nullptr) << e.name;
      EXPECT_EQ(a->GetNumberOfComponents(), e.components) << e.name;
      EXPECT_EQ(a->GetNumberOfTuples(), 5) << e.name;
      EXPECT_EQ(a->GetDataType(), e.type) << e.name;
    }
    EXPECT_EQ(pd->GetArray("grain_id")->GetTuple1(0), 7);
    EXPECT_EQ(pd->GetArray("grain_id")->GetTuple1(4), 9);
    EXPECT_EQ(pd->GetArray("layer")->GetTuple1(3), 1);
    EXPECT_EQ(pd->GetArray("region")->GetTuple1(4), 2);
    EXPECT_EQ(pd->GetArray("color")->GetComponent(0, 0), 0);
    EXPECT_EQ(pd->GetArray("color")->GetComponent(0, 1), 128);
    EXPECT_EQ(pd->GetArray("color")->GetComponent(0, 2), 255);
    EXPECT_EQ(pd->GetArray("color")->GetComponent(4, 0), 255);
    EXPECT_DOUBLE_EQ(pd->GetArray("speed")->GetTuple1(1), 5.0);
    EXPECT_DOUBLE_EQ(pd->GetArray("radius")->GetTuple1(4), 2e-4);
    EXPECT_DOUBLE_EQ(pd->GetArray("angular_velocity")->GetComponent(2, 1), 2.0);
    if (f == 2) {
      EXPECT_DOUBLE_EQ(pd->GetArray("force")->GetComponent(3, 2), -3e-6);
      EXPECT_DOUBLE_EQ(pd->GetArray("orientation")->GetComponent(4, 3), 0.5);
    }
    vtkDataArray* time = g->GetFieldData()->GetArray("TIME");
    ASSERT_NE(time, nullptr);
    EXPECT_EQ(time->GetNumberOfTuples(), 1);
    EXPECT_EQ(time->GetTuple1(0), times[f]);
  }

  // The PVD lists every frame with its simulation time, relative paths.
  const std::string pvd = slurp(d / "sandpile.pvd");
  EXPECT_NE(pvd.find("type=\"Collection\""), std::string::npos);
  const std::regex dataset(R"re(<DataSet\s+timestep="([^"]+)"[^>]*\sfile="([^"]+)"\s*/>)re");
  std::vector<std::pair<double, std::string>> listed;
  for (auto it = std::sregex_iterator(pvd.begin(), pvd.end(), dataset); it != std::sregex_iterator(); ++it)
    listed.emplace_back(std::stod((*it)[1]), (*it)[2]);
  ASSERT_EQ(listed.size(), times.size()) << pvd;
  for (size_t f = 0; f < times.size(); ++f) {
    EXPECT_EQ(listed[f].first, times[f]);
    EXPECT_TRUE(fs::path(listed[f].second).is_relative());
    EXPECT_TRUE(fs::exists(d / listed[f].second)) << listed[f].second;
  }
  EXPECT_EQ(run->frames().size(), times.size());
  fs::remove_all(d);
}

TEST(RunFolder, InconsistentSnapshotThrows) {
  const fs::path d = scratch("bad_snapshot");
  std::string error;
  auto run = RunFolder::create(d.string(), false, error);
  ASSERT_TRUE(run) << error;
  Snapshot s = makeSnapshot(0);
  s.sphereGrain[2] = 5;
  EXPECT_THROW(run->writeFrame(s, kColors), std::runtime_error);
  EXPECT_FALSE(fs::exists(d / "frames" / "frame_000000.vtu"));
  EXPECT_TRUE(run->frames().empty());
  fs::remove_all(d);
}

TEST(RunFolder, FinalGrains) {
  const fs::path d = scratch("final");
  std::string error;
  auto run = RunFolder::create(d.string(), false, error);
  ASSERT_TRUE(run) << error;
  run->writeFinalGrains(makeSnapshot(0.5));
  const auto rows = lines(slurp(d / "final_grains.csv"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0], "grain_id,x,y,z,layer,region");
  EXPECT_EQ(rows[2].substr(0, 2), "9,");
  EXPECT_NE(rows[2].find("0.30000000000000004"), std::string::npos) << rows[2];
  EXPECT_EQ(rows[2].substr(rows[2].size() - 4), ",0,2");
  fs::remove_all(d);
}

TEST(RunFolder, FunnelGeometryReadsBack) {
  const fs::path d = scratch("funnel");
  std::string error;
  auto run = RunFolder::create(d.string(), false, error);
  ASSERT_TRUE(run) << error;
  const Scene s = defaultScene();
  run->writeFunnelGeometry(s);
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName((d / "funnel.vtp").c_str());
  reader->Update();
  vtkPolyData* p = reader->GetOutput();
  EXPECT_GT(p->GetNumberOfPoints(), 64 * 10);
  vtkDataArray* part = p->GetCellData()->GetArray("part");
  ASSERT_NE(part, nullptr);
  ASSERT_EQ(part->GetNumberOfTuples(), p->GetNumberOfCells());
  std::set<int> parts;
  vtkIdType floorCell = -1;
  for (vtkIdType c = 0; c < p->GetNumberOfCells(); ++c) {
    parts.insert(int(part->GetTuple1(c)));
    if (part->GetTuple1(c) == 1) floorCell = c;
  }
  EXPECT_EQ(parts, (std::set<int>{0, 1}));
  ASSERT_GE(floorCell, 0);
  EXPECT_EQ(p->GetCellType(floorCell), VTK_QUAD);
  double b[6];
  p->GetCell(floorCell)->GetBounds(b);
  EXPECT_DOUBLE_EQ(b[0], s.domain.minM.x);
  EXPECT_DOUBLE_EQ(b[1], s.domain.maxM.x);
  EXPECT_DOUBLE_EQ(b[3], s.domain.maxM.y);
  EXPECT_DOUBLE_EQ(b[4], 0.0);
  EXPECT_DOUBLE_EQ(b[5], 0.0);
  p->GetBounds(b);
  EXPECT_NEAR(b[5], s.funnel.outletHeightM + s.funnel.coneHeightM + s.funnel.wallThicknessM, 1e-3);
  fs::remove_all(d);
}

namespace {
EnergySample sampleAt(double t) {
  EnergySample e;
  e.timeS = t;
  e.potentialJ = 1.0 + t;
  e.grainsPerRegion[2] = 3;
  return e;
}
}  // namespace

// energy.csv is appended a frame at a time: the rows already on disk are
// never rewritten (their bytes stay as they were), the writer keeps only the
// rows since the last flush, and resume keeps exactly the bytes and frames a
// checkpoint counts: later whole rows, a row cut by a kill, later frames'
// files (also one the .pvd does not list yet) all go.
TEST(RunFolder, EnergyRowsAreAppendedAndResumeKeepsWhatTheCheckpointCounts) {
  const fs::path d = scratch("append");
  std::string error;
  auto run = RunFolder::create(d.string(), false, error);
  ASSERT_TRUE(run) << error;
  for (int i = 0; i < 3; ++i) run->appendEnergy(sampleAt(1e-4 * i));
  EXPECT_EQ(run->energyRows(), 3u);
  EXPECT_EQ(run->energyRowsOnDisk(), 0);
  run->flushEnergy();
  run->writeFrame(makeSnapshot(2e-4), kColors);
  const std::string atCheckpoint = slurp(d / "energy.csv");
  const std::int64_t bytes = run->energyBytesOnDisk(), rows = run->energyRowsOnDisk();
  EXPECT_EQ(rows, 3);
  EXPECT_EQ(bytes, std::int64_t(atCheckpoint.size()));
  for (int i = 3; i < 6; ++i) run->appendEnergy(sampleAt(1e-4 * i));
  run->flushEnergy();
  const std::string later = slurp(d / "energy.csv");
  EXPECT_EQ(later.substr(0, atCheckpoint.size()), atCheckpoint) << "rows on disk are appended to, not rewritten";
  EXPECT_EQ(lines(later).size(), 7u);
  run->writeFrame(makeSnapshot(5e-4), kColors);
  std::ofstream(d / "frames" / "frame_000002.vtu") << "written before a kill stopped the .pvd";
  std::ofstream(d / "energy.csv", std::ios::app) << "0.0006,1.00";  // a row cut by a kill
  run.reset();

  // The checkpoint at t = 2e-4 s counted 3 rows, their bytes and 1 frame.
  EXPECT_FALSE(RunFolder::resume(d.string(), 2e-4, bytes + 1, rows, 1, error)) << "bytes that end inside a row";
  EXPECT_NE(error.find("energy.csv"), std::string::npos) << error;
  EXPECT_FALSE(RunFolder::resume(d.string(), 3e-4, bytes, rows, 1, error)) << "a last row at another time";
  EXPECT_FALSE(RunFolder::resume(d.string(), 2e-4, bytes, rows, 5, error)) << "more frames than the .pvd lists";
  EXPECT_NE(error.find("sandpile.pvd"), std::string::npos) << error;
  auto resumed = RunFolder::resume(d.string(), 2e-4, bytes, rows, 1, error);
  ASSERT_TRUE(resumed) << error;
  EXPECT_EQ(slurp(d / "energy.csv"), atCheckpoint);
  EXPECT_EQ(resumed->frames().size(), 1u);
  EXPECT_TRUE(fs::exists(d / "frames" / "frame_000000.vtu"));
  EXPECT_FALSE(fs::exists(d / "frames" / "frame_000001.vtu"));
  EXPECT_FALSE(fs::exists(d / "frames" / "frame_000002.vtu"));
  // It goes on appending after the kept bytes.
  resumed->appendEnergy(sampleAt(3e-4));
  resumed->flushEnergy();
  EXPECT_EQ(lines(slurp(d / "energy.csv")).size(), 5u);
  EXPECT_EQ(resumed->energyRows(), 4u);
  fs::remove_all(d);
}
