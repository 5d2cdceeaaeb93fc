// Reading a run folder back (io/run_reader.h) and what RunFolder refuses to
// write: a good .pvd and .vtu read; a truncated, empty, foreign or
// non-finite one is an error naming the file; a NaN sample or snapshot is
// left out of the folder, so that every file of it parses.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <vtkUnstructuredGrid.h>

#include "io/run_reader.h"
#include "io/run_writer.h"

namespace fs = std::filesystem;
using namespace sp;
using namespace sp::io;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("sandpile_reader_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

void writeText(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

Snapshot twoSpheres(double t) {
  Snapshot s;
  s.timeS = t;
  s.grainId = {0, 1};
  s.grainLayer = {0, 0};
  s.grainRegion = {0, 2};
  s.grainPositionM = {{0, 0, 0.01}, {0.001, 0, 0.0001}};
  s.grainVelocityMps = {{0, 0, -1}, {0, 0, 0}};
  s.grainAngularVelocityRadps = {{0, 0, 0}, {0, 0, 0}};
  s.grainOrientation = {{0, 0, 0, 1}, {0, 0, 0, 1}};
  s.spherePositionM = s.grainPositionM;
  s.sphereVelocityMps = s.grainVelocityMps;
  s.sphereRadiusM = {1e-4, 1e-4};
  s.sphereGrain = {0, 1};
  s.sphereForceN = {{0, 0, 0}, {0, 0, 0}};
  return s;
}

const std::vector<std::array<double, 3>> kColors = {{1, 0, 0}};

struct Folder {
  fs::path dir;
  std::optional<RunFolder> run;
  explicit Folder(const std::string& name) : dir(scratch(name)) {
    std::string error;
    run = RunFolder::create(dir.string(), false, error);
  }
  ~Folder() { fs::remove_all(dir); }
};

TEST(RunReader, ReadsWhatRunFolderWrites) {
  Folder f("good");
  ASSERT_TRUE(f.run);
  f.run->writeFrame(twoSpheres(0), kColors);
  f.run->writeFrame(twoSpheres(0.5), kColors);
  std::vector<PvdFrame> frames;
  std::string error;
  ASSERT_TRUE(readPvd((f.dir / "sandpile.pvd").string(), frames, error)) << error;
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].timeS, 0.5);
  EXPECT_EQ(frames[1].file, "frames/frame_000001.vtu");
  const auto grid = readVtuFrame((f.dir / frames[1].file).string(), error);
  ASSERT_TRUE(grid) << error;
  EXPECT_EQ(grid->GetNumberOfPoints(), 2);
}

TEST(RunReader, ATruncatedOrEmptyFrameIsAnErrorNamingTheFile) {
  Folder f("truncated");
  ASSERT_TRUE(f.run);
  const std::string path = f.run->writeFrame(twoSpheres(0), kColors);
  const auto size = fs::file_size(path);
  std::string error;
  for (const double keep : {0.9, 0.5, 0.1, 0.0}) {
    fs::resize_file(path, std::uintmax_t(double(size) * keep));
    EXPECT_FALSE(readVtuFrame(path, error)) << "kept " << keep;
    EXPECT_EQ(error.rfind(path, 0), 0u) << error;
  }
  EXPECT_FALSE(readVtuFrame((f.dir / "nope.vtu").string(), error));
  EXPECT_NE(error.find("does not exist"), std::string::npos) << error;
  writeText(f.dir / "text.vtu", "hello");
  EXPECT_FALSE(readVtuFrame((f.dir / "text.vtu").string(), error));
  EXPECT_FALSE(readVtuFrame(f.dir.string(), error)) << "a folder";
}

TEST(RunReader, BadPvdFilesAreErrorsNamingTheFile) {
  const fs::path d = scratch("pvd");
  fs::create_directories(d);
  const std::string p = (d / "sandpile.pvd").string();
  std::vector<PvdFrame> frames;
  std::string error;
  const char* bad[] = {"", "not xml <<<", "<?xml version=\"1.0\"?><VTKFile type=\"UnstructuredGrid\"></VTKFile>",
                       "<VTKFile type=\"Collection\"><Collection><DataSet file=\"a.vtu\"/></Collection></VTKFile>",
                       "<VTKFile type=\"Collection\"><Collection><DataSet timestep=\"nan\" file=\"a.vtu\"/></Collection></VTKFile>",
                       "<VTKFile type=\"Collection\"><Collection><DataSet timestep=\"1e999\" file=\"a.vtu\"/></Collection></VTKFile>",
                       "<VTKFile type=\"Collection\"><Collection><DataSet timestep=\"0\" file=\"\"/></Collection></VTKFile>",
                       "<VTKFile type=\"Collection\"><Collection><DataSet timestep=\"0\" file=\"a.vtu\"/>"};
  for (const char* text : bad) {
    writeText(p, text);
    EXPECT_FALSE(readPvd(p, frames, error)) << text;
    EXPECT_EQ(error.rfind(p, 0), 0u) << error;
    EXPECT_TRUE(frames.empty());
  }
  EXPECT_FALSE(readPvd((d / "missing.pvd").string(), frames, error));
  fs::remove_all(d);
}

TEST(RunFolderFinite, NonFiniteSamplesAndSnapshotsAreLeftOut) {
  Folder f("finite");
  ASSERT_TRUE(f.run);
  EnergySample good;
  good.timeS = 0;
  f.run->appendEnergy(good);
  EnergySample bad = good;
  bad.timeS = 1e-4;
  bad.kineticPileJ[1] = std::numeric_limits<double>::quiet_NaN();
  f.run->appendEnergy(bad);
  bad.kineticPileJ[1] = 0;
  bad.potentialJ = std::numeric_limits<double>::infinity();
  f.run->appendEnergy(bad);
  f.run->flushEnergy();
  EXPECT_EQ(f.run->energyRows(), 1u);
  EXPECT_EQ(f.run->skippedNonFinite(), 2);

  EXPECT_FALSE(f.run->writeFrame(twoSpheres(0), kColors).empty());
  Snapshot nan = twoSpheres(1e-4);
  nan.spherePositionM[1].z = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(f.run->writeFrame(nan, kColors).empty());
  EXPECT_EQ(f.run->frames().size(), 1u);
  f.run->writeFinalGrains(nan);
  EXPECT_FALSE(fs::exists(f.dir / "final_grains.csv"));
  Snapshot q = twoSpheres(1e-4);
  q.grainOrientation[0].w = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(f.run->writeFrame(q, kColors).empty());
  EXPECT_EQ(f.run->skippedNonFinite(), 5);
  std::vector<PvdFrame> frames;
  std::string error;
  ASSERT_TRUE(readPvd((f.dir / "sandpile.pvd").string(), frames, error)) << error;
  EXPECT_EQ(frames.size(), 1u);
}

TEST(RunReader, AFrameWithoutPointsIsValid) {
  Folder f("empty-frame");
  ASSERT_TRUE(f.run);
  Snapshot s;
  const std::string path = f.run->writeFrame(s, kColors);
  std::string error;
  const auto grid = readVtuFrame(path, error);
  ASSERT_TRUE(grid) << error;
  EXPECT_EQ(grid->GetNumberOfPoints(), 0);
}

}  // namespace
