// Contacts that remember on the GPU: every tangential and rolling
// sub-model against the CPU float backend on small deterministic cases
// (oblique impacts with spin, a sphere that slides then rolls, two clumps
// colliding, a settling heap), the history carried through the GPU's
// renumbering (a clump on a slope must not creep), the slot overflow
// warning, and the cost of the history on the small funnel.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "gpu_scenes.h"
#include "tests/solver/resting_pile.h"

namespace sp::gputest {
namespace {

constexpr double kR = 125e-6;

const char* tangentialName(TangentialModel m) {
  switch (m) {
    case TangentialModel::Mindlin: return "mindlin";
    case TangentialModel::LinearSpring: return "linear-spring";
    case TangentialModel::RegularisedCoulomb: return "regularised-coulomb";
    case TangentialModel::None: return "none";
  }
  return "?";
}
const char* rollingName(RollingModel m) {
  return m == RollingModel::Epsd ? "epsd" : m == RollingModel::ConstantTorque ? "constant-torque" : "none";
}

Scene frictionalScene(TangentialModel tangential, RollingModel rolling, double mu, double e) {
  Scene s = explicitScene(e);
  s.contact.tangential = tangential;
  s.contact.rolling = rolling;
  for (PairProperties* p : {&s.grainGrain, &s.grainFloor, &s.grainFunnel}) {
    p->frictionCoefficient = mu;
    p->rollingFriction = 0.1;
  }
  return s;
}

// Worst differences between two states of the same grains (matched by id):
// centres in sphere radii, velocities and spins relative to given scales.
struct Gap {
  double position = 0, velocity = 0, spin = 0;
  double worst() const { return std::max({position, velocity, spin}); }
};
Gap gapBetween(const Snapshot& c, const Snapshot& g, double speedScale, double spinScale) {
  Gap gap;
  EXPECT_EQ(c.grainId.size(), g.grainId.size());
  std::map<int, size_t> where;
  for (size_t k = 0; k < g.grainId.size(); ++k) where[g.grainId[k]] = k;
  for (size_t k = 0; k < c.grainId.size(); ++k) {
    const auto it = where.find(c.grainId[k]);
    if (it == where.end()) {
      ADD_FAILURE() << "grain " << c.grainId[k] << " missing on the GPU";
      gap.position = INFINITY;
      return gap;
    }
    const size_t j = it->second;
    gap.position = std::max(gap.position, length(c.grainPositionM[k] - g.grainPositionM[j]) / kR);
    gap.velocity = std::max(gap.velocity, length(c.grainVelocityMps[k] - g.grainVelocityMps[j]) / speedScale);
    gap.spin = std::max(gap.spin, length(c.grainAngularVelocityRadps[k] - g.grainAngularVelocityRadps[j]) / spinScale);
  }
  return gap;
}

// Runs both backends `chunks` x `stepsPerChunk` steps and returns the worst
// gap over the checkpoints.
Gap runBoth(Pair& p, int chunks, int stepsPerChunk, double speedScale, double spinScale) {
  Gap worst;
  for (int c = 0; c < chunks; ++c) {
    p.cpu->step(stepsPerChunk);
    p.gpu->step(stepsPerChunk);
    const Gap g = gapBetween(p.cpu->snapshot(), p.gpu->snapshot(), speedScale, spinScale);
    worst.position = std::max(worst.position, g.position);
    worst.velocity = std::max(worst.velocity, g.velocity);
    worst.spin = std::max(worst.spin, g.spin);
  }
  EXPECT_FALSE(p.cpu->diagnostic().failed) << p.cpu->diagnostic().message();
  EXPECT_FALSE(p.gpu->diagnostic().failed) << p.gpu->diagnostic().message();
  return worst;
}

const TangentialModel kTangentials[] = {TangentialModel::Mindlin, TangentialModel::LinearSpring,
                                        TangentialModel::RegularisedCoulomb};
const RollingModel kRollings[] = {RollingModel::None, RollingModel::ConstantTorque, RollingModel::Epsd};

// A spinning sphere hits the floor obliquely (35 deg from the normal, back
// spin): sticking and sliding within one impact, a spring loaded and
// unloaded, the rolling couple while in contact. Every sub-model pair.
TEST(GpuContactHistory, ObliqueSpinningImpactOnFloorMatchesCpuForEverySubModel) {
  SP_REQUIRE_EGL_DISPLAY();
  const double v = 0.5, th = 35.0 * M_PI / 180.0, spin = 2000.0;
  for (TangentialModel tm : kTangentials)
    for (RollingModel rm : kRollings) {
      Scene s = frictionalScene(tm, rm, 0.3, 0.5);
      s.integration.timeStepS = 2e-8;
      s.grains = {sphereAt({0, 0, kR + 1e-7}, {v * std::sin(th), 0, -v * std::cos(th)}, {0, -spin, 0})};
      Pair p = buildPair(s);
      ASSERT_TRUE(p.gpu);
      // 1,600 steps of 20 ns: the impact (about 1,000 steps) and the flight after.
      const Gap gap = runBoth(p, 8, 200, v, spin);
      const Snapshot c = p.cpu->snapshot();
      std::printf("[ gpu history ] impact %-19s %-15s: v_x' %.6f omega_y' %.2f; gpu-cpu: position %.2g R, velocity %.2g, spin %.2g\n",
                  tangentialName(tm), rollingName(rm), c.grainVelocityMps[0].x, c.grainAngularVelocityRadps[0].y, gap.position,
                  gap.velocity, gap.spin);
      EXPECT_GT(c.grainVelocityMps[0].z, 0.0) << "the sphere should have rebounded";
      EXPECT_LT(gap.worst(), 1e-5) << tangentialName(tm) << " / " << rollingName(rm);
    }
}

// A sphere pushed along the floor without spin under gravity: it slides,
// friction spins it up until the contact point sticks (~0.8 ms), then it
// rolls, slowed by the rolling resistance. 2,000 steps of 1 us: the springs
// and the epsd rolling spring carry history over thousands of steps.
TEST(GpuContactHistory, SlideThenRollOnFloorMatchesCpuForEverySubModel) {
  SP_REQUIRE_EGL_DISPLAY();
  const double v0 = 0.008;
  for (TangentialModel tm : kTangentials)
    for (RollingModel rm : kRollings) {
      Scene s = frictionalScene(tm, rm, 0.3, 0.3);
      s.gravityMps2 = {0, 0, -9.81};
      s.integration.timeStepS = 1e-6;
      const double grainMass = 2650 * 4.0 / 3.0 * M_PI * kR * kR * kR;
      s.grainFloor.tangentialViscosityNsPerM = 0.5 * (2.0 / 7.0) * grainMass / s.integration.timeStepS;
      s.grains = {sphereAt({0, 0, kR * 0.9995}, {v0, 0, 0})};
      Pair p = buildPair(s);
      ASSERT_TRUE(p.gpu);
      const Gap gap = runBoth(p, 4, 500, v0, v0 / kR);
      const Snapshot c = p.cpu->snapshot();
      const double slip = c.grainVelocityMps[0].x - c.grainAngularVelocityRadps[0].y * kR;
      std::printf("[ gpu history ] slide-roll %-19s %-15s: v %.6f m/s, slip %.2g m/s; gpu-cpu: position %.2g R, velocity %.2g, spin %.2g\n",
                  tangentialName(tm), rollingName(rm), c.grainVelocityMps[0].x, slip, gap.position, gap.velocity, gap.spin);
      EXPECT_LT(c.grainVelocityMps[0].x, v0) << "friction should have slowed the sphere";
      EXPECT_LT(gap.worst(), 1e-5) << tangentialName(tm) << " / " << rollingName(rm);
    }
}

// The x separation of two clumps (grains 0 and 1 of s, kept at their y and
// z and orientation) at which their closest children are `gap` apart.
double separationForGap(const Scene& s, double gap) {
  const FillResult fill = buildInitialGrains(s);
  const ResolvedModel m = resolveModel(s, fill.grains);
  const Snapshot snap = makeCpuBackend(s, fill.grains, m, Precision::Double, 1)->snapshot();
  const double x0 = snap.grainPositionM[1].x - snap.grainPositionM[0].x;
  for (double sep = x0; sep > 0; sep -= 0.005 * kR) {
    double closest = INFINITY;
    for (size_t i = 0; i < snap.spherePositionM.size(); ++i)
      for (size_t j = 0; j < snap.spherePositionM.size(); ++j)
        if (snap.sphereGrain[i] == 0 && snap.sphereGrain[j] == 1) {
          const Vec3d d = snap.spherePositionM[j] - snap.spherePositionM[i] - Vec3d{x0 - sep, 0, 0};
          closest = std::min(closest, length(d) - 2 * kR);
        }
    if (closest < gap) return sep;
  }
  ADD_FAILURE() << "no separation found";
  return x0;
}

// Two spinning tetrahedral clumps collide off-centre: several child pairs in
// contact at once, the grain-grain path in the CPU's pair orientation, each
// pair's history kept by both spheres.
TEST(GpuContactHistory, TwoClumpsCollidingMatchCpu) {
  SP_REQUIRE_EGL_DISPLAY();
  const struct {
    TangentialModel tm;
    RollingModel rm;
  } cases[] = {{TangentialModel::Mindlin, RollingModel::Epsd},
               {TangentialModel::LinearSpring, RollingModel::ConstantTorque},
               {TangentialModel::Mindlin, RollingModel::None},
               {TangentialModel::RegularisedCoulomb, RollingModel::Epsd}};
  const double v = 0.4;
  for (const auto& k : cases) {
    Scene s = frictionalScene(k.tm, k.rm, 0.4, 0.5);
    s.integration.timeStepS = 2e-8;
    ExplicitGrain a = sphereAt({-3 * kR, 0.3 * kR, 0.5}, {0.5 * v, 0, 0}, {300, 0, 900});
    ExplicitGrain b = sphereAt({3 * kR, -0.3 * kR, 0.5}, {-0.5 * v, 0, 0}, {0, -500, 0});
    a.shape = b.shape = GrainShapeKind::Tetrahedron;
    a.orientation = normalize(Vec4d{0.3, -0.2, 0.1, 0.9});
    b.orientation = normalize(Vec4d{-0.1, 0.4, 0.2, 0.8});
    s.grains = {a, b};
    // Bring them to 0.15 R apart (closest children), so they meet after ~2,300 steps.
    const double separation = separationForGap(s, 0.15 * kR);
    s.grains[0].positionM.x = -0.5 * separation;
    s.grains[1].positionM.x = 0.5 * separation;
    Pair p = buildPair(s);
    ASSERT_TRUE(p.gpu);
    const Gap gap = runBoth(p, 20, 200, v, 1000.0);
    const Snapshot c = p.cpu->snapshot();
    std::printf("[ gpu history ] two clumps %-19s %-15s: %.1f contacts/step, v0 %.4f v1 %.4f; gpu-cpu: position %.2g R, velocity %.2g, spin %.2g\n",
                tangentialName(k.tm), rollingName(k.rm), p.gpu->stats().contactsPerStep, c.grainVelocityMps[0].x,
                c.grainVelocityMps[1].x, gap.position, gap.velocity, gap.spin);
    EXPECT_GT(p.gpu->stats().contactsPerStep, 0.0);
    EXPECT_LT(c.grainVelocityMps[0].x, 0.5 * v) << "the clumps should have met";
    EXPECT_LT(gap.worst(), 1e-4) << tangentialName(k.tm) << " / " << rollingName(k.rm);
  }
}

// A small heap: 48 tetrahedral clumps dropped on the floor and settling,
// mindlin + epsd at the default sand's parameters (E = 1 MPa, 10 us). The
// first 1,000 steps (the bottom layer lands) are compared grain by grain;
// the settled heap (60 ms; a chaotic settling, so CPU and GPU end in
// different but equivalent heaps) by its potential energy and its rest.
TEST(GpuContactHistory, SettlingHeapWithMindlinAndEpsdMatchesCpu) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = test::floorPileScene(0.5, DampingSource::Restitution);
  s.contact.tangential = TangentialModel::Mindlin;
  s.contact.rolling = RollingModel::Epsd;
  test::dropLattice(s, 48, 4);
  Pair p = buildPair(s);
  ASSERT_TRUE(p.gpu);
  const Gap early = runBoth(p, 10, 100, 0.1, 100.0);
  std::printf("[ gpu history ] heap, first 1000 steps: gpu-cpu position %.2g R, velocity %.2g (of 0.1 m/s), spin %.2g (of 100 rad/s)\n",
              early.position, early.velocity, early.spin);
  EXPECT_LT(early.position, 1e-3);
  EXPECT_LT(early.velocity, 1e-3);
  EXPECT_LT(early.spin, 1e-2);
  p.cpu->step(5000);
  p.gpu->step(5000);
  const EnergySample ec = p.cpu->sample(), eg = p.gpu->sample();
  const double kc = test::kineticTotal(ec), kg = test::kineticTotal(eg);
  // Potential energy measured from the floor's contact height, where a heap's differ.
  const double restingPotential = 48 * p.grains[0].clump.massKg * 9.81 * kR;
  const double dPot = std::abs(eg.potentialJ - ec.potentialJ) / (ec.potentialJ - restingPotential);
  std::printf("[ gpu history ] heap at 60 ms: potential cpu %.6g gpu %.6g J (rel above floor %.2g), kinetic cpu %.3g gpu %.3g J, "
              "pile grains %d / %d, max overlap %.3g / %.3g\n",
              ec.potentialJ, eg.potentialJ, dPot, kc, kg, ec.grainsPerRegion[kRegionPile], eg.grainsPerRegion[kRegionPile],
              p.cpu->stats().maxOverlapRatio, p.gpu->stats().maxOverlapRatio);
  EXPECT_LT(dPot, 0.03);
  // Settling, not settled: what is left moving is a few percent of the
  // heap's potential energy on both, within a factor of 3 of each other.
  EXPECT_LT(kg, 0.1 * (ec.potentialJ - restingPotential)) << "the GPU heap should be coming to rest";
  EXPECT_LT(kg, 3 * kc);
  EXPECT_GT(kg, kc / 3);
  EXPECT_EQ(eg.grainsPerRegion[kRegionPile], ec.grainsPerRegion[kRegionPile]);
  EXPECT_NEAR(p.gpu->stats().maxOverlapRatio, p.cpu->stats().maxOverlapRatio, 0.1 * p.cpu->stats().maxOverlapRatio);
  EXPECT_FALSE(p.gpu->diagnostic().failed) << p.gpu->diagnostic().message();
}

// A face-down tetrahedral clump on a 20 degree slope (gravity tilted,
// mu = 0.5: below the friction angle), beside three spheres that fall and
// land on the floor: each landing changes the grid order, and at the next
// renumbering (every 200 steps) the clump's spheres move, slots and all.
// After 10 ms of settling the clump is watched for 4,000 steps (20
// renumberings); a spring lost in one lets it slip by F/k_t (about 5e-5 R)
// each time. (In float, CPU and GPU alike, the resting clump still drifts
// by about 1.5e-5 R per 2 ms; in double by 2e-9 R: docs/gpu.md.)
struct SlopeCreep {
  double early = 0, late = 0;  // clump displacement in the two halves of the watch [m]
  bool renumbered = false;     // the clump's index changed
};
// Grain 0 (the clump) wherever the renumbering has put it.
Vec3d clumpAt(const Snapshot& snap, size_t* index = nullptr) {
  for (size_t i = 0; i < snap.grainId.size(); ++i)
    if (snap.grainId[i] == 0) {
      if (index) *index = i;
      return snap.grainPositionM[i];
    }
  return Vec3d{1e9, 0, 0};
}

SlopeCreep slopeCreep(Backend& b) {
  SlopeCreep c;
  b.step(10000 - b.stepCount());  // settle
  size_t i0 = 0, i1 = 0;
  const Vec3d p0 = clumpAt(b.snapshot(), &i0);
  b.step(2000);
  const Vec3d p1 = clumpAt(b.snapshot(), &i1);
  b.step(2000);
  const Vec3d p2 = clumpAt(b.snapshot());
  c.early = length(p1 - p0);
  c.late = length(p2 - p1);
  c.renumbered = i1 > i0;
  EXPECT_FALSE(b.diagnostic().failed) << b.diagnostic().message();
  return c;
}

Scene slopeScene(TangentialModel model) {
  Scene s = frictionalScene(model, RollingModel::None, 0.5, 0.3);
  const double a = 20.0 * M_PI / 180.0;
  s.gravityMps2 = {9.81 * std::sin(a), 0, -9.81 * std::cos(a)};
  s.shape.childDistanceSpread = 0.0;
  s.integration.timeStepS = 1e-6;
  const double grainMass = 4 * 2650 * 4.0 / 3.0 * M_PI * std::pow(kR, 3);
  s.grainFloor.tangentialViscosityNsPerM = 0.5 * (2.0 / 7.0) * grainMass / s.integration.timeStepS;
  ExplicitGrain g = test::faceDownTetrahedron(s.shape);
  s.grains = {g};
  s.domain.minM = {-0.01, -0.01, -0.01};
  s.domain.maxM = {0.01, 0.01, 0.01};
  // Three spheres fall beside it (a row of higher cells: they sort after
  // the clump) and land at about 5, 9 and 12 ms (the floor's row, a lower y:
  // they sort before it): three renumberings move the resting clump's
  // spheres, springs loaded, the last one in the watch window.
  const double drop[3] = {0.25e-3, 0.5e-3, 0.8e-3};
  for (int i = 0; i < 3; ++i) s.grains.push_back(sphereAt({-1e-3 + 1e-3 * i, -2e-3, drop[i]}));
  return s;
}

TEST(GpuContactHistory, HistorySurvivesGpuRenumberingClumpOnSlopeDoesNotCreep) {
  SP_REQUIRE_EGL_DISPLAY();
  const Scene mindlin = slopeScene(TangentialModel::Mindlin);
  Pair p = buildPair(mindlin);
  ASSERT_TRUE(p.gpu);
  // The first 1,000 steps (the clump lands and loads its springs), grain by grain.
  const Gap landing = runBoth(p, 5, 200, 0.01, 10.0);
  EXPECT_LT(landing.position, 1e-5);
  EXPECT_LT(landing.velocity, 1e-4);
  const SlopeCreep gpu = slopeCreep(*p.gpu), cpu = slopeCreep(*p.cpu);
  Pair paper = buildPair(slopeScene(TangentialModel::RegularisedCoulomb), false);
  ASSERT_TRUE(paper.gpu);
  const SlopeCreep creeps = slopeCreep(*paper.gpu);
  const double apart = length(clumpAt(p.gpu->snapshot()) - clumpAt(p.cpu->snapshot()));
  std::printf("[ gpu history ] clump on a 20 deg slope: first 1000 steps gpu-cpu %.2g R, %.2g of 1 cm/s; 2 x 2 ms after 10 ms: gpu-cpu %.3g R; mindlin gpu %.3g / %.3g R, cpu %.3g / %.3g R; "
              "regularised-coulomb gpu %.3g / %.3g R; renumbered %d\n",
              landing.position, landing.velocity, apart / kR, gpu.early / kR, gpu.late / kR, cpu.early / kR, cpu.late / kR, creeps.early / kR, creeps.late / kR, int(gpu.renumbered));
  EXPECT_TRUE(gpu.renumbered) << "a landing sphere should have moved the clump in the grain order during the watch";
  EXPECT_LT(gpu.late, 5e-5 * kR);
  EXPECT_LT(apart, 2e-5 * kR) << "GPU and CPU float should hold the clump at the same place";
  EXPECT_GT(creeps.late, 4 * gpu.late) << "the law without a spring creeps: this test can tell";
}

// More grain-grain contacts on one sphere than it has slots: 20 spheres
// pressed around one. The extra contacts are counted and reported (a
// warning on stderr), nothing is written out of bounds, the run goes on.
TEST(GpuContactHistory, SlotOverflowIsCountedAndReported) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene s = frictionalScene(TangentialModel::Mindlin, RollingModel::None, 0.5, 0.5);
  s.integration.timeStepS = 1e-8;
  s.grains = {sphereAt({0, 0, 0.5})};
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const int around = 20;
  for (int i = 0; i < around; ++i) {  // a Fibonacci sphere of centres at 1.6 R
    const double z = 1.0 - 2.0 * (i + 0.5) / around, r = std::sqrt(1.0 - z * z);
    s.grains.push_back(sphereAt(Vec3d{r * std::cos(golden * i), r * std::sin(golden * i), z} * (1.6 * kR) + Vec3d{0, 0, 0.5}));
  }
  Pair p = buildPair(s, false);
  ASSERT_TRUE(p.gpu);
  testing::internal::CaptureStderr();
  p.gpu->step(3);
  const RunStats st = p.gpu->stats();
  const std::string err = testing::internal::GetCapturedStderr();
  std::printf("[ gpu history ] %d spheres around one: %.1f contacts per step; stderr: %s", around, st.contactsPerStep, err.c_str());
  EXPECT_NE(err.find("no free history slot"), std::string::npos) << err;
  EXPECT_GT(st.contactSlotOverflows, 0) << "the overflow count reaches RunStats (and run.json)";
  EXPECT_FALSE(p.gpu->diagnostic().failed) << p.gpu->diagnostic().message();
  const Snapshot snap = p.gpu->snapshot();
  EXPECT_TRUE(test::finiteSnapshot(snap));
}

