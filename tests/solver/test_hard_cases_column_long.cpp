// The full-size resting column of the hard-case suite: 1,000 tetrahedral grains in the
// closed funnel for 1e6 steps (10 s). About 40 minutes on the 2-core
// development machine, so ctest label `long`, left out of the default run:
// `scripts/test.sh --long` runs it.
// SANDPILE_LONG_REST_STEPS=N shortens the resting phase for a look at the
// trend (the bounds below are stated for the full 1e6 steps).
#include <omp.h>

#include <cstdlib>

#include "resting_pile.h"

namespace sp::test {
namespace {

TEST(HardCasesLong, ThousandGrainColumnUnderTheClosedGateStaysAtRestForAMillionSteps) {
  constexpr int n = 1000;
  std::int64_t rest = 1'000'000;
  if (const char* env = std::getenv("SANDPILE_LONG_REST_STEPS")) rest = std::max<std::int64_t>(1000, std::atoll(env));
  const ColumnRun r = columnAtRest(n, 20'000, rest, 1000, omp_get_num_procs());
  printRecord("1000-grain column, long", r.rest, r.scaleJ);
  // The CI bounds (kinetic energy 1/10 of the collapse's peak and below the
  // column at 2 mm/s, energy, overlap, every grain in the funnel); the
  // displacement bound there is the creep speed times the phase.
  expectColumnBounds(r, n, rest);
  // Over 10 s the creep must slow down, not heat up: the column cannot
  // compact forever under a closed gate. Measured over the first 1e5 steps
  // (1 s): centres moved up to 0.29 mm and the kinetic energy fell from
  // 1.4e-11 J to 9.3e-12 J (the column at 0.46 mm/s). Bounds for the 10 s:
  // centres move less than 3 mm (what that first second's creep, kept up,
  // would give) and the last tenth's kinetic energy is below that of the
  // column at 0.5 mm/s (1.1e-11 J).
  EXPECT_LT(r.rest.maxDisplacementM, 3e-3);
  EXPECT_LT(r.rest.kineticLastTenthJ, kineticAtSpeedJ(r.built, 0.5e-3));
}

}  // namespace
}  // namespace sp::test
