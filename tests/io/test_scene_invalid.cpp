// A table of bad scenes: each must yield an issue whose path names the bad key
// (and, where given, whose message holds the allowed range or value).
#include <gtest/gtest.h>

#include <functional>

#include "io/scene_json.h"

using nlohmann::json;
using namespace sp::io;

namespace {

enum class Base { Funnel, Explicit };

struct BadScene {
  const char* label;
  Base base;
  std::function<void(json&)> edit;
  std::string path;      // an issue must have exactly this path
  std::string message;   // ... and a message containing this (may be empty)
};

json base(Base b) {
  if (b == Base::Funnel) return json::parse(defaultSceneText());
  return json::parse(R"({
    "name": "two", "funnel": {"enabled": false}, "gravity_mps2": [0, 0, 0],
    "grains": [{"position_m": [-0.001, 0, 0.01], "velocity_mps": [1, 0, 0]},
               {"position_m": [0.001, 0, 0.01], "velocity_mps": [-1, 0, 0], "shape": "sphere"}]})");
}

const std::vector<BadScene>& table() {
  static const std::vector<BadScene> t = {
      {"unknown top-level key", Base::Funnel, [](json& j) { j["nmae"] = "x"; }, "nmae", "did you mean \"name\""},
      {"unknown nested key", Base::Funnel, [](json& j) { j["funnel"]["outlet_radius"] = 1e-3; },
       "funnel.outlet_radius", "unknown key"},
      {"unknown layer key", Base::Funnel, [](json& j) { j["fill"]["layers"][1]["colour"] = "#ffffff"; },
       "fill.layers[1].colour", "unknown key"},
      {"wrong type number", Base::Funnel, [](json& j) { j["integration"]["time_step_s"] = "1e-5"; },
       "integration.time_step_s", "must be a number"},
      {"wrong type object", Base::Funnel, [](json& j) { j["funnel"] = 3; }, "funnel", "must be an object"},
      {"wrong type bool", Base::Funnel, [](json& j) { j["funnel"]["enabled"] = "yes"; }, "funnel.enabled",
       "true or false"},
      {"wrong type vector", Base::Funnel, [](json& j) { j["gravity_mps2"] = "down"; }, "gravity_mps2", "3 finite"},
      {"tilt too fast", Base::Funnel, [](json& j) { j["gravity_tilt"]["rate_deg_per_s"] = 11; }, "gravity_tilt.rate_deg_per_s",
       "<= 10 deg/s"},
      {"tilt past 90 deg", Base::Funnel, [](json& j) { j["gravity_tilt"] = {{"rate_deg_per_s", 1}, {"max_deg", 91}}; },
       "gravity_tilt.max_deg", "<= 90 deg"},
      {"unknown tilt key", Base::Funnel, [](json& j) { j["gravity_tilt"]["rate"] = 1; }, "gravity_tilt.rate", "unknown"},
      {"negative plate radius", Base::Funnel, [](json& j) { j["plate"]["radius_m"] = -1e-3; }, "plate.radius_m",
       ">= 0 and <= 10 m"},
      {"plate outside the domain", Base::Funnel, [](json& j) { j["plate"] = {{"radius_m", 0.2}}; }, "plate",
       "inside the domain"},
      {"plate with the domain's floor at 0", Base::Funnel,
       [](json& j) {
         j["plate"]["radius_m"] = 0.01;
         j["domain"]["min_m"] = {-0.05, -0.05, 0.0};
       },
       "domain.min_m", "min z < 0"},
      {"apex source behind a gate", Base::Funnel,
       [](json& j) {
         j["funnel"]["enabled"] = false;
         j["fill"]["source"]["kind"] = "apex";
       },
       "fill.source.kind", "fill.mode \"continuous\""},
      {"apex source under a funnel", Base::Funnel,
       [](json& j) {
         j["fill"]["mode"] = "continuous";
         j["fill"]["insertion_rate_grains_per_s"] = 100;
         j["fill"]["source"]["kind"] = "apex";
       },
       "fill.source.kind", "funnel.enabled false"},
      {"unknown source kind", Base::Funnel, [](json& j) { j["fill"]["source"]["kind"] = "hopper"; }, "fill.source.kind",
       "\"funnel-top\""},
      {"negative drop height", Base::Funnel, [](json& j) { j["fill"]["source"]["drop_height_m"] = -1e-3; },
       "fill.source.drop_height_m", ">= 0 and <= 1 m"},
      {"wake speed under the sleep speed", Base::Funnel, [](json& j) { j["savings"]["wake_speed_mps"] = 1e-4; },
       "savings.wake_speed_mps", ">= savings.sleep_speed_mps"},
      {"negative layer rate", Base::Funnel, [](json& j) { j["fill"]["layers"][0]["insertion_rate_grains_per_s"] = -5; },
       "fill.layers[0].insertion_rate_grains_per_s", ">= 0 and <= 1e7"},
      {"e_n = 0", Base::Funnel, [](json& j) { j["pairs"]["grain_grain"]["restitution"] = 0; },
       "pairs.grain_grain.restitution", "> 0 and <= 1"},
      {"e_n > 1", Base::Funnel, [](json& j) { j["pairs"]["grain_floor"]["restitution"] = 1.2; },
       "pairs.grain_floor.restitution", "got 1.2"},
      {"negative friction", Base::Funnel, [](json& j) { j["pairs"]["grain_funnel"]["friction"] = -0.1; },
       "pairs.grain_funnel.friction", ">= 0"},
      {"negative k_t", Base::Funnel, [](json& j) { j["pairs"]["grain_grain"]["tangential_viscosity_ns_per_m"] = -1; },
       "pairs.grain_grain.tangential_viscosity_ns_per_m", ">= 0"},
      {"negative time step", Base::Funnel, [](json& j) { j["integration"]["time_step_s"] = -1; },
       "integration.time_step_s", "must be > 0 and <= 1e-3 s, got -1"},
      {"huge time step", Base::Funnel, [](json& j) { j["integration"]["time_step_s"] = 0.01; },
       "integration.time_step_s", "<= 1e-3"},
      {"sample < step", Base::Funnel, [](json& j) { j["integration"]["sample_interval_s"] = 1e-6; },
       "integration.sample_interval_s", ">= integration.time_step_s"},
      {"frame < sample", Base::Funnel, [](json& j) { j["integration"]["frame_interval_s"] = 1e-5; },
       "integration.frame_interval_s", ">= integration.sample_interval_s"},
      {"zero duration", Base::Funnel, [](json& j) { j["integration"]["duration_s"] = 0; }, "integration.duration_s",
       "> 0"},
      {"min steps per contact", Base::Funnel, [](json& j) { j["integration"]["min_steps_per_contact"] = 0.5; },
       "integration.min_steps_per_contact", ">= 1"},
      {"overlap ratio 0", Base::Funnel, [](json& j) { j["integration"]["max_overlap_ratio"] = 0; },
       "integration.max_overlap_ratio", "> 0 and <= 1"},
      {"overlap ratio > 1", Base::Funnel, [](json& j) { j["integration"]["max_overlap_ratio"] = 1.5; },
       "integration.max_overlap_ratio", ""},
      {"bad integrator", Base::Funnel, [](json& j) { j["integration"]["integrator"] = "rk4"; },
       "integration.integrator", "\"euler\"|\"symplectic-euler\"|\"velocity-verlet\""},
      {"bad policy", Base::Funnel, [](json& j) { j["integration"]["time_step_policy"] = "ignore"; },
       "integration.time_step_policy", "\"substep\""},
      {"bad normal", Base::Funnel, [](json& j) { j["contact"]["normal"] = "hooke"; }, "contact.normal", "\"hertz\""},
      {"bad damping", Base::Funnel, [](json& j) { j["contact"]["damping"] = 3; }, "contact.damping", "\"paper\""},
      {"bad tangential", Base::Funnel, [](json& j) { j["contact"]["tangential"] = "coulomb"; }, "contact.tangential",
       "\"regularised-coulomb\""},
      {"linear without stiffness", Base::Funnel, [](json& j) { j["contact"]["normal"] = "linear"; },
       "contact.linear_stiffness_n_per_m", "> 0"},
      {"bad fill mode", Base::Funnel, [](json& j) { j["fill"]["mode"] = "pour"; }, "fill.mode", "\"gate\""},
      {"continuous without rate", Base::Funnel, [](json& j) { j["fill"]["mode"] = "continuous"; },
       "fill.insertion_rate_grains_per_s", "> 0"},
      {"soft modulus", Base::Funnel, [](json& j) { j["materials"]["grain"]["youngs_modulus_pa"] = 100; },
       "materials.grain.youngs_modulus_pa", "> 1e3 and <= 1e12 Pa"},
      {"poisson 0.5", Base::Funnel, [](json& j) { j["materials"]["funnel"]["poisson_ratio"] = 0.5; },
       "materials.funnel.poisson_ratio", "< 0.5"},
      {"zero density", Base::Funnel, [](json& j) { j["materials"]["floor"]["density_kg_per_m3"] = 0; },
       "materials.floor.density_kg_per_m3", "> 0"},
      {"huge sphere", Base::Funnel, [](json& j) { j["grain_shape"]["sphere_diameter_m"] = 0.5; },
       "grain_shape.sphere_diameter_m", "<= 0.1 m"},
      {"child distance", Base::Funnel, [](json& j) { j["grain_shape"]["child_distance_ratio"] = 3; },
       "grain_shape.child_distance_ratio", "<= 2"},
      {"spread 0.3", Base::Funnel, [](json& j) { j["grain_shape"]["child_distance_spread"] = 0.3; },
       "grain_shape.child_distance_spread", "< 0.3"},
      {"bad shape", Base::Funnel, [](json& j) { j["grain_shape"]["kind"] = "cube"; }, "grain_shape.kind",
       "\"tetrahedron\"|\"sphere\""},
      {"top radius < outlet", Base::Funnel, [](json& j) { j["funnel"]["top_radius_m"] = 1e-3; },
       "funnel.top_radius_m", "> funnel.outlet_radius_m"},
      {"top radius and half angle", Base::Funnel, [](json& j) { j["funnel"]["half_angle_deg"] = 30; },
       "funnel.half_angle_deg", "not both"},
      {"half angle 95", Base::Funnel,
       [](json& j) {
         j["funnel"].erase("top_radius_m");
         j["funnel"]["half_angle_deg"] = 95;
       },
       "funnel.half_angle_deg", "< 89"},
      {"zero outlet radius", Base::Funnel, [](json& j) { j["funnel"]["outlet_radius_m"] = 0; },
       "funnel.outlet_radius_m", "> 0"},
      {"zero wall thickness", Base::Funnel, [](json& j) { j["funnel"]["wall_thickness_m"] = 0; },
       "funnel.wall_thickness_m", "> 0"},
      {"negative outlet height", Base::Funnel, [](json& j) { j["funnel"]["outlet_height_m"] = -0.01; },
       "funnel.outlet_height_m", "> 0"},
      {"bad hex colour", Base::Funnel, [](json& j) { j["fill"]["layers"][2]["color"] = "#12345"; },
       "fill.layers[2].color", "#rrggbb"},
      {"colour out of 0..1", Base::Funnel, [](json& j) { j["fill"]["layers"][1]["color"] = {1, 2, 0}; },
       "fill.layers[1].color", "0..1"},
      {"count and height", Base::Funnel, [](json& j) { j["fill"]["layers"][0]["height_m"] = 0.01; },
       "fill.layers[0]", "not both"},
      {"neither count nor height", Base::Funnel, [](json& j) { j["fill"]["layers"][3]["grain_count"] = 0; },
       "fill.layers[3]", "grain_count >= 1 or height_m > 0"},
      {"fractional count", Base::Funnel, [](json& j) { j["fill"]["layers"][0]["grain_count"] = 12.5; },
       "fill.layers[0].grain_count", "integer"},
      {"no layers", Base::Funnel, [](json& j) { j["fill"]["layers"] = json::array(); }, "fill.layers",
       "at least one layer"},
      {"layers not an array", Base::Funnel, [](json& j) { j["fill"]["layers"] = 4; }, "fill.layers", "array"},
      {"domain min > max", Base::Funnel, [](json& j) { j["domain"]["min_m"][0] = 1.0; }, "domain.max_m",
       "> domain.min_m in x"},
      {"funnel outside domain", Base::Funnel, [](json& j) { j["domain"]["max_m"][2] = 0.02; }, "domain",
       "must contain the funnel"},
      {"floor outside domain", Base::Funnel, [](json& j) { j["domain"]["min_m"][2] = 0.001; }, "domain.min_m",
       "floor"},
      {"negative seed", Base::Funnel, [](json& j) { j["seed"] = -1; }, "seed", "integer >= 0"},
      {"fractional seed", Base::Funnel, [](json& j) { j["seed"] = 1.5; }, "seed", "integer >= 0"},
      {"empty name", Base::Funnel, [](json& j) { j["name"] = ""; }, "name", "empty"},
      {"zero quaternion", Base::Explicit, [](json& j) { j["grains"][0]["orientation"] = {0, 0, 0, 0}; },
       "grains[0].orientation", "normalisable"},
      {"bad grain shape", Base::Explicit, [](json& j) { j["grains"][1]["shape"] = "cube"; }, "grains[1].shape",
       "\"sphere\""},
      {"short position", Base::Explicit, [](json& j) { j["grains"][0]["position_m"] = {1, 2}; },
       "grains[0].position_m", "3 finite numbers"},
      {"missing position", Base::Explicit, [](json& j) { j["grains"][1].erase("position_m"); },
       "grains[1].position_m", "required"},
      {"grain outside domain", Base::Explicit, [](json& j) { j["grains"][1]["position_m"] = {1, 0, 0}; },
       "grains[1].position_m", "inside the domain"},
      {"unknown grain key", Base::Explicit, [](json& j) { j["grains"][0]["velocity"] = {0, 0, 0}; },
       "grains[0].velocity", "did you mean \"velocity_mps\""},
      {"negative layer", Base::Explicit, [](json& j) { j["grains"][0]["layer"] = -1; }, "grains[0].layer", ">= 0"},
      {"empty grain list", Base::Explicit, [](json& j) { j["grains"] = json::array(); }, "grains", "at least one"},
      {"grain not an object", Base::Explicit, [](json& j) { j["grains"][0] = 5; }, "grains[0]", "grain object"},
  };
  return t;
}

