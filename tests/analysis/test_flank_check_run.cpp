// The flank check on a real run folder: `sandpile run`
// pours a small pile of spheres (continuous fill), `sandpile analyze` reads
// its frames, and the flank check in report.json is checked against the run's
// own files: the frames it read, the pile grains in each frame against
// energy.csv's grains_pile at the same time, the energy avalanches it matched
// against the report's, and one interval's moved-grain count recomputed here
// from the two frames.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "analysis/run_folder.h"
#include "analysis/run_frames.h"
#include "app/analyze_command.h"
#include "io/run_reader.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sp::analysis;

namespace {

json readJson(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

int run(const std::string& args) {
  const std::string cmd = std::string(SANDPILE_EXE) + " " + args + " > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST(FlankCheckRun, TheReportReadsTheRunsFramesAndAgreesWithItsFiles) {
  const fs::path dir = fs::temp_directory_path() / ("sandpile-flank-run-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // 1,500 spheres of 0.5 mm poured at 30,000 grains/s onto the floor; frames
  // every 10 ms. Spheres roll: the heap spreads (5 to 25 degrees) instead of
  // building a cone, so the check is run with a low minimum pile and angle:
  // what is tested here is reading real frames and matching them, the
  // thresholds are tested on the synthetic cone (test_flank_check.cpp). A
  // cone of tetrahedra takes thousands of grains and minutes to pour.
  const json scene = json::parse(R"({
    "name": "flank-check",
    "grain_shape": {"kind": "sphere", "sphere_diameter_m": 5e-4},
    "fill": {"mode": "continuous", "insertion_rate_grains_per_s": 30000,
             "layers": [{"name": "a", "color": "#ff0000", "grain_count": 750},
                        {"name": "b", "color": "#0000ff", "grain_count": 750}]},
    "integration": {"duration_s": 0.16, "frame_interval_s": 0.01, "time_step_policy": "warn"}})");
  std::ofstream(dir / "scene.json") << scene.dump();
  const fs::path out = dir / "out";
  ASSERT_EQ(run("run " + (dir / "scene.json").string() + " --threads 2 --quiet -o " + out.string()), 0);
  ASSERT_TRUE(fs::exists(out / "sandpile.pvd"));

  sp::AnalyzeOptions ao;
  ao.runDir = out.string();
  ao.quiet = true;
  ao.flank.angle.minGrains = 300;
  ao.flank.minConeAngleDeg = 0;
  ASSERT_EQ(sp::runAnalyzeCommand(ao), 0);
  const json r = readJson(out / "analysis" / "report.json");
  ASSERT_TRUE(r.contains("flank_check"));
  const json& f = r.at("flank_check");
  ASSERT_EQ(f.at("status"), "ok") << f.at("message");
  ASSERT_TRUE(r.at("avalanches").at("status") == "ok");
  // the energy avalanches it matched are the report's
  EXPECT_EQ(f.at("energy_events").get<std::size_t>(), r.at("avalanches").at("count").get<std::size_t>());
  ASSERT_EQ(f.at("energy_event_list").size(), r.at("avalanches").at("events").size());
  for (std::size_t k = 0; k < f.at("energy_event_list").size(); ++k)
    EXPECT_DOUBLE_EQ(f.at("energy_event_list")[k].at("t_start").get<double>(),
                     r.at("avalanches").at("events")[k].at("t_start").get<double>());
  // the frames it read are the .pvd's
  std::vector<sp::io::PvdFrame> pvd;
  std::string error;
  ASSERT_TRUE(sp::io::readPvd((out / "sandpile.pvd").string(), pvd, error)) << error;
  const std::size_t listed = pvd.size();
  ASSERT_GE(listed, 10u);
  ASSERT_EQ(f.at("frames").get<std::size_t>(), listed);
  ASSERT_EQ(f.at("intervals").size(), listed - 1);
  EXPECT_GE(f.at("measured_intervals").get<std::size_t>(), 3u);

  // each frame's pile grains are energy.csv's grains_pile at that time
  const EnergySeries es = readEnergyCsv(out);
  const auto& t = es.time();
  const auto& pile = es.column("grains_pile");
  std::size_t matched = 0;
  for (const json& fr : f.at("frame_list")) {
    const double tf = fr.at("t").get<double>();
    for (std::size_t i = 0; i < t.size(); ++i)
      if (std::abs(t[i] - tf) < 1e-9) {
        EXPECT_EQ(fr.at("pile_grains").get<double>(), pile[i]) << "frame at " << tf << " s";
        ++matched;
      }
  }
  EXPECT_GE(matched, listed - 1);
  const json& last = f.at("frame_list").back();
  ASSERT_FALSE(last.at("angle_deg").is_null()) << last.at("message");
  EXPECT_GT(last.at("angle_deg").get<double>(), 0.5);
  EXPECT_LT(last.at("angle_deg").get<double>(), 60.0);

  // the last interval's count, recomputed here from its two frames
  const json& ivj = f.at("intervals").back();
  ASSERT_TRUE(ivj.at("measured").get<bool>());
  const FrameGrains a = readFrameGrains(out / pvd[listed - 2].file, pvd[listed - 2].timeS);
  const FrameGrains b = readFrameGrains(out / pvd[listed - 1].file, pvd[listed - 1].timeS);
  EXPECT_DOUBLE_EQ(a.time, ivj.at("t0").get<double>());
  const json& fa = f.at("frame_list")[listed - 2];
  const FlankFrame ffa = measureFlankFrame(a, ao.flank);
  ASSERT_TRUE(ffa.angleOk);
  EXPECT_DOUBLE_EQ(ffa.angleDeg, fa.at("angle_deg").get<double>());
  std::map<long long, std::size_t> inB;
  for (std::size_t j = 0; j < b.id.size(); ++j)
    if (b.region[j] == 2) inB[b.id[j]] = j;
  const double th = ffa.angleDeg * std::numbers::pi / 180, limit = ivj.at("move_threshold_m").get<double>();
  std::size_t compared = 0, moved = 0;
  for (std::size_t i = 0; i < a.id.size(); ++i) {
    if (a.region[i] != 2 || !inB.count(a.id[i])) continue;
    const std::size_t j = inB[a.id[i]];
    ++compared;
    const double r0 = std::hypot(a.x[i] - ffa.apexX, a.y[i] - ffa.apexY), r1 = std::hypot(b.x[j] - ffa.apexX, b.y[j] - ffa.apexY);
    // the radial displacement measured as the change of r: equal to the
    // projection on the outward direction up to second order in the step
    const double s = (r1 - r0) * std::cos(th) - (b.z[j] - a.z[i]) * std::sin(th);
    moved += s > limit;
  }
  EXPECT_EQ(ivj.at("compared").get<std::size_t>(), compared);
  EXPECT_NEAR(static_cast<double>(ivj.at("moved_down").get<std::size_t>()), static_cast<double>(moved), 0.02 * moved + 2);
  // report.md has the section
  std::ifstream md(out / "analysis" / "report.md");
  const std::string mdText((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(mdText.find("flank check"), std::string::npos);
  for (const char* png : {"flank_moved.png", "flank_slope.png"}) {
    ASSERT_TRUE(fs::exists(out / "analysis" / png)) << png;
    EXPECT_GT(fs::file_size(out / "analysis" / png), 5000u) << png;
    EXPECT_NE(mdText.find(png), std::string::npos) << png;
  }
  fs::remove_all(dir);
}
