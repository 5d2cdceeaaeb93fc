// `sandpile bench` end to end on the --quick sweep: the files it writes, the
// exactness of the exact savings, and bad options refused before any work.
#include <gtest/gtest.h>

#include "cli_runner.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace sp {
namespace {

using test::Result;
using test::run;

fs::path tempDir(const std::string& name) { return test::tempDir("sandpile-bench-", name); }

// sweep.csv rows by case name, fields by column name (quoted fields hold commas).
std::map<std::string, std::map<std::string, std::string>> readSweep(const fs::path& p) {
  std::ifstream in(p);
  const auto split = [](const std::string& line) {
    std::vector<std::string> f;
    std::string cur;
    bool quoted = false;
    for (char c : line) {
      if (c == '"') quoted = !quoted;
      else if (c == ',' && !quoted) { f.push_back(cur); cur.clear(); }
      else cur += c;
    }
    f.push_back(cur);
    return f;
  };
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split(line);
  std::map<std::string, std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split(line);
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < header.size() && i < f.size(); ++i) row[header[i]] = f[i];
    rows[row["case"]] = row;
  }
  return rows;
}

TEST(BenchCli, QuickSweepWritesTableCsvPlotAndJson) {
  const fs::path dir = tempDir("quick");
  const Result r = run("bench --quick -q -o " + dir.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"sweep.csv", "sweep.md", "pareto.png", "bench.json"}) EXPECT_TRUE(fs::exists(dir / f)) << f;
  // A PNG, not an empty file.
  std::ifstream png(dir / "pareto.png", std::ios::binary);
  std::array<char, 8> magic{};
  png.read(magic.data(), 8);
  EXPECT_EQ(std::string(magic.data() + 1, 3), "PNG");
  EXPECT_GT(fs::file_size(dir / "pareto.png"), 10000u);

  auto rows = readSweep(dir / "sweep.csv");
  for (const char* name : {"reference", "baseline", "euler", "float", "wall-culling", "verlet-skin-1R", "sleep-1mm/s"})
    ASSERT_TRUE(rows.count(name)) << name;
  for (auto& [name, row] : rows) {
    EXPECT_EQ(row["failure"], "") << name;
    EXPECT_GT(std::stod(row["sphere_steps_per_s"]), 1e4) << name;
    if (name == "reference") continue;
    const double profile = std::stod(row["profile_rms_error"]);
    EXPECT_TRUE(std::isfinite(profile) && profile >= 0 && profile < 1) << name << " profile error " << profile;
  }
  // Wall culling is exact: the same pile as the baseline, to the last bit.
  EXPECT_EQ(rows["wall-culling"]["potential_energy_rel_error"], rows["baseline"]["potential_energy_rel_error"]);
  EXPECT_EQ(rows["wall-culling"]["profile_rms_error"], rows["baseline"]["profile_rms_error"]);
  // The reference runs at a quarter of the time step (--quick), 4x the steps.
  EXPECT_EQ(std::stol(rows["reference"]["steps"]), 4 * std::stol(rows["baseline"]["steps"]));
  // Sleeping grains skip the force loop.
  EXPECT_LT(std::stod(rows["sleep-1mm/s"]["awake_fraction"]), 1.0);

  nlohmann::json j;
  std::ifstream(dir / "bench.json") >> j;
  EXPECT_EQ(j["cases"].size(), rows.size());
  EXPECT_FALSE(j["pareto_front_profile_rms"].empty());
  EXPECT_FALSE(j["pareto_front_potential_energy_rel"].empty());
  EXPECT_TRUE(fs::exists(dir / "pareto_potential_energy.png"));
  std::ifstream md(dir / "sweep.md");
  std::stringstream text;
  text << md.rdbuf();
  EXPECT_NE(text.str().find("| baseline | time step |"), std::string::npos);
  fs::remove_all(dir);
}

