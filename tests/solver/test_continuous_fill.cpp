// fill.mode "continuous" on the CPU backend: grains go in
// at the top of the funnel at insertion_rate_grains_per_s, layer after layer,
// never overlapping anything when they appear; the schedule, the positions
// and the orientations are seeded, and the result is the same for 1 and 2
// threads; contact histories survive the insertions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <set>

#include "scene_builders.h"

namespace sp::test {
namespace {

// The default funnel, a small pour of three layers (30, 20, 25 grains).
Scene pourScene(double rateGrainsPerS) {
  Scene s;
  s.fill.mode = FillMode::Continuous;
  s.fill.insertionRateGrainsPerS = rateGrainsPerS;
  s.fill.layers = {{"a", {1, 0, 0}, 30, 0}, {"b", {0, 1, 0}, 20, 0}, {"c", {0, 0, 1}, 25, 0}};
  s.integration.policy = TimeStepPolicy::Warn;
  return s;
}

int layerOfPourIndex(const Scene& s, int k) {
  for (size_t li = 0; li < s.fill.layers.size(); ++li) {
    k -= s.fill.layers[li].grainCount;
    if (k < 0) return int(li);
  }
  return -1;
}

TEST(ContinuousFill, QueueHoldsEveryGrainInPourOrderWithItsDueTime) {
  const Scene s = pourScene(20000);
  const FillResult f = buildInitialGrains(s);
  ASSERT_TRUE(f.error.empty()) << f.error;
  ASSERT_EQ(f.grains.size(), 75u);
  std::set<std::array<double, 4>> orientations;
  for (size_t k = 0; k < f.grains.size(); ++k) {
    const GrainInit& g = f.grains[k];
    EXPECT_TRUE(g.queued);
    EXPECT_DOUBLE_EQ(g.dueTimeS, double(k) / 20000.0);
    EXPECT_EQ(g.layer, layerOfPourIndex(s, int(k)));
    const Vec4d& q = g.orientation;
    EXPECT_NEAR(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w, 1.0, 1e-12);
    orientations.insert({g.orientation.x, g.orientation.y, g.orientation.z, g.orientation.w});
  }
  EXPECT_EQ(orientations.size(), f.grains.size()) << "orientations are drawn per grain";
  // The gate fill of the same layers is untouched: present at t = 0 on the lattice.
  Scene gate = s;
  gate.fill.mode = FillMode::Gate;
  for (const GrainInit& g : buildInitialGrains(gate).grains) EXPECT_FALSE(g.queued);
}

TEST(ContinuousFill, InsertedCountFollowsTheRateAndTheLayersInOrder) {
  const double rate = 20000;  // 0.2 grains per 10 us step
  const Scene s = pourScene(rate);
  Built b = build(s);
  EXPECT_EQ(b.backend->grainCount(), 0);
  int worstLag = 0;
  while (b.backend->stats().insertedGrains < 75 && b.backend->stepCount() < 1000) {
    const double tStart = b.backend->time();
    b.backend->step(1);
    // Grains k with k / rate <= tStart (the step's start) are in: floor(rate t) + 1.
    const int expected = std::min(75, int(std::floor(rate * tStart + 1e-9)) + 1);
    const int inserted = b.backend->stats().insertedGrains;
    worstLag = std::max(worstLag, std::abs(inserted - expected));
    EXPECT_LE(std::abs(inserted - expected), 1) << "at t = " << tStart;
  }
  const RunStats st = b.backend->stats();
  EXPECT_EQ(st.insertedGrains, 75);
  EXPECT_EQ(st.plannedInsertions, 75);
  EXPECT_EQ(st.insertionWaitSteps, 0) << "the funnel top is empty: nothing should wait";
  EXPECT_NEAR(st.lastInsertionTimeS, 74 / rate, 1e-5 + 1e-12);
  // After the last one nothing more goes in.
  b.backend->step(200);
  EXPECT_EQ(b.backend->stats().insertedGrains, 75);
  EXPECT_EQ(b.backend->grainCount(), 75);
  // Ids follow the pour: grain id k is the k-th inserted, of its layer.
  const Snapshot snap = b.backend->snapshot();
  std::map<int, int> perLayer;
  for (size_t g = 0; g < snap.grainId.size(); ++g) {
    EXPECT_EQ(snap.grainLayer[g], layerOfPourIndex(s, snap.grainId[g])) << "grain id " << snap.grainId[g];
    perLayer[snap.grainLayer[g]]++;
  }
  EXPECT_EQ(perLayer[0], 30);
  EXPECT_EQ(perLayer[1], 20);
  EXPECT_EQ(perLayer[2], 25);
  std::printf("[ rate ] 75 grains at %.0f /s: worst lag %d grain(s), last in at %.6f s\n", rate, worstLag, st.lastInsertionTimeS);
}

TEST(ContinuousFill, BatchedInsertionKeepsTheRateAndSavesListRebuilds) {
  // fill.insertion_interval_s: the due grains go in together every 0.2 ms
  // (20 steps): never early, at most one interval late, and the Verlet lists
  // are rebuilt per batch instead of per inserted grain.
  const double rate = 20000, interval = 2e-4;
  Scene s = pourScene(rate);
  Scene batched = s;
  batched.fill.insertionIntervalS = interval;
  Built every = build(s), batch = build(batched);
  int worstLate = 0;
  for (int k = 0; k < 400; ++k) {
    const double tStart = batch.backend->time();
    every.backend->step(1);
    batch.backend->step(1);
    const int due = std::min(75, int(std::floor(rate * tStart + 1e-9)) + 1);
    const int inserted = batch.backend->stats().insertedGrains;
    EXPECT_LE(inserted, due) << "never before its time, t = " << tStart;
    const int dueAnIntervalAgo = std::min(75, int(std::floor(rate * (tStart - interval) + 1e-9)) + 1);
    EXPECT_GE(inserted, tStart >= interval ? dueAnIntervalAgo : 0) << "at most one interval late, t = " << tStart;
    worstLate = std::max(worstLate, due - inserted);
  }
  EXPECT_EQ(batch.backend->stats().insertedGrains, 75);
  EXPECT_EQ(batch.backend->stats().insertionWaitSteps, 0);
  const std::int64_t buildsEvery = every.backend->stats().neighbourListBuilds, buildsBatch = batch.backend->stats().neighbourListBuilds;
  std::printf("[ batched ] worst lag %d grains; list builds per step %lld, per 0.2 ms batch %lld\n", worstLate,
              static_cast<long long>(buildsEvery), static_cast<long long>(buildsBatch));
  EXPECT_LT(2 * buildsBatch, buildsEvery);
}

// Every grain that appears in a step is checked against every sphere there:
// a snapshot's sphere positions are those the step's force pass saw, that is
// the poses at insertion.
struct InsertionCheck {
  int inserted = 0;
  double closestGapM = 1e9;   // smallest surface gap of a new sphere to any other sphere
  double largestNewForceN = 0;  // contact force on a new sphere in its first step
};
InsertionCheck checkInsertions(const Scene& s, std::int64_t steps) {
  Built b = build(s);
  InsertionCheck c;
  std::set<int> seen;
  for (std::int64_t k = 0; k < steps; ++k) {
    b.backend->step(1);
    const Snapshot snap = b.backend->snapshot();
    for (size_t g = 0; g < snap.grainId.size(); ++g) {
      if (!seen.insert(snap.grainId[g]).second) continue;
      ++c.inserted;
      for (size_t i = 0; i < snap.spherePositionM.size(); ++i) {
        if (snap.sphereGrain[i] != int(g)) continue;
        c.largestNewForceN = std::max(c.largestNewForceN, length(snap.sphereForceN[i]));
        for (size_t j = 0; j < snap.spherePositionM.size(); ++j) {
          if (snap.sphereGrain[j] == int(g)) continue;
          const double gap = length(snap.spherePositionM[j] - snap.spherePositionM[i]) - snap.sphereRadiusM[i] - snap.sphereRadiusM[j];
          c.closestGapM = std::min(c.closestGapM, gap);
        }
      }
    }
  }
  EXPECT_FALSE(b.backend->diagnostic().failed) << b.backend->diagnostic().message();
  return c;
}

TEST(ContinuousFill, NoGrainOverlapsAnythingWhenItAppearsEvenWhenTheTopIsCrowded) {
  // 1e6 grains/s into a narrow funnel: 10 due per step, far more than the
  // band holds, so grains wait for room; the rule must hold for each one
  // that goes in.
  Scene s = pourScene(1e6);
  s.funnel.outletRadiusM = 1e-3;
  s.funnel.topRadiusM = 2e-3;  // an insertion disc ~1.7 mm across: a few dozen grains fill it
  s.fill.layers = {{"a", {1, 0, 0}, 400, 0}};
  const InsertionCheck c = checkInsertions(s, 300);
  Built probe = build(s);
  probe.backend->step(300);
  const RunStats st = probe.backend->stats();
  std::printf("[ crowd ] %d inserted in 300 steps, %lld waiting steps, closest new gap %.3g m, largest first-step force %.3g N\n",
              c.inserted, static_cast<long long>(st.insertionWaitSteps), c.closestGapM, c.largestNewForceN);
  EXPECT_GT(st.insertionWaitSteps, 0) << "this scene should make grains wait (else the test tests nothing)";
  EXPECT_GT(c.inserted, 50);
  EXPECT_LT(c.inserted, 400);
  EXPECT_EQ(c.inserted, st.insertedGrains);
  EXPECT_GT(c.closestGapM, 0.0);
  EXPECT_EQ(c.largestNewForceN, 0.0) << "a new sphere touches no wall and no grain";
}

TEST(ContinuousFill, DeterministicForASeedAndTheSameForOneAndTwoThreads) {
  Scene s = pourScene(1e5);
  s.fill.layers = {{"a", {1, 0, 0}, 150, 0}, {"b", {0, 1, 0}, 150, 0}};
  const auto runIt = [&](int threads, std::uint64_t seed) {
    Scene t = s;
    t.seed = seed;
    Built b = build(t, Precision::Double, threads);
    b.backend->step(600);  // all in (3 ms), falling and colliding in the funnel
    return std::make_pair(b.backend->snapshot(), b.backend->stats());
  };
  const auto [one, st1] = runIt(1, 7);
  const auto [oneAgain, st1b] = runIt(1, 7);
  const auto [two, st2] = runIt(2, 7);
  const auto [other, st3] = runIt(1, 8);
  ASSERT_EQ(st1.insertedGrains, 300);
  EXPECT_EQ(st1.insertedGrains, st2.insertedGrains);
  EXPECT_EQ(st1.insertionWaitSteps, st2.insertionWaitSteps);
  EXPECT_EQ(st1.lastInsertionTimeS, st2.lastInsertionTimeS);
  ASSERT_EQ(one.grainId, two.grainId);
  ASSERT_EQ(one.grainId, oneAgain.grainId);
  for (size_t g = 0; g < one.grainPositionM.size(); ++g) {
    EXPECT_EQ(one.grainPositionM[g].x, two.grainPositionM[g].x) << g;
    EXPECT_EQ(one.grainPositionM[g].z, two.grainPositionM[g].z) << g;
    EXPECT_EQ(one.grainVelocityMps[g].z, two.grainVelocityMps[g].z) << g;
    EXPECT_EQ(one.grainOrientation[g].w, two.grainOrientation[g].w) << g;
    EXPECT_EQ(one.grainPositionM[g].x, oneAgain.grainPositionM[g].x) << g;
  }
  // Another seed pours elsewhere.
  double moved = 0;
  for (size_t g = 0; g < std::min(one.grainPositionM.size(), other.grainPositionM.size()); ++g)
    moved = std::max(moved, length(one.grainPositionM[g] - other.grainPositionM[g]));
  EXPECT_GT(moved, 1e-4);
}

TEST(ContinuousFill, HeightLayersBecomeTheGateFillsCounts) {
  Scene s = pourScene(1e4);
  s.fill.layers = {{"a", {1, 0, 0}, 0, 2e-3}, {"b", {0, 1, 0}, 10, 0}, {"c", {0, 0, 1}, 0, 1e-3}};
  Scene gate = s;
  gate.fill.mode = FillMode::Gate;
  const FillResult g = buildInitialGrains(gate), c = buildInitialGrains(s);
  ASSERT_TRUE(g.error.empty()) << g.error;
  ASSERT_TRUE(c.error.empty()) << c.error;
  std::map<int, int> gateCounts, pourCounts;
  for (const GrainInit& x : g.grains) gateCounts[x.layer]++;
  for (const GrainInit& x : c.grains) pourCounts[x.layer]++;
  EXPECT_EQ(gateCounts, pourCounts);
  EXPECT_GT(pourCounts[0], 10);
  // Layer order in the pour: all of a, then b, then c.
  for (size_t k = 1; k < c.grains.size(); ++k) EXPECT_LE(c.grains[k - 1].layer, c.grains[k].layer);
}

TEST(ContinuousFill, AFunnelTopTooSmallForOneGrainIsRefused) {
  Scene s = pourScene(1e4);
  s.funnel.outletRadiusM = 0.1e-3;
  s.funnel.topRadiusM = 0.3e-3;  // a grain's bounding radius is ~0.3 mm
  const FillResult f = buildInitialGrains(s);
  EXPECT_NE(f.error.find("fill.mode \"continuous\": the top of the funnel cannot hold one grain"), std::string::npos) << f.error;
  EXPECT_TRUE(f.grains.empty());
  Scene noFunnel = pourScene(1e4);
  noFunnel.funnel.enabled = false;
  EXPECT_NE(buildInitialGrains(noFunnel).error.find("funnel.enabled"), std::string::npos);
}

// A settled clump on the floor under tilted gravity (as in
// test_contact_history's clumpCreep), upslope of the funnel, while the pour
// goes in far above it: each insertion renumbers nothing but rebuilds the
// lists, and a history lost there would let the clump slip.
TEST(ContinuousFill, ContactHistoriesSurviveInsertions) {
  constexpr double kR = 125e-6;
  const double a = 20.0 * M_PI / 180.0;
  Scene s = pourScene(4000);
  s.fill.layers = {{"a", {1, 0, 0}, 150, 0}, {"b", {0, 1, 0}, 50, 0}};  // 0..50 ms
  s.contact.tangential = TangentialModel::Mindlin;
  s.gravityMps2 = {9.81 * std::sin(a), 0, -9.81 * std::cos(a)};
  s.grainMaterial = {"sand", 1e7, 0.3, 2650};
  s.floorMaterial = {"floor", 1e7, 0.3, 2650};
  s.funnelMaterial = s.floorMaterial;
  s.grainFloor = {0.5, 0.3, 0.0};
  s.grainGrain = {0.5, 0.3, 0.0};
  s.grainFunnel = {0.5, 0.3, 0.0};
  s.shape.childDistanceSpread = 0.0;
  s.integration.timeStepS = 1e-6;
  // The clump: the explicit scene of clumpCreep, made into a GrainInit.
  Scene e = explicitScene(0.3);
  e.shape = s.shape;
  ExplicitGrain g = faceDownTetrahedron(s.shape, -0.03);
  e.grains = {g};
  std::vector<GrainInit> grains = buildInitialGrains(e).grains;
  ASSERT_EQ(grains.size(), 1u);
  for (GrainInit& q : buildInitialGrains(s).grains) grains.push_back(q);
  ASSERT_EQ(grains.size(), 201u);
  const ResolvedModel m = resolveModel(s, grains);
  auto backend = makeCpuBackend(s, grains, m, Precision::Double, 1);
  const auto clumpAt = [](const Snapshot& snap) {
    for (size_t i = 0; i < snap.grainId.size(); ++i)
      if (snap.grainId[i] == 0) return snap.grainPositionM[i];
    return Vec3d{1e9, 0, 0};
  };
  backend->step(20000);  // settle 20 ms (80 grains in)
  const Vec3d p0 = clumpAt(backend->snapshot());
  const int insertedBefore = backend->stats().insertedGrains;
  const std::int64_t buildsBefore = backend->stats().neighbourListBuilds;
  backend->step(30000);  // watch 30 ms of the pour
  const Vec3d p1 = clumpAt(backend->snapshot());
  const RunStats st = backend->stats();
  std::printf("[ history ] %d grains inserted and %lld list builds while watching: clump moved %.3g m\n",
              st.insertedGrains - insertedBefore, static_cast<long long>(st.neighbourListBuilds - buildsBefore), length(p1 - p0));
  ASSERT_FALSE(backend->diagnostic().failed) << backend->diagnostic().message();
  EXPECT_GE(st.insertedGrains - insertedBefore, 100);
  EXPECT_GE(st.neighbourListBuilds - buildsBefore, 100);
  EXPECT_LT(length(p1 - p0), 1e-5 * kR);
}

// A small pile of clumps (grain-grain and floor springs loaded by a tilted
// gravity) upslope of the funnel, with and without the pour going in: the
// pile's trajectory must not know about the insertions (each one grows the
// sphere arrays and rebuilds the lists; a history lost there would change it).
struct PileWatch {
  double maxMoveM = 0;  // largest displacement of a pile grain over the watch
  int inserted = 0;
  int pairContacts = 0;     // sphere-sphere contacts between pile grains at the end
  std::vector<Vec3d> endM;  // pile grains' positions at the end, by id
};
PileWatch watchPile(bool pour) {
  const double a = 15.0 * M_PI / 180.0;
  Scene s = pourScene(4000);
  s.fill.layers = {{"a", {1, 0, 0}, pour ? 200 : 1, 0}};
  s.contact.tangential = TangentialModel::Mindlin;
  s.gravityMps2 = {9.81 * std::sin(a), 0, -9.81 * std::cos(a)};
  s.grainMaterial = {"sand", 1e7, 0.3, 2650};
  s.floorMaterial = {"floor", 1e7, 0.3, 2650};
  s.funnelMaterial = s.floorMaterial;
  s.grainFloor = {0.6, 0.3, 0.0};
  s.grainGrain = {0.6, 0.3, 0.0};
  s.grainFunnel = {0.6, 0.3, 0.0};
  s.integration.timeStepS = 1e-6;
  Scene e = explicitScene(0.3);
  e.shape = s.shape;
  e.seed = 3;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 2; ++k) {
        ExplicitGrain g = sphereAt({-0.03 + 0.6e-3 * i + 0.3e-3 * k, 0.6e-3 * j + 0.3e-3 * k, 0.3e-3 + 0.6e-3 * k});
        g.shape = GrainShapeKind::Tetrahedron;
        const double h = 0.3 * (i + 3 * j + 9 * k);
        g.orientation = {std::sin(h), 0, 0, std::cos(h)};
        e.grains.push_back(g);
      }
  std::vector<GrainInit> grains = buildInitialGrains(e).grains;
  const int pile = int(grains.size());
  std::vector<GrainInit> queued = buildInitialGrains(s).grains;
  if (pour) grains.insert(grains.end(), queued.begin(), queued.end());
  const ResolvedModel m = resolveModel(s, grains);
  auto backend = makeCpuBackend(s, grains, m, Precision::Double, 1);
  backend->step(40000);  // settle 40 ms (the pour: 160 grains in)
  const Snapshot before = backend->snapshot();
  const int insertedBefore = backend->stats().insertedGrains;
  backend->step(10000);  // watch 10 ms (the pour: 40 more)
  const Snapshot after = backend->snapshot();
  PileWatch w;
  w.inserted = backend->stats().insertedGrains - insertedBefore;
  const auto at = [](const Snapshot& snap, int id) {
    for (size_t i = 0; i < snap.grainId.size(); ++i)
      if (snap.grainId[i] == id) return snap.grainPositionM[i];
    return Vec3d{1e9, 0, 0};
  };
  for (int id = 0; id < pile; ++id) {
    w.maxMoveM = std::max(w.maxMoveM, length(at(after, id) - at(before, id)));
    w.endM.push_back(at(after, id));
  }
  // Grain-grain contacts in the pile (the springs this test is about).
  for (size_t i = 0; i < after.spherePositionM.size(); ++i)
    for (size_t j = i + 1; j < after.spherePositionM.size(); ++j) {
      const int gi = after.sphereGrain[i], gj = after.sphereGrain[j];
      if (gi == gj || after.grainId[size_t(gi)] >= pile || after.grainId[size_t(gj)] >= pile) continue;
      if (length(after.spherePositionM[i] - after.spherePositionM[j]) < after.sphereRadiusM[i] + after.sphereRadiusM[j]) ++w.pairContacts;
    }
  EXPECT_FALSE(backend->diagnostic().failed) << backend->diagnostic().message();
  return w;
}

TEST(ContinuousFill, FlankKineticEnergyLeavesOutTheImpactZone) {
  // energy.csv's kinetic_flank (the avalanche signal): the translational E_k
  // of pile grains farther than kImpactZoneOutletRadii outlet radii from the
  // funnel axis, recomputed here from the snapshot (grains of one mass: m
  // from the total E_k).
  const Scene s = pourScene(20000);
  const ImpactZone zone = impactZone(s);
  ASSERT_DOUBLE_EQ(zone.radiusM, kImpactZoneOutletRadii * s.funnel.outletRadiusM);
  Built b = build(s);
  int between = 0, checked = 0;
  for (int k = 0; k < 40; ++k) {
    b.backend->step(250);
    const EnergySample e = b.backend->sample();
    const Snapshot snap = b.backend->snapshot();
    double v2All = 0, v2Flank = 0;
    for (size_t g = 0; g < snap.grainVelocityMps.size(); ++g) {
      const Vec3d& v = snap.grainVelocityMps[g];
      const double v2 = v.x * v.x + v.y * v.y + v.z * v.z;
      v2All += v2;
      const Vec3d& p = snap.grainPositionM[g];
      if (snap.grainRegion[g] == kRegionPile && std::hypot(p.x - zone.centreXM, p.y - zone.centreYM) > zone.radiusM)
        v2Flank += v2;
    }
    const double pile = e.kineticPileJ[0] + e.kineticPileJ[1] + e.kineticPileJ[2];
    EXPECT_GE(e.kineticFlankJ, 0.0);
    EXPECT_LE(e.kineticFlankJ, pile * (1 + 1e-12) + 1e-300);
    if (v2All <= 0) continue;
    const double mass = 2 * e.kineticJ / v2All;
    EXPECT_NEAR(e.kineticFlankJ, 0.5 * mass * v2Flank, 1e-9 * e.kineticJ + 1e-300) << "at t = " << e.timeS;
    ++checked;
    if (e.kineticFlankJ > 0 && e.kineticFlankJ < 0.9 * pile) ++between;
  }
  EXPECT_GT(checked, 30);
  EXPECT_GT(between, 0) << "the pile spread beyond the impact zone and part of it stayed inside at some sample";
}

TEST(ContinuousFill, GrainLandingEnergyIsMassTimesGravityTimesOutletHeight) {
  // the avalanche size floor's unit (analysis/avalanches.h): m g h
  Scene s = pourScene(20000);
  const double r = 0.5 * s.shape.sphereDiameterM;
  const double mass = 4 * s.grainMaterial.densityKgPerM3 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(grainLandingEnergyJ(s), mass * 9.81 * s.funnel.outletHeightM, 1e-9 * mass * 9.81 * s.funnel.outletHeightM);
  s.funnel.outletHeightM *= 2;
  EXPECT_NEAR(grainLandingEnergyJ(s), 2 * mass * 9.81 * 0.5 * s.funnel.outletHeightM, 1e-9 * mass * 9.81 * s.funnel.outletHeightM);
  s.funnel.enabled = false;
  EXPECT_EQ(grainLandingEnergyJ(s), 0.0);
}

TEST(ContinuousFill, GrainGrainHistoriesSurviveInsertions) {
  constexpr double kR = 125e-6;
  const PileWatch quiet = watchPile(false), pouring = watchPile(true);
  std::printf("[ pile ] 18 clumps over 10 ms: %.3g m alone, %.3g m while %d grains are inserted\n", quiet.maxMoveM,
              pouring.maxMoveM, pouring.inserted);
  double apart = 0;
  for (size_t id = 0; id < quiet.endM.size(); ++id) apart = std::max(apart, length(quiet.endM[id] - pouring.endM[id]));
  std::printf("[ pile ] %d grain-grain contacts in the pile; largest difference between the two runs at the end: %.3g m\n",
              quiet.pairContacts, apart);
  EXPECT_GE(pouring.inserted, 30);
  EXPECT_GE(quiet.pairContacts, 5) << "the pile must lean on itself";
  // The pour never reaches the pile, so the pile's forces are summed in the
  // same order with or without it: the same trajectory to rounding. A
  // history dropped at an insertion changes a spring by a finite amount.
  EXPECT_LT(apart, 1e-6 * kR);
}

}  // namespace
}  // namespace sp::test
