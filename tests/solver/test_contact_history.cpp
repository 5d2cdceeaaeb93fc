// Contacts that remember: the tangential springs (mindlin,
// linear-spring), rolling resistance (constant-torque, epsd) and the
// per-contact history, against exact answers: restitution over e_n and
// oblique impacts (Chung & Ooi 2011 tests 2 and 3; the sliding regime in
// closed form, the sticking regime against an independent integration of the
// same contact ODE), rolling deceleration 5/7 mu_r g, static friction without
// creep, history carried through Verlet rebuilds, renumbering and removals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "scene_builders.h"
#include "solver/contact_law.h"

namespace sp::test {
namespace {

constexpr double kR = 125e-6;

Scene frictionalScene(TangentialModel tangential, double mu, double e) {
  Scene s = explicitScene(e);
  s.contact.tangential = tangential;
  s.grainFloor.frictionCoefficient = mu;
  s.grainGrain.frictionCoefficient = mu;
  s.grainFunnel.frictionCoefficient = mu;
  s.grainFloor.tangentialDampingRatio = 0.0;  // the theory is for an elastic tangential spring
  s.grainGrain.tangentialDampingRatio = 0.0;
  return s;
}

struct Rebound {
  double normalRestitution = 0;   // v_n' / v_n (rebound over impact normal speed)
  double tangentialVelocity = 0;  // centre, after
  double contactPointVelocity = 0;  // tangential velocity of the contact point after (v_t - omega R)
  double spin = 0;                // omega_y after
};

// A sphere hits the floor at speed v and incident angle theta from the normal.
Rebound obliqueImpact(Scene s, double v, double thetaDeg, double dt) {
  const double th = thetaDeg * M_PI / 180.0;
  const double vn = v * std::cos(th), vt = v * std::sin(th);
  s.integration.timeStepS = dt;
  s.grains = {sphereAt({0, 0, kR + 1e-7}, {vt, 0, -vn})};
  Built b = build(s);
  bool touched = false;
  for (int i = 0; i < 2000000; ++i) {
    b.backend->step(1);
    const Snapshot snap = b.backend->snapshot();
    const double z = snap.spherePositionM[0].z;
    if (z < kR) touched = true;
    if (touched && z > kR + 1e-9) {
      Rebound r;
      const Vec3d vel = snap.grainVelocityMps[0], w = snap.grainAngularVelocityRadps[0];
      r.normalRestitution = vel.z / vn;  // e_n
      r.tangentialVelocity = vel.x;
      r.spin = w.y;
      r.contactPointVelocity = vel.x - w.y * kR;  // v + omega x (-R z): x part = v_x - omega_y R
      return r;
    }
  }
  ADD_FAILURE() << "the sphere never left the floor";
  return {};
}

// The same impact integrated independently: the Hertz normal ODE and the
// Mindlin no-slip spring of the contact point (k_t = 8 G* sqrt(R delta)),
// capped at mu f_n, for a rigid sphere (I = 2/5 m R^2), by RK4 at a tiny
// step. No damping: the e_n = 1 case of Chung & Ooi's test 3.
Rebound mindlinReference(const Scene& s, double v, double thetaDeg) {
  const double th = thetaDeg * M_PI / 180.0;
  const Material& a = s.grainMaterial;
  const Material& b = s.floorMaterial;
  const double estar = 1.0 / ((1 - a.poissonRatio * a.poissonRatio) / a.youngsModulusPa + (1 - b.poissonRatio * b.poissonRatio) / b.youngsModulusPa);
  const double gstar = 1.0 / (2 * (2 - a.poissonRatio) * (1 + a.poissonRatio) / a.youngsModulusPa +
                              2 * (2 - b.poissonRatio) * (1 + b.poissonRatio) / b.youngsModulusPa);
  const double m = a.densityKgPerM3 * 4.0 / 3.0 * M_PI * kR * kR * kR, I = 0.4 * m * kR * kR;
  const double kn = 4.0 / 3.0 * estar * std::sqrt(kR), kt0 = 8.0 * gstar * std::sqrt(kR);
  const double mu = s.grainFloor.frictionCoefficient;
  // State: overlap d, its rate dd, centre tangential velocity u, spin w,
  // spring zeta. Contact point slip V = -(u - w R) (the floor relative to the sphere).
  double d = 0, dd = v * std::cos(th), u = v * std::sin(th), w = 0, zeta = 0;
  const double h = 1e-10;
  for (int i = 0; i < 100000000; ++i) {
    // One step: normal by RK4 (it does not depend on the tangential part),
    // tangential by the same increments the spring takes (first order but
    // at a step 100x below the solver's).
    const auto fn = [&](double x) { return x > 0 ? kn * std::pow(x, 1.5) : 0.0; };
    const double k1 = dd, l1 = -fn(d) / m;
    const double k2 = dd + 0.5 * h * l1, l2 = -fn(d + 0.5 * h * k1) / m;
    const double k3 = dd + 0.5 * h * l2, l3 = -fn(d + 0.5 * h * k2) / m;
    const double k4 = dd + h * l3, l4 = -fn(d + h * k3) / m;
    const double dMid = d + 0.5 * h * dd;
    d += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    dd += h / 6 * (l1 + 2 * l2 + 2 * l3 + l4);
    // The contact point sits mid-overlap (design.md), so the lever is
    // R - delta/2: it sets the effective tangential mass, and with it the
    // phase of the tangential oscillation that decides the rebound.
    const double lever = kR - 0.5 * std::max(dMid, 0.0);
    const double slip = -(u - w * lever);
    const double kt = kt0 * std::sqrt(std::max(dMid, 0.0));
    zeta += slip * h;
    double F = kt * zeta;  // on the sphere, along x
    const double cap = mu * fn(dMid);
    if (std::abs(F) > cap) {
      F = std::copysign(cap, F);
      zeta = kt > 0 ? F / kt : 0.0;
    }
    u += F / m * h;
    w += -F * lever / I * h;  // torque (-lever z) x (F x) = -lever F y
    if (d < 0 && i > 10) break;
  }
  Rebound r;
  r.tangentialVelocity = u;
  r.spin = w;
  r.contactPointVelocity = u - w * kR;  // after separation the lever is R again
  r.normalRestitution = -dd / (v * std::cos(th));  // dd is the overlap rate: negative on rebound
  return r;
}

TEST(ContactHistory, SphereWallRestitutionOverRangeWithMindlin) {
  // Chung & Ooi test 2: the normal rebound is the requested e_n whatever
  // the tangential model (normal impact: the spring stays unloaded).
  for (double e : {0.1, 0.3, 0.5, 0.7, 0.9, 1.0}) {
    Scene s = frictionalScene(TangentialModel::Mindlin, 0.3, e);
    const Rebound r = obliqueImpact(s, 0.5, 0.0, 2e-8);
    std::printf("[ restitution ] e_n %.2f -> %.4f\n", e, r.normalRestitution);
    EXPECT_NEAR(r.normalRestitution, e, 0.01 * e + 1e-3);
    EXPECT_NEAR(r.tangentialVelocity, 0.0, 1e-9);
  }
}

TEST(ContactHistory, ObliqueImpactSlidingRegimeMatchesCoulombImpulse) {
  // Chung & Ooi test 3, sliding throughout (large incident angles): the
  // tangential impulse is mu (1 + e) m v_n, so v_t' = v_t - mu (1 + e) v_n and
  // omega' R = 5/2 mu (1 + e) v_n, for any tangential spring.
  const double mu = 0.1, v = 0.5;
  for (TangentialModel model : {TangentialModel::Mindlin, TangentialModel::LinearSpring}) {
    for (double theta : {50.0, 65.0, 80.0}) {
      const Scene s = frictionalScene(model, mu, 1.0);
      const Rebound r = obliqueImpact(s, v, theta, 2e-8);
      const double th = theta * M_PI / 180.0, vn = v * std::cos(th), vt = v * std::sin(th);
      const double e = r.normalRestitution;
      const double vtExpected = vt - mu * (1 + e) * vn, spinExpected = 2.5 * mu * (1 + e) * vn / kR;
      std::printf("[ oblique sliding ] %s %.0f deg: v_t' %.6f (theory %.6f), omega' %.2f (theory %.2f)\n",
                  model == TangentialModel::Mindlin ? "mindlin" : "linear-spring", theta, r.tangentialVelocity, vtExpected,
                  r.spin, spinExpected);
      EXPECT_NEAR(r.tangentialVelocity, vtExpected, 0.002 * vt);
      // The contact point sits mid-overlap, so the lever is R - delta/2 (peak
      // delta/R is 3 % here): the spin is up to 2 % below the rigid-sphere value.
      EXPECT_NEAR(r.spin, spinExpected, 0.025 * spinExpected);
      EXPECT_LT(r.spin, spinExpected);
    }
  }
}

TEST(ContactHistory, ObliqueImpactStickingRegimeMatchesMindlinTheory) {
  // Small incident angles: the contact sticks for part of the impact and
  // the tangential spring oscillates; the contact point's recoil velocity
  // even reverses (Maw, Barnes & Beer 1976; Thornton 1997). The reference is
  // an independent integration of the same Hertz-Mindlin contact ODE.
  const double mu = 0.3, v = 0.5;
  bool reversed = false;
  for (double theta : {2.0, 5.0, 10.0, 20.0, 30.0}) {
    const Scene s = frictionalScene(TangentialModel::Mindlin, mu, 1.0);
    const Rebound r = obliqueImpact(s, v, theta, 2e-8);
    const Rebound ref = mindlinReference(s, v, theta);
    const double vt = v * std::sin(theta * M_PI / 180.0);
    // Normalised as Maw et al. and Thornton plot them: recoil of the contact
    // point and spin R over the incident tangential speed.
    std::printf("[ oblique sticking ] %.0f deg: contact-point recoil %.5f (reference %.5f), omega R / v_t %.5f (%.5f)\n", theta,
                r.contactPointVelocity / vt, ref.contactPointVelocity / vt, r.spin * kR / vt, ref.spin * kR / vt);
    EXPECT_NEAR(r.contactPointVelocity / vt, ref.contactPointVelocity / vt, 0.01);
    EXPECT_NEAR(r.spin * kR / vt, ref.spin * kR / vt, 0.01);
    if (ref.contactPointVelocity < 0) reversed = true;
  }
  EXPECT_TRUE(reversed) << "the no-slip Mindlin contact should reverse the contact point at small angles";
}

// A sphere resting on the floor, rolling at v0 without slip.
double rollingDeceleration(RollingModel model, double muR) {
  Scene s = frictionalScene(TangentialModel::Mindlin, 0.5, 0.3);
  s.gravityMps2 = {0, 0, -9.81};
  s.contact.rolling = model;
  s.grainFloor.rollingFriction = muR;
  s.grainFloor.tangentialDampingRatio = 1.0;
  s.integration.timeStepS = 1e-6;
  const double v0 = 0.05;
  s.grains = {sphereAt({0, 0, kR * 0.9995}, {v0, 0, 0}, {0, v0 / kR, 0})};
  Built b = build(s);
  b.backend->step(2000);  // the overlap settles
  const Snapshot s0 = b.backend->snapshot();
  b.backend->step(10000);
  const Snapshot s1 = b.backend->snapshot();
  return -(s1.grainVelocityMps[0].x - s0.grainVelocityMps[0].x) / (s1.timeS - s0.timeS);
}

TEST(ContactHistory, ConstantTorqueRollingDeceleratesAtFiveSeventhsMuRG) {
  for (double muR : {0.05, 0.2}) {
    const double a = rollingDeceleration(RollingModel::ConstantTorque, muR);
    const double expected = 5.0 / 7.0 * muR * 9.81;
    std::printf("[ rolling ] mu_r %.2f: deceleration %.4f m/s^2 (theory %.4f)\n", muR, a, expected);
    EXPECT_NEAR(a, expected, 0.02 * expected);
  }
  EXPECT_NEAR(rollingDeceleration(RollingModel::None, 0.2), 0.0, 0.01);
}

// A face-down tetrahedral clump on a slope (gravity tilted), after settling:
// how far it moves in the next `watchS`.
struct Creep {
  double early = 0, late = 0;  // displacement in the first and the second half of the watch
};
Creep clumpCreep(TangentialModel model, double slopeDeg, double watchS, double skinRatio = 1.0, int extraGrains = 0) {
  Scene s = frictionalScene(model, 0.5, 0.3);
  const double a = slopeDeg * M_PI / 180.0;
  s.gravityMps2 = {9.81 * std::sin(a), 0, -9.81 * std::cos(a)};
  s.grainFloor.tangentialDampingRatio = 1.0;
  s.shape.childDistanceSpread = 0.0;
  s.savings.neighbourSkinRatio = skinRatio;
  s.integration.timeStepS = 1e-6;
  const double grainMass = 4 * 2650 * 4.0 / 3.0 * M_PI * std::pow(kR, 3);
  s.grainFloor.tangentialViscosityNsPerM = 0.5 * (2.0 / 7.0) * grainMass / s.integration.timeStepS;
  ExplicitGrain g = faceDownTetrahedron(s.shape);
  s.grains = {g};
  // Other grains that fly about (their list entries go stale and make the
  // lists rebuild) and leave the domain (a removal renumbers the grains).
  s.domain.minM = {-0.01, -0.01, -0.01};
  s.domain.maxM = {0.01, 0.01, 0.01};
  for (int i = 0; i < extraGrains; ++i)
    s.grains.push_back(sphereAt({4e-3 + 4e-4 * i, 2e-3, 1e-3}, {0.05 * (i + 1), 0.05 * (i % 3), 0.3}));
  Built b = build(s);
  b.backend->step(20000);  // settle 20 ms
  const Vec3d p0 = b.backend->snapshot().grainPositionM[0];
  const std::int64_t half = std::llround(0.5 * watchS / s.integration.timeStepS);
  b.backend->step(half);
  const Snapshot mid = b.backend->snapshot();
  // Grain 0 is the clump: find it by id (renumbering moves it).
  const auto clumpAt = [](const Snapshot& snap) {
    for (size_t i = 0; i < snap.grainId.size(); ++i)
      if (snap.grainId[i] == 0) return snap.grainPositionM[i];
    return Vec3d{1e9, 0, 0};
  };
  b.backend->step(half);
  const Snapshot end = b.backend->snapshot();
  Creep c;
  c.early = length(clumpAt(mid) - p0);
  c.late = length(clumpAt(end) - clumpAt(mid));
  if (extraGrains > 0) {
    EXPECT_GT(b.backend->stats().neighbourListBuilds, 20) << "the flying grains should make the lists rebuild";
    EXPECT_GT(b.backend->stats().removedGrains, 0) << "some grains should have left the domain";
  }
  EXPECT_FALSE(b.backend->diagnostic().failed) << b.backend->diagnostic().message();
  return c;
}

TEST(ContactHistory, SteadyTangentialLoadBelowCoulombDoesNotCreep) {
  // 20 deg slope, mu = 0.5 (26.6 deg): the regularised Coulomb law creeps at
  // F / k_t; a tangential spring holds the clump still.
  const Creep paper = clumpCreep(TangentialModel::RegularisedCoulomb, 20.0, 0.1);
  const Creep mindlin = clumpCreep(TangentialModel::Mindlin, 20.0, 0.1);
  const Creep linear = clumpCreep(TangentialModel::LinearSpring, 20.0, 0.1);
  std::printf("[ creep ] 2 x 50 ms: regularised-coulomb %.3g / %.3g m, mindlin %.3g / %.3g m, linear-spring %.3g / %.3g m\n",
              paper.early, paper.late, mindlin.early, mindlin.late, linear.early, linear.late);
  EXPECT_GT(paper.late, 0.003 * kR);  // the law without a spring creeps (this test can tell)
  EXPECT_LT(mindlin.late, 1e-5 * kR);
  EXPECT_LT(linear.late, 1e-5 * kR);
  // And above the friction angle the spring slips: the clump slides.
  EXPECT_GT(clumpCreep(TangentialModel::Mindlin, 35.0, 0.02).late, 5 * kR);
}

TEST(ContactHistory, HistorySurvivesRebuildsRenumberingAndRemovals) {
  // The clump on the slope while other grains fly through the domain and
  // leave it: 100 renumberings (every 200 steps), many Verlet rebuilds and
  // removals. A history lost on the way lets the clump slip each time.
  for (double skin : {1.0, 0.0}) {
    const Creep c = clumpCreep(TangentialModel::Mindlin, 20.0, 0.1, skin, 6);
    std::printf("[ carry ] skin %.1f R: clump moved %.3g m then %.3g m\n", skin, c.early, c.late);
    EXPECT_LT(c.late, 1e-5 * kR);
  }
}

TEST(ContactHistory, EpsdRollingSpringHoldsASphereOnAGentleSlope) {
  // A sphere on a slope of angle theta needs a rolling torque m g R sin(theta)
  // about its contact; epsd holds it while tan(theta) < mu_r (the cap
  // mu_r R f_n) and lets it roll beyond.
  const auto travel = [](double slopeDeg, RollingModel model) {
    Scene s = frictionalScene(TangentialModel::Mindlin, 0.5, 0.3);
    const double a = slopeDeg * M_PI / 180.0;
    s.gravityMps2 = {9.81 * std::sin(a), 0, -9.81 * std::cos(a)};
    s.contact.rolling = model;
    s.grainFloor.rollingFriction = 0.2;
    s.grainFloor.tangentialDampingRatio = 1.0;
    s.integration.timeStepS = 1e-6;
    s.grains = {sphereAt({0, 0, kR * 0.9995})};
    Built b = build(s);
    b.backend->step(20000);
    const Vec3d p0 = b.backend->snapshot().grainPositionM[0];
    b.backend->step(50000);
    return length(b.backend->snapshot().grainPositionM[0] - p0);
  };
  const double held = travel(0.5 * std::atan(0.2) * 180 / M_PI, RollingModel::Epsd);
  const double rolls = travel(2.0 * std::atan(0.2) * 180 / M_PI, RollingModel::Epsd);
  const double free = travel(0.5 * std::atan(0.2) * 180 / M_PI, RollingModel::None);
  std::printf("[ epsd ] 50 ms on the slope: held %.3g m, steep %.3g m, no rolling resistance %.3g m\n", held, rolls, free);
  EXPECT_LT(held, 1e-3 * kR);
  EXPECT_GT(rolls, 10 * kR);
  EXPECT_GT(free, 10 * kR);
}

TEST(ContactHistory, MixedMassDampingScalesWithTheReducedMass) {
  // Regression: the C++ build of the shared law once called C's int abs(int)
  // in dampingFor, so every reduced mass under 1 kg compared equal to the
  // reference and mixed-mass contacts (a sphere on a tetrahedron) got the
  // unscaled damping on the CPU.
  Law<double>::PairLaw law{};
  law.dampingCoefficient = 2.0;
  law.dampingMassExponent = 0.5;
  law.referenceReducedMass = 4e-8;
  EXPECT_DOUBLE_EQ(Law<double>::dampingFor(law, 4e-8), 2.0);
  EXPECT_NEAR(Law<double>::dampingFor(law, 1e-8), 1.0, 1e-12);
  Law<float>::PairLaw lawF{};
  lawF.dampingCoefficient = 2.0f;
  lawF.dampingMassExponent = 0.5f;
  lawF.referenceReducedMass = 4e-8f;
  EXPECT_NEAR(Law<float>::dampingFor(lawF, 1e-8f), 1.0f, 1e-5f);
}

TEST(ContactHistory, MixedMassCollisionReboundsWithTheRequestedRestitution) {
  // A single sphere hits a resting tetrahedral clump head-on: the pair's
  // reduced mass differs from the grain-grain reference (two clumps), and
  // the restitution damping must follow it (m_eff^0.5 scaling).
  Scene s = explicitScene(0.5);
  s.integration.timeStepS = 2e-8;
  s.contact.restitutionReferenceSpeedMps = 0.5;  // KK restitution depends on the speed: calibrate at this one
  s.shape.childDistanceSpread = 0.0;
  ExplicitGrain clump = sphereAt({0, 0, 0.5});
  clump.shape = GrainShapeKind::Tetrahedron;
  s.grains = {clump};
  // Where the clump's first child is (its principal frame decides): the
  // sphere comes in along the line from the clump's centre through it, so the
  // impact is central and the restitution is that of a two-body collision.
  const Vec3d child = build(s).backend->snapshot().spherePositionM[0];
  const Vec3d dir = normalize(child - clump.positionM);
  const double v = 0.5;
  s.grains = {clump, sphereAt(child + dir * (2 * kR + 1e-7), dir * (-v))};
  Built b = build(s);
  bool touched = false;
  double minGap = 1e9;
  for (int i = 0; i < 400000; ++i) {
    b.backend->step(1);
    const Snapshot snap = b.backend->snapshot();
    double gap = 1e9;
    for (size_t k = 0; k + 1 < snap.spherePositionM.size(); ++k)
      if (snap.sphereGrain[k] != snap.sphereGrain.back())
        gap = std::min(gap, length(snap.spherePositionM.back() - snap.spherePositionM[k]) - 2 * kR);
    minGap = std::min(minGap, gap);
    if (gap < 0) touched = true;
    if (touched && gap > 1e-8) break;
  }
  ASSERT_TRUE(touched) << "closest gap " << minGap;
  const Snapshot snap = b.backend->snapshot();
  // Grain-centre velocities along the line of impact; the clump also spins,
  // so compare the kinetic energy lost with a head-on restitution bound.
  int sphere = snap.grainId[0] == 1 ? 0 : 1, tetra = 1 - sphere;
  const double vs = dot(snap.grainVelocityMps[size_t(sphere)], dir);
  const double vc = dot(snap.grainVelocityMps[size_t(tetra)], dir);
  // Separation speed of the centres along the impact line over the approach
  // speed is the restitution for a central impact (the clump's centre lies on it).
  const double e = (vs - vc) / v;
  std::printf("[ mixed mass ] sphere on tetrahedron: e = %.4f (requested 0.5)\n", e);
  EXPECT_NEAR(e, 0.5, 0.03);
}

TEST(ContactHistory, ThreadCountDoesNotChangeHistoryResults) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 150}, Layer{"b", {0, 0, 1}, 150}};
  s.integration.policy = TimeStepPolicy::Warn;
  s.contact.tangential = TangentialModel::Mindlin;
  s.contact.rolling = RollingModel::Epsd;
  s.contact.damping = DampingSource::Restitution;
  for (Precision p : {Precision::Double, Precision::Float}) {
    Built one = build(s, p, 1), two = build(s, p, 2);
    one.backend->step(600);  // past three renumberings
    two.backend->step(600);
    const Snapshot a = one.backend->snapshot(), c = two.backend->snapshot();
    ASSERT_EQ(a.grainPositionM.size(), c.grainPositionM.size());
    for (size_t i = 0; i < a.grainPositionM.size(); ++i) {
      EXPECT_EQ(a.grainPositionM[i].x, c.grainPositionM[i].x) << one.backend->name();
      EXPECT_EQ(a.grainPositionM[i].z, c.grainPositionM[i].z) << one.backend->name();
      EXPECT_EQ(a.grainAngularVelocityRadps[i].y, c.grainAngularVelocityRadps[i].y) << one.backend->name();
    }
  }
}

