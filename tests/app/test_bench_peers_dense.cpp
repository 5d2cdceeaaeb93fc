// The dense-pile peer case of `sandpile bench --peers` end to end on a small
// pile (1,500 spheres, few steps): the pile is poured and settled once, is a
// random packing (>= 4 contacts per sphere, counted here from the file), and
// every code (ours double, float, 2 threads; LIGGGHTS; LAMMPS) starts from
// exactly its positions. A peer that is not installed is reported as such
// (skip, naming bench/peers/install-peers.sh) after our own rows are checked.
#include <gtest/gtest.h>

#include "cli_runner.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace sp {
namespace {

using test::Result;
using test::run;

struct P {
  double x, y, z;
};

std::vector<P> statePositions(const fs::path& file) {
  nlohmann::json j;
  std::ifstream(file) >> j;
  std::vector<P> out;
  for (const auto& p : j.at("spheres_m")) out.push_back({p[0].get<double>(), p[1].get<double>(), p[2].get<double>()});
  return out;
}

// x_m,y_m,z_m of a peer's initial.csv, parsed with strtod as the bench does.
std::vector<P> csvPositions(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("x_m,y_m,z_m", 0), 0u) << file;
  std::vector<P> out;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ls(line);
    std::string a, b, c;
    std::getline(ls, a, ',');
    std::getline(ls, b, ',');
    std::getline(ls, c, ',');
    out.push_back({std::strtod(a.c_str(), nullptr), std::strtod(b.c_str(), nullptr), std::strtod(c.c_str(), nullptr)});
  }
  return out;
}

// Mean sphere-sphere contacts per sphere (centre distance < d), all pairs.
double contactsPerSphere(const std::vector<P>& p, double radius) {
  long pairs = 0;
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = i + 1; j < p.size(); ++j) {
      const double dx = p[i].x - p[j].x, dy = p[i].y - p[j].y, dz = p[i].z - p[j].z;
      if (dx * dx + dy * dy + dz * dz < 4 * radius * radius) ++pairs;
    }
  return 2.0 * double(pairs) / double(p.size());
}

