// Energy conservation, friction, rigid-clump dynamics, walls and the domain.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "scene_builders.h"
#include "solver/contact_law.h"

namespace sp::test {
namespace {

using LawD = Law<double>;

// Elastic energy stored in the Hertz contacts of a sphere snapshot.
double elasticEnergy(const Snapshot& s, const ResolvedModel& m) {
  double u = 0;
  const auto hertz = [](const PairLawD& l, double overlap) { return l.elasticStiffness / (l.elasticExponent + 1) * std::pow(overlap, l.elasticExponent + 1); };
  for (size_t i = 0; i < s.spherePositionM.size(); ++i) {
    const double ri = s.sphereRadiusM[i];
    if (ri - s.spherePositionM[i].z > 0) u += hertz(m.laws[kGrainFloor], ri - s.spherePositionM[i].z);
    for (size_t j = i + 1; j < s.spherePositionM.size(); ++j) {
      const double overlap = ri + s.sphereRadiusM[j] - length(s.spherePositionM[j] - s.spherePositionM[i]);
      if (overlap > 0) u += hertz(m.laws[kGrainGrain], overlap);
    }
  }
  return u;
}

// integrateOrientation against the exponential map written out with
// std::sin/std::cos, on both sides of the series' 0.05 rad half angle.
template <class Real>
void expectOrientationStepMatchesExponentialMap(double tolerance) {
  using L = Law<Real>;
  const Vec4<Real> q0 = normalize(Vec4<Real>(Real(0.3), Real(-0.5), Real(0.2), Real(0.8)));
  const Vec3<Real> axis = normalize(Vec3<Real>(Real(1), Real(2), Real(-0.5)));
  const Real dt = Real(1e-5);
  for (const double halfAngle : {1e-9, 1e-6, 1e-3, 0.02, 0.0499, 0.0501, 0.3, 1.2}) {
    const Real rate = Real(2 * halfAngle / double(dt));
    const Vec3<Real> w = axis * rate;
    const Vec4<Real> q = L::integrateOrientation(q0, w, dt);
    const double s = std::sin(halfAngle), c = std::cos(halfAngle);
    const Vec4<double> dq(double(axis.x) * s, double(axis.y) * s, double(axis.z) * s, c);
    const Vec4<double> a(double(q0.x), double(q0.y), double(q0.z), double(q0.w));
    const Vec3<double> av(dq.x, dq.y, dq.z), bv(a.x, a.y, a.z);
    const Vec3<double> v = bv * dq.w + av * a.w + cross(av, bv);
    const Vec4<double> expected(v.x, v.y, v.z, dq.w * a.w - dot(av, bv));
    EXPECT_NEAR(double(q.x), expected.x, tolerance) << "half angle " << halfAngle;
    EXPECT_NEAR(double(q.y), expected.y, tolerance) << "half angle " << halfAngle;
    EXPECT_NEAR(double(q.z), expected.z, tolerance) << "half angle " << halfAngle;
    EXPECT_NEAR(double(q.w), expected.w, tolerance) << "half angle " << halfAngle;
  }
}

TEST(Orientation, StepMatchesTheExponentialMapInDoubleAndFloat) {
  expectOrientationStepMatchesExponentialMap<double>(2e-15);
  expectOrientationStepMatchesExponentialMap<float>(3e-7);
}

// A million small turns (the series branch) keep |q| at 1 to round-off and
// add up to the analytic angle: renormalise()'s Newton step does not let
// the norm drift.
TEST(Orientation, MillionSmallTurnsKeepUnitNormAndTheAnalyticAngle) {
  using L = Law<double>;
  const double dt = 1e-5, rate = 37.0;  // half angle 1.85e-4 rad a step
  const Vec3<double> w(0, 0, rate);
  Vec4<double> q(0, 0, 0, 1);
  double worstNorm = 0;
  const int steps = 1000000;
  for (int i = 0; i < steps; ++i) {
    q = L::integrateOrientation(q, w, dt);
    worstNorm = std::max(worstNorm, std::abs(dot(q, q) - 1));
  }
  EXPECT_LT(worstNorm, 1e-15);
  const double half = 0.5 * rate * dt * steps;  // 92.5 rad of half angle
  EXPECT_NEAR(q.z, std::sin(half), 1e-9);
  EXPECT_NEAR(q.w, std::cos(half), 1e-9);
}

TEST(Orientation, RenormaliseRestoresUnitNormNearOneAndFarFromIt) {
  using L = Law<double>;
  const Vec4<double> unit = normalize(Vec4<double>(0.1, 0.7, -0.2, 0.5));
  for (const double scale : {1.0 + 4e-16, 1.0 - 3e-7, 1.0 + 4e-7, 2.0, 0.25, 1e3}) {
    const Vec4<double> q = L::renormalise(unit * scale);
    EXPECT_NEAR(dot(q, q), 1.0, 1e-12) << "scale " << scale;
    EXPECT_NEAR(q.y, unit.y, 1e-12) << "scale " << scale;
  }
}

// CpuSolver::updateSpheres skips the rotation of a sphere at its grain's
// centre (offset +0) and sets its lever to +0: the rotation of +0 by any
// unit quaternion is +0 bit for bit (every term a product of +0, and +0
// plus -0 is +0), in both precisions, for quaternions with negative and
// zero components (which make -0 products inside).
template <class Real>
int nonPositiveZeroLevers() {
  using L = Law<Real>;
  int wrong = 0;
  const Vec3<Real> centre{};
  for (int k = 0; k < 2000; ++k) {
    const double a = 0.37 * k, b = 1.3 * k + 0.2;
    Vec4<double> q(std::sin(a) * std::cos(b), std::sin(a) * std::sin(b), std::cos(a) * std::sin(2 * b), std::cos(a) * std::cos(2 * b));
    if (k % 7 == 0) q.x = 0;
    if (k % 11 == 0) q = Vec4<double>(0, 0, 0, k % 2 ? 1.0 : -1.0);
    const Vec3<Real> lever = L::rotateVector(Vec4<Real>(normalize(q)), centre);
    wrong += std::memcmp(&lever, &centre, sizeof lever) != 0;
  }
  return wrong;
}

TEST(Orientation, TheCentreRotatesToPositiveZeroBitForBit) {
  EXPECT_EQ(nonPositiveZeroLevers<double>(), 0);
  EXPECT_EQ(nonPositiveZeroLevers<float>(), 0);
}

TEST(EnergyConservation, BouncingSpheresVelocityVerletDriftBelowPointOnePercent) {
  Scene s = explicitScene(1.0);
  s.gravityMps2 = {0, 0, -9.81};
  s.integration.scheme = Integrator::VelocityVerlet;
  s.integration.timeStepS = 2e-6;
  const double r = 125e-6;
  // A loose cluster of 27 spheres above the floor, with sideways velocities
  // so they also collide with each other.
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        s.grains.push_back(sphereAt({i * 2.6 * r, j * 2.6 * r, 3 * r + k * 2.6 * r}, {0.02 * (1 - i), 0.015 * (j - 1), 0.0}));
  Built b = build(s);
  const auto total = [&] {
    const EnergySample e = b.backend->sample();
    double rot = e.rotationalJ[0] + e.rotationalJ[1] + e.rotationalJ[2];
    return e.potentialJ + e.kineticJ + rot + elasticEnergy(b.backend->snapshot(), b.model);
  };
  const double e0 = total();
  double worst = 0;
  for (int chunk = 0; chunk < 100; ++chunk) {
    b.backend->step(1000);
    worst = std::max(worst, std::abs(total() - e0) / e0);
  }
  std::printf("[ energy ] 1e5 velocity-verlet steps: max |dE|/E = %.3g\n", worst);
  EXPECT_LT(worst, 1e-3);
  EXPECT_FALSE(b.backend->diagnostic().failed);
}

TEST(Friction, SlidingSphereEndsRollingAtFiveSevenths) {
  Scene s = explicitScene(0.5);
  s.gravityMps2 = {0, 0, -9.81};
  s.contact.tangential = TangentialModel::RegularisedCoulomb;
  s.grainFloor = {0.3, 0.5, 0.05};
  s.integration.timeStepS = 2e-6;
  const double r = 125e-6, v0 = 0.05;
  s.grains = {sphereAt({0, 0, r * 0.999}, {v0, 0, 0})};
  Built b = build(s);
  // Slipping lasts 2 v0 / (7 mu g) = 5 ms; run well past it.
  b.backend->step(20000);
  const Snapshot snap = b.backend->snapshot();
  const double v = snap.grainVelocityMps[0].x, w = snap.grainAngularVelocityRadps[0].y;
  std::printf("[ friction ] final v/v0 = %.5f, omega r / v = %.5f\n", v / v0, w * r / v);
  EXPECT_NEAR(v / v0, 5.0 / 7.0, 0.01 * 5.0 / 7.0);
  EXPECT_NEAR(w * r / v, 1.0, 0.01);  // rolling without slip
}

// A tetrahedral clump resting on a slope (gravity tilted by the slope angle).
double clumpDisplacementOnSlope(double slopeDeg, double mu) {
  Scene s = explicitScene(0.3);
  const double a = slopeDeg * M_PI / 180.0;
  s.gravityMps2 = {9.81 * std::sin(a), 0, -9.81 * std::cos(a)};
  s.contact.tangential = TangentialModel::RegularisedCoulomb;
  s.shape.childDistanceSpread = 0.0;
  s.integration.timeStepS = 1e-6;
  // Tangential viscosity at half the explicit limit k_t dt / m_t < 1, with
  // m_t = 2/7 m the effective mass of a rolling sphere at its contact point.
  const double grainMass = 4 * 2650 * 4.0 / 3.0 * M_PI * std::pow(125e-6, 3);
  s.grainFloor = {mu, 0.3, 0.5 * (2.0 / 7.0) * grainMass / s.integration.timeStepS};
  ExplicitGrain g = faceDownTetrahedron(s.shape);
  s.grains = {g};
  Built b = build(s);
  b.backend->step(20000);  // settle 20 ms
  const Vec3d p0 = b.backend->snapshot().grainPositionM[0];
  b.backend->step(100000);  // watch 100 ms
  const Vec3d p1 = b.backend->snapshot().grainPositionM[0];
  return length(p1 - p0);
}

TEST(Friction, ClumpOnSlopeBelowFrictionAngleStaysPut) {
  const double mu = 0.5;  // friction angle 26.6 deg
  const double still = clumpDisplacementOnSlope(20.0, mu);
  const double slides = clumpDisplacementOnSlope(35.0, mu);
  std::printf("[ slope ] displacement over 0.1 s: 20 deg %.3g m, 35 deg %.3g m\n", still, slides);
  // The paper's regularised Coulomb law has no tangential spring, so a grain
  // under a tangential load creeps at F / k_t: here about 2 um per 0.1 s.
  EXPECT_LT(still, 0.05 * 125e-6);
  EXPECT_GT(slides, 10 * 125e-6);
}

TEST(Clump, MassCentreAndInertiaMatchHandComputation) {
  GrainShape shape;
  shape.childDistanceSpread = 0.0;
  std::mt19937_64 rng(3);
  const ClumpGeometry c = makeClump(shape, GrainShapeKind::Tetrahedron, 2650.0, rng);
  const double r = 125e-6, a = shape.childDistanceRatio * 250e-6;
  const double ms = 2650.0 * 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_NEAR(c.massKg / (4 * ms), 1.0, 1e-12);
  // Regular tetrahedron: sum r r^T = 4a^2/3 I, so I = (8/3 a^2 + 8/5 r^2) m_s, isotropic.
  const double expected = ms * (8.0 / 3.0 * a * a + 1.6 * r * r);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c.principalInertiaKgM2[k] / expected, 1.0, 1e-9);
  Vec3d centre;
  for (const Vec3d& o : c.childOffsetsM) {
    centre += o;
    EXPECT_NEAR(length(o), a, 1e-12);
  }
  EXPECT_LT(length(centre), 1e-18);
}

TEST(Clump, SpreadRecentresAndDiagonalisesInertia) {
  GrainShape shape;
  shape.childDistanceSpread = 0.1;
  std::mt19937_64 rng(11);
  const ClumpGeometry c = makeClump(shape, GrainShapeKind::Tetrahedron, 2650.0, rng);
  Vec3d centre;
  for (const Vec3d& o : c.childOffsetsM) centre += o;
  EXPECT_LT(length(centre), 1e-18);
  const double ms = c.massKg / 4;
  const auto t = clumpInertiaTensor(c.childOffsetsM, ms, c.sphereRadiusM);
  const double scale = c.principalInertiaKgM2.x;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      EXPECT_NEAR(t[3 * a + b] / scale, a == b ? c.principalInertiaKgM2[a] / scale : 0.0, 1e-9);
  EXPECT_GT(std::abs(c.principalInertiaKgM2.z - c.principalInertiaKgM2.x) / scale, 1e-3);  // really asymmetric
}

TEST(Clump, FreeAsymmetricClumpConservesAngularMomentumAndEnergy) {
  Scene s = explicitScene(1.0);
  s.shape.childDistanceSpread = 0.2;
  s.integration.timeStepS = 1e-6;
  ExplicitGrain g = sphereAt({0, 0, 0.5}, {0, 0, 0}, {300, -200, 500});
  g.shape = GrainShapeKind::Tetrahedron;
  s.grains = {g};
  Built b = build(s);
  const Vec3d I = b.grains[0].clump.principalInertiaKgM2;
  const auto momentum = [&](const Snapshot& sn) {
    const Vec4d q = sn.grainOrientation[0];
    const Vec3d wb = LawD::rotateVectorInverse(q, sn.grainAngularVelocityRadps[0]);
    return LawD::rotateVector(q, Vec3d(wb.x * I.x, wb.y * I.y, wb.z * I.z));
  };
  const Vec3d L0 = momentum(b.backend->snapshot());
  const double E0 = 0.5 * dot(b.backend->snapshot().grainAngularVelocityRadps[0], L0);
  b.backend->step(20000);
  const Snapshot sn = b.backend->snapshot();
  const Vec3d L1 = momentum(sn);
  EXPECT_LT(length(L1 - L0) / length(L0), 1e-9);
  const double E1 = 0.5 * dot(sn.grainAngularVelocityRadps[0], L1);
  EXPECT_NEAR(E1 / E0, 1.0, 1e-3);
  // The body axes really tumble: omega is not constant in the world frame.
  EXPECT_GT(length(sn.grainAngularVelocityRadps[0] - Vec3d{300, -200, 500}), 1.0);
}

TEST(Domain, GrainsLeavingTheBoxAreRemovedAndCounted) {
  Scene s = explicitScene(0.5);
  s.domain.minM = {-0.01, -0.01, -0.01};
  s.domain.maxM = {0.01, 0.01, 0.01};
  s.integration.timeStepS = 1e-5;
  s.grains = {sphereAt({0, 0, 0.005}, {1.0, 0, 0}), sphereAt({0.002, 0.003, 0.005})};
  Built b = build(s);
  b.backend->step(2000);  // 20 ms at 1 m/s: 2 cm, out of the box
  EXPECT_EQ(b.backend->stats().removedGrains, 1);
  EXPECT_EQ(b.backend->grainCount(), 1);
  EXPECT_EQ(b.backend->snapshot().grainId[0], 1);
  EXPECT_FALSE(b.backend->diagnostic().failed);
}

// The escape test by blocks of 16 grains (float) and grain by grain
// (double, and the grains past the last block): 40 grains at rest on a
// diagonal, six of them sent out through each face of the box, in different
// blocks and at different places in them. Exactly those six go.
TEST(Domain, EachFaceOfTheBoxRemovesItsGrainInEitherPrecision) {
  Scene s = explicitScene(0.5);
  s.domain.minM = {-0.02, -0.02, 0.004};
  s.domain.maxM = {0.02, 0.02, 0.02};
  s.integration.timeStepS = 1e-5;
  const Vec3d out[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -0.2}};
  const int movers[6] = {3, 14, 17, 26, 31, 38};  // (blocks 0, 0, 1, 1, 1 and the tail past grain 32)
  for (Precision p : {Precision::Float, Precision::Double}) {
    s.grains.clear();
    for (int i = 0; i < 40; ++i) {
      Vec3d v{0, 0, 0};
      for (int k = 0; k < 6; ++k)
        if (movers[k] == i) v = out[k];
      s.grains.push_back(sphereAt({-0.0195 + 0.001 * i, -0.0195 + 0.00097 * i, 0.005}, v));  // (a diagonal: no mover meets a grain)
    }
    Built b = build(s, p);
    b.backend->step(4000);  // 40 ms: 4 cm at 1 m/s, 8 mm at 0.2 m/s
    EXPECT_EQ(b.backend->stats().removedGrains, 6) << b.backend->name();
    const Snapshot sn = b.backend->snapshot();
    ASSERT_EQ(sn.grainId.size(), 34u) << b.backend->name();
    for (const int id : sn.grainId)
      for (const int m : movers) EXPECT_NE(id, m) << b.backend->name();
    EXPECT_FALSE(b.backend->diagnostic().failed);
  }
}

