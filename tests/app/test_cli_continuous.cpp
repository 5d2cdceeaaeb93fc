// `sandpile run` with fill.mode "continuous": run.json
// says how many grains went in and when the last one did, on the CPU and
// the GPU backend; bad rates and a funnel top too small for a grain exit 2
// on both and name the key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_runner.h"

namespace fs = std::filesystem;

namespace sp {
namespace {

using test::Result;
using test::run;

// The default funnel, two layers of 20 grains poured at 20,000 grains/s
// (the last one due at 39 / 20000 = 1.95 ms), a run of 5 ms.
nlohmann::json pour(double rate) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "name": "pour",
    "fill": {"mode": "continuous", "layers": [{"name": "a", "color": "#ff0000", "grain_count": 20},
                                              {"name": "b", "color": "#0000ff", "grain_count": 20}]},
    "integration": {"duration_s": 0.005, "frame_interval_s": 0.001, "time_step_policy": "warn"}})");
  j["fill"]["insertion_rate_grains_per_s"] = rate;
  return j;
}

fs::path writeScene(const fs::path& dir, const nlohmann::json& scene) {
  fs::create_directories(dir);
  std::ofstream(dir / "scene.json") << scene.dump();
  return dir / "scene.json";
}

TEST(CliContinuous, RunJsonSaysHowManyWentInAndWhenTheLastDid) {
  const fs::path dir = test::tempDir("sandpile-cont-", "ok");
  const fs::path scene = writeScene(dir, pour(20000));
  const Result r = run("run " + scene.string() + " --threads 1 --quiet -o " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir / "out" / "run.json");
  const nlohmann::json info = nlohmann::json::parse(in);
  ASSERT_TRUE(info.contains("insertion")) << info.dump(2);
  const nlohmann::json& ins = info["insertion"];
  EXPECT_EQ(ins["planned_grains"], 40);
  EXPECT_EQ(ins["inserted_grains"], 40);
  EXPECT_EQ(ins["waiting_steps"], 0);
  EXPECT_DOUBLE_EQ(ins["rate_grains_per_s"].get<double>(), 20000);
  EXPECT_NEAR(ins["last_insertion_time_s"].get<double>(), 39.0 / 20000, 1e-5);
  EXPECT_EQ(ins["grains_in_domain"], 40);
  EXPECT_EQ(info["status"], "finished");
  // "grains" is the start's count (none yet); the end's and the most are reported beside it.
  EXPECT_EQ(info["grains"], 0);
  EXPECT_EQ(info["final_grains"], 40);
  EXPECT_EQ(info["peak_grains"], 40);
  EXPECT_GT(info["final_spheres"].get<int>(), 40);
  // The resolved scene keeps the mode and the rate: run it again to repeat the pour.
  std::ifstream sceneIn(dir / "out" / "scene.json");
  const nlohmann::json resolved = nlohmann::json::parse(sceneIn);
  EXPECT_EQ(resolved["fill"]["mode"], "continuous");
  EXPECT_DOUBLE_EQ(resolved["fill"]["insertion_rate_grains_per_s"].get<double>(), 20000);
  fs::remove_all(dir);
}

TEST(CliContinuous, ARunStoppedMidPourSaysSo) {
  const fs::path dir = test::tempDir("sandpile-cont-", "mid");
  const fs::path scene = writeScene(dir, pour(20000));
  const Result r = run("run " + scene.string() + " --threads 1 --quiet --duration 0.001 -o " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir / "out" / "run.json");
  const nlohmann::json ins = nlohmann::json::parse(in)["insertion"];
  // 100 steps of 10 us: grains 0..19 were due at the steps' starts 0..0.99 ms.
  EXPECT_NEAR(ins["inserted_grains"].get<int>(), 20, 1);
  EXPECT_NEAR(ins["last_insertion_time_s"].get<double>(), 19.0 / 20000, 1e-5);
  fs::remove_all(dir);
}

TEST(CliContinuous, BadRatesExitTwoNamingTheKeyAndTheRange) {
  for (double rate : {0.0, -5.0, 1e8}) {
    const fs::path dir = test::tempDir("sandpile-cont-", "rate");
    const fs::path scene = writeScene(dir, pour(rate));
    for (const std::string& cmd : {"run " + scene.string() + " -o " + (dir / "out").string(),
                                   "run " + scene.string() + " --backend gpu -o " + (dir / "out").string(),
                                   "validate " + scene.string()}) {
      const Result r = run(cmd);
      EXPECT_EQ(r.code, 2) << rate << ": " << r.output;
      EXPECT_NE(r.output.find("fill.insertion_rate_grains_per_s"), std::string::npos) << r.output;
      EXPECT_NE(r.output.find("> 0 and <= 1e7 grains/s"), std::string::npos) << r.output;
    }
    EXPECT_FALSE(fs::exists(dir / "out")) << "nothing is written on bad input";
    fs::remove_all(dir);
  }
}

TEST(CliContinuous, AFunnelTopTooSmallForOneGrainExitsTwo) {
  const fs::path dir = test::tempDir("sandpile-cont-", "small");
  nlohmann::json j = pour(20000);
  j["funnel"] = {{"outlet_radius_m", 0.1e-3}, {"top_radius_m", 0.3e-3}};
  const fs::path scene = writeScene(dir, j);
  const Result r = run("run " + scene.string() + " -o " + (dir / "out").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("fill.mode"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the top of the funnel cannot hold one grain"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(CliContinuous, TheGpuBackendPoursAContinuousFillToo) {
  const fs::path dir = test::tempDir("sandpile-cont-", "gpu");
  const fs::path scene = writeScene(dir, pour(20000));
  const Result gpu = run("run " + scene.string() + " --backend gpu --quiet -o " + (dir / "out").string());
  if (gpu.code == 2 && gpu.output.find("GPU backend unavailable") != std::string::npos) GTEST_SKIP() << gpu.output;
  if (gpu.code == 2 && gpu.output.find("this build has no GPU backend") != std::string::npos) GTEST_SKIP() << gpu.output;
  ASSERT_EQ(gpu.code, 0) << gpu.output;
  std::ifstream in(dir / "out" / "run.json");
  const nlohmann::json info = nlohmann::json::parse(in);
  EXPECT_EQ(info["backend"], "gpu-float");
  const nlohmann::json& ins = info["insertion"];
  EXPECT_EQ(ins["planned_grains"], 40);
  EXPECT_EQ(ins["inserted_grains"], 40);
  EXPECT_EQ(ins["waiting_steps"], 0);
  EXPECT_NEAR(ins["last_insertion_time_s"].get<double>(), 39.0 / 20000, 1e-5);
  EXPECT_EQ(ins["grains_in_domain"], 40);
  EXPECT_EQ(info["contact_slot_overflows"], 0);
  EXPECT_EQ(info["status"], "finished");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sp
