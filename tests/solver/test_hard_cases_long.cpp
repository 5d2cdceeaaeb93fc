// Hard cases that need many steps: resting piles at e_n = 0.01 and
// e_n = 1 for 1e6 steps, a small column in a closed funnel for 1e6 steps, and
// the 1,000-grain column for as long as CI affords (its 1e6-step version is in
// test_hard_cases_column_long.cpp, label long; the wedged outlet is in
// test_hard_cases.cpp). Every test asserts a bound that a regression would
// break; bounds, measured values and run times are in docs/hard-cases.md.
#include "resting_pile.h"

namespace sp::test {
namespace {

// ---- resting piles on the floor: 1e6 steps at the extremes of e_n -----------

constexpr int kPileGrains = 24;                  // tetrahedral clumps, 96 spheres
constexpr std::int64_t kMaxSettleSteps = 200'000;  // at most 2 s at e_n = 0.5 / 0.3 before the resting phase
constexpr std::int64_t kRestingSteps = 1'000'000;  // 10 s at 10 us

struct PileRun {
  RestingRecord rest;
  double scaleJ = 0, slowJ = 0;
};

PileRun restingPile(double e, DampingSource damping) {
  Scene settleScene = floorPileScene(0.5, DampingSource::Restitution);
  settleScene.grainFloor.restitutionCoefficient = 0.3;
  dropLattice(settleScene, kPileGrains, 3);
  Built settled = build(settleScene);
  // Settled: translational + rotational kinetic energy below that of the
  // pile moving at 20 um/s.
  const double settledJ = kineticAtSpeedJ(settled, 20e-6);
  const double kin = settle(*settled.backend, settledJ, kMaxSettleSteps);
  EXPECT_FALSE(settled.backend->diagnostic().failed) << settled.backend->diagnostic().message();
  EXPECT_LE(kin, settledJ) << "the pile did not settle in " << kMaxSettleSteps << " steps";
  std::printf("[ resting ] settled in %lld steps (kinetic %.3g J)\n", static_cast<long long>(settled.backend->stepCount()), kin);

  Scene restScene = floorPileScene(e, damping);
  restScene.grains = settleScene.grains;
  restScene = restartFrom(restScene, settled);
  Built b = build(restScene);
  // The restart reproduces the settled state sphere by sphere (to 1e-9 m a
  // sphere: the principal frame is recomputed).
  EXPECT_NEAR(sphereHeightSum(b.backend->snapshot()), sphereHeightSum(settled.backend->snapshot()), 1e-9 * b.backend->sphereCount());
  std::printf("[ resting ] e_n = %g: grain-grain damping coefficient %.4g, grain-floor %.4g\n", e,
              b.model.laws[kGrainGrain].dampingCoefficient, b.model.laws[kGrainFloor].dampingCoefficient);
  PileRun r;
  r.scaleJ = liftScaleJ(b);
  r.slowJ = kineticAtSpeedJ(b, 1e-3);
  r.rest = watchResting(*b.backend, kRestingSteps, 1000);
  return r;
}

// Bounds of the resting phase (docs/hard-cases.md), each far below what a
// heating or exploding pile would show and far above what it measures:
// - mechanical energy (potential + kinetic + rotational) never above its
//   start by more than 1e-3 of the lift scale (every grain lifted by 0.25 um);
// - kinetic energy (translational + rotational) never above that of the whole
//   pile moving at 1 mm/s, and over the last tenth of the phase below that of
//   the pile at `finalSpeed` (it decays);
// - grain centres move less than 2 sphere diameters over the 10 s: the
//   paper's friction law has no tangential spring, so a loaded contact creeps
//   at F / k_t until the pile has relaxed (measured: 0.15 mm);
// - overlap below 5 % of a radius, no watchdog stop, everything finite.
void expectRestingBounds(const PileRun& r, const char* what, double finalSpeedMps) {
  printRecord(what, r.rest, r.scaleJ);
  EXPECT_FALSE(r.rest.diagnostic.failed) << r.rest.diagnostic.message();
  EXPECT_TRUE(r.rest.finite);
  EXPECT_EQ(r.rest.steps, kRestingSteps);
  EXPECT_LT(r.rest.maxRiseJ, 1e-3 * r.scaleJ);
  EXPECT_LT(r.rest.maxKineticJ, r.slowJ);
  EXPECT_LT(r.rest.kineticLastTenthJ, r.slowJ * (finalSpeedMps / 1e-3) * (finalSpeedMps / 1e-3));
  EXPECT_LT(r.rest.maxDisplacementM, 2 * kSphereDiameterM);
  EXPECT_LT(r.rest.maxOverlapRatio, 0.05);
}

TEST(HardCasesResting, PileAtRestitutionOneHundredthStaysAtRestForAMillionSteps) {
  expectRestingBounds(restingPile(0.01, DampingSource::Restitution), "e_n = 0.01 restitution", 10e-6);
}

TEST(HardCasesResting, PileAtPaperDampingOneHundredthStaysAtRestForAMillionSteps) {
  expectRestingBounds(restingPile(0.01, DampingSource::Paper), "e_n = 0.01 paper", 10e-6);
}

// e_n = 1: no normal damping at all (both damping sources give 0); only the
// tangential friction dissipates, so the vibration a settling grain starts
// stays in the normal contacts. Nothing may heat up.
TEST(HardCasesResting, PileAtRestitutionOneHasNoRunawayForAMillionSteps) {
  expectRestingBounds(restingPile(1.0, DampingSource::Restitution), "e_n = 1", 100e-6);
}

// ---- columns in the closed funnel ---------------------------------------------

// 24 grains on the closed gate (they touch the gate and the cone): 1e6
// steps = 10 s. Bounds as for the piles, the displacement within one sphere
// diameter, and every grain still in the funnel.
TEST(HardCasesColumn, SmallColumnUnderTheClosedGateStaysAtRestForAMillionSteps) {
  constexpr int n = 24;
  const ColumnRun r = columnAtRest(n, 20'000, 1'000'000, 1000);
  printRecord("24-grain column", r.rest, r.scaleJ);
  EXPECT_FALSE(r.rest.diagnostic.failed) << r.rest.diagnostic.message();
  EXPECT_TRUE(r.rest.finite);
  EXPECT_EQ(r.rest.steps, 1'000'000);
  EXPECT_LT(r.rest.maxRiseJ, 1e-3 * r.scaleJ);
  EXPECT_LT(r.rest.maxKineticJ, kineticAtSpeedJ(r.built, 1e-3));
  EXPECT_LT(r.rest.kineticLastTenthJ, kineticAtSpeedJ(r.built, 10e-6));
  EXPECT_LT(r.rest.maxDisplacementM, kSphereDiameterM);
  EXPECT_LT(r.rest.maxOverlapRatio, 0.05);
  EXPECT_EQ(r.built.backend->sample().grainsPerRegion[kRegionFunnel], n);
}

// 1,000 grains filled into the closed funnel: the fill lattice collapses,
// then a resting phase of as many steps as about 90 s allow on the 2-core
// development machine at 1 thread (0.1 s + 0.1 s). The column's walls carry
// part of its weight, so it creeps (kCreepBoundMps); the test bounds the
// creep and the kinetic energy and asserts it decayed from the collapse. The
// 1e6-step version is HardCasesLong.ThousandGrainColumn... (label long).
TEST(HardCasesColumn, ThousandGrainColumnUnderTheClosedGateSettlesAndStaysAtRest) {
  constexpr int n = 1000;
  constexpr std::int64_t rest = 10'000;
  const ColumnRun r = columnAtRest(n, 10'000, rest, 500);
  printRecord("1000-grain column", r.rest, r.scaleJ);
  expectColumnBounds(r, n, rest);
}

}  // namespace
}  // namespace sp::test
