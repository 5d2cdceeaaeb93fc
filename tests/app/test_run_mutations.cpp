// Mutation test of `sandpile run`: a few hundred small scenes, each
// a valid seed scene with one to three random changes (a number scaled,
// negated, zeroed or made extreme; a value of the wrong type; a key removed; a
// different enum name; a flipped boolean; a grain duplicated; the text
// truncated or given a number that overflows), are run for a few steps. Every
// exit must be 0, 2 or 3, within the time limit; exit 2 writes nothing; a
// folder that is written parses completely, with no NaN or inf anywhere.
// Deterministic: case k always makes the same scene (seeded by k).
// SANDPILE_MUTATION_CASES=N runs N cases per seed instead of 75 (a deeper
// search by hand; CI keeps the default).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "run_folder_check.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace sp {
namespace {

int casesPerSeed() {
  const char* n = std::getenv("SANDPILE_MUTATION_CASES");
  return n && std::atoi(n) > 0 ? std::atoi(n) : 75;
}
constexpr int kHangSeconds = 60;

json smallFunnel() {
  json j = json::parse(test::readAll(fs::path(SANDPILE_SOURCE_DIR) / "tests/ui/scenes/small_funnel.json"));
  for (auto& layer : j["fill"]["layers"]) layer["grain_count"] = 8;
  return j;
}

json twoSpheres() { return json::parse(test::readAll(fs::path(SANDPILE_SOURCE_DIR) / "resources/scenes/two-spheres.json")); }

json tetrahedraOnTheFloor() {
  return json::parse(R"({
    "name": "tetra-drop", "funnel": {"enabled": false},
    "domain": {"min_m": [-0.005, -0.005, -0.001], "max_m": [0.005, 0.005, 0.01]},
    "fill": {"layers": [{"name": "a", "color": "#aa3300"}, {"name": "b", "color": [0.1, 0.2, 0.9]}]},
    "contact": {"damping": "restitution"},
    "integration": {"integrator": "velocity-verlet", "time_step_s": 2e-6, "sample_interval_s": 1e-5,
                    "frame_interval_s": 2e-5, "duration_s": 1e-4, "time_step_policy": "warn"},
    "grains": [
      {"position_m": [0, 0, 0.0002], "velocity_mps": [0, 0, -0.5], "orientation": [0, 0, 0, 1], "layer": 0},
      {"position_m": [0.0004, 0, 0.0008], "angular_velocity_radps": [10, 0, 5], "orientation": [0.3, 0.1, 0, 0.9], "layer": 1},
      {"position_m": [-0.0004, 0.0002, 0.0005], "velocity_mps": [0.2, 0, 0], "shape": "sphere", "layer": 1}
    ]})");
}

json savingsFunnel() {
  json j = smallFunnel();
  j["name"] = "savings";
  j["savings"] = {{"sleep", true}, {"sleep_speed_mps", 0.01}, {"neighbour_skin_ratio", 0.5}, {"wall_culling", true}};
  j["integration"]["integrator"] = "velocity-verlet";
  j["contact"]["damping"] = "restitution";
  return j;
}

struct Seed {
  const char* name;
  json (*make)();
};
const Seed kSeeds[] = {{"small-funnel", smallFunnel}, {"two-spheres", twoSpheres}, {"tetra-drop", tetrahedraOnTheFloor},
                       {"savings", savingsFunnel}};

// JSON pointers to every value in j (leaves and containers, not the root).
void pointers(const json& j, const json::json_pointer& at, std::vector<json::json_pointer>& out) {
  if (j.is_object())
    for (const auto& [k, v] : j.items()) {
      out.push_back(at / k);
      pointers(v, at / k, out);
    }
  else if (j.is_array())
    for (size_t i = 0; i < j.size(); ++i) {
      out.push_back(at / i);
      pointers(j[i], at / i, out);
    }
}

const std::vector<std::string> kEnumNames = {
    "hertz", "linear", "paper", "restitution", "regularised-coulomb", "mindlin", "linear-spring", "none",
    "constant-torque", "epsd", "euler", "symplectic-euler", "velocity-verlet", "refuse", "warn", "substep",
    "tetrahedron", "sphere", "gate", "continuous", "", "#zzzzzz", "#ffffff"};

class Mutator {
 public:
  explicit Mutator(unsigned seed) : rng_(seed) {}
  int below(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }

