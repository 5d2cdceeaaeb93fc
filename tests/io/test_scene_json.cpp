// Scene files: the default scene, defaults of missing keys, round trips.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include "io/pair_coefficients.h"
#include "io/scene_json.h"
#include "solver/fill.h"

using nlohmann::json;
using namespace sp;
using namespace sp::io;

namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string kSource = SANDPILE_SOURCE_DIR;

}  // namespace

TEST(DefaultScene, ParsesWithoutIssues) {
  const SceneParse p = parseSceneText(defaultSceneText(), "default.json");
  EXPECT_TRUE(p.ok()) << formatIssues(p.issues);
  const Scene s = defaultScene();
  ASSERT_EQ(s.fill.layers.size(), 4u);
  int total = 0;
  for (const Layer& l : s.fill.layers) {
    EXPECT_EQ(l.grainCount, 1250);
    total += l.grainCount;
  }
  EXPECT_GE(total, 5000);
  EXPECT_DOUBLE_EQ(s.shape.sphereDiameterM, 250e-6);
  EXPECT_TRUE(s.funnel.enabled);
  EXPECT_FALSE(s.hasExplicitGrains);
  // Red first, white-ish last.
  EXPECT_GT(s.fill.layers[0].colorRgb[0], 0.7);
  EXPECT_LT(s.fill.layers[0].colorRgb[2], 0.3);
  for (double c : s.fill.layers[3].colorRgb) EXPECT_GT(c, 0.85);
}

TEST(DefaultScene, EmbeddedTextMatchesResourceFile) {
  EXPECT_EQ(defaultSceneText(), readFile(kSource + "/resources/scenes/default.json"))
      << "rebuild: the embedded default scene is stale";
}

TEST(DefaultScene, FillsTheFunnel) {
  const Scene s = defaultScene();
  const FillResult fill = buildInitialGrains(s);
  EXPECT_TRUE(fill.error.empty()) << fill.error;
  EXPECT_EQ(fill.grains.size(), 5000u);
}

TEST(ExampleScenes, PaperLawAndPaperScaleScenesParseAndFill) {
  // The paper's own contact law, as the default scene had it before the cone.
  const SceneParse law = parseSceneFile(kSource + "/resources/scenes/paper-law.json");
  ASSERT_TRUE(law.ok()) << formatIssues(law.issues);
  EXPECT_EQ(law.scene.contact.tangential, TangentialModel::RegularisedCoulomb);
  EXPECT_EQ(law.scene.contact.damping, DampingSource::Paper);
  EXPECT_EQ(law.scene.contact.rolling, RollingModel::None);
  // The paper-scale continuous pour: 50,000 grains over 2.5 s.
  const SceneParse paper = parseSceneFile(kSource + "/resources/scenes/paper.json");
  ASSERT_TRUE(paper.ok()) << formatIssues(paper.issues);
  EXPECT_EQ(paper.scene.fill.mode, FillMode::Continuous);
  const FillResult fill = buildInitialGrains(paper.scene);
  ASSERT_TRUE(fill.error.empty()) << fill.error;
  EXPECT_EQ(fill.grains.size(), 50000u);
  EXPECT_GE(double(fill.grains.size()) / paper.scene.fill.insertionRateGrainsPerS, 1.5) << "at least 1.5 s of pouring";
  EXPECT_TRUE(validateScene(paper.scene).empty());
}

TEST(ExampleScenes, SlowFeedExperimentsParseAndFill) {
  // docs/paper-reproduction.md: continuous pours through a short hopper at
  // 200 to 1,000 grains/s
  int seen = 0;
  for (const auto& e : std::filesystem::directory_iterator(kSource + "/resources/scenes/experiments")) {
    if (e.path().extension() != ".json" || e.path().filename().string().rfind("slow-feed", 0) != 0) continue;
    ++seen;
    const SceneParse p = parseSceneFile(e.path().string());
    ASSERT_TRUE(p.ok()) << e.path() << "\n" << formatIssues(p.issues);
    EXPECT_EQ(p.scene.fill.mode, FillMode::Continuous) << e.path();
    EXPECT_LE(p.scene.fill.insertionRateGrainsPerS, 1000) << e.path();
    const FillResult fill = buildInitialGrains(p.scene);
    EXPECT_TRUE(fill.error.empty()) << e.path() << ": " << fill.error;
    EXPECT_TRUE(validateScene(p.scene).empty()) << e.path();
  }
  EXPECT_EQ(seen, 4);
}