TEST(ContactHistory, StableStepIncludesTheSprings) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 50}};
  s.contact.damping = DampingSource::Restitution;
  s.contact.tangential = TangentialModel::Mindlin;
  s.contact.rolling = RollingModel::Epsd;
  const auto grains = buildInitialGrains(s).grains;
  const ResolvedModel m = resolveModel(s, grains);
  for (int k = 0; k < kPairKinds; ++k) {
    EXPECT_GT(m.stability.tangentialStepS[k], 0.0) << pairKindName(k);
    EXPECT_GT(m.stability.rollingStepS[k], 0.0) << pairKindName(k);
    // The tangential spring (k_t ~ 0.8 k_n, mass 2/7 m) is faster than the normal contact.
    EXPECT_LT(m.stability.tangentialStepS[k], m.stability.contactDurationS[k] / s.integration.minStepsPerContact);
  }
  EXPECT_LE(m.stability.stableStepS, m.stability.tangentialStepS[m.stability.limitingPair] + 1e-18);
  // A step between the normal limit and the spring's is refused.
  Scene tight = s;
  double normal = 1e30;
  for (int k = 0; k < kPairKinds; ++k) normal = std::min(normal, m.stability.contactDurationS[k] / s.integration.minStepsPerContact);
  tight.integration.timeStepS = 0.5 * (normal + m.stability.stableStepS);
  ASSERT_GT(tight.integration.timeStepS, m.stability.stableStepS);
  const ResolvedModel refused = resolveModel(tight, grains);
  EXPECT_FALSE(refused.refusal.empty());
  EXPECT_NE(refused.refusal.find("tangential"), std::string::npos) << refused.refusal;
}

}  // namespace
}  // namespace sp::test
