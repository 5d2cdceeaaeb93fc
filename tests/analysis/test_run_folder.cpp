#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "analysis/run_folder.h"

namespace fs = std::filesystem;
using namespace sp::analysis;

namespace {
fs::path freshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("sandpile-run-folder-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(RunFolder, FinalGrainsByColumnName) {
  const GrainPositions g = parseFinalGrainsCsv("layer,region,z,y,x,grain_id,extra\n0,2,0.003,0.002,0.001,7,9\n1,1,1e-3,0,0,8,9\n");
  ASSERT_EQ(g.x.size(), 2u);
  EXPECT_DOUBLE_EQ(g.x[0], 0.001);
  EXPECT_DOUBLE_EQ(g.y[0], 0.002);
  EXPECT_DOUBLE_EQ(g.z[0], 0.003);
  EXPECT_EQ(g.region, (std::vector<int>{2, 1}));
}

TEST(RunFolder, MalformedFinalGrainsNamesLineAndColumn) {
  try {
    parseFinalGrainsCsv("grain_id,x,y,z,layer,region\n0,0,0,0,0,2\n1,0,zz,0,0,2\n", "f.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3u);
    EXPECT_EQ(e.column(), 3u);
    EXPECT_NE(std::string(e.what()).find("f.csv, line 3, column 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parseFinalGrainsCsv("grain_id,x,y\n"), InputError);
  EXPECT_THROW(parseFinalGrainsCsv(""), InputError);
  const fs::path d = freshDir("grains");
  std::string msg;
  EXPECT_FALSE(readFinalGrains(d, msg).has_value());
  EXPECT_NE(msg.find("final_grains.csv not found"), std::string::npos) << msg;
  std::ofstream(d / "final_grains.csv") << "grain_id,x,y,z\n1,2\n";
  EXPECT_FALSE(readFinalGrains(d, msg).has_value());
  EXPECT_NE(msg.find("line 2"), std::string::npos) << msg;
  fs::remove_all(d);
}

TEST(RunFolder, MissingEnergyCsvNamesTheFile) {
  const fs::path d = freshDir("energy");
  try {
    readEnergyCsv(d);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((d / "energy.csv").string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  fs::create_directories(d / "energy.csv");
  EXPECT_THROW(readEnergyCsv(d), InputError);  // a directory, not a file
  fs::remove_all(d);
}

TEST(RunFolder, AtomicWriteReplacesAndLeavesNoTemporaries) {
  const fs::path d = freshDir("atomic");
  const fs::path out = ensureAnalysisDir(d);
  EXPECT_TRUE(fs::is_directory(out));
  writeFileAtomic(out / "a.txt", "first");
  writeFileAtomic(out / "a.txt", "second, longer");
  std::ifstream in(out / "a.txt");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "second, longer");
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(out)) {
    ++files;
    EXPECT_EQ(e.path().filename(), "a.txt");
  }
  EXPECT_EQ(files, 1u);
  EXPECT_THROW(writeFileAtomic(d / "no-such-dir" / "x.txt", "x"), std::runtime_error);
  fs::remove_all(d);
}