// A pile fed from above its apex onto a bounded plate: the keys read back
// and round-trip.
TEST(ExampleScenes, PlatePileParsesWithItsApexSourceAndPlate) {
  const SceneParse p = parseSceneFile(kSource + "/resources/scenes/experiments/plate-pile.json");
  ASSERT_TRUE(p.ok()) << formatIssues(p.issues);
  EXPECT_EQ(p.scene.fill.source.kind, FillSourceKind::Apex);
  EXPECT_EQ(p.scene.fill.source.dropHeightM, 0.0005);
  EXPECT_EQ(p.scene.plate.radiusM, 0.004);
  EXPECT_GT(p.scene.fill.layers[0].insertionRateGrainsPerS, 0.0);
  EXPECT_TRUE(buildInitialGrains(p.scene).error.empty());
  const SceneParse back = parseScene(sceneToJson(p.scene));
  ASSERT_TRUE(back.ok()) << formatIssues(back.issues);
  EXPECT_EQ(sceneToJson(back.scene), sceneToJson(p.scene));
}

// docs/calibration.md, "Hysteresis": the default grains poured, then tilted
// at 1 deg/s (no faster, so that the slope is quasi-static).
TEST(ExampleScenes, HysteresisScenesPourAndThenTiltSlowly) {
  int seen = 0;
  for (const char* name : {"hysteresis", "hysteresis-mur03", "hysteresis-spheres", "hysteresis-spheres-mur03"}) {
    const std::string path = kSource + "/resources/scenes/experiments/" + name + ".json";
    const SceneParse p = parseSceneFile(path);
    ASSERT_TRUE(p.ok()) << path << "\n" << formatIssues(p.issues);
    EXPECT_TRUE(validateScene(p.scene).empty()) << path;
    EXPECT_TRUE(p.scene.gravityTilt.enabled()) << path;
    EXPECT_LE(p.scene.gravityTilt.rateDegPerS, 1.0) << path;
    EXPECT_GT(p.scene.integration.durationS, p.scene.gravityTilt.startS + 10) << path;
    const FillResult fill = buildInitialGrains(p.scene);
    EXPECT_TRUE(fill.error.empty()) << path << ": " << fill.error;
    ++seen;
  }
  EXPECT_EQ(seen, 4);
}

TEST(ExampleScenes, TwoSpheresParses) {
  const SceneParse p = parseSceneFile(kSource + "/resources/scenes/two-spheres.json");
  ASSERT_TRUE(p.ok()) << formatIssues(p.issues);
  const Scene& s = p.scene;
  EXPECT_TRUE(s.hasExplicitGrains);
  EXPECT_FALSE(s.funnel.enabled);
  ASSERT_EQ(s.grains.size(), 2u);
  EXPECT_EQ(s.grains[0].shape, GrainShapeKind::Sphere);
  EXPECT_DOUBLE_EQ(s.grains[0].velocityMps.x, 0.5);
  EXPECT_DOUBLE_EQ(s.grains[1].velocityMps.x, -0.5);
  EXPECT_EQ(s.grains[1].layer, 1);
  EXPECT_EQ(s.contact.damping, DampingSource::Restitution);
  EXPECT_EQ(s.integration.scheme, Integrator::VelocityVerlet);
}

TEST(SceneDefaults, MissingKeysTakeStructDefaults) {
  const SceneParse p = parseSceneText(R"({"fill": {"layers": [{"grain_count": 10}]}})", "min.json");
  ASSERT_TRUE(p.ok()) << formatIssues(p.issues);
  Scene expected;
  Layer l;
  l.name = "layer 0";
  l.grainCount = 10;
  expected.fill.layers.push_back(l);
  EXPECT_EQ(sceneToJson(p.scene), sceneToJson(expected));
}

