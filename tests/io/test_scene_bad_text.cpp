// Scene text that the JSON library itself rejects: a number that
// overflows a double, nesting deeper than any scene needs, odd key names. Each
// is one issue naming the key (or FILE:LINE:COLUMN), never an exception; and
// every input the fuzzer ever crashed on (fuzz/regressions/scene/) parses.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "io/json_text.h"
#include "io/scene_json.h"

using namespace sp::io;

namespace {

SceneParse parse(const std::string& text) { return parseSceneText(text, "s.json"); }

TEST(SceneBadText, OverflowingNumberNamesTheKeyAndTheRange) {
  const SceneParse p = parse(R"({"gravity_mps2": [0, 0, -1e999]})");
  ASSERT_EQ(p.issues.size(), 1u);
  EXPECT_EQ(p.issues[0].path, "gravity_mps2[2]");
  EXPECT_NE(p.issues[0].message.find("-1e999"), std::string::npos) << p.issues[0].message;
  EXPECT_NE(p.issues[0].message.find("1.8e308"), std::string::npos) << p.issues[0].message;
  EXPECT_NE(p.issues[0].message.find("s.json:1:"), std::string::npos) << p.issues[0].message;
}

TEST(SceneBadText, OverflowInNestedObjectsAndArraysNamesTheFullPath) {
  EXPECT_EQ(parse(R"({"funnel": {"enabled": true, "outlet_radius_m": 1e400}})").issues.at(0).path,
            "funnel.outlet_radius_m");
  EXPECT_EQ(parse(R"({"fill": {"layers": [{"name": "a"}, {"height_m": -2e308}]}})").issues.at(0).path,
            "fill.layers[1].height_m");
  EXPECT_EQ(parse(R"({"grains": [{"position_m": [1, 2, 3]}, {"position_m": [0, 1e999]}]})").issues.at(0).path,
            "grains[1].position_m[1]");
  // A 400-digit integer overflows too (nlohmann reads it as a double).
  EXPECT_EQ(parse(R"({"seed": 1)" + std::string(400, '0') + "}").issues.at(0).path, "seed");
  // At the root there is no key: the position names it.
  EXPECT_EQ(parse("1e999").issues.at(0).path.rfind("s.json:1:", 0), 0u);
}

TEST(SceneBadText, UnderflowIsZeroNotAnError) {
  const SceneParse p = parse(R"({"gravity_mps2": [0, 0, -1e-999]})");
  for (const SceneIssue& i : p.issues) EXPECT_EQ(i.path.find("gravity"), std::string::npos) << formatIssue(i);
  EXPECT_EQ(p.scene.gravityMps2.z, 0.0);
}

TEST(SceneBadText, DeepNestingIsRefusedWithThePath) {
  const std::string deep = R"({"grains": )" + std::string(5000, '[') + std::string(5000, ']') + "}";
  const SceneParse p = parse(deep);
  ASSERT_EQ(p.issues.size(), 1u);
  EXPECT_NE(p.issues[0].message.find("nesting deeper than 64"), std::string::npos) << p.issues[0].message;
  EXPECT_EQ(p.issues[0].path.rfind("grains", 0), 0u) << p.issues[0].path;
}

TEST(SceneBadText, SyntaxErrorInsideAKeyNamesItAndKeepsLineAndColumn) {
  const SceneParse p = parse("{\n  \"funnel\": {\"enabled\": tru}\n}");
  ASSERT_EQ(p.issues.size(), 1u);
  EXPECT_EQ(p.issues[0].path, "s.json:2:28");
  EXPECT_NE(p.issues[0].message.find("(in funnel.enabled)"), std::string::npos) << p.issues[0].message;
}

TEST(SceneBadText, EmptyAndOddKeysAreShownQuoted) {
  const SceneParse p = parse(R"({"name": "x", "": 1, "fill": {"a.b": 2}})");
  bool empty = false, dotted = false;
  for (const SceneIssue& i : p.issues) {
    empty = empty || i.path == "\"\"";
    dotted = dotted || i.path == "fill.\"a.b\"";
  }
  EXPECT_TRUE(empty && dotted) << formatIssues(p.issues);
}

TEST(SceneBadText, InvalidUtf8IsASyntaxError) {
  const SceneParse p = parse("{\"name\": \"\xff\xfe\"}");
  ASSERT_EQ(p.issues.size(), 1u);
  EXPECT_NE(p.issues[0].message.find("syntax error"), std::string::npos) << p.issues[0].message;
}

TEST(SceneBadText, LongNonAsciiValueIsShortenedOnACharacterBoundary) {
  std::string name;
  for (int i = 0; i < 40; ++i) name += "\xc3\xa9";  // é
  const SceneParse p = parse(R"({"seed": ")" + name + "\"}");
  ASSERT_FALSE(p.ok());
  const std::string& m = p.issues[0].message;
  const size_t dots = m.rfind("...");
  ASSERT_NE(dots, std::string::npos) << m;
  EXPECT_NE(static_cast<unsigned char>(m[dots - 1]), 0xc3) << "cut inside a UTF-8 sequence";
}