TEST(BenchPeersDense, SmallDensePileRunsInEveryCodeFromTheSamePositions) {
  const fs::path dir = test::tempDir("sandpile-bench-", "dense");
  const std::string args = "bench --peers-only --peer-cases dense --peer-dense-spheres 1500 --peer-warmup-steps 20 --peer-timed-steps 100 -q -o ";
  const Result r = run(args + dir.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const fs::path peers = dir / "peers";
  for (const char* f : {"peers.md", "peers_dense.csv", "dense.json", "dense_state.json", "dense/peer_scene.json"})
    EXPECT_TRUE(fs::exists(peers / f)) << f;
  EXPECT_FALSE(fs::exists(peers / "peers.csv")) << "the block case was not selected";

  // The state: 1500 spheres, settled (slow), a random packing with >= 4
  // contacts per sphere, counted here independently of the bench.
  nlohmann::json state;
  std::ifstream(peers / "dense_state.json") >> state;
  const std::vector<P> pos = statePositions(peers / "dense_state.json");
  ASSERT_EQ(pos.size(), 1500u);
  const double radius = state.at("radius_m").get<double>();
  EXPECT_DOUBLE_EQ(radius, 125e-6);
  const double z = contactsPerSphere(pos, radius);
  EXPECT_GE(z, 4.0) << "contacts per sphere of the settled pile";
  EXPECT_LT(z, 7.0) << "a random pile, not a crystal (12) or an overlapped blob";
  EXPECT_TRUE(state.at("settle").at("settled").get<bool>()) << state["settle"].dump();
  EXPECT_LT(state["settle"]["max_speed_mps"].get<double>(), 1e-2);

  nlohmann::json d;
  std::ifstream(peers / "dense.json") >> d;
  EXPECT_NEAR(d["contacts_per_sphere"].get<double>(), z, 1e-12);
  EXPECT_EQ(d["state_origin"], "poured and settled in this run");
  ASSERT_EQ(d["rows"].size(), 5u);
  for (int i = 0; i < 3; ++i) {  // ours: double 1 thread, float 1 thread, double 2 threads
    const nlohmann::json& row = d["rows"][i];
    EXPECT_EQ(row["code"], "sandpile");
    EXPECT_EQ(row["failure"], "") << row.dump();
    EXPECT_EQ(row["timed_steps"], 100);
    EXPECT_EQ(row["spheres"], 1500);
    EXPECT_GT(row["sphere_steps_per_s"].get<double>(), 1e4);
    // Identical start in double; float holds the positions rounded to float.
    if (row["precision"] == "double") EXPECT_EQ(row["initial_max_abs_diff_m"].get<double>(), 0.0) << row.dump();
    else EXPECT_LT(row["initial_max_abs_diff_m"].get<double>(), 1e-9) << row.dump();
    // A settled pile stays put over 120 steps: the median sphere moves less
    // than 1 % of a radius, the fastest (at most 1 cm/s after settling) less
    // than a quarter.
    EXPECT_LT(row["median_displacement_m"].get<double>(), 1.25e-6) << row.dump();
    EXPECT_LT(row["max_displacement_m"].get<double>(), 31e-6) << row.dump();
    EXPECT_GE(row["contacts_per_sphere_run"].get<double>(), 4.0);
    // which pair stage ran (avx512, avx2, sse2 or scalar), for the record
    EXPECT_NE(row["device"].get<std::string>().find("pair stage "), std::string::npos) << row.dump();
  }
  EXPECT_EQ(d["rows"][1]["precision"], "float");
  EXPECT_EQ(d["rows"][2]["threads"], 2);
  EXPECT_TRUE(d["ratios"]["threads_2_over_1"].is_number());
  EXPECT_TRUE(d["ratios"]["threads_2_over_1_single_runs"].is_number());
  // The scaling figure is the median of five alternated pairs of 10-step
  // runs (timed steps / 10), each pair's ratio positive and finite.
  const nlohmann::json& alt = d["scaling_alternated"];
  EXPECT_EQ(alt["threads"], 2);
  EXPECT_EQ(alt["segment_steps"], 10);
  ASSERT_EQ(alt["pairs"].size(), 5u) << alt.dump();
  std::vector<double> pairs;
  for (const nlohmann::json& pairRatio : alt["pairs"]) {
    ASSERT_TRUE(pairRatio.is_number()) << alt.dump();
    EXPECT_GT(pairRatio.get<double>(), 0.0);
    EXPECT_LT(pairRatio.get<double>(), 10.0);
    pairs.push_back(pairRatio.get<double>());
  }
  // Each pair's ratio is its two segments' rates, listed beside it.
  ASSERT_EQ(alt["sphere_steps_per_s_1_thread"].size(), 5u) << alt.dump();
  ASSERT_EQ(alt["sphere_steps_per_s_threads"].size(), 5u) << alt.dump();
  for (size_t k = 0; k < 5; ++k) {
    const double one = alt["sphere_steps_per_s_1_thread"][k].get<double>(), two = alt["sphere_steps_per_s_threads"][k].get<double>();
    EXPECT_GT(one, 1e4);
    EXPECT_NEAR(two / one, pairs[k], 1e-9 * pairs[k]) << alt.dump();
  }
  std::sort(pairs.begin(), pairs.end());
  EXPECT_DOUBLE_EQ(alt["median"].get<double>(), pairs[2]);
  EXPECT_DOUBLE_EQ(d["ratios"]["threads_2_over_1"].get<double>(), pairs[2]);

  // The same state again from the cache, and given as a file: not poured again.
  const Result again = run(args + dir.string() + " --force --peer-cases dense");
  ASSERT_EQ(again.code, 0) << again.output;
  std::ifstream(peers / "dense.json") >> d;
  EXPECT_EQ(d["state_origin"], "cached (made by an earlier run, same recipe)");
  const fs::path dir2 = test::tempDir("sandpile-bench-", "dense-given");
  const Result given = run(args + dir2.string() + " --peer-dense-state " + (peers / "dense_state.json").string());
  ASSERT_EQ(given.code, 0) << given.output;
  nlohmann::json d2;
  std::ifstream(dir2 / "peers" / "dense.json") >> d2;
  EXPECT_EQ(d2["state_origin"], "given (--peer-dense-state)");
  EXPECT_EQ(d2["rows"][0]["initial_max_abs_diff_m"].get<double>(), 0.0);
  EXPECT_FALSE(fs::exists(dir2 / "peers" / "dense_state.json")) << "a given state is used where it is";

  // The peers: each read exactly the state's positions (their own dump at step 0).
  std::vector<std::string> missing;
  for (int i = 3; i < 5; ++i) {
    const nlohmann::json& row = d["rows"][i];
    const std::string code = row["code"];
    const std::string failure = row["failure"];
    if (failure.find("is not installed") != std::string::npos) {
      EXPECT_NE(failure.find("install-peers.sh"), std::string::npos) << failure;
      missing.push_back(code + " (" + failure + ")");
      continue;
    }
    EXPECT_EQ(failure, "") << code;
    EXPECT_EQ(row["timed_steps"], 100) << code;
    EXPECT_EQ(row["spheres"], 1500) << code;
    EXPECT_GT(row["sphere_steps_per_s"].get<double>(), 1e4) << code;
    EXPECT_EQ(row["initial_max_abs_diff_m"].get<double>(), 0.0) << code;
    const std::vector<P> read = csvPositions(peers / "dense" / code / "initial.csv");
    ASSERT_EQ(read.size(), pos.size()) << code;
    for (size_t s = 0; s < pos.size(); ++s)
      ASSERT_TRUE(read[s].x == pos[s].x && read[s].y == pos[s].y && read[s].z == pos[s].z) << code << " sphere " << s;
    EXPECT_LT(row["median_displacement_m"].get<double>(), 1.25e-6) << code;
    EXPECT_LT(row["max_displacement_m"].get<double>(), 31e-6) << code;
    EXPECT_TRUE(d["ratios"]["ours_double_over_" + code].is_number()) << code;
  }
  fs::remove_all(dir);
  fs::remove_all(dir2);
  if (!missing.empty()) {
    std::string m = "peer codes not installed, their rows were not checked:";
    for (const std::string& s : missing) m += " " + s;
    GTEST_SKIP() << m;
  }
}

}  // namespace
}  // namespace sp