TEST(SceneDefaults, HalfAngleResolvesTopRadius) {
  const SceneParse p = parseSceneText(
      R"({"funnel": {"outlet_radius_m": 0.002, "cone_height_m": 0.01, "half_angle_deg": 30},
          "fill": {"layers": [{"height_m": 0.005}]}})",
      "angle.json");
  ASSERT_TRUE(p.ok()) << formatIssues(p.issues);
  EXPECT_NEAR(p.scene.funnel.topRadiusM, 0.002 + 0.01 * std::tan(std::numbers::pi / 6), 1e-15);
  EXPECT_NEAR(p.scene.funnel.halfAngleDeg(), 30.0, 1e-9);
  EXPECT_FALSE(sceneToJson(p.scene)["funnel"].contains("half_angle_deg"));
}

TEST(SceneDefaults, ColoursByHexOrArray) {
  const SceneParse p = parseSceneText(
      R"({"fill": {"layers": [{"color": "#FF8000", "grain_count": 1}, {"color": [0.25, 0.5, 1], "grain_count": 2}]}})",
      "c.json");
  ASSERT_TRUE(p.ok()) << formatIssues(p.issues);
  EXPECT_DOUBLE_EQ(p.scene.fill.layers[0].colorRgb[0], 1.0);
  EXPECT_DOUBLE_EQ(p.scene.fill.layers[0].colorRgb[1], 128.0 / 255.0);
  EXPECT_DOUBLE_EQ(p.scene.fill.layers[0].colorRgb[2], 0.0);
  EXPECT_DOUBLE_EQ(p.scene.fill.layers[1].colorRgb[1], 0.5);
}

TEST(SceneRoundTrip, DefaultSceneExactly) {
  const Scene s = defaultScene();
  const json j = sceneToJson(s);
  const SceneParse p = parseScene(j);
  ASSERT_TRUE(p.ok()) << formatIssues(p.issues);
  EXPECT_EQ(sceneToJson(p.scene), j);
  // Through text as well (as scene.json is written and read back).
  const SceneParse t = parseSceneText(j.dump(2), "scene.json");
  ASSERT_TRUE(t.ok()) << formatIssues(t.issues);
  EXPECT_EQ(sceneToJson(t.scene), j);
}

TEST(SceneRoundTrip, EveryFieldNonDefault) {
  Scene s;
  s.name = "odd";
  s.gravityMps2 = {0.1, -0.2, -9.80665};
  s.seed = 18446744073709551615ull;
  s.grainMaterial = {"glass", 6.3e10, 0.22, 2500.1};
  s.funnelMaterial = {"pmma", 3.1e9, 0.35, 1180};
  s.floorMaterial = {"wood", 1.1e10, 0.1, 600};
  s.grainGrain = {0.1 + 0.2, 1.0, 0.0};
  s.grainFunnel = {0.0, 0.123456789012345678, 2.5};
  s.grainFloor = {1.5, 1e-3, 1e-9};
  s.contact = {NormalModel::Linear, 1.0, 1234.5, DampingSource::Restitution, 0.0, 0.03, 1.7, false,
               TangentialModel::None};
  s.shape = {GrainShapeKind::Sphere, 1e-3, 0.5, 0.1};
  s.funnel = {false, 1e-3, -2e-3, 3e-3, 9e-3, 20e-3, 5e-3, 25e-3, 1e-3};
  s.fill.mode = FillMode::Continuous;
  s.fill.gateOpenTimeS = 0;
  s.fill.insertionRateGrainsPerS = 1e4;
  s.fill.latticeGapRatio = 0.2;
  s.fill.layers = {{"a", {0.1, 0.2, 0.3}, 0, 0.004}, {"b", {1, 1, 1}, 7, 0}};
  s.domain = {{-0.1, -0.2, -0.3}, {0.4, 0.5, 0.6}};
  s.integration = {Integrator::Euler, 3e-7, 3e-6, 3e-5, 1.25, TimeStepPolicy::Substep, 25, 0.3};
  s.hasExplicitGrains = true;
  s.grains = {{{0.01, 0.02, 0.03}, {1, 2, 3}, {4, 5, 6}, {0.5, 0.5, 0.5, 0.5}, GrainShapeKind::Tetrahedron, 1},
              {{0, 0, 0.1}, {}, {}, {0, 0, 0, 1}, GrainShapeKind::Sphere, 0}};
  ASSERT_TRUE(validateScene(s).empty()) << formatIssues(validateScene(s));
  const json j = sceneToJson(s);
  const SceneParse p = parseSceneText(j.dump(), "odd.json");
  ASSERT_TRUE(p.ok()) << formatIssues(p.issues);
  EXPECT_EQ(sceneToJson(p.scene), j);
  const Scene& r = p.scene;
  EXPECT_EQ(r.seed, s.seed);
  EXPECT_EQ(r.grainGrain.frictionCoefficient, 0.1 + 0.2);
  EXPECT_EQ(r.grainFunnel.restitutionCoefficient, s.grainFunnel.restitutionCoefficient);
  EXPECT_EQ(r.contact.normal, NormalModel::Linear);
  EXPECT_EQ(r.contact.clampAttraction, false);
  EXPECT_EQ(r.funnel.topRadiusM, 9e-3);
  EXPECT_EQ(r.fill.layers[0].heightM, 0.004);
  EXPECT_EQ(r.integration.policy, TimeStepPolicy::Substep);
  EXPECT_EQ(r.grains[0].orientation.w, 0.5);
  EXPECT_EQ(r.grains[0].shape, GrainShapeKind::Tetrahedron);
}

