// fill.mode "continuous" on the GPU backend: the queued
// grains go in at their due time, in pour order, where their bounding sphere
// overlaps nothing, by the CPU's rule through the same code
// (solver/insertion.h): on llvmpipe the pour is step for step the CPU float
// backend's while the trajectories agree, and the pour's statistics agree
// with the CPU double backend's after they have parted.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <vector>

#include "gpu_scenes.h"
#include "solver/insertion.h"

namespace sp::gputest {
namespace {

// The small funnel of the GPU tests, fed from its top: `perLayer` grains in
// each of three layers at `rate` grains/s.
Scene pourScene(double rate, int perLayer) {
  Scene s = smallFunnelScene();
  s.funnel.topRadiusM = 5e-3;  // room for the pour at its top (grains stay ~6 ms in the band)
  s.fill.mode = FillMode::Continuous;
  s.fill.insertionRateGrainsPerS = rate;
  s.fill.layers = {Layer{"a", {1, 0, 0}, perLayer, 0.0}, Layer{"b", {0, 1, 0}, perLayer, 0.0}, Layer{"c", {0, 0, 1}, perLayer, 0.0}};
  return s;
}

// A narrow funnel top fed far faster than it takes grains: they wait for room.
Scene crowdedScene() {
  Scene s = pourScene(1e6, 100);
  s.funnel.outletRadiusM = 1e-3;
  s.funnel.topRadiusM = 2e-3;
  return s;
}

// Grains are matched by id (a backend may keep them in any order).
double maxPositionDifference(const Snapshot& a, const Snapshot& b) {
  EXPECT_EQ(a.grainId.size(), b.grainId.size());
  std::map<int, size_t> where;
  for (size_t k = 0; k < b.grainId.size(); ++k) where[b.grainId[k]] = k;
  double worst = 0;
  for (size_t k = 0; k < a.grainId.size(); ++k) {
    const auto it = where.find(a.grainId[k]);
    if (it == where.end()) {
      ADD_FAILURE() << "grain " << a.grainId[k] << " missing";
      return 1.0;
    }
    worst = std::max(worst, length(a.grainPositionM[k] - b.grainPositionM[it->second]));
  }
  return worst;
}

int layerOfPourIndex(const Scene& s, int k) {
  for (size_t li = 0; li < s.fill.layers.size(); ++li) {
    k -= s.fill.layers[li].grainCount;
    if (k < 0) return int(li);
  }
  return -1;
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Grains due by the start tStart of a step (k / rate <= tStart, 1e-9 s of
// slack for the float step's rounding of tStart): floor(rate tStart) + 1.
int dueBy(double rate, double tStart, int planned) { return std::min(planned, int(std::floor(rate * (tStart + 1e-9))) + 1); }

TEST(GpuContinuousFill, RateLayersIdsAndNoOverlapAtInsertion) {
  // 210 grains at 20,000 grains/s (one every 5 steps): every step checked.
  SP_REQUIRE_EGL_DISPLAY();
  const auto t0 = std::chrono::steady_clock::now();
  const double rate = 2e4;
  const int planned = 210;
  const Scene s = pourScene(rate, planned / 3);
  Pair p = buildPair(s, false);
  ASSERT_TRUE(p.gpu);
  EXPECT_EQ(p.gpu->grainCount(), 0);
  EXPECT_EQ(p.gpu->stats().plannedInsertions, planned);
  std::set<int> seen;
  int worstLag = 0, checkedSpheres = 0;
  double closestGap = 1e9, largestNewForce = 0;
  while (p.gpu->stats().insertedGrains < planned && p.gpu->stepCount() < 2000) {
    const double tStart = p.gpu->time();
    p.gpu->step(1);
    const int expected = dueBy(rate, tStart, planned);
    const int inserted = p.gpu->stats().insertedGrains;
    worstLag = std::max(worstLag, std::abs(inserted - expected));
    EXPECT_LE(std::abs(inserted - expected), 1) << "at t = " << tStart;
    // The snapshot's spheres are where the step's force pass saw them: at
    // the new grains' insertion poses.
    const Snapshot snap = p.gpu->snapshot();
    ASSERT_EQ(int(snap.grainId.size()), inserted);
    for (size_t g = 0; g < snap.grainId.size(); ++g) {
      if (!seen.insert(snap.grainId[g]).second) continue;
      EXPECT_EQ(snap.grainLayer[g], layerOfPourIndex(s, snap.grainId[g])) << "grain id " << snap.grainId[g];
      for (size_t i = 0; i < snap.spherePositionM.size(); ++i) {
        if (snap.sphereGrain[i] != int(g)) continue;
        ++checkedSpheres;
        largestNewForce = std::max(largestNewForce, length(snap.sphereForceN[i]));
        for (size_t j = 0; j < snap.spherePositionM.size(); ++j) {
          if (snap.sphereGrain[j] == int(g)) continue;
          const double gap = length(snap.spherePositionM[j] - snap.spherePositionM[i]) - snap.sphereRadiusM[i] - snap.sphereRadiusM[j];
          closestGap = std::min(closestGap, gap);
        }
      }
    }
  }
  const RunStats st = p.gpu->stats();
  EXPECT_EQ(st.insertedGrains, planned);
  EXPECT_EQ(st.insertionWaitSteps, 0) << "the funnel top has room at this rate";
  EXPECT_NEAR(st.lastInsertionTimeS, (planned - 1) / rate, 1e-9);
  EXPECT_EQ(int(seen.size()), planned);
  EXPECT_EQ(*seen.begin(), 0);
  EXPECT_EQ(*seen.rbegin(), planned - 1) << "fresh ids in pour order";
  EXPECT_EQ(checkedSpheres, 4 * planned);
  EXPECT_GT(closestGap, 0.0);
  EXPECT_EQ(largestNewForce, 0.0) << "a new sphere touches no wall and no grain";
  // Counts per layer once all are in, and nothing more goes in afterwards.
  p.gpu->step(100);
  const Snapshot snap = p.gpu->snapshot();
  std::map<int, int> perLayer;
  for (int layer : snap.grainLayer) perLayer[layer]++;
  EXPECT_EQ(perLayer[0], planned / 3);
  EXPECT_EQ(perLayer[1], planned / 3);
  EXPECT_EQ(perLayer[2], planned / 3);
  EXPECT_EQ(p.gpu->stats().insertedGrains, planned);
  EXPECT_FALSE(p.gpu->diagnostic().failed) << p.gpu->diagnostic().message();
  std::printf("[ gpu pour ] %d grains at %.0f /s: worst lag %d, last in at %.6f s, closest new gap %.3g m, %.1f s\n", planned, rate,
              worstLag, st.lastInsertionTimeS, closestGap, seconds(t0));
}

TEST(GpuContinuousFill, BatchedInsertionNeverEarlyAtMostOneIntervalLate) {
  SP_REQUIRE_EGL_DISPLAY();
  const double rate = 2e4, interval = 2e-4;  // batches of 4 grains every 20 steps
  Scene s = pourScene(rate, 40);
  s.fill.insertionIntervalS = interval;
  Pair p = buildPair(s, false);
  ASSERT_TRUE(p.gpu);
  int before = 0;
  for (int k = 0; k < 700; ++k) {
    const double tStart = p.gpu->time();
    p.gpu->step(1);
    const int due = dueBy(rate, tStart, 120);
    const int inserted = p.gpu->stats().insertedGrains;
    EXPECT_LE(inserted, due) << "never before its time, t = " << tStart;
    const int dueAnIntervalAgo = dueBy(rate, tStart - interval, 120);
    EXPECT_GE(inserted, tStart >= interval ? dueAnIntervalAgo : 0) << "at most one interval late, t = " << tStart;
    if (k % 20 != 0) {
      EXPECT_EQ(inserted, before) << "grains go in only at batch steps, step " << k;
    }
    before = inserted;
  }
  EXPECT_EQ(p.gpu->stats().insertedGrains, 120);
  EXPECT_EQ(p.gpu->stats().insertionWaitSteps, 0);
}

// Steps both backends `chunks` times `steps` steps; after each chunk the same
// grains are in, in the same order (with sameWaits also the same waiting
// steps and last insertion time), and no sphere is more than chunkLimit m
// apart. Returns the worst position difference.
double stepTogether(Pair& p, int chunks, int steps, bool sameWaits, double chunkLimit = 1e300) {
  double worst = 0;
  for (int chunk = 1; chunk <= chunks; ++chunk) {
    p.cpu->step(steps);
    p.gpu->step(steps);
    const RunStats c = p.cpu->stats(), g = p.gpu->stats();
    EXPECT_EQ(g.insertedGrains, c.insertedGrains) << "step " << chunk * steps;
    if (sameWaits) {
      EXPECT_EQ(g.insertionWaitSteps, c.insertionWaitSteps) << "step " << chunk * steps;
      EXPECT_EQ(g.lastInsertionTimeS, c.lastInsertionTimeS) << "step " << chunk * steps;
    }
    if (g.insertedGrains != c.insertedGrains) return 1e300;
    const Snapshot cs = p.cpu->snapshot(), gs = p.gpu->snapshot();
    EXPECT_EQ(cs.grainId, gs.grainId) << "the same grains in the same order, step " << chunk * steps;
    const double d = maxPositionDifference(cs, gs);
    EXPECT_LT(d, chunkLimit) << "step " << chunk * steps;
    worst = std::max(worst, d);
  }
  return worst;
}

TEST(GpuContinuousFill, CrowdedPourIsTheCpuFloatPourStepForStep) {
  // 1e6 grains/s into a narrow top: 10 due per step, a few dozen fit, grains
  // wait. The draws, the room tests against the read-back spheres, the waits,
  // the renumbering (every 200 steps) and the appended rows must all be the
  // CPU float backend's for the two pours to stay identical. (Without the
  // Verlet skin the CPU's grid cell is the GPU's, so both renumber the
  // grains into the same order too.)
  SP_REQUIRE_EGL_DISPLAY();
  const auto t0 = std::chrono::steady_clock::now();
  Scene s = crowdedScene();
  s.savings.neighbourSkinRatio = 0;
  Pair p = buildPair(s);
  ASSERT_TRUE(p.gpu);
  const double worst = stepTogether(p, 8, 50, true);
  const RunStats st = p.gpu->stats();
  std::printf("[ gpu crowd ] 400 steps: %d inserted, %lld waiting steps (CPU float the same), worst position difference "
              "%.3g m, %.1f s\n",
              st.insertedGrains, static_cast<long long>(st.insertionWaitSteps), worst, seconds(t0));
  EXPECT_GT(st.insertionWaitSteps, 0) << "the scene should make grains wait (else the test tests nothing)";
  EXPECT_GT(st.insertedGrains, 50);
  EXPECT_LT(st.insertedGrains, 300);
  EXPECT_LT(worst, 1e-9);
}

TEST(GpuContinuousFill, ContactHistoryOfNewSpheresStartsEmpty) {
  // Mindlin springs and epsd rolling springs while grains keep arriving: a
  // short narrow funnel and ten times Earth's gravity, so the crowd jams on
  // the cone within a few hundred steps while new spheres keep joining it.
  // The slots are laid out for every sphere of the run and a new sphere's
  // are empty: the pour stays the CPU float backend's up to the chaotic
  // growth of the sin/cos ulps (docs/gpu.md), which the history-free law
  // shows alike. A history slot read wrong would move grains by ~1e-4 m in
  // 100 steps of contact.
  SP_REQUIRE_EGL_DISPLAY();
  const auto t0 = std::chrono::steady_clock::now();
  Scene s = crowdedScene();
  s.funnel.outletRadiusM = 0.6e-3;
  s.funnel.coneHeightM = 2e-3;
  s.gravityMps2 = {0, 0, -98.1};
  s.contact.tangential = TangentialModel::Mindlin;
  s.contact.rolling = RollingModel::Epsd;
  // Without the Verlet skin the CPU's grid cell is the GPU's, so both also
  // renumber the grains into the same order.
  s.savings.neighbourSkinRatio = 0;
  Pair p = buildPair(s);
  ASSERT_TRUE(p.gpu);
  const double worst = stepTogether(p, 6, 100, false, 2e-7);
  const RunStats st = p.gpu->stats();
  std::printf("[ gpu crowd history ] 600 steps, mindlin + epsd: %d inserted, %.3g contacts/step (CPU %.3g), worst "
              "position difference %.3g m, %lld slot overflows, %.1f s\n",
              st.insertedGrains, st.contactsPerStep, p.cpu->stats().contactsPerStep, worst,
              static_cast<long long>(st.contactSlotOverflows), seconds(t0));
  EXPECT_GT(st.contactsPerStep, 5.0) << "the crowd should touch (else the history is not exercised)";
  EXPECT_GT(st.insertedGrains, 30);
  EXPECT_EQ(st.contactSlotOverflows, 0);
}

TEST(GpuContinuousFill, PourStatisticsMatchTheCpuDoubleBackend) {
  // The whole pour of 210 grains (10.5 ms) and 24.5 ms of fall and settling: by
  // then float GPU and double CPU have parted grain by grain (chaos), so
  // the comparison is of the pour's statistics, averaged over two seeds:
  // grains per region and the mean height, and the same inserted count and
  // last insertion time (the schedule does not depend on the trajectories
  // when nothing waits).
  SP_REQUIRE_EGL_DISPLAY();
  const auto t0 = std::chrono::steady_clock::now();
  double pileCpu = 0, pileGpu = 0, heightCpu = 0, heightGpu = 0, funnelCpu = 0, funnelGpu = 0, streamCpu = 0, streamGpu = 0;
  double apart = 0;
  const int steps = 3500;
  double cpuSeconds = 0, gpuSeconds = 0;
  for (std::uint64_t seed : {1u, 2u}) {
    Scene s = pourScene(2e4, 70);
    s.seed = seed;
    Pair p = buildPair(s, false);
    ASSERT_TRUE(p.gpu);
    std::unique_ptr<Backend> cpu = makeCpuBackend(s, p.grains, p.model, Precision::Double, 2);
    auto t = std::chrono::steady_clock::now();
    cpu->step(steps);
    cpuSeconds += seconds(t);
    t = std::chrono::steady_clock::now();
    p.gpu->step(steps);
    gpuSeconds += seconds(t);
    const RunStats c = cpu->stats(), g = p.gpu->stats();
    EXPECT_EQ(g.insertedGrains, c.insertedGrains);
    EXPECT_EQ(g.insertedGrains, 210);
    EXPECT_NEAR(g.lastInsertionTimeS, c.lastInsertionTimeS, 1e-9) << "the same step (the GPU's step is a float)";
    EXPECT_EQ(g.insertionWaitSteps, c.insertionWaitSteps);
    EXPECT_FALSE(p.gpu->diagnostic().failed) << p.gpu->diagnostic().message();
    EXPECT_FALSE(cpu->diagnostic().failed) << cpu->diagnostic().message();
    const EnergySample ec = cpu->sample(), eg = p.gpu->sample();
    pileCpu += ec.grainsPerRegion[kRegionPile];
    pileGpu += eg.grainsPerRegion[kRegionPile];
    funnelCpu += ec.grainsPerRegion[kRegionFunnel];
    funnelGpu += eg.grainsPerRegion[kRegionFunnel];
    streamCpu += ec.grainsPerRegion[kRegionStream];
    streamGpu += eg.grainsPerRegion[kRegionStream];
    const Snapshot sc = cpu->snapshot(), sg = p.gpu->snapshot();
    double zc = 0, zg = 0;
    for (const Vec3d& x : sc.grainPositionM) zc += x.z;
    for (const Vec3d& x : sg.grainPositionM) zg += x.z;
    heightCpu += zc / double(sc.grainPositionM.size());
    heightGpu += zg / double(sg.grainPositionM.size());
    apart = std::max(apart, maxPositionDifference(sc, sg));
    std::printf("[ gpu stats ] seed %llu at %.0f ms: pile %d / %d, funnel %d / %d, stream %d / %d (CPU double / GPU)\n",
                static_cast<unsigned long long>(seed), 1e3 * cpu->time(), ec.grainsPerRegion[kRegionPile],
                eg.grainsPerRegion[kRegionPile], ec.grainsPerRegion[kRegionFunnel], eg.grainsPerRegion[kRegionFunnel],
                ec.grainsPerRegion[kRegionStream], eg.grainsPerRegion[kRegionStream]);
  }
  pileCpu /= 2, pileGpu /= 2, heightCpu /= 2, heightGpu /= 2, funnelCpu /= 2, funnelGpu /= 2, streamCpu /= 2, streamGpu /= 2;
  std::printf("[ gpu stats ] mean of 2 seeds: pile %.1f / %.1f grains, funnel %.1f / %.1f, mean height %.4f / %.4f mm; "
              "largest grain position difference %.2f mm; %.1f s (CPU double %.1f s, GPU %.1f s)\n",
              pileCpu, pileGpu, funnelCpu, funnelGpu, 1e3 * heightCpu, 1e3 * heightGpu, 1e3 * apart, seconds(t0), cpuSeconds,
              gpuSeconds);
  EXPECT_GT(apart, 1e-4) << "the trajectories should have parted (else this compares nothing new)";
  // Limits: 5 % of the pour (10.5 grains) per region, 3 % of the mean
  // height. Measured here (mid-flow, 35 ms): pile 89.5 / 88.5, funnel 57.0
  // / 56.5, stream 63.5 / 65.0, height 1.7757 / 1.7762 mm; single seeds
  // differ by up to 5 grains per region.
  EXPECT_NEAR(pileGpu, pileCpu, 0.05 * 210);
  EXPECT_NEAR(funnelGpu, funnelCpu, 0.05 * 210);
  EXPECT_NEAR(streamGpu, streamCpu, 0.05 * 210);
  EXPECT_NEAR(heightGpu, heightCpu, 0.03 * heightCpu);
}

}  // namespace
}  // namespace sp::gputest