  // One change to j; returns what it did.
  std::string mutate(json& j) {
    std::vector<json::json_pointer> all;
    pointers(j, json::json_pointer(), all);
    std::vector<json::json_pointer> numbers, strings, bools;
    for (const auto& p : all) {
      if (j[p].is_number()) numbers.push_back(p);
      if (j[p].is_string()) strings.push_back(p);
      if (j[p].is_boolean()) bools.push_back(p);
    }
    const int kind = below(10);
    if (kind <= 3 && !numbers.empty()) {
      const auto& p = numbers[size_t(below(int(numbers.size())))];
      const double x = j[p].get<double>();
      static const double factors[] = {0, -1, 0.5, 2, 10, 1e3, 1e-3, 1e6, 1e-9};
      static const double extremes[] = {1e308, -1e308, 5e-324, 1e18, -1e18, 2147483648.0, 1e-300};
      double y;
      if (below(3) == 0) y = extremes[below(int(std::size(extremes)))];
      else y = x * factors[below(int(std::size(factors)))] + (x == 0 ? factors[below(int(std::size(factors)))] : 0);
      j[p] = y;
      return p.to_string() + " = " + json(y).dump();
    }
    if (kind == 4 && !all.empty()) {
      const auto& p = all[size_t(below(int(all.size())))];
      static const json others[] = {"x", nullptr, true, json::array(), json::object(), json::array({1, 2}), 1, -1, "1e-5"};
      const json v = others[below(int(std::size(others)))];
      j[p] = v;
      return p.to_string() + " = " + v.dump();
    }
    if (kind == 5 && !all.empty()) {
      const auto p = all[size_t(below(int(all.size())))];
      j[p.parent_pointer()].is_object() ? (void)j[p.parent_pointer()].erase(p.back())
                                        : j[p.parent_pointer()].erase(std::stoul(p.back()));
      return "removed " + p.to_string();
    }
    if (kind == 6 && !strings.empty()) {
      const auto& p = strings[size_t(below(int(strings.size())))];
      j[p] = kEnumNames[size_t(below(int(kEnumNames.size())))];
      return p.to_string() + " = " + j[p].dump();
    }
    if (kind == 7 && !bools.empty()) {
      const auto& p = bools[size_t(below(int(bools.size())))];
      j[p] = !j[p].get<bool>();
      return p.to_string() + " flipped";
    }
    if (kind == 8 && j.contains("grains") && j["grains"].is_array() && !j["grains"].empty()) {
      j["grains"].push_back(j["grains"][size_t(below(int(j["grains"].size())))]);  // a coincident twin
      return "duplicated a grain";
    }
    if (kind == 8 && j.contains("fill") && j["fill"].is_object() && j["fill"].contains("layers") && j["fill"]["layers"].is_array()) {
      j["fill"]["layers"].push_back({{"name", "extra"}, {"color", "#00ff00"}, {"grain_count", below(20)}});
      return "added a layer";
    }
    j["integration"]["time_step_policy"] = kEnumNames[size_t(13 + below(3))];
    return "policy " + j["integration"]["time_step_policy"].dump();
  }

  // Text-level damage, rarely.
  std::string damage(std::string& text, std::string& what) {
    const int kind = below(20);
    if (kind == 0) {
      text.resize(size_t(below(int(text.size()))));
      what += "; truncated";
    } else if (kind == 1) {
      const size_t colon = text.find(':', size_t(below(int(text.size()))));
      if (colon != std::string::npos) text.insert(colon + 1, " -1e999, \"x\":");
      what += "; overflow inserted";
    }
    return text;
  }

 private:
  std::mt19937 rng_;
};

class RunMutations : public ::testing::TestWithParam<int> {};