TEST(SceneRoundTrip, EveryKeyPresent) {
  const json j = sceneToJson(defaultScene());
  for (const char* key : {"name", "gravity_mps2", "seed", "materials", "pairs", "contact", "grain_shape", "funnel",
                          "fill", "plate", "domain", "integration"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["materials"]["grain"].size(), 4u);
  EXPECT_EQ(j["pairs"]["grain_floor"].size(), 7u);  // friction, restitution, tangential viscosity, stiffness and damping ratios, rolling friction and damping
  EXPECT_EQ(j["contact"].size(), 10u);  // ... tangential, rolling
  EXPECT_EQ(j["grain_shape"].size(), 4u);
  EXPECT_EQ(j["funnel"].size(), 9u);
  EXPECT_EQ(j["fill"].size(), 7u);  // ... source
  EXPECT_EQ(j["fill"]["source"].size(), 5u);
  EXPECT_EQ(j["fill"]["layers"][0].size(), 5u);  // ... insertion_rate_grains_per_s
  EXPECT_EQ(j["plate"].size(), 3u);
  EXPECT_EQ(j["integration"].size(), 8u);
}

TEST(SceneFile, MissingFileIsAnIssue) {
  const SceneParse p = parseSceneFile("/nonexistent/dir/scene.json");
  ASSERT_EQ(p.issues.size(), 1u);
  EXPECT_EQ(p.issues[0].path, "/nonexistent/dir/scene.json");
  EXPECT_NE(p.issues[0].message.find("cannot open"), std::string::npos);
}

TEST(SceneFile, SyntaxErrorHasLineAndColumn) {
  const SceneParse p = parseSceneText("{\n  \"name\": \"x\",\n  oops: 1\n}\n", "broken.json");
  ASSERT_EQ(p.issues.size(), 1u);
  EXPECT_EQ(p.issues[0].path, "broken.json:3:3");
  EXPECT_NE(p.issues[0].message.find("line 3, column 3"), std::string::npos) << p.issues[0].message;
}

TEST(SceneValidation, ListsEveryProblem) {
  const SceneParse p = parseSceneText(
      R"({"integration": {"time_step_s": -1, "duration_s": 0},
          "pairs": {"grain_grain": {"restitution": 0}},
          "funnel": {"outlet_radius_mm": 1},
          "fill": {"layers": [{"grain_count": 5, "color": "red"}]}})",
      "many.json");
  std::set<std::string> paths;
  for (const SceneIssue& i : p.issues) paths.insert(i.path);
  for (const char* expected : {"integration.time_step_s", "integration.duration_s", "pairs.grain_grain.restitution",
                               "funnel.outlet_radius_mm", "fill.layers[0].color"})
    EXPECT_TRUE(paths.count(expected)) << expected << " missing in\n" << formatIssues(p.issues);
  EXPECT_NE(formatIssues(p.issues).find("integration.time_step_s: must be > 0 and <= 1e-3 s, got -1"),
            std::string::npos)
      << formatIssues(p.issues);
}

