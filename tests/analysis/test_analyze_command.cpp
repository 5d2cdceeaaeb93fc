#include <gtest/gtest.h>

#include <cmath>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <cstdlib>
#include <set>
#include <sstream>

#include "analysis/report_figures.h"
#include "app/analyze_command.h"
#include "io/scene_json.h"
#include "solver/fill.h"
#include "synthetic_run.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sp::analysis::test;

namespace {
fs::path freshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("sandpile-analysis-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

json readJson(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// The schema of docs/analysis-report.md, checked by hand (no JSON-schema
// package on this system): required keys and their types.
void expectKeys(const json& j, const std::string& where, std::initializer_list<std::pair<const char*, json::value_t>> keys) {
  ASSERT_TRUE(j.is_object()) << where << " is not an object";
  for (const auto& [k, type] : keys) {
    ASSERT_TRUE(j.contains(k)) << where << " lacks '" << k << "'";
    const json& v = j.at(k);
    const bool numberOk = type == json::value_t::number_float && (v.is_number() || v.is_null());
    const bool intOk = type == json::value_t::number_unsigned && v.is_number_integer();
    EXPECT_TRUE(numberOk || intOk || v.type() == type) << where << "." << k << " has type " << v.type_name();
  }
}
constexpr auto S = json::value_t::string;
constexpr auto N = json::value_t::number_float;  // a number or null (NaN)
constexpr auto I = json::value_t::number_unsigned;
constexpr auto A = json::value_t::array;
constexpr auto O = json::value_t::object;

void expectInterval(const json& j, const std::string& where) {
  ASSERT_TRUE(j.is_array() && j.size() == 2) << where << " is not a [lo, hi] pair";
}

void expectSection(const json& j, const std::string& where) {
  expectKeys(j, where, {{"status", S}, {"message", S}});
  const std::string st = j.at("status");
  EXPECT_TRUE(st == "ok" || st == "error" || st == "skipped") << where << ".status = " << st;
  if (st != "ok") {
    EXPECT_FALSE(j.at("message").get<std::string>().empty()) << where << " failed without a message";
  }
}

void expectPowerLaw(const json& j, const std::string& where) {
  expectSection(j, where);
  if (j.at("status") != "ok") return;
  expectKeys(j, where, {{"method", S}, {"alpha", N}, {"alpha_ci", A}, {"beta", N}, {"beta_ci", A}, {"xmin", N},
                        {"xmin_ci", A}, {"ks", N}, {"n_tail", I}, {"bootstrap_replicates", I}});
  expectInterval(j.at("beta_ci"), where + ".beta_ci");
}

void validateReport(const json& r) {
  expectKeys(r, "report", {{"schema", S}, {"schema_version", I}, {"run_dir", S}, {"status", S}, {"messages", A},
                           {"input", O}, {"pour", O}, {"periods", O}, {"power_law_overall", O},
                           {"finite_size_scaling", O}, {"spectra", O}, {"avalanches", O}, {"angle_of_repose", O},
                           {"paper_comparison", A}, {"figures", A}});
  EXPECT_EQ(r.at("schema"), "sandpile-analysis-report");
  EXPECT_EQ(r.at("schema_version"), 1);
  expectKeys(r.at("input"), "input", {{"energy_csv", O}, {"final_grains_csv", O}});
  expectKeys(r.at("input").at("energy_csv"), "input.energy_csv", {{"status", S}, {"message", S}, {"samples", I}, {"columns", A}});
  expectKeys(r.at("input").at("final_grains_csv"), "input.final_grains_csv", {{"status", S}, {"message", S}, {"grains", I}});
  expectSection(r.at("pour"), "pour");
  expectKeys(r.at("periods"), "periods", {{"status", S}, {"message", S}, {"method", S}, {"items", A}});
  for (const auto& p : r.at("periods").at("items")) {
    expectKeys(p, "period", {{"label", S}, {"t_start", N}, {"t_end", N}, {"samples", I}, {"ep", N},
                             {"power_law", O}, {"truncated_pareto", O}, {"phase", O}});
    expectPowerLaw(p.at("power_law"), "period.power_law");
    expectSection(p.at("truncated_pareto"), "period.truncated_pareto");
    if (p.at("truncated_pareto").at("status") == "ok")
      expectKeys(p.at("truncated_pareto"), "period.truncated_pareto",
                 {{"beta", N}, {"beta_ci", A}, {"emin", N}, {"emin_ci", A}, {"emax", N}, {"emax_ci", A}, {"beta_least_squares", N}});
    expectSection(p.at("phase"), "period.phase");
  }
  expectPowerLaw(r.at("power_law_overall"), "power_law_overall");
  expectSection(r.at("finite_size_scaling"), "finite_size_scaling");
  if (r.at("finite_size_scaling").at("status") == "ok")
    expectKeys(r.at("finite_size_scaling"), "finite_size_scaling",
               {{"D", N}, {"D_ci", A}, {"ep_definition", S}, {"spread_at_D", N}, {"spread_at_paper_D", N}});
  expectKeys(r.at("spectra"), "spectra", {{"method", S}, {"items", A}});
  EXPECT_EQ(r.at("spectra").at("items").size(), 9u);
  for (const auto& s : r.at("spectra").at("items")) {
    expectKeys(s, "spectrum", {{"name", S}, {"column", S}, {"group", S}, {"paper_colour", S}});
    expectSection(s, "spectrum " + s.at("name").get<std::string>());
    if (s.at("status") == "ok")
      expectKeys(s, "spectrum", {{"slope", N}, {"slope_stderr", N}, {"band_hz", A}, {"colour", S}});
  }
  expectSection(r.at("avalanches"), "avalanches");
  if (r.at("avalanches").at("status") == "ok")
    expectKeys(r.at("avalanches"), "avalanches",
               {{"method", S}, {"baseline_window_s", N}, {"merge_gap_s", N}, {"min_samples", I}, {"min_duration_s", N}, {"signal", S}, {"k", N}, {"threshold", N},
                {"count", I}, {"max_peak_sigmas", N}, {"max_peak_time", N}, {"events", A}, {"size_power_law", O}});
  if (r.contains("flank_check")) {
    expectSection(r.at("flank_check"), "flank_check");
    if (r.at("flank_check").at("status") == "ok")
      expectKeys(r.at("flank_check"), "flank_check",
                 {{"method", S}, {"frames", I}, {"measured_intervals", I}, {"moved_threshold", N}, {"energy_events", I},
                  {"energy_events_checkable", I}, {"energy_events_seen", I}, {"flank_events_in_pour", I},
                  {"flank_events_missed", I}, {"chance_seen", N}, {"frame_list", A}, {"intervals", A},
                  {"energy_event_list", A}, {"flank_event_list", A}});
  }
  expectSection(r.at("angle_of_repose"), "angle_of_repose");
  if (r.at("angle_of_repose").at("status") == "ok")
    expectKeys(r.at("angle_of_repose"), "angle_of_repose", {{"angle_deg", N}, {"angle_stderr_deg", N}, {"sector_spread_deg", N}});
  for (const auto& c : r.at("paper_comparison"))
    expectKeys(c, "paper_comparison", {{"quantity", S}, {"paper", S}, {"ours", S}, {"verdict", S}, {"note", S}});
  for (const auto& f : r.at("figures")) expectKeys(f, "figure", {{"file", S}, {"title", S}});
}

std::string section(const json& r, const std::string& key) { return r.at(key).at("status"); }

// A synthetic run folder (energy.csv, final_grains.csv, and scene.json when
// sceneText is given) through `sandpile analyze`: the folder and its report.json.
struct Analysed {
  fs::path dir;
  json report;
};
Analysed analyzeSynthetic(const std::string& name, const SyntheticRun& cfg, const std::string& sceneText = "") {
  const fs::path dir = freshDir(name);
  writeEnergyCsv(dir / "energy.csv", cfg);
  writeFinalGrainsCsv(dir / "final_grains.csv", cfg);
  if (!sceneText.empty()) std::ofstream(dir / "scene.json") << sceneText;
  sp::AnalyzeOptions o;
  o.runDir = dir.string();
  o.quiet = true;
  EXPECT_EQ(sp::runAnalyzeCommand(o), 0);
  return {dir, readJson(dir / "analysis" / "report.json")};
}
}  // namespace

TEST(AnalyzeCommand, EndToEndOnASyntheticRun) {
  const fs::path dir = freshDir("e2e");
  SyntheticRun cfg;
  writeEnergyCsv(dir / "energy.csv", cfg);
  writeFinalGrainsCsv(dir / "final_grains.csv", cfg);
  sp::AnalyzeOptions o;
  o.runDir = dir.string();
  o.quiet = true;
  ASSERT_EQ(sp::runAnalyzeCommand(o), 0);
  const fs::path out = dir / "analysis";
  ASSERT_TRUE(fs::exists(out / "report.json"));
  ASSERT_TRUE(fs::exists(out / "report.md"));
  // every figure of docs/analysis-report.md
  const std::vector<std::string> expected = {
      "potential_energy.png", "pile_kinetic_energy.png", "ccdf_periods.png",   "ccdf_overall.png",
      "collapse.png",         "phase_ek_dek.png",        "phase_dek_d2ek.png", "spectrum_pile.png",
      "spectrum_stream.png",  "spectrum_rotation.png",   "avalanche_sizes.png", "avalanche_durations.png",
      "pile_profile.png"};
  // and the flank check's, made only from frames (test_flank_check_run.cpp); this folder has none
  std::vector<std::string> all = expected;
  all.push_back("flank_moved.png");
  all.push_back("flank_slope.png");
  // and the plate's, made only where grains fall over a bounded plate's rim (test_cli.cpp)
  all.push_back("plate_mass.png");
  all.push_back("mass_loss_sizes.png");
  all.push_back("mass_loss_kinetic.png");
  all.push_back("mass_loss_waiting.png");
  EXPECT_EQ(all, sp::analysis::allFigureFiles());
  EXPECT_FALSE(fs::exists(out / "flank_moved.png"));
  for (const auto& f : expected) {
    ASSERT_TRUE(fs::exists(out / f)) << f;
    EXPECT_GT(fs::file_size(out / f), 5000u) << f;
  }
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "left a temporary file " << e.path();
  const json r = readJson(out / "report.json");
  validateReport(r);
  EXPECT_EQ(r.at("status"), "ok") << r.at("messages").dump(2);
  std::set<std::string> listed;
  for (const auto& f : r.at("figures")) listed.insert(f.at("file").get<std::string>());
  for (const auto& f : expected) EXPECT_TRUE(listed.count(f)) << f << " not listed in report.json";
  // the synthetic run's known features come back
  EXPECT_EQ(r.at("periods").at("items").size(), 4u);
  // the pour starts with the first grain on the pile: the synthetic funnel has
  // lost its first 30 (stream) grains 0.012 s after the gate opens
  EXPECT_NEAR(r.at("pour").at("t_start").get<double>(), cfg.pourStart + 0.012, 2e-3);
  EXPECT_NEAR(r.at("pour").at("t_end").get<double>(), cfg.pourEnd, 2e-3);
  EXPECT_NEAR(r.at("angle_of_repose").at("angle_deg").get<double>(), cfg.angleDeg, 0.5);
  EXPECT_EQ(r.at("input").at("final_grains_csv").at("grains").get<std::size_t>() > 1000, true);
  EXPECT_GT(r.at("avalanches").at("count").get<std::size_t>(), 10u);
  for (const auto& s : r.at("spectra").at("items"))
    if (s.at("group") == "stream") {
      EXPECT_EQ(s.at("colour"), "white") << s.dump();
    }
  for (const auto& s : r.at("spectra").at("items"))
    if (s.at("group") == "rotation") {
      EXPECT_EQ(s.at("colour"), "pink") << s.dump();
    }
  EXPECT_EQ(r.at("paper_comparison").size(), 1u + 1u + 4u + 1u + 1u + 1u + 9u);
  // the synthetic E_p falls linearly over the pour (the funnel filled at t = 0)
  ASSERT_EQ(r.at("potential").at("status"), "ok");
  EXPECT_EQ(r.at("potential").at("normalised_by"), "E_p(t = 0)");
  EXPECT_LT(r.at("potential").at("pour_slope_j_per_s").get<double>(), 0.0);
  EXPECT_GT(r.at("potential").at("pour_r2").get<double>(), 0.99);
  bool avalancheRow = false;
  for (const auto& c : r.at("paper_comparison"))
    if (c.at("quantity") == "avalanches during the pour (Fig. 3)") {
      avalancheRow = true;
      EXPECT_EQ(c.at("verdict"), "agrees") << c.dump();  // more than 10 events (above)
    }
  EXPECT_TRUE(avalancheRow);
  // the markdown reads like a results section and has the paper's values beside ours
  std::ifstream md(out / "report.md");
  std::stringstream ss;
  ss << md.rdbuf();
  const std::string text = ss.str();
  for (const char* s : {"## Comparison with the paper", "-0.78", "0.56", "≈ 34", "## Power spectra", "ccdf_periods.png"})
    EXPECT_NE(text.find(s), std::string::npos) << s;
  if (std::getenv("SANDPILE_KEEP_TEST_OUTPUT")) std::printf("kept %s\n", dir.c_str());  // to look at the figures
  else fs::remove_all(dir);
}

TEST(AnalyzeCommand, AvalanchesReadTheFlankWhenTheRunHasIt) {
  // The same bursts at half the size on the flank, and a one-sample landing
  // of 1e-5 J every 10 ms in the pile column only: the avalanche definition
  // (scale-free: median + k MAD) reads kinetic_flank and finds the bursts of
  // the folder without the column, not the landings.
  SyntheticRun plain;
  const json a = analyzeSynthetic("flank-none", plain).report.at("avalanches");
  SyntheticRun flank;
  flank.flankScale = 0.5;
  flank.flankLandingJ = 1e-5;
  const json b = analyzeSynthetic("flank-half", flank).report.at("avalanches");
  ASSERT_EQ(a.at("status"), "ok");
  ASSERT_EQ(b.at("status"), "ok");
  EXPECT_NE(a.at("method").get<std::string>().find("no kinetic_flank column"), std::string::npos) << a.at("method");
  EXPECT_NE(b.at("method").get<std::string>().find("kinetic_flank: pile grains outside"), std::string::npos) << b.at("method");
  ASSERT_GT(a.at("count").get<std::size_t>(), 10u);
  ASSERT_EQ(b.at("count"), a.at("count"));
  for (std::size_t k = 0; k < a.at("events").size(); ++k)
    EXPECT_DOUBLE_EQ(b.at("events")[k].at("t_start").get<double>(), a.at("events")[k].at("t_start").get<double>());
}

TEST(AnalyzeCommand, APourWithoutExcursionsSaysSo) {
  // A smooth rise with neither bursts nor noise: no run of the signal
  // crosses the k-sigma threshold, and the comparison row says that instead
  // of "largest run 0.0 σ".
  SyntheticRun calm;
  calm.burstProbability = 0;
  calm.noiseScale = 0;
  const Analysed a = analyzeSynthetic("calm", calm);
  ASSERT_EQ(a.report.at("avalanches").at("status"), "ok") << a.report.at("avalanches").dump();
  EXPECT_EQ(a.report.at("avalanches").at("count"), 0u);
  EXPECT_EQ(a.report.at("avalanches").at("max_peak_sigmas").get<double>(), 0.0);
  bool seen = false;
  for (const auto& c : a.report.at("paper_comparison"))
    if (c.at("quantity") == "avalanches during the pour (Fig. 3)") {
      seen = true;
      EXPECT_EQ(c.at("ours"), "0 (no run above 3.0 σ)") << c.dump();
      EXPECT_EQ(c.at("verdict"), "differs");
    }
  EXPECT_TRUE(seen);
  // the bursty default names its largest run
  const Analysed b = analyzeSynthetic("bursty", SyntheticRun{});
  for (const auto& c : b.report.at("paper_comparison")) {
    if (c.at("quantity") == "avalanches during the pour (Fig. 3)") {
      EXPECT_NE(c.at("ours").get<std::string>().find("(largest run "), std::string::npos) << c.dump();
    }
  }
  fs::remove_all(a.dir);
  fs::remove_all(b.dir);
}

TEST(AnalyzeCommand, TheAvalancheSizeFloorIsTenGrainLandingsOfTheRunsScene) {
  // With the run's scene.json the events must release at least 10 m g h;
  // without it there is no floor and the report says so.
  SyntheticRun cfg;
  const json none = analyzeSynthetic("floor-none", cfg).report;
  const json with = analyzeSynthetic("floor-scene", cfg, sp::io::defaultSceneText()).report;
  const json& a = none.at("avalanches");
  const json& b = with.at("avalanches");
  EXPECT_EQ(a.at("min_release_j").get<double>(), 0.0);
  bool said = false;
  for (const auto& m : none.at("messages")) said = said || m.get<std::string>().find("no scene.json") != std::string::npos;
  EXPECT_TRUE(said);
  const double landing = sp::grainLandingEnergyJ(sp::io::defaultScene());
  EXPECT_GT(landing, 0.0);
  EXPECT_DOUBLE_EQ(b.at("grain_landing_energy_j").get<double>(), landing);
  EXPECT_DOUBLE_EQ(b.at("min_release_j").get<double>(), 10 * landing);
  std::size_t above = 0;
  for (const auto& e : a.at("events")) above += e.at("release").get<double>() >= 10 * landing ? 1 : 0;
  EXPECT_EQ(b.at("count").get<std::size_t>(), above);
  EXPECT_LT(b.at("count").get<std::size_t>(), a.at("count").get<std::size_t>()) << "the floor should drop some synthetic events";
  for (const auto& e : b.at("events")) EXPECT_GE(e.at("release").get<double>(), 10 * landing);
}

TEST(AnalyzeCommand, AContinuousFillsPotentialIsNormalisedByItsLargest) {
  // fill.mode "continuous": E_p(0) = 0 (nothing inserted yet), then a linear
  // rise while grains go in at a constant rate: E_p / max E_p, and the line's
  // slope is positive
  SyntheticRun cfg;
  cfg.risingPotential = true;
  const Analysed a = analyzeSynthetic("continuous-potential", cfg);
  const json& r = a.report;
  ASSERT_EQ(r.at("potential").at("status"), "ok");
  EXPECT_EQ(r.at("potential").at("normalised_by"), "max E_p");
  EXPECT_GT(r.at("potential").at("pour_slope_j_per_s").get<double>(), 0.0);
  EXPECT_TRUE(fs::exists(a.dir / "analysis" / "potential_energy.png"));
  for (const auto& m : r.at("messages")) EXPECT_EQ(m.get<std::string>().find("normalised potential"), std::string::npos) << m;
}

// A continuous fill's E_p rises as grains go in, so "E_p released since
// t = 0" is negative and the finite-size scaling had no size variable; with
// energy.csv's potential_pile (the pile's own E_p, growing with it) it has.
TEST(AnalyzeCommand, AContinuousFillsFiniteSizeScalingReadsThePilesOwnPotential) {
  SyntheticRun cfg;
  cfg.risingPotential = true;
  const Analysed without = analyzeSynthetic("continuous-fss-without", cfg);
  EXPECT_NE(without.report.at("finite_size_scaling").at("status"), "ok");
  cfg.pilePotential = true;
  const Analysed with = analyzeSynthetic("continuous-fss-with", cfg);
  const json& f = with.report.at("finite_size_scaling");
  ASSERT_EQ(f.at("status"), "ok") << f.dump();
  EXPECT_EQ(f.at("ep_definition"), "mean of potential_pile over the period (J)");
  EXPECT_TRUE(std::isfinite(f.at("D").get<double>()));
}

TEST(AnalyzeCommand, GivenPeriodTimes) {
  const fs::path dir = freshDir("times");
  SyntheticRun cfg;
  cfg.duration = 0.5;
  cfg.pourEnd = 0.45;
  writeEnergyCsv(dir / "energy.csv", cfg);
  sp::AnalyzeOptions o;
  o.runDir = dir.string();
  o.quiet = true;
  o.periodTimes = {0.05, 0.2, 0.45};
  ASSERT_EQ(sp::runAnalyzeCommand(o), 0);
  const json r = readJson(dir / "analysis" / "report.json");
  validateReport(r);
  ASSERT_EQ(r.at("periods").at("items").size(), 2u);
  EXPECT_NEAR(r.at("periods").at("items")[1].at("t_start").get<double>(), 0.2, 1e-12);
  // no final_grains.csv: the angle of repose is skipped with a message, the rest runs
  EXPECT_EQ(section(r, "angle_of_repose"), "skipped");
  EXPECT_NE(r.at("angle_of_repose").at("message").get<std::string>().find("final_grains.csv"), std::string::npos);
  EXPECT_EQ(r.at("status"), "partial");
  EXPECT_EQ(section(r, "power_law_overall"), "ok");
  fs::remove_all(dir);
}

TEST(AnalyzeCommand, MissingFolderIsBadInput) {
  sp::AnalyzeOptions o;
  o.runDir = "/nonexistent/sandpile/run";
  o.quiet = true;
  EXPECT_EQ(sp::runAnalyzeCommand(o), 2);
  o.runDir = "";
  EXPECT_EQ(sp::runAnalyzeCommand(o), 2);
}

TEST(AnalyzeCommand, BadOptionsAreBadInput) {
  const fs::path dir = freshDir("opts");
  sp::AnalyzeOptions o;
  o.runDir = dir.string();
  o.quiet = true;
  o.periods = 0;
  EXPECT_EQ(sp::runAnalyzeCommand(o), 2);
  o.periods = 4;
  o.periodTimes = {1.0};
  EXPECT_EQ(sp::runAnalyzeCommand(o), 2);
  o.periodTimes = {1.0, 0.5};
  EXPECT_EQ(sp::runAnalyzeCommand(o), 2);
  fs::remove_all(dir);
}

TEST(AnalyzeCommand, MissingEnergyCsvStillFitsTheAngle) {
  const fs::path dir = freshDir("noenergy");
  SyntheticRun cfg;
  writeFinalGrainsCsv(dir / "final_grains.csv", cfg);
  sp::AnalyzeOptions o;
  o.runDir = dir.string();
  o.quiet = true;
  EXPECT_EQ(sp::runAnalyzeCommand(o), 2);
  const json r = readJson(dir / "analysis" / "report.json");
  validateReport(r);
  EXPECT_EQ(r.at("status"), "failed");
  const std::string msg = r.at("input").at("energy_csv").at("message");
  EXPECT_NE(msg.find("energy.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;
  EXPECT_EQ(section(r, "angle_of_repose"), "ok");
  EXPECT_TRUE(fs::exists(dir / "analysis" / "pile_profile.png"));
  EXPECT_TRUE(fs::exists(dir / "analysis" / "report.md"));
  fs::remove_all(dir);
}

TEST(AnalyzeCommand, MalformedEnergyCsvNamesLineAndColumn) {
  const fs::path dir = freshDir("malformed");
  SyntheticRun cfg;
  cfg.duration = 0.01;
  writeEnergyCsv(dir / "energy.csv", cfg);
  // corrupt the third field of line 5
  std::ifstream in(dir / "energy.csv");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  in.close();
  auto& l = lines[4];
  const auto c1 = l.find(','), c2 = l.find(',', c1 + 1), c3 = l.find(',', c2 + 1);
  l = l.substr(0, c2 + 1) + "1.2.3" + l.substr(c3);
  std::ofstream outFile(dir / "energy.csv");
  for (const auto& s : lines) outFile << s << "\n";
  outFile.close();
  // a figure left by an earlier analysis, which this one cannot make
  fs::create_directories(dir / "analysis");
  std::ofstream(dir / "analysis" / "ccdf_periods.png") << "stale";
  std::ofstream(dir / "analysis" / "notes.txt") << "the user's own file";
  sp::AnalyzeOptions o;
  o.runDir = dir.string();
  o.quiet = true;
  EXPECT_EQ(sp::runAnalyzeCommand(o), 2);
  EXPECT_FALSE(fs::exists(dir / "analysis" / "ccdf_periods.png"));
  EXPECT_TRUE(fs::exists(dir / "analysis" / "notes.txt"));  // only our own figure names are removed
  const json r = readJson(dir / "analysis" / "report.json");
  validateReport(r);
  const std::string msg = r.at("input").at("energy_csv").at("message");
  EXPECT_NE(msg.find("line 5, column 3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'kinetic'"), std::string::npos) << msg;
  EXPECT_EQ(section(r, "angle_of_repose"), "skipped");  // no final_grains.csv either
  fs::remove_all(dir);
}

TEST(AnalyzeCommand, TooFewSamplesAndConstantSeries) {
  {
    const fs::path dir = freshDir("short");
    SyntheticRun cfg;
    cfg.duration = 0.001;  // 11 samples
    writeEnergyCsv(dir / "energy.csv", cfg);
    writeFinalGrainsCsv(dir / "final_grains.csv", cfg);
    sp::AnalyzeOptions o;
    o.runDir = dir.string();
    o.quiet = true;
    EXPECT_EQ(sp::runAnalyzeCommand(o), 0);
    const json r = readJson(dir / "analysis" / "report.json");
    validateReport(r);
    EXPECT_EQ(r.at("status"), "partial");
    EXPECT_EQ(section(r, "power_law_overall"), "error");
    EXPECT_NE(r.at("power_law_overall").at("message").get<std::string>().find("too few"), std::string::npos);
    EXPECT_NE(r.at("spectra").at("items")[0].at("message").get<std::string>().find("too few samples"), std::string::npos);
    EXPECT_EQ(section(r, "angle_of_repose"), "ok");  // the other analyses still run
    fs::remove_all(dir);
  }
  {
    const fs::path dir = freshDir("constant");
    SyntheticRun cfg;
    cfg.duration = 0.2;
    cfg.constantPile = true;
    writeEnergyCsv(dir / "energy.csv", cfg);
    sp::AnalyzeOptions o;
    o.runDir = dir.string();
    o.quiet = true;
    EXPECT_EQ(sp::runAnalyzeCommand(o), 0);
    const json r = readJson(dir / "analysis" / "report.json");
    validateReport(r);
    EXPECT_EQ(section(r, "avalanches"), "error");
    EXPECT_NE(r.at("avalanches").at("message").get<std::string>().find("constant"), std::string::npos);
    EXPECT_NE(r.at("spectra").at("items")[0].at("message").get<std::string>().find("constant"), std::string::npos);
    EXPECT_NE(r.at("power_law_overall").at("message").get<std::string>().find("constant"), std::string::npos);
    // the stream and rotation are not constant: their spectra still run
    EXPECT_EQ(r.at("spectra").at("items")[3].at("status"), "ok");
    EXPECT_EQ(r.at("spectra").at("items")[6].at("status"), "ok");
    fs::remove_all(dir);
  }
}
