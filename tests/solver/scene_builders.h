#pragma once
// Small scenes built in code for the physics tests.
#include <cmath>
#include <memory>

#include "solver/backend.h"

namespace sp::test {

// How many components of the grains' positions, velocities and angular
// velocities differ between two snapshots of the same grains (0: the same
// run, bit for bit).
inline int differingGrainComponents(const Snapshot& x, const Snapshot& y) {
  int differing = 0;
  for (size_t i = 0; i < x.grainPositionM.size() && i < y.grainPositionM.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      differing += x.grainPositionM[i][c] != y.grainPositionM[i][c];
      differing += x.grainVelocityMps[i][c] != y.grainVelocityMps[i][c];
      differing += x.grainAngularVelocityRadps[i][c] != y.grainAngularVelocityRadps[i][c];
    }
  return differing;
}

inline Scene explicitScene(double e, DampingSource damping = DampingSource::Restitution) {
  Scene s;
  s.hasExplicitGrains = true;
  s.funnel.enabled = false;
  s.fill.layers.clear();
  s.gravityMps2 = {0, 0, 0};
  s.grainMaterial = {"sand", 1e7, 0.3, 2650};
  s.floorMaterial = {"floor", 1e7, 0.3, 2650};
  s.funnelMaterial = s.floorMaterial;
  s.grainGrain = {0.0, e, 0.0};
  s.grainFloor = {0.0, e, 0.0};
  s.grainFunnel = {0.0, e, 0.0};
  s.contact.damping = damping;
  s.contact.tangential = TangentialModel::None;
  s.integration.policy = TimeStepPolicy::Warn;
  s.integration.maxOverlapRatio = 0.9;
  s.domain.minM = {-1, -1, -1};
  s.domain.maxM = {1, 1, 1};
  return s;
}

// A two-layer pour of 300 tetrahedra with per-contact history (Mindlin) and
// rolling resistance (EPSD): the pile that the checkpoint and tilt tests run.
inline Scene pileScene(double gateOpenTimeS = 0.012, DampingSource damping = DampingSource::Restitution) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 150}, Layer{"b", {0, 0, 1}, 150}};
  s.fill.gateOpenTimeS = gateOpenTimeS;
  s.integration.policy = TimeStepPolicy::Warn;
  s.contact.tangential = TangentialModel::Mindlin;
  s.contact.rolling = RollingModel::Epsd;
  s.contact.damping = damping;
  return s;
}

inline ExplicitGrain sphereAt(Vec3d p, Vec3d v = {}, Vec3d w = {}) {
  ExplicitGrain g;
  g.positionM = p;
  g.velocityMps = v;
  g.angularVelocityRadps = w;
  g.shape = GrainShapeKind::Sphere;
  return g;
}

/// A tetrahedral clump resting face down on the floor at (x, y): a regular
/// tetrahedron's face is a/3 below its centre, so the three base spheres sit
/// just on the floor (0.1 % overlap). The face (1,1,1),(1,-1,-1),(-1,1,-1) of
/// the nominal frame, whose mean is (1,1,-1)/3, is turned to -z. Use with
/// shape.child_distance_spread 0 (the regular tetrahedron).
inline ExplicitGrain faceDownTetrahedron(const GrainShape& shape, double x = 0, double y = 0) {
  ExplicitGrain g = sphereAt({0, 0, 0});
  g.shape = GrainShapeKind::Tetrahedron;
  const double childZ = shape.childDistanceRatio * shape.sphereDiameterM / 3.0;
  g.positionM = {x, y, childZ + 0.5 * shape.sphereDiameterM * 0.999};
  const Vec3d from = normalize(Vec3d{1, 1, -1}), to{0, 0, -1};
  const Vec3d axis = normalize(cross(from, to));
  const double angle = std::acos(dot(from, to));
  g.orientation = {axis.x * std::sin(angle / 2), axis.y * std::sin(angle / 2), axis.z * std::sin(angle / 2), std::cos(angle / 2)};
  return g;
}

struct Built {
  std::vector<GrainInit> grains;
  ResolvedModel model;
  std::unique_ptr<Backend> backend;
};

inline Built build(const Scene& s, Precision p = Precision::Double, int threads = 1, const CpuOptions& options = {}) {
  Built b;
  b.grains = buildInitialGrains(s).grains;
  b.model = resolveModel(s, b.grains);
  b.backend = makeCpuBackend(s, b.grains, b.model, p, threads, options);
  return b;
}

}  // namespace sp::test