namespace {

void collectKeys(const json& j, std::set<std::string>& keys) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) {
      keys.insert(k);
      collectKeys(v, keys);
    }
  } else if (j.is_array()) {
    for (const json& v : j) collectKeys(v, keys);
  }
}

}  // namespace

TEST(SceneDocs, ExamplesParseAndEveryKeyIsDocumented) {
  const std::string doc = readFile(kSource + "/docs/scene-format.md");
  ASSERT_FALSE(doc.empty());
  size_t blocks = 0;
  for (size_t pos = doc.find("```json\n"); pos != std::string::npos; pos = doc.find("```json\n", pos)) {
    pos += 8;
    const size_t end = doc.find("```", pos);
    ASSERT_NE(end, std::string::npos);
    const SceneParse p = parseSceneText(doc.substr(pos, end - pos), "scene-format.md example");
    EXPECT_TRUE(p.ok()) << formatIssues(p.issues);
    ++blocks;
    pos = end + 3;
  }
  EXPECT_GE(blocks, 2u);
  Scene explicitScene = parseSceneFile(kSource + "/resources/scenes/two-spheres.json").scene;
  std::set<std::string> keys;
  collectKeys(sceneToJson(defaultScene()), keys);
  collectKeys(sceneToJson(explicitScene), keys);
  keys.insert("half_angle_deg");
  for (const std::string& k : keys) {
    const bool documented = doc.find("`" + k + "`") != std::string::npos || doc.find("." + k + "`") != std::string::npos;
    EXPECT_TRUE(documented) << k << " undocumented";
  }
}

// Without a frame interval of its own a long run writes at most
// kDefaultFramesPerRun frames; a given interval is kept.
TEST(SceneJson, TheDefaultFrameIntervalOfALongRunKeepsItsFramesToAThousand) {
  const char* shortRun = R"({"fill": {"layers": [{"grain_count": 10}]}, "integration": {"duration_s": 0.5}})";
  const char* longRun = R"({"fill": {"layers": [{"grain_count": 10}]}, "integration": {"duration_s": 100}})";
  const char* given = R"({"fill": {"layers": [{"grain_count": 10}]}, "integration": {"duration_s": 100, "frame_interval_s": 0.01}})";
  EXPECT_EQ(parseSceneText(shortRun, "a.json").scene.integration.frameIntervalS, 10e-3);
  EXPECT_DOUBLE_EQ(parseSceneText(longRun, "b.json").scene.integration.frameIntervalS, 100 / sp::kDefaultFramesPerRun);
  EXPECT_EQ(parseSceneText(given, "c.json").scene.integration.frameIntervalS, 0.01);
}

// docs/scene-format.md's Material pairs table gives every coefficient of
// io/pair_coefficients.h with the range the validator applies, and the
// validator refuses a value just outside it and takes one at its edge.
TEST(PairCoefficients, TheDocsAndTheValidatorFollowTheTable) {
  const std::string doc = readFile(kSource + "/docs/scene-format.md");
  for (const PairCoefficient& c : kPairCoefficients) {
    const std::string key(c.key);
    const size_t row = doc.find("| `" + key + "` |");
    ASSERT_NE(row, std::string::npos) << key << " has no row in docs/scene-format.md";
    const std::string line = doc.substr(row, doc.find('\n', row) - row);
    EXPECT_NE(line.find("| " + rangeDoc(c) + " |"), std::string::npos) << key << ": the docs do not give the range " << rangeDoc(c)
                                                                       << ": " << line;
    Scene s;
    s.grainFunnel.*c.member = c.min;
    const auto issuesAtMin = validateScene(s);
    bool named = false;
    for (const auto& i : issuesAtMin) named = named || i.path == "pairs.grain_funnel." + key;
    EXPECT_EQ(named, !c.minIncluded) << key << " at its minimum " << c.min;
    s.grainFunnel.*c.member = c.min - 1e-9;
    named = false;
    for (const auto& i : validateScene(s)) named = named || (i.path == "pairs.grain_funnel." + key && i.message.find(rangeRule(c)) != std::string::npos);
    EXPECT_TRUE(named) << key << " below its minimum is not refused with the rule " << rangeRule(c);
  }
}