TEST_P(RunMutations, EveryExitIsZeroTwoOrThreeAndWhatIsWrittenParses) {
  const Seed& seed = kSeeds[GetParam()];
  const fs::path root = test::tempDir("sandpile-mutations-", seed.name);
  fs::create_directories(root);
  std::map<int, int> codes;
  double slowest = 0;
  const int cases = casesPerSeed();
  for (int k = 0; k < cases; ++k) {
    Mutator m(unsigned(1000 * GetParam() + k));
    json scene = seed.make();
    std::string what;
    const int changes = 1 + m.below(3);
    for (int c = 0; c < changes; ++c) what += (c ? "; " : "") + m.mutate(scene);
    std::string text = scene.dump(2);
    m.damage(text, what);
    const fs::path scenePath = root / ("case" + std::to_string(k) + ".json");
    const fs::path out = root / ("out" + std::to_string(k));
    std::ofstream(scenePath, std::ios::binary) << text;
    // A few steps: 20 of the scene's own step when it has a sane one.
    double dt = 1e-5;
    if (scene.contains("integration") && scene["integration"].is_object() && scene["integration"].contains("time_step_s") &&
        scene["integration"]["time_step_s"].is_number()) {
      const double d = scene["integration"]["time_step_s"].get<double>();
      if (d > 1e-9 && d <= 1e-3) dt = d;
    }
    char duration[32];
    std::snprintf(duration, sizeof duration, "%.6g", 20 * dt);
    const auto t0 = std::chrono::steady_clock::now();
    const test::Result r = test::run("run " + scenePath.string() + " -o " + out.string() + " --duration " + duration +
                                         " --threads 1 --quiet",
                                     "timeout -s KILL " + std::to_string(kHangSeconds));
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    slowest = std::max(slowest, secs);
    ++codes[r.code];
    const std::string label = std::string(seed.name) + " case " + std::to_string(k) + " (" + what + "), kept in " +
                              scenePath.string() + ":\n" + r.output;
    ASSERT_NE(r.code, 137) << "hang: killed after " << kHangSeconds << " s: " << label;
    EXPECT_TRUE(r.code == 0 || r.code == 2 || r.code == 3) << "exit " << r.code << ": " << label;
    if (r.code == 2) {
      EXPECT_FALSE(fs::exists(out)) << "exit 2 wrote " << out << ": " << label;
      EXPECT_NE(r.output.find(':'), std::string::npos) << "exit 2 without a message: " << label;
    }
    if (r.code == 0 || r.code == 3) {
      const test::FolderCheck c = test::checkRunFolder(out);
      for (const std::string& p : c.problems) ADD_FAILURE() << p << "\n" << label;
      EXPECT_TRUE(c.hasRunJson) << label;
      EXPECT_EQ(c.status, r.code == 0 ? "finished" : "numerical failure") << label;
      EXPECT_GE(c.frames, 1u) << label;
    }
    if (!HasFailure()) {
      fs::remove_all(out);
      fs::remove(scenePath);
    }
  }
  std::string summary;
  for (const auto& [code, n] : codes) summary += " exit " + std::to_string(code) + ": " + std::to_string(n) + ";";
  std::printf("%s: %d mutated scenes,%s slowest run %.2f s\n", seed.name, cases, summary.c_str(), slowest);
  // The mutations must reach both sides: scenes that run and scenes that are refused.
  EXPECT_GE(codes[0] + codes[3], cases / 5) << summary;
  EXPECT_GE(codes[2], cases / 5) << summary;
  if (!HasFailure()) fs::remove_all(root);
}

// Found by the mutations: "substep" with a tangential viscosity of 1000 N s/m
// needed millions of sub-steps per step and never finished.
TEST(RunBounds, SubsteppingToANearZeroStepIsRefusedNamingThePolicy) {
  const fs::path root = test::tempDir("sandpile-substep-", "cap");
  fs::create_directories(root);
  json scene = smallFunnel();
  scene["integration"]["time_step_policy"] = "substep";
  scene["pairs"]["grain_grain"]["tangential_viscosity_ns_per_m"] = 1000.0;
  std::ofstream(root / "s.json") << scene.dump();
  const test::Result v = test::run("validate " + (root / "s.json").string(), "timeout -s KILL 60");
  EXPECT_EQ(v.code, 2) << v.output;
  EXPECT_NE(v.output.find("integration.time_step_policy: \"substep\" would need"), std::string::npos) << v.output;
  EXPECT_NE(v.output.find("at most 1000"), std::string::npos) << v.output;
  const test::Result r = test::run("run " + (root / "s.json").string() + " -o " + (root / "out").string(), "timeout -s KILL 60");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_FALSE(fs::exists(root / "out"));
  fs::remove_all(root);
}

INSTANTIATE_TEST_SUITE_P(Seeds, RunMutations, ::testing::Range(0, int(std::size(kSeeds))),
                         [](const ::testing::TestParamInfo<int>& p) {
                           std::string n = kSeeds[p.param].name;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

}  // namespace
}  // namespace sp