// The cost of the history on the GPU: a block of 800 spheres resting on the
// floor on a cubic lattice at 0.9999 d (up to 6 contacts each from the first step,
// as in a settled pile), mindlin + epsd against the paper's regularised
// Coulomb law, the same steps, alternated so that a busy machine slows both
// alike.
TEST(GpuContactHistory, HistoryCostOnARestingBlock) {
  SP_REQUIRE_EGL_DISPLAY();
  Scene paper = explicitScene(0.5);
  paper.contact.tangential = TangentialModel::RegularisedCoulomb;
  paper.gravityMps2 = {0, 0, -9.81};
  paper.integration.timeStepS = 1e-6;
  const double pitch = 0.9999 * 2 * kR;
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 10; ++i) paper.grains.push_back(sphereAt({i * pitch, j * pitch, kR * 0.999 + k * pitch}));
  Scene mindlin = paper;
  mindlin.contact.tangential = TangentialModel::Mindlin;
  mindlin.contact.rolling = RollingModel::Epsd;
  Pair a = buildPair(paper, false), b = buildPair(mindlin, false);
  ASSERT_TRUE(a.gpu);
  ASSERT_TRUE(b.gpu);
  double ta = 0, tb = 0;
  const auto timed = [](Backend& backend, int steps) {
    const auto t0 = std::chrono::steady_clock::now();
    backend.step(steps);
    backend.stepCount();  // waits for the watch block: the steps have run
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const int chunks = 4, steps = 100;
  for (int k = 0; k < chunks; ++k) {
    ta += timed(*a.gpu, steps);
    tb += timed(*b.gpu, steps);
  }
  const double perStep = 1e3 / (chunks * steps);
  std::printf("[ gpu history ] resting block of 800 spheres, %d steps on %s: regularised-coulomb %.2f ms/step (%.0f contacts/step), "
              "mindlin + epsd %.2f ms/step (%.0f contacts/step), ratio %.2f\n",
              chunks * steps, a.gpu->device().c_str(), ta * perStep, a.gpu->stats().contactsPerStep, tb * perStep,
              b.gpu->stats().contactsPerStep, tb / ta);
  EXPECT_GT(b.gpu->stats().contactsPerStep, 3000.0);
  EXPECT_FALSE(b.gpu->diagnostic().failed) << b.gpu->diagnostic().message();
  // Measured on llvmpipe: 1.7-1.9 (docs/gpu.md); 3 catches a path gone wrong, not noise.
  EXPECT_LT(tb / ta, 3.0) << "the history should cost less than two more steps";
}

}  // namespace
}  // namespace sp::gputest