TEST(SceneBadText, EveryFuzzerRegressionGivesIssuesNotACrash) {
  const std::filesystem::path dir = std::filesystem::path(SANDPILE_SOURCE_DIR) / "fuzz/regressions/scene";
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(e.path(), std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    const SceneParse p = parseSceneText(ss.str(), e.path().filename().string());
    for (const SceneIssue& i : p.issues) EXPECT_FALSE(i.path.empty() || i.message.empty()) << e.path();
    ++n;
  }
  EXPECT_GE(n, 3);
}

TEST(SceneBadText, HugeTokensAreShortenedInTheMessage) {
  const SceneParse a = parse(R"({"seed": 1)" + std::string(5000, '0') + "}");
  ASSERT_EQ(a.issues.size(), 1u);
  EXPECT_LT(a.issues[0].message.size(), 200u) << a.issues[0].message;
  const SceneParse b = parse(R"({"name": ")" + std::string(100000, 'x'));  // unterminated string
  ASSERT_EQ(b.issues.size(), 1u);
  EXPECT_LT(b.issues[0].message.size(), 500u);
  EXPECT_NE(b.issues[0].message.find("syntax error"), std::string::npos) << b.issues[0].message;
}

// Found by the mutation test of `sandpile run`: finite values whose energies overflow.
TEST(SceneBounds, ValuesThatWouldOverflowTheEnergiesAreRefusedWithTheRange) {
  const auto issueAt = [](const std::string& text, const std::string& path) {
    const SceneParse p = parseSceneText(text, "s.json");
    for (const SceneIssue& i : p.issues)
      if (i.path == path) return i.message;
    return std::string("no issue at " + path + ":\n" + formatIssues(p.issues));
  };
  const std::string grains = R"("funnel": {"enabled": false}, "grains": [{"position_m": [0, 0, 0.01], )";
  EXPECT_NE(issueAt("{" + grains + R"("velocity_mps": [1e308, 0, 0]}]})", "grains[0].velocity_mps").find("<= 1e3 m/s"),
            std::string::npos);
  EXPECT_NE(issueAt("{" + grains + R"("angular_velocity_radps": [0, 0, 1e7]}]})", "grains[0].angular_velocity_radps")
                .find("<= 1e6 rad/s"),
            std::string::npos);
  EXPECT_NE(issueAt(R"({"gravity_mps2": [0, 0, -2147483648]})", "gravity_mps2").find("<= 1e4 m/s^2"), std::string::npos);
  EXPECT_NE(issueAt(R"({"materials": {"grain": {"density_kg_per_m3": 1e308}}})", "materials.grain.density_kg_per_m3")
                .find("<= 1e5"),
            std::string::npos);
  EXPECT_NE(issueAt(R"({"contact": {"restitution_reference_speed_mps": 1e300}})", "contact.restitution_reference_speed_mps")
                .find("<= 1e3 m/s"),
            std::string::npos);
  EXPECT_NE(issueAt(R"({"integration": {"time_step_s": 5e-324}})", "integration.time_step_s").find(">= 1e-10 s"),
            std::string::npos);
  // The defaults and the bundled scenes stay inside.
  EXPECT_TRUE(parseSceneText(defaultSceneText(), "default.json").ok());
}

TEST(JsonText, ParsesWhatTheLibraryParses) {
  nlohmann::json j;
  EXPECT_FALSE(parseJsonText(R"({"a": [1, 2.5, "x", null, true, {"b": []}]})", "t.json", j));
  EXPECT_EQ(j["a"][1], 2.5);
  EXPECT_EQ(j["a"][5]["b"].size(), 0u);
}

}  // namespace
