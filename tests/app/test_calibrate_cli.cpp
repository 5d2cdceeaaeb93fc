// `sandpile calibrate`: a small sweep writes its table,
// CSV and plot with one row per combination, a point that cannot be
// measured says why and the sweep goes on, bad options exit 2 and run nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_runner.h"

namespace fs = std::filesystem;

namespace sp {
namespace {

std::string readAll(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(CalibrateCli, SmallSweepWritesOneRowPerCombination) {
  const fs::path dir = test::tempDir("sandpile-calibrate-", "sweep");
  // 60 grains for 0.03 s: the gate opens at 0.02 s, so the grains are still
  // falling: no pile to fit, and each row must say so.
  const test::Result r = test::run("calibrate -o " + dir.string() +
                                   " --grains 60 --duration 0.03 --tangential mindlin,regularised-coulomb --rolling-friction 0,0.2 --threads 1");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string csv = readAll(dir / "calibration.csv");
  size_t rows = 0;
  for (char c : csv) rows += c == '\n' ? 1 : 0;
  EXPECT_EQ(rows, 1u + 4u) << csv;  // header + 2 tangential x 2 rolling friction
  EXPECT_NE(csv.find("mindlin,tetrahedron,0.5,none,0,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("regularised-coulomb,tetrahedron,0.5,epsd,0.2,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("grains"), std::string::npos) << "the rows say why there is no angle: " << csv;
  EXPECT_TRUE(fs::exists(dir / "calibration.md"));
  EXPECT_GT(fs::file_size(dir / "calibration.png"), 1000u);
  // The folder is not overwritten without --force.
  const test::Result again = test::run("calibrate -o " + dir.string() + " --grains 60 --duration 0.01");
  EXPECT_EQ(again.code, 2) << again.output;
  EXPECT_NE(again.output.find("--force"), std::string::npos) << again.output;
  fs::remove_all(dir);
}

TEST(CalibrateCli, BadOptionsExitTwoNamingTheOption) {
  const fs::path dir = test::tempDir("sandpile-calibrate-", "bad");
  const struct {
    std::string args, mentions;
  } cases[] = {
      {"--friction 3", "--friction"},
      {"--rolling-friction -0.1", "--rolling-friction"},
      {"--tangential sticky", "--tangential"},
      {"--shapes cube", "--shapes"},
      {"--rolling spring", "--rolling"},
      {"--grains 5", "--grains"},
  };
  for (const auto& c : cases) {
    const test::Result r = test::run("calibrate -o " + dir.string() + " " + c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.mentions), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir / "calibration.csv")) << c.args;
  }
}

}  // namespace
}  // namespace sp
