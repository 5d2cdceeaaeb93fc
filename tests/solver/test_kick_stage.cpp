// The batched kick (solver/simd/kick_kernel.h) against the scalar kick, bit
// for bit: on synthetic grains that take every path of the scalar kick
// (lanes for the common one, the scalar kick for the others), and in a
// velocity-verlet run of the whole solver.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "scene_builders.h"
#include "solver/contact_law.h"
#include "solver/simd/kick_kernel.h"

namespace sp::test {
namespace {

// The arrays of a set of grains and the scalar kick of one: the solver's
// kickGrain (solver/cpu/kernels.h), formula for formula.
template <class Real>
struct Grains {
  using L = Law<Real>;
  std::vector<int> order;
  std::vector<Vec3<Real>> vel, pos, angMom, omega, force, torque, invInertia;
  std::vector<Vec4<Real>> quat;
  std::vector<Real> mass;
  Real dt = Real(1e-5);

  void kickGrain(int g) {
    const Real h = Real(0.5) * dt;
    vel[g] += force[g] * (h / mass[g]);
    pos[g] += vel[g] * dt;
    angMom[g] += torque[g] * h;
    const Vec3<Real> w = L::angularVelocityFromMomentum(quat[g], invInertia[g], angMom[g]);
    quat[g] = L::integrateOrientation(quat[g], w, dt);
    omega[g] = L::angularVelocityFromMomentum(quat[g], invInertia[g], angMom[g]);
  }

  // The scalar closing kick (velocity-verlet's second half): the solver's
  // closingKickGrain.
  void closingKickGrain(int g) {
    const Real h = Real(0.5) * dt;
    const Vec3<Real> a = force[g] / mass[g];
    vel[g] += a * h;
    angMom[g] += torque[g] * h;
    omega[g] = L::angularVelocityFromMomentum(quat[g], invInertia[g], angMom[g]);
  }

  bool consecutive = false;  // order is 0, 1, 2, ... (KickArgs::consecutive)

