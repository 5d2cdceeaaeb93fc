// The CPU solver's stages one at a time (solver/cpu/): each test builds a
// stage's inputs, a solver of a few grains placed by hand, changes what the
// stage reads, runs that stage alone through StageProbe (a friend of
// CpuSolver) and checks what it made of them: the Verlet lists, their
// staleness, the wall candidates, the sleeping sets and the watchdog.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "scene_builders.h"
#include "solver/cpu/cpu_solver.h"

namespace sp::cpu {

template <class Real>
struct StageProbe {
  CpuSolver<Real>& s;

  // stages
  void updateSpheres() { s.updateSpheres(); }
  bool listsStale() const { return s.listsStale(); }
  void rebuildLists() {
    s.buildGrid();
    s.buildNeighbourLists();
  }
  void updateRegions() { s.updateRegions(); }
  void updateSleep() { s.updateSleep(); }
  void watchdog() { s.watchdog(); }

  // what they read and write
  std::vector<int> partnersOf(int sphere) const {
    return {s.listPartner_.begin() + std::ptrdiff_t(s.listStart_[size_t(sphere)]),
            s.listPartner_.begin() + std::ptrdiff_t(s.listStart_[size_t(sphere) + 1])};
  }
  Real skin() const { return s.skin_; }
  void moveGrain(int g, const Vec3<Real>& to) { s.pos_[size_t(g)] = to; }
  void setVelocity(int g, const Vec3<Real>& v) { s.vel_[size_t(g)] = v; }
  bool asleep(int g) const { return s.asleep_[size_t(g)] != 0; }
  std::size_t awakeGrains() const { return s.awakeGrains_.size(); }
  bool wallCandidate(int sphere) const {
    return std::find(s.wallCandidates_.begin(), s.wallCandidates_.end(), sphere) != s.wallCandidates_.end();
  }
  int region(int g) const { return s.region_[size_t(g)]; }
};

namespace {

constexpr double kRadius = 125e-6;  // the default sphere

// Single-sphere grains at the given centres, at rest, in zero gravity.
struct Probed {
  std::vector<GrainInit> grains;
  ResolvedModel model;
  std::unique_ptr<CpuSolver<double>> solver;
  StageProbe<double> probe() { return {*solver}; }
};

Probed solverOf(const std::vector<Vec3d>& centres, Scene s = test::explicitScene(0.5)) {
  for (const Vec3d& c : centres) s.grains.push_back(test::sphereAt(c));
  Probed p;
  p.grains = buildInitialGrains(s).grains;
  p.model = resolveModel(s, p.grains);
  p.solver = std::make_unique<CpuSolver<double>>(s, p.grains, p.model, 1, CpuOptions{});
  return p;
}

// The lists hold every pair within reach + skin once, in the list of its
// lower-numbered sphere, and nothing farther; a sphere that moves half the
// skin makes them stale, and the rebuild takes in the partner it now reaches.
TEST(CpuStages, TheVerletListsHoldThePairsWithinReachAndSkinOnce) {
  Scene s = test::explicitScene(0.5);
  s.savings.neighbourSkinRatio = 1.0;  // skin = one radius
  const double reach = 2 * kRadius, skin = kRadius;
  Probed p = solverOf({{0, 0, 0.01}, {reach + 0.5 * skin, 0, 0.01}, {0, reach + 1.5 * skin, 0.01}}, s);
  StageProbe<double> probe = p.probe();
  ASSERT_DOUBLE_EQ(probe.skin(), skin);
  EXPECT_EQ(probe.partnersOf(0), std::vector<int>({1}));  // the near one; the far one is out
  EXPECT_TRUE(probe.partnersOf(1).empty());               // (0, 1) is in 0's list only
  EXPECT_TRUE(probe.partnersOf(2).empty());
  EXPECT_FALSE(probe.listsStale());
  // grain 2 closes in by 0.6 skin: past half the skin, the lists are stale
  probe.moveGrain(2, {0, reach + 0.9 * skin, 0.01});
  probe.updateSpheres();
  EXPECT_TRUE(probe.listsStale());
  probe.rebuildLists();
  probe.updateSpheres();  // the next step's test, against the new lists
  EXPECT_FALSE(probe.listsStale());
  std::vector<int> partners = probe.partnersOf(0);
  std::sort(partners.begin(), partners.end());
  EXPECT_EQ(partners, std::vector<int>({1, 2}));
}

// With wall culling, the spheres that can reach a wall before the lists go
// stale are the wall stage's candidates, and only those.
TEST(CpuStages, WallCandidatesAreTheSpheresWithinHalfTheSkinOfAWall) {
  Scene s = test::explicitScene(0.5);
  s.savings.neighbourSkinRatio = 1.0;
  s.savings.wallCulling = true;
  // on the floor, 0.4 skin above touching it, 2 skins above touching it
  Probed p = solverOf({{0, 0, kRadius}, {1e-3, 0, kRadius * 1.4}, {2e-3, 0, kRadius * 3}}, s);
  StageProbe<double> probe = p.probe();
  EXPECT_TRUE(probe.wallCandidate(0));
  EXPECT_TRUE(probe.wallCandidate(1));
  EXPECT_FALSE(probe.wallCandidate(2));
}

// Regions and sleeping sets: grains touching the floor become pile grains;
// a pile grain at rest falls asleep once it has stayed slow for
// sleep_time_s (the stage counts one time step a call), one that moves does
// not, nor does a grain in the air, and a sleeper leaves the awake list.
TEST(CpuStages, APileGrainAtRestFallsAsleepAfterTheSleepTime) {
  Scene s = test::explicitScene(0.5);
  s.savings.sleep = true;
  s.savings.sleepSpeedMps = 1e-3;
  s.savings.sleepTimeS = 1e-4;
  s.integration.timeStepS = 1e-5;
  Probed p = solverOf({{0, 0, 0.99 * kRadius}, {1e-3, 0, 0.99 * kRadius}, {2e-3, 0, 0.01}}, s);  // two pressed 1 % into the floor
  StageProbe<double> probe = p.probe();
  // the region stage: the two on the floor (the contact stage saw them
  // touch it) become pile grains, the one in the air stays in the stream
  probe.updateRegions();
  EXPECT_EQ(probe.region(2), kRegionStream);
  ASSERT_EQ(probe.region(0), kRegionPile);
  ASSERT_EQ(probe.region(1), kRegionPile);
  probe.setVelocity(1, {5e-3, 0, 0});  // faster than the sleep speed
  for (int k = 0; k < 9; ++k) probe.updateSleep();
  EXPECT_FALSE(probe.asleep(0)) << "9 steps of 10 us are less than the 0.1 ms sleep time";
  probe.updateSleep();
  probe.updateSleep();
  EXPECT_TRUE(probe.asleep(0));
  EXPECT_FALSE(probe.asleep(1));
  EXPECT_FALSE(probe.asleep(2)) << "only pile grains sleep";
  EXPECT_EQ(probe.awakeGrains(), 2u);
}

// The watchdog stops the run at the first non-finite value and names the
// grain and the quantity.
TEST(CpuStages, TheWatchdogNamesTheGrainAndTheQuantity) {
  Probed p = solverOf({{0, 0, 0.01}, {1e-3, 0, 0.01}, {2e-3, 0, 0.01}});
  StageProbe<double> probe = p.probe();
  probe.watchdog();
  EXPECT_FALSE(p.solver->diagnostic().failed);
  probe.setVelocity(1, {std::numeric_limits<double>::quiet_NaN(), 0, 0});
  probe.watchdog();
  const Diagnostic& d = p.solver->diagnostic();
  ASSERT_TRUE(d.failed);
  EXPECT_EQ(d.grainId, 1);
  EXPECT_EQ(d.quantity, "velocity");
}

}  // namespace
}  // namespace sp::cpu
