// The per-grain stages that run as one pass a chunk of grains at
// a time (the kick with the sphere update; the reduction to grains with the
// closing kick or the Euler step, the regions and the watchdog's scan; the
// next step's escape test taken from the drift) give the run the stages
// give one by one (CpuOptions::fusedPasses false), bit for bit, for every
// integrator, in both precisions, on one thread and on two.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "scene_builders.h"

namespace sp::test {
namespace {

Built buildFused(const Scene& s, Precision p, int threads, bool fused) {
  CpuOptions o;
  o.fusedPasses = fused;
  return build(s, p, threads, o);
}

const char* schemeName(Integrator i) {
  return i == Integrator::Euler ? "euler" : i == Integrator::SymplecticEuler ? "symplectic-euler" : "velocity-verlet";
}

void expectSameState(Backend& a, Backend& b, const std::string& what) {
  EXPECT_EQ(a.stats().removedGrains, b.stats().removedGrains) << what;
  EXPECT_EQ(a.stats().contactsPerStep, b.stats().contactsPerStep) << what;
  EXPECT_EQ(a.diagnostic().failed, b.diagnostic().failed) << what;
  const Snapshot x = a.snapshot(), y = b.snapshot();
  ASSERT_EQ(x.grainId, y.grainId) << what;
  EXPECT_EQ(x.grainRegion, y.grainRegion) << what;
  int differing = differingGrainComponents(x, y);
  for (size_t i = 0; i < x.sphereForceN.size(); ++i)
    for (int c = 0; c < 3; ++c) differing += x.sphereForceN[i][c] != y.sphereForceN[i][c];
  EXPECT_EQ(differing, 0) << what << ": components that differ from the stages one by one";
}

// The default funnel pour, 300 tetrahedra through the gate (open at 20 ms)
// onto the floor (regions change from funnel to stream to pile), in a
// domain box cut 0.5 mm past the axis in x, so that the grains beyond leave
// it, from the funnel at once and from the stream as they fall (the escape
// test).
TEST(FusedPasses, GiveTheStagesResultsBitForBit) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 150}, Layer{"b", {0, 0, 1}, 150}};
  s.integration.policy = TimeStepPolicy::Warn;
  s.contact.tangential = TangentialModel::Mindlin;
  s.contact.rolling = RollingModel::Epsd;
  s.domain.maxM.x = 0.5e-3;
  constexpr int kSteps = 9000;  // 90 ms: the first grains are on the floor
  int compared = 0;
  for (Integrator scheme : {Integrator::Euler, Integrator::SymplecticEuler, Integrator::VelocityVerlet}) {
    s.integration.scheme = scheme;
    for (Precision p : {Precision::Double, Precision::Float}) {
      Built reference = buildFused(s, p, 1, false);
      reference.backend->step(kSteps);
      const Snapshot r = reference.backend->snapshot();
      int pile = 0;
      for (int region : r.grainRegion) pile += region == 2 ? 1 : 0;
      for (int threads : {1, 2}) {
        Built fused = buildFused(s, p, threads, true);
        fused.backend->step(kSteps);
        expectSameState(*reference.backend, *fused.backend,
                        std::string(schemeName(scheme)) + ", " + fused.backend->name() + ", " + std::to_string(threads) + " thread(s)");
        ++compared;
      }
      EXPECT_FALSE(reference.backend->diagnostic().failed) << schemeName(scheme) << ": " << reference.backend->diagnostic().message();
      // (the run did reach the pile, grains left the box, and the lists
      // were rebuilt as the grains moved: a reduction that lost the stale
      // test kept the first lists, and the pour blew up)
      EXPECT_GT(pile, 0) << schemeName(scheme);
      EXPECT_GT(reference.backend->stats().removedGrains, 0) << schemeName(scheme);
      EXPECT_GT(reference.backend->stats().neighbourListBuilds, 10) << schemeName(scheme);
    }
  }
  EXPECT_EQ(compared, 12);
}

}  // namespace
}  // namespace sp::test