class BadSceneTest : public testing::TestWithParam<size_t> {};

}  // namespace

TEST(BadScenes, BasesAreValid) {
  for (Base b : {Base::Funnel, Base::Explicit}) {
    const SceneParse p = parseScene(base(b));
    EXPECT_TRUE(p.ok()) << formatIssues(p.issues);
  }
}

TEST_P(BadSceneTest, IssueNamesTheKey) {
  const BadScene& c = table()[GetParam()];
  json j = base(c.base);
  c.edit(j);
  // Through text, as a user's file would be read.
  const SceneParse p = parseSceneText(j.dump(2), "bad.json");
  ASSERT_FALSE(p.ok()) << c.label;
  bool found = false;
  for (const SceneIssue& i : p.issues)
    found = found || (i.path == c.path && i.message.find(c.message) != std::string::npos);
  EXPECT_TRUE(found) << c.label << ": expected an issue at " << c.path << " containing '" << c.message << "', got\n"
                     << formatIssues(p.issues);
}

INSTANTIATE_TEST_SUITE_P(Table, BadSceneTest, testing::Range<size_t>(0, table().size()),
                         [](const testing::TestParamInfo<size_t>& param) {
                           std::string name = table()[param.param].label;
                           for (char& ch : name)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return name;
                         });

TEST(BadScenes, JsonSyntaxError) {
  const SceneParse p = parseSceneText(R"({"name": "x",, "seed": 1})", "bad.json");
  ASSERT_EQ(p.issues.size(), 1u);
  EXPECT_EQ(p.issues[0].path.rfind("bad.json:1:", 0), 0u) << p.issues[0].path;
  EXPECT_NE(p.issues[0].message.find("syntax error"), std::string::npos) << p.issues[0].message;
}

TEST(BadScenes, RootMustBeAnObject) {
  const SceneParse p = parseSceneText("[1, 2]", "bad.json");
  ASSERT_EQ(p.issues.size(), 1u);
  EXPECT_EQ(p.issues[0].path, "(root)");
}