TEST(Watchdog, ExcessiveOverlapStopsWithDiagnostic) {
  Scene s = explicitScene(0.5);
  s.integration.timeStepS = 1e-5;
  s.integration.maxOverlapRatio = 0.2;
  s.grains = {sphereAt({0, 0, 0.5}, {5.0, 0, 0}), sphereAt({260e-6, 0, 0.5}, {-5.0, 0, 0})};
  Built b = build(s);
  b.backend->step(100);
  const Diagnostic& d = b.backend->diagnostic();
  ASSERT_TRUE(d.failed);
  EXPECT_NE(d.quantity.find("overlap"), std::string::npos);
  EXPECT_GT(d.value, 0.2);
  EXPECT_LE(d.step, 5);
  EXPECT_NE(d.message().find("grain"), std::string::npos);
}

TEST(Determinism, ThreadCountDoesNotChangeResults) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 150}, Layer{"b", {0, 0, 1}, 150}};
  s.integration.policy = TimeStepPolicy::Warn;
  Built one = build(s, Precision::Double, 1), two = build(s, Precision::Double, 2);
  one.backend->step(300);
  two.backend->step(300);
  const Snapshot a = one.backend->snapshot(), c = two.backend->snapshot();
  ASSERT_EQ(a.grainPositionM.size(), c.grainPositionM.size());
  for (size_t i = 0; i < a.grainPositionM.size(); ++i) {
    EXPECT_EQ(a.grainPositionM[i].x, c.grainPositionM[i].x);
    EXPECT_EQ(a.grainPositionM[i].z, c.grainPositionM[i].z);
  }
}

}  // namespace
}  // namespace sp::test
