// CPU float and GPU on a small funnel scene (200 tetrahedral grains): the
// grain positions agree for the first 1,000 steps, the pile's kinetic-energy
// statistics agree over a longer pour, and two GPU runs are identical.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "gpu_scenes.h"

namespace sp::gputest {
namespace {

// Grains are matched by id: a backend may keep them in any order.
double maxRelativePositionError(const Snapshot& a, const Snapshot& b) {
  EXPECT_EQ(a.grainPositionM.size(), b.grainPositionM.size());
  std::vector<int> where(a.grainId.size() + b.grainId.size() + 1, -1);
  for (size_t k = 0; k < b.grainId.size(); ++k)
    if (b.grainId[k] >= 0 && size_t(b.grainId[k]) < where.size()) where[size_t(b.grainId[k])] = int(k);
  double worst = 0;
  for (size_t k = 0; k < a.grainId.size(); ++k) {
    const int j = size_t(a.grainId[k]) < where.size() ? where[size_t(a.grainId[k])] : -1;
    if (j < 0) {
      ADD_FAILURE() << "grain " << a.grainId[k] << " missing";
      return 1.0;
    }
    worst = std::max(worst, length(a.grainPositionM[k] - b.grainPositionM[size_t(j)]) / length(a.grainPositionM[k]));
  }
  return worst;
}

TEST(GpuFunnel, PositionsMatchCpuForFirstThousandSteps) {
  SP_REQUIRE_EGL_DISPLAY();
  const Scene s = smallFunnelScene();
  Pair p = buildPair(s);
  ASSERT_TRUE(p.gpu);
  ASSERT_EQ(p.gpu->grainCount(), 200);
  double worst = 0;
  int identical = 0;
  for (int chunk = 1; chunk <= 20; ++chunk) {
    p.cpu->step(50);
    p.gpu->step(50);
    const Snapshot c = p.cpu->snapshot(), g = p.gpu->snapshot();
    const double err = maxRelativePositionError(c, g);
    worst = std::max(worst, err);
    identical += err == 0 ? 1 : 0;
    if (chunk % 5 == 0) std::printf("[ gpu ] step %4d: max |x_gpu - x_cpu| / |x_cpu| = %.3g\n", chunk * 50, err);
  }
  std::printf("[ gpu ] 1000 steps: worst relative position difference %.3g (%d of 20 checks bit-identical)\n", worst,
              identical);
  EXPECT_LT(worst, 1e-5);
  // Both renumbered the grains along the grid (every 200 steps) the same way.
  EXPECT_EQ(p.cpu->snapshot().grainId, p.gpu->snapshot().grainId);
  const EnergySample ec = p.cpu->sample(), eg = p.gpu->sample();
  EXPECT_NEAR(eg.potentialJ, ec.potentialJ, 1e-5 * std::abs(ec.potentialJ));
  EXPECT_NEAR(eg.kineticJ, ec.kineticJ, 1e-3 * ec.kineticJ + 1e-15);
  for (int r = 0; r < 3; ++r) EXPECT_EQ(eg.grainsPerRegion[r], ec.grainsPerRegion[r]);
}

// The pile's terms of the sample (kinetic_flank, pile_mass, potential_pile)
// are the CPU's sums over the same grains: spheres sliding on the floor,
// all pile grains (no funnel: no impact zone), one of them gone out of the
// domain.
TEST(GpuFunnel, ThePilesSampleTermsMatchTheCpu) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = test::explicitScene(0.5);
  s.gravityMps2 = {0, 0, -9.81};
  s.grainFloor = {0.3, 0.5, 0.0};
  s.domain.minM = {-0.01, -0.01, -0.002};
  s.domain.maxM = {0.0095, 0.01, 0.01};
  const double r = 0.5 * s.shape.sphereDiameterM;
  s.grains = {test::sphereAt({-2e-3, 0, 0.99 * r}, {0.05, 0, 0}), test::sphereAt({0, 1e-3, 0.99 * r}, {0, -0.03, 0}),
              test::sphereAt({2e-3, -1e-3, 1.2 * r}, {0.02, 0.02, 0}), test::sphereAt({9.4e-3, 0, 0.99 * r}, {1.0, 0, 0})};
  Pair p = buildPair(s);
  ASSERT_TRUE(p.gpu);
  p.cpu->step(300);
  p.gpu->step(300);
  const EnergySample ec = p.cpu->sample(), eg = p.gpu->sample();
  EXPECT_EQ(ec.grainsPerRegion[kRegionPile], 3);
  EXPECT_EQ(eg.grainsPerRegion[kRegionPile], 3);
  EXPECT_EQ(ec.removedGrains, 1);
  EXPECT_EQ(eg.removedGrains, 1);
  EXPECT_GT(ec.kineticFlankJ, 0.0) << "pile grains moving";
  EXPECT_NEAR(eg.kineticFlankJ, ec.kineticFlankJ, 1e-3 * ec.kineticFlankJ);
  EXPECT_NEAR(eg.kineticFlankJ, ec.kineticPileJ[0] + ec.kineticPileJ[1] + ec.kineticPileJ[2], 1e-3 * ec.kineticFlankJ);
  EXPECT_GT(ec.pileMassKg, 0.0);
  EXPECT_NEAR(eg.pileMassKg, ec.pileMassKg, 1e-6 * ec.pileMassKg);
  EXPECT_GT(ec.potentialPileJ, 0.0);
  EXPECT_NEAR(eg.potentialPileJ, ec.potentialPileJ, 1e-5 * ec.potentialPileJ);
  EXPECT_NEAR(eg.potentialJ, ec.potentialJ, 1e-5 * ec.potentialJ);
}

TEST(GpuFunnel, RefusesThePlateAndTheApexSourceNamingTheKey) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = smallFunnelScene();
  s.plate.radiusM = 5e-3;
  std::vector<GrainInit> grains = buildInitialGrains(s).grains;
  std::string error;
  EXPECT_FALSE(makeGpuBackend(s, grains, resolveModel(s, grains), error));
  EXPECT_NE(error.find("plate.radius_m"), std::string::npos) << error;
  s = smallFunnelScene();
  s.funnel.enabled = false;
  s.fill.mode = FillMode::Continuous;
  s.fill.insertionRateGrainsPerS = 100;
  s.fill.source.kind = FillSourceKind::Apex;
  grains = buildInitialGrains(s).grains;
  ASSERT_FALSE(grains.empty());
  error.clear();
  EXPECT_FALSE(makeGpuBackend(s, grains, resolveModel(s, grains), error));
  EXPECT_NE(error.find("fill.source.kind"), std::string::npos) << error;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool sameSample(const EnergySample& a, const EnergySample& b) {
  bool same = sameBits(a.timeS, b.timeS) && sameBits(a.potentialJ, b.potentialJ) && sameBits(a.kineticJ, b.kineticJ) &&
              sameBits(a.maxOverlapRatio, b.maxOverlapRatio) && sameBits(a.kineticFlankJ, b.kineticFlankJ);
  for (int k = 0; k < 3; ++k)
    same = same && sameBits(a.kineticPileJ[k], b.kineticPileJ[k]) && sameBits(a.kineticStreamJ[k], b.kineticStreamJ[k]) &&
           sameBits(a.rotationalJ[k], b.rotationalJ[k]) && a.grainsPerRegion[k] == b.grainsPerRegion[k];
  return same;
}

// Two GPU runs of the same scene agree bit for bit: the grid's buckets are
// sorted by sphere index, per-sphere gathers have a fixed order, and every
// reduction (energies, counters) has a fixed order or is order-free.
TEST(GpuFunnel, TwoGpuRunsAreIdentical) {
  SP_REQUIRE_EGL_DISPLAY();
  const Scene s = smallFunnelScene();
  Pair a = buildPair(s, false);
  ASSERT_TRUE(a.gpu);
  auto b = makeGpu(s, a.grains, a.model);
  ASSERT_TRUE(b);
  for (int chunk = 0; chunk < 25; ++chunk) {  // through the gate opening and onto the floor
    a.gpu->step(100);
    b->step(100);
    const EnergySample ea = a.gpu->sample(), eb = b->sample();
    ASSERT_TRUE(sameSample(ea, eb)) << "energy samples differ after " << (chunk + 1) * 100 << " steps";
  }
  const Snapshot sa = a.gpu->snapshot(), sb = b->snapshot();
  ASSERT_EQ(sa.grainPositionM.size(), sb.grainPositionM.size());
  int differing = 0;
  for (size_t g = 0; g < sa.grainPositionM.size(); ++g)
    differing += std::memcmp(&sa.grainPositionM[g], &sb.grainPositionM[g], sizeof(Vec3d)) != 0 ||
                 std::memcmp(&sa.grainAngularVelocityRadps[g], &sb.grainAngularVelocityRadps[g], sizeof(Vec3d)) != 0;
  for (size_t i = 0; i < sa.sphereForceN.size(); ++i)
    differing += std::memcmp(&sa.sphereForceN[i], &sb.sphereForceN[i], sizeof(Vec3d)) != 0;
  EXPECT_EQ(differing, 0);
  EXPECT_EQ(a.gpu->stats().contactsPerStep, b->stats().contactsPerStep);
  std::printf("[ gpu ] two GPU runs, 2500 steps: %d differing values; %.1f contacts per step\n", differing,
              a.gpu->stats().contactsPerStep);
}

struct Series {
  std::vector<double> pile;  // pile kinetic energy per sample [J]
  int finalPile = 0;
  double seconds = 0;
};

Series pour(Backend& b, int samples, int stepsPerSample) {
  Series s;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < samples; ++k) {
    b.step(stepsPerSample);
    const EnergySample e = b.sample();
    s.pile.push_back(e.kineticPileJ[0] + e.kineticPileJ[1] + e.kineticPileJ[2]);
    s.finalPile = e.grainsPerRegion[kRegionPile];
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

void meanVariance(const std::vector<double>& v, size_t from, double& mean, double& variance) {
  mean = variance = 0;
  const double n = double(v.size() - from);
  for (size_t i = from; i < v.size(); ++i) mean += v[i] / n;
  for (size_t i = from; i < v.size(); ++i) variance += (v[i] - mean) * (v[i] - mean) / n;
}

int envInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

// The pour (3 fills, about 40 s here unloaded): the gate opens at 2 ms, the first grains reach the floor after
// about 22 ms, the 200 grains are on the floor by about 55 ms. Pile kinetic
// energy is sampled every 100 us; its mean and variance over the window from
// 20 ms to the end are averaged over an ensemble of fills (seeds), because
// one realisation of a chaotic pour is too few events for 5 % (see
// docs/gpu.md: CPU and GPU trajectories decorrelate after about 3,000 steps,
// as CPU float and CPU double do).
TEST(GpuFunnel, PileKineticEnergyStatisticsMatchCpu) {
  SP_REQUIRE_EGL_DISPLAY();
  const int stepsPerSample = 10;
  const int samples = envInt("SP_GPU_POUR_SAMPLES", 600);
  const int seeds = envInt("SP_GPU_POUR_SEEDS", 3);
  const size_t windowStart = 200;
  double mc = 0, vc = 0, mg = 0, vg = 0, md = 0, vd = 0, cpuS = 0, gpuS = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    Scene s = smallFunnelScene();
    s.seed = std::uint64_t(seed);
    Pair p = buildPair(s);
    ASSERT_TRUE(p.gpu);
    const Series cpu = pour(*p.cpu, samples, stepsPerSample);
    const Series gpu = pour(*p.gpu, samples, stepsPerSample);
    double m, v;
    meanVariance(cpu.pile, windowStart, m, v);
    mc += m / seeds;
    vc += v / seeds;
    const double m1 = m, v1 = v;
    meanVariance(gpu.pile, windowStart, m, v);
    mg += m / seeds;
    vg += v / seeds;
    cpuS += cpu.seconds;
    gpuS += gpu.seconds;
    std::printf("[ gpu ] seed %d: pile grains cpu %d gpu %d; pile E_k mean cpu %.4g gpu %.4g J, variance cpu %.4g gpu %.4g J^2\n",
                seed, cpu.finalPile, gpu.finalPile, m1, m, v1, v);
    EXPECT_FALSE(p.gpu->diagnostic().failed) << p.gpu->diagnostic().message();
    if (std::getenv("SP_GPU_CONTROL")) {  // the spread chaos alone gives: CPU double against CPU float
      auto dbl = makeCpuBackend(s, p.grains, p.model, Precision::Double, 1);
      const Series d = pour(*dbl, samples, stepsPerSample);
      meanVariance(d.pile, windowStart, m, v);
      md += m / seeds;
      vd += v / seeds;
    }
  }
  const double ms = 1e3 * stepsPerSample * 1e-5;
  std::printf("[ gpu ] %d seeds x %d steps (cpu %.1f s, gpu %.1f s), window %.0f-%.0f ms: pile E_k mean cpu %.5g gpu %.5g J (rel %.3g), "
              "variance cpu %.5g gpu %.5g J^2 (rel %.3g)\n",
              seeds, samples * stepsPerSample, cpuS, gpuS, windowStart * ms, samples * ms, mc, mg, std::abs(mg - mc) / mc, vc, vg,
              std::abs(vg - vc) / vc);
  if (std::getenv("SP_GPU_CONTROL"))
    std::printf("[ gpu ] control cpu-double vs cpu-float: mean rel %.3g, variance rel %.3g\n", std::abs(md - mc) / mc,
                std::abs(vd - vc) / vc);
  EXPECT_GT(mc, 0);
  EXPECT_LT(std::abs(mg - mc) / mc, 0.05);
  EXPECT_LT(std::abs(vg - vc) / vc, 0.05);
}

}  // namespace
}  // namespace sp::gputest