  simd::KickArgs<Real> args() {
    simd::KickArgs<Real> a;
    a.grains = order.data();
    a.consecutive = consecutive;
    a.velocity = vel.data();
    a.position = pos.data();
    a.angularMomentum = angMom.data();
    a.orientation = quat.data();
    a.angularVelocity = omega.data();
    a.force = force.data();
    a.torque = torque.data();
    a.mass = mass.data();
    a.inverseInertia = invInertia.data();
    a.dt = dt;
    a.scalarKick = [](void* self, int g) { static_cast<Grains*>(self)->kickGrain(g); };
    a.context = this;
    return a;
  }
};

// n grains in a shuffled order, most of them on the common path; every
// `rare`-th one is off it in one of four ways.
template <class Real>
Grains<Real> randomGrains(int n, int rare, unsigned seed, bool shuffled = true) {
  Grains<Real> s;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const auto v3 = [&](double scale) { return Vec3<Real>(Real(scale * u(rng)), Real(scale * u(rng)), Real(scale * u(rng))); };
  for (int g = 0; g < n; ++g) {
    s.order.push_back(g);
    s.vel.push_back(v3(0.1));
    s.pos.push_back(v3(0.01));
    s.force.push_back(v3(1e-6));
    s.torque.push_back(v3(1e-12));
    s.mass.push_back(Real(1.6e-8 * (1 + 0.1 * u(rng))));
    const Real inertia = Real(1e9 * (1 + 0.1 * u(rng)));
    s.invInertia.push_back(Vec3<Real>(inertia));
    s.angMom.push_back(v3(1e-10));  // spins of order 0.1 rad/s .. 100 rad/s: series path
    Vec4<double> q(u(rng), u(rng), u(rng), u(rng));
    q = q * (1.0 / std::sqrt(dot(q, q)));
    s.quat.push_back(Vec4<Real>(q));
    s.omega.push_back(Vec3<Real>(Real(0)));
    if (g % rare == rare - 1) {
      switch ((g / rare) % 4) {
        case 0: s.invInertia.back().y *= Real(1.5); break;           // unequal moments: a rotation of L
        case 1: s.angMom.back() = Vec3<Real>(Real(0)); break;         // no turn
        case 2: s.angMom.back() = Vec3<Real>(Real(1e-3)); break;      // a turn beyond 0.05 rad: sin and cos
        case 3: s.quat.back() = s.quat.back() * Real(1.01); break;    // far from unit norm: normalize
      }
    }
  }
  if (shuffled) std::shuffle(s.order.begin(), s.order.end(), rng);
  return s;
}

template <class Real>
void expectBitIdentical(const Grains<Real>& a, const Grains<Real>& b, const std::string& what) {
  int differing = 0;
  for (size_t g = 0; g < a.vel.size(); ++g) {
    differing += std::memcmp(&a.vel[g], &b.vel[g], sizeof a.vel[g]) != 0;
    differing += std::memcmp(&a.pos[g], &b.pos[g], sizeof a.pos[g]) != 0;
    differing += std::memcmp(&a.angMom[g], &b.angMom[g], sizeof a.angMom[g]) != 0;
    differing += std::memcmp(&a.quat[g], &b.quat[g], sizeof a.quat[g]) != 0;
    differing += std::memcmp(&a.omega[g], &b.omega[g], sizeof a.omega[g]) != 0;
  }
  EXPECT_EQ(differing, 0) << what << ": grain arrays that differ from the scalar kick's";
}

template <class Real>
void checkKick(const char* isa, bool consecutive) {
  const simd::KickStage<Real> stage = simd::kickStageFor<Real>(isa);
  if (!stage) {
    std::printf("[ kick ] %s not on this CPU\n", isa);
    return;
  }
  const std::string what = std::string(isa) + (sizeof(Real) == 8 ? ", double" : ", float") + (consecutive ? ", consecutive grains" : "");
  const int n = 1003, rare = 37;  // a partial batch at the end, and rare grains in some batches only
  Grains<Real> scalar = randomGrains<Real>(n, rare, 7, !consecutive), batched = scalar;
  batched.consecutive = consecutive;
  for (int step = 0; step < 5; ++step) {
    for (int k = 0; k < n; ++k) scalar.kickGrain(scalar.order[k]);
    const simd::KickArgs<Real> args = batched.args();
    const int toScalar = stage(args, 0, 500) + stage(args, 500, n);
    // The rare grains' batches and the two ranges' partial last batches
    // went to the scalar kick; everything else ran on lanes.
    EXPECT_GT(toScalar, 0) << what;
    EXPECT_LT(toScalar, n / 2) << what;
  }
  expectBitIdentical(scalar, batched, what);
}

TEST(KickStage, BatchedKickIsBitIdenticalToTheScalarKick) {
  // Shuffled grains, and the grains in order (no sleepers: the runs of
  // memory that AVX-512 reads and writes by permutes).
  for (const char* isa : {"avx512", "avx2", "sse2"})
    for (bool consecutive : {false, true}) {
      checkKick<double>(isa, consecutive);
      checkKick<float>(isa, consecutive);
    }
}

// The closing kick on lanes against the scalar one: a batch with a grain
// of unequal moments (every 37th grain in four is one) goes grain by grain.
template <class Real>
void checkClosingKick(const char* isa, bool consecutive) {
  const simd::KickStage<Real> stage = simd::closingKickStageFor<Real>(isa);
  if (!stage) return;
  const std::string what = std::string(isa) + (sizeof(Real) == 8 ? ", double" : ", float") + (consecutive ? ", consecutive grains" : "");
  const int n = 1003, rare = 37;
  Grains<Real> scalar = randomGrains<Real>(n, rare, 11, !consecutive), batched = scalar;
  batched.consecutive = consecutive;
  for (int step = 0; step < 5; ++step) {
    for (int k = 0; k < n; ++k) scalar.closingKickGrain(scalar.order[k]);
    simd::KickArgs<Real> args = batched.args();
    args.scalarKick = [](void* self, int g) { static_cast<Grains<Real>*>(self)->closingKickGrain(g); };
    const int toScalar = stage(args, 0, 500) + stage(args, 500, n);
    EXPECT_GT(toScalar, 0) << what;  // the unequal moments' batches and the partial last ones
    EXPECT_LT(toScalar, n / 2) << what;
  }
  expectBitIdentical(scalar, batched, what);
}

TEST(KickStage, BatchedClosingKickIsBitIdenticalToTheScalarOne) {
  for (const char* isa : {"avx512", "avx2", "sse2"})
    for (bool consecutive : {false, true}) {
      checkClosingKick<double>(isa, consecutive);
      checkClosingKick<float>(isa, consecutive);
    }
}

TEST(KickStage, AllOnLanesWhenEveryGrainIsOnTheCommonPath) {
  for (const char* isa : {"avx512", "avx2", "sse2"}) {
    const simd::KickStage<double> stage = simd::kickStageFor<double>(isa);
    if (!stage) continue;
    Grains<double> g = randomGrains<double>(64, 1000000, 3);
    EXPECT_EQ(stage(g.args(), 0, 64), 0) << isa;
  }
}

// The whole solver with velocity-verlet: spheres (equal moments, the lanes)
// and tetrahedral clumps, scalar kick and pair loop against the batched ones.
TEST(KickStage, VelocityVerletRunIsBitIdenticalWithTheBatchedKick) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 150}, Layer{"b", {0, 0, 1}, 150}};
  s.integration.policy = TimeStepPolicy::Warn;
  s.integration.scheme = Integrator::VelocityVerlet;
  s.contact.tangential = TangentialModel::Mindlin;
  s.contact.rolling = RollingModel::Epsd;
  s.contact.damping = DampingSource::Restitution;
  for (GrainShapeKind shape : {GrainShapeKind::Sphere, GrainShapeKind::Tetrahedron}) {
    s.shape.kind = shape;
    for (Precision p : {Precision::Double, Precision::Float}) {
      setenv("SANDPILE_SIMD", "off", 1);
      Built scalar = build(s, p, 1);
      unsetenv("SANDPILE_SIMD");
      Built batched = build(s, p, 2);
      scalar.backend->step(400);
      batched.backend->step(400);
      const Snapshot x = scalar.backend->snapshot(), y = batched.backend->snapshot();
      ASSERT_EQ(x.grainPositionM.size(), y.grainPositionM.size());
      int differing = 0;
      for (size_t i = 0; i < x.grainPositionM.size(); ++i) {
        differing += std::memcmp(&x.grainPositionM[i], &y.grainPositionM[i], sizeof(Vec3d)) != 0;
        differing += std::memcmp(&x.grainVelocityMps[i], &y.grainVelocityMps[i], sizeof(Vec3d)) != 0;
        differing += std::memcmp(&x.grainAngularVelocityRadps[i], &y.grainAngularVelocityRadps[i], sizeof(Vec3d)) != 0;
        differing += std::memcmp(&x.grainOrientation[i], &y.grainOrientation[i], sizeof(Vec4d)) != 0;
      }
      EXPECT_EQ(differing, 0) << batched.backend->name() << (shape == GrainShapeKind::Sphere ? ", spheres" : ", tetrahedra");
    }
  }
}

}  // namespace
}  // namespace sp::test
