// The sandpile CLI end to end: exit codes, messages, what is (not) written.
#include <gtest/gtest.h>

#include "cli_runner.h"

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace sp {
namespace {

using test::Result;
using test::run;

fs::path tempDir(const std::string& name) { return test::tempDir("sandpile-cli-", name); }

void writeText(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

// Two spheres flying at each other, no funnel: a run of a few ms.
nlohmann::json twoSpheres() {
  return nlohmann::json::parse(R"({
    "name": "two", "gravity_mps2": [0, 0, 0],
    "funnel": {"enabled": false},
    "fill": {"layers": [{"name": "a", "color": "#ff0000", "grain_count": 0, "height_m": 0}]},
    "domain": {"min_m": [-0.01, -0.01, -0.001], "max_m": [0.01, 0.01, 0.01]},
    "contact": {"damping": "restitution"},
    "integration": {"time_step_s": 1e-6, "sample_interval_s": 1e-5, "frame_interval_s": 1e-3, "duration_s": 0.003,
                    "time_step_policy": "warn"},
    "grains": [
      {"position_m": [-0.0002, 0, 0.005], "velocity_mps": [0.1, 0, 0], "shape": "sphere"},
      {"position_m": [0.0002, 0, 0.005], "velocity_mps": [-0.1, 0, 0], "shape": "sphere"}
    ]})");
}

TEST(Cli, BadSceneKeysExitTwoNamingEveryKeyAndWriteNothing) {
  const fs::path dir = tempDir("bad");
  fs::create_directories(dir);
  nlohmann::json scene = twoSpheres();
  scene["integration"]["time_step_s"] = -1;
  scene["pairs"]["grain_grain"]["restitution"] = 0;
  scene["funnel"]["outlet_radiuss_m"] = 1;
  writeText(dir / "bad.json", scene.dump());
  const Result v = run("validate " + (dir / "bad.json").string());
  EXPECT_EQ(v.code, 2);
  EXPECT_NE(v.output.find("integration.time_step_s"), std::string::npos) << v.output;
  EXPECT_NE(v.output.find("pairs.grain_grain.restitution"), std::string::npos) << v.output;
  EXPECT_NE(v.output.find("funnel.outlet_radiuss_m"), std::string::npos) << v.output;
  const Result r = run("run " + (dir / "bad.json").string() + " -o " + (dir / "out").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(Cli, BadFlagsExitTwo) {
  const fs::path dir = tempDir("flags");
  EXPECT_EQ(run("run --backend quantum -o " + dir.string()).code, 2);
  EXPECT_EQ(run("run --precision half -o " + dir.string()).code, 2);
  EXPECT_EQ(run("run --duration -1 -o " + dir.string()).code, 2);
  EXPECT_EQ(run("run --threads -3 -o " + dir.string()).code, 2);
  EXPECT_EQ(run("run --no-such-flag").code, 2);
  EXPECT_EQ(run("run --partitions 0 -o " + dir.string()).code, 2);
  EXPECT_EQ(run("validate /nonexistent/scene.json").code, 2);
  EXPECT_FALSE(fs::exists(dir));
}

TEST(Cli, TimeStepAboveStableLimitIsRefusedBeforeTheFirstStep) {
  const fs::path dir = tempDir("dt");
  fs::create_directories(dir);
  nlohmann::json scene = twoSpheres();
  scene["integration"]["time_step_s"] = 1e-4;
  scene["integration"]["sample_interval_s"] = 1e-4;
  scene["integration"]["time_step_policy"] = "refuse";
  scene["materials"]["grain"]["youngs_modulus_pa"] = 7e10;  // quartz
  writeText(dir / "stiff.json", scene.dump());
  const Result r = run("run " + (dir / "stiff.json").string() + " -o " + (dir / "out").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("stable step"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(Cli, RunWritesTheFolderAndRefusesToOverwriteWithoutForce) {
  const fs::path dir = tempDir("ok");
  fs::create_directories(dir);
  writeText(dir / "two.json", twoSpheres().dump());
  const std::string args = "run " + (dir / "two.json").string() + " -o " + (dir / "out").string();
  const Result r = run(args);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("paraview"), std::string::npos);
  for (const char* f : {"scene.json", "run.json", "energy.csv", "sandpile.pvd", "funnel.vtp", "final_grains.csv"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  int frames = 0;
  for (const auto& e : fs::directory_iterator(dir / "out" / "frames")) frames += e.path().extension() == ".vtu";
  EXPECT_EQ(frames, 4);  // t = 0, 1, 2, 3 ms
  std::ifstream runJson(dir / "out" / "run.json");
  const nlohmann::json info = nlohmann::json::parse(runJson);
  EXPECT_EQ(info["status"], "finished");
  EXPECT_EQ(info["steps"], 3000);
  EXPECT_GT(info["sphere_steps_per_s"].get<double>(), 0.0);
  EXPECT_TRUE(info["stability"].contains("estimated_stable_time_step_s"));
  // energy.csv: header + 301 samples (t = 0 and every 10 us)
  std::ifstream csv(dir / "out" / "energy.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 302);
  // The resolved scene runs again as it is.
  EXPECT_EQ(run("validate " + (dir / "out" / "scene.json").string()).code, 0);

  const Result again = run(args);
  EXPECT_EQ(again.code, 2);
  EXPECT_NE(again.output.find("--force"), std::string::npos) << again.output;
  EXPECT_EQ(run(args + " --force").code, 0);
  fs::remove_all(dir);
}

TEST(Cli, PartitionedAndPerGrainFrames) {
  const fs::path dir = tempDir("frames");
  fs::create_directories(dir);
  writeText(dir / "two.json", twoSpheres().dump());
  ASSERT_EQ(run("run " + (dir / "two.json").string() + " --partitions 2 -o " + (dir / "p").string()).code, 0);
  EXPECT_TRUE(fs::exists(dir / "p" / "frames" / "frame_000000.pvtu"));
  ASSERT_EQ(run("run " + (dir / "two.json").string() + " --per-grain -o " + (dir / "g").string()).code, 0);
  EXPECT_TRUE(fs::exists(dir / "g" / "frames" / "frame_000000.vtu"));
  fs::remove_all(dir);
}

TEST(Cli, NumericalFailureExitsThreeAndKeepsFrames) {
  const fs::path dir = tempDir("fail");
  fs::create_directories(dir);
  nlohmann::json scene = twoSpheres();
  scene["grains"][0]["velocity_mps"] = {20.0, 0, 0};
  scene["grains"][1]["velocity_mps"] = {-20.0, 0, 0};
  scene["integration"]["max_overlap_ratio"] = 0.3;
  writeText(dir / "fast.json", scene.dump());
  const Result r = run("run " + (dir / "fast.json").string() + " -o " + (dir / "out").string());
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("overlap"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("grain"), std::string::npos) << r.output;
  std::ifstream runJson(dir / "out" / "run.json");
  const nlohmann::json info = nlohmann::json::parse(runJson);
  EXPECT_EQ(info["status"], "numerical failure");
  EXPECT_TRUE(info.contains("diagnostic"));
  EXPECT_TRUE(fs::exists(dir / "out" / "frames" / "frame_000000.vtu"));
  EXPECT_TRUE(fs::exists(dir / "out" / "sandpile.pvd"));
  fs::remove_all(dir);
}

TEST(Cli, GpuBackendSaysClearlyWhenUnavailable) {
  const fs::path dir = tempDir("gpu");
  fs::create_directories(dir);
  writeText(dir / "two.json", twoSpheres().dump());
  const Result r = run("run " + (dir / "two.json").string() + " --backend gpu -o " + (dir / "out").string());
  // Either the GPU backend runs (a GL 4.3 context exists) or it fails with exit 2 and says why.
  if (r.code != 0) {
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("--backend gpu"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
  fs::remove_all(dir);
}

TEST(Cli, WithoutGl43TheGpuBackendFailsAtOnceAndAutoSaysItPickedTheCpu) {
  // Mesa's override makes the driver offer only OpenGL 3.3 (no compute).
  const std::string noCompute = "MESA_GL_VERSION_OVERRIDE=3.3";
  const fs::path dir = tempDir("gl33");
  fs::create_directories(dir);
  writeText(dir / "two.json", twoSpheres().dump());
  const Result gpu = run("run " + (dir / "two.json").string() + " --backend gpu -o " + (dir / "gpu").string(), noCompute);
  if (gpu.code == 0) GTEST_SKIP() << "this GL driver is not Mesa and ignores MESA_GL_VERSION_OVERRIDE";
  EXPECT_EQ(gpu.code, 2) << gpu.output;
  // A build without gpu/ (e.g. the sanitizer build) says that instead.
  const bool noGpuModule = gpu.output.find("this build has no GPU backend") != std::string::npos;
  EXPECT_TRUE(noGpuModule || gpu.output.find("OpenGL 4.3") != std::string::npos) << gpu.output;
  EXPECT_FALSE(fs::exists(dir / "gpu"));
  const Result autoPick = run("run " + (dir / "two.json").string() + " --backend auto -o " + (dir / "auto").string(), noCompute);
  EXPECT_EQ(autoPick.code, 0) << autoPick.output;
  EXPECT_NE(autoPick.output.find("picked the CPU"), std::string::npos) << autoPick.output;
  std::ifstream runJson(dir / "auto" / "run.json");
  EXPECT_EQ(nlohmann::json::parse(runJson)["backend"].get<std::string>().rfind("cpu", 0), 0u);
  fs::remove_all(dir);
}

TEST(Cli, GrainsLeavingTheDomainAreCountedInRunJsonAndTheSummary) {
  const fs::path dir = tempDir("removed");
  fs::create_directories(dir);
  nlohmann::json scene = twoSpheres();
  scene["grains"][0]["velocity_mps"] = {-5.0, 0, 0};  // reaches the domain's x = -0.01 face in 2 ms
  scene["grains"][1]["velocity_mps"] = {0.0, 0, 0};
  writeText(dir / "out.json", scene.dump());
  const Result r = run("run " + (dir / "out.json").string() + " -o " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1 grains removed"), std::string::npos) << r.output;
  std::ifstream runJson(dir / "out" / "run.json");
  const nlohmann::json info = nlohmann::json::parse(runJson);
  EXPECT_EQ(info["removed_grains"], 1);
  EXPECT_EQ(info["status"], "finished");
  fs::remove_all(dir);
}

// A funnel whose outlet radius (0.5 mm) is under one grain size: the grains
// jam in it after the gate opens at 10 ms (the scene of the solver test
// HardCases.GrainsWedgedInANarrowOutlet...); 0.2 s long.
nlohmann::json narrowOutletScene(double frameIntervalS) {
  nlohmann::json scene = nlohmann::json::parse(R"({
    "name": "narrow-outlet",
    "funnel": {"outlet_radius_m": 0.5e-3, "top_radius_m": 4e-3, "cone_height_m": 6e-3, "outlet_height_m": 5e-3},
    "fill": {"gate_open_time_s": 0.01, "layers": [{"name": "a", "color": "#ff0000", "grain_count": 100}]},
    "integration": {"duration_s": 0.2, "time_step_policy": "warn"}})");
  scene["integration"]["frame_interval_s"] = frameIntervalS;
  return scene;
}

// A pile fed from above its apex on a 1.5 mm plate: grains fall over the
// rim, energy.csv counts them, run.json says how many, and analyze finds the
// mass-loss events with the grains they lost.
TEST(Cli, APileOnAPlateLosesGrainsOverTheRimAndAnalyzeCountsThem) {
  const fs::path dir = tempDir("plate");
  fs::create_directories(dir);
  const nlohmann::json scene = nlohmann::json::parse(R"({
    "name": "small-plate",
    "funnel": {"enabled": false},
    "plate": {"radius_m": 1.5e-3},
    "domain": {"min_m": [-0.004, -0.004, -0.002], "max_m": [0.004, 0.004, 0.008]},
    "fill": {"mode": "continuous", "insertion_rate_grains_per_s": 150,
             "source": {"kind": "apex", "drop_height_m": 0.5e-3, "radius_m": 0.3e-3},
             "layers": [{"name": "a", "color": "#ff0000", "grain_count": 120}]},
    "integration": {"duration_s": 1.2, "frame_interval_s": 0.1, "time_step_policy": "warn"}})");
  writeText(dir / "plate.json", scene.dump());
  const Result r = run("run " + (dir / "plate.json").string() + " --quiet --threads 2 -o " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream runJson(dir / "out" / "run.json");
  const nlohmann::json info = nlohmann::json::parse(runJson);
  const int removed = info["removed_grains"].get<int>();
  EXPECT_GT(removed, 5) << "a 1.5 mm plate holds a few dozen grains";
  EXPECT_EQ(info["final_grains"].get<int>() + removed, 120);
  const Result a = run("analyze " + (dir / "out").string() + " --quiet");
  ASSERT_EQ(a.code, 0) << a.output;
  std::ifstream reportJson(dir / "out" / "analysis" / "report.json");
  const nlohmann::json rep = nlohmann::json::parse(reportJson);
  ASSERT_TRUE(rep.contains("mass_loss")) << rep.dump(1).substr(0, 2000);
  const nlohmann::json& m = rep["mass_loss"];
  ASSERT_GT(m["events"].size(), 0u) << m.dump(1);
  int lost = 0;
  for (const auto& e : m["events"]) lost += e["grains_lost"].get<int>();
  EXPECT_EQ(lost, removed) << "every removal is in one event (no build layer: counted from t = 0)";
  // A longer gap joins more removals into one event: never more events.
  ASSERT_EQ(m["events_by_gap"].size(), 3u);
  EXPECT_GE(m["events_by_gap"][0]["events"].get<int>(), m["events_by_gap"][1]["events"].get<int>());
  EXPECT_GE(m["events_by_gap"][1]["events"].get<int>(), m["events_by_gap"][2]["events"].get<int>());
  EXPECT_EQ(m["events_by_gap"][1]["events"].get<std::size_t>(), m["events"].size());
  EXPECT_TRUE(fs::exists(dir / "out" / "analysis" / "plate_mass.png"));
  EXPECT_TRUE(fs::exists(dir / "out" / "analysis" / "mass_loss_kinetic.png"));
  // A second seed, and the two pooled.
  nlohmann::json second = scene;
  second["seed"] = 2;
  writeText(dir / "plate2.json", second.dump());
  ASSERT_EQ(run("run " + (dir / "plate2.json").string() + " --quiet --threads 2 -o " + (dir / "out2").string()).code, 0);
  const Result pooled = run("analyze " + (dir / "out").string() + " " + (dir / "out2").string() + " --quiet --pooled " +
                            (dir / "pooled").string());
  ASSERT_EQ(pooled.code, 0) << pooled.output;
  std::ifstream pooledJson(dir / "pooled" / "pooled.json");
  const nlohmann::json pj = nlohmann::json::parse(pooledJson);
  ASSERT_EQ(pj["runs"].size(), 2u);
  EXPECT_EQ(pj["runs"][0]["events"].get<std::size_t>(), m["events"].size());
  EXPECT_EQ(pj["events_by_threshold"][0]["events"].get<std::size_t>(),
            pj["runs"][0]["events"].get<std::size_t>() + pj["runs"][1]["events"].get<std::size_t>());
  EXPECT_TRUE(fs::exists(dir / "pooled" / "pooled.md"));
  // A folder without a plate cannot be pooled: exit 2, naming it.
  const Result bad = run("analyze " + (dir / "out").string() + " " + (dir / "nowhere").string() + " --quiet");
  EXPECT_EQ(bad.code, 2) << bad.output;
  fs::remove_all(dir);
}

// The narrow outlet jams; the run reports it once and goes on.
TEST(Cli, JammedOutletIsReportedOnceOnStderrAndInRunJsonAndTheRunGoesOn) {
  const fs::path dir = tempDir("jam");
  fs::create_directories(dir);
  const nlohmann::json scene = narrowOutletScene(0.1);
  writeText(dir / "jam.json", scene.dump());
  const Result r = run("run " + (dir / "jam.json").string() + " --threads 1 -o " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string says = "warning: outlet jammed: ";
  const size_t at = r.output.find(says);
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(says, at + 1), std::string::npos) << "reported twice: " << r.output;
  EXPECT_NE(r.output.find("grains in the funnel, none has left it since t = ", at), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(outlet radius 0.0005 m is 0.87 grain sizes)", at), std::string::npos) << r.output;
  std::ifstream runJson(dir / "out" / "run.json");
  const nlohmann::json info = nlohmann::json::parse(runJson);
  EXPECT_EQ(info["status"], "finished");
  EXPECT_EQ(info["steps"], 20000);  // went on to the duration
  ASSERT_EQ(info["events"].size(), 1u) << info.dump(2);
  const nlohmann::json& e = info["events"][0];
  EXPECT_EQ(e["kind"], "outlet_jammed");
  EXPECT_GT(e["grains_in_funnel"].get<int>(), 50);
  EXPECT_GE(e["since_s"].get<double>(), 0.01);
  EXPECT_NEAR(e["time_s"].get<double>() - e["since_s"].get<double>(), 0.05, 2e-4);  // the monitor's window
  EXPECT_DOUBLE_EQ(e["outlet_radius_m"].get<double>(), 0.5e-3);
  bool inWarnings = false;
  for (const auto& w : info["warnings"]) inWarnings |= w.get<std::string>() == e["message"].get<std::string>();
  EXPECT_TRUE(inWarnings) << info["warnings"].dump();
  fs::remove_all(dir);
}

// The outlet monitor's state is in the checkpoint: a run stopped while the
// outlet is jamming (before the report) and one stopped after the report
// both resume to the uninterrupted run's one event.
TEST(Cli, AResumedRunReportsTheJamOfTheUninterruptedRunOnce) {
  const fs::path dir = tempDir("jamresume");
  fs::create_directories(dir);
  const nlohmann::json scene = narrowOutletScene(0.01);
  writeText(dir / "jam.json", scene.dump());
  ASSERT_EQ(run("run " + (dir / "jam.json").string() + " --quiet --threads 1 -o " + (dir / "whole").string()).code, 0);
  std::ifstream wholeJson(dir / "whole" / "run.json");
  const nlohmann::json whole = nlohmann::json::parse(wholeJson);
  ASSERT_EQ(whole["events"].size(), 1u);
  const double jamAt = whole["events"][0]["time_s"].get<double>();
  ASSERT_GT(jamAt, 0.04);
  ASSERT_LT(jamAt, 0.145);
  for (int checkpoints : {4, 16}) {  // stopped at t = 0.03 s (jamming, not yet reported) and at 0.15 s (reported)
    const fs::path out = dir / ("stopped" + std::to_string(checkpoints));
    const Result first = run("run " + (dir / "jam.json").string() + " --threads 1 -o " + out.string(),
                             "SANDPILE_STOP_AFTER_WRITE=checkpoint:" + std::to_string(checkpoints));
    ASSERT_EQ(first.code, 75) << first.output;
    EXPECT_EQ(first.output.find("outlet jammed") != std::string::npos, checkpoints == 16) << first.output;
    const Result resumed = run("run --resume " + out.string() + " --threads 1");
    ASSERT_EQ(resumed.code, 0) << resumed.output;
    EXPECT_EQ(resumed.output.find("outlet jammed") != std::string::npos, checkpoints == 4) << resumed.output;
    std::ifstream runJson(out / "run.json");
    const nlohmann::json info = nlohmann::json::parse(runJson);
    EXPECT_EQ(info["events"], whole["events"]) << checkpoints;
    int inWarnings = 0;
    for (const auto& w : info["warnings"]) inWarnings += w == whole["events"][0]["message"] ? 1 : 0;
    EXPECT_EQ(inWarnings, 1) << info["warnings"].dump();
  }
  fs::remove_all(dir);
}

TEST(Cli, FreelyPouringRunHasNoEvents) {
  const fs::path dir = tempDir("noevents");
  fs::create_directories(dir);
  writeText(dir / "two.json", twoSpheres().dump());
  ASSERT_EQ(run("run " + (dir / "two.json").string() + " -o " + (dir / "out").string()).code, 0);
  std::ifstream runJson(dir / "out" / "run.json");
  const nlohmann::json info = nlohmann::json::parse(runJson);
  EXPECT_TRUE(info["events"].is_array());
  EXPECT_TRUE(info["events"].empty());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sp