// The backend axis: the GPU backend (llvmpipe in CI) against the same CPU
// reference. Without OpenGL 4.3 the case is a row with its failure, not a crash.
TEST(BenchCli, GpuCaseRunsAgainstTheCpuReference) {
  const fs::path dir = tempDir("gpu");
  const Result r = run("bench --quick -q --grains 60 --duration 0.12 --backends gpu --cases gpu -o " + dir.string());
  ASSERT_EQ(r.code, 0) << r.output;
  auto rows = readSweep(dir / "sweep.csv");
  ASSERT_TRUE(rows.count("gpu") && rows.count("reference"));
  if (rows["gpu"]["failure"].find("backend:") == 0) {
    // No GL 4.3 here: the failure names the backend and the run still wrote its table.
    EXPECT_NE(rows["gpu"]["failure"].find("OpenGL"), std::string::npos) << rows["gpu"]["failure"];
    GTEST_SKIP() << "no OpenGL 4.3 compute: " << rows["gpu"]["failure"];
  }
  EXPECT_EQ(rows["gpu"]["failure"], "");
  EXPECT_NE(rows["gpu"]["device"].find("gpu"), std::string::npos) << rows["gpu"]["device"];
  EXPECT_EQ(std::stol(rows["gpu"]["steps"]) * 4, std::stol(rows["reference"]["steps"]));
  const double ep = std::stod(rows["gpu"]["potential_energy_rel_error"]);
  EXPECT_TRUE(std::isfinite(ep) && ep < 0.2) << ep;
  fs::remove_all(dir);
}

TEST(BenchCli, ExistingFolderNeedsForce) {
  const fs::path dir = tempDir("exists");
  fs::create_directories(dir);
  std::ofstream(dir / "keep.txt") << "x";
  const Result r = run("bench --quick --cases baseline -o " + dir.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--force"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "keep.txt"));
  EXPECT_FALSE(fs::exists(dir / "sweep.csv"));
  fs::remove_all(dir);
}

TEST(BenchCli, BadOptionsExitTwoNamingTheOptionAndWriteNothing) {
  const fs::path dir = tempDir("bad");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--grains 5", "--grains must be in [20, 200000]"},
      {"--duration -1", "--duration must be > 0"},
      {"--threads 0", "--threads must be in [1, 1024]"},
      {"--reference-divisor 1", "--reference-divisor must be in [2, 100]"},
      {"--backends cpu,tpu", "--backends takes cpu and/or gpu"},
      {"--cases nosuch", "no case named 'nosuch'"},
      {"--peers --peer-spheres 3", "--peer-spheres must be in [8, 1000000]"},
      {"--peers --peer-cases block,heap", "--peer-cases takes block and/or dense, got 'heap'"},
      {"--peers --peer-dense-spheres 10", "--peer-dense-spheres must be in [500, 1000000], got 10"},
      {"--peers --peer-warmup-steps 0", "--peer-warmup-steps must be in [1, 1000000], got 0"},
      {"--peers --peer-timed-steps 0", "--peer-timed-steps must be in [1, 10000000], got 0"},
      {"--peers --peer-dense-state /nonexistent/state.json", "--peer-dense-state: /nonexistent/state.json: cannot be read"},
  };
  for (const auto& [flags, message] : cases) {
    const Result r = run("bench " + flags + " -o " + dir.string());
    EXPECT_EQ(r.code, 2) << flags << ": " << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << flags << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir)) << flags;
  }
}

TEST(BenchCli, ListNamesEveryCaseAndItsReference) {
  const Result r = run("bench --list");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* name : {"reference", "sphere-reference", "baseline", "seed-2", "seed-3", "euler", "symplectic-euler", "float", "sphere-dt-5us",
                           "paper-damping", "wall-culling", "verlet-skin-1R", "sleep-1mm/s", "all-savings+float"})
    EXPECT_NE(r.output.find(std::string(name) + "  ["), std::string::npos) << name;
  EXPECT_NE(r.output.find("sphere-dt-5us  [grain shape]  velocity-verlet, double, dt 5us, sphere"), std::string::npos);
  EXPECT_NE(r.output.find("(compared with sphere-reference)"), std::string::npos);
}

}  // namespace
}  // namespace sp
