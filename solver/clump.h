#pragma once
// Rigid clumps: child-sphere offsets, mass and principal inertia of a grain.
#include <cstdint>
#include <random>
#include <vector>

#include "solver/scene.h"
#include "solver/vec.h"

namespace sp {

/// One grain's rigid geometry in its principal body frame.
struct ClumpGeometry {
  std::vector<Vec3d> childOffsetsM;  // child centres relative to the centre of mass, principal frame
  double sphereRadiusM = 0;
  double massKg = 0;
  Vec3d principalInertiaKgM2;        // diagonal of the inertia tensor in the body frame
  Vec4d principalFrame{0, 0, 0, 1};  // rotation nominal (tetrahedron) frame -> principal frame
};

/// Inertia tensor about the origin of equal spheres at the given offsets:
/// point masses plus each sphere's own 2/5 m r^2. Overlap between children is
/// not subtracted (each child counts as a full sphere): with touching children
/// and a 5 % spread the overlap volume is below 1 % of the grain.
std::array<double, 9> clumpInertiaTensor(const std::vector<Vec3d>& offsets, double sphereMassKg, double radiusM);

/// Builds a grain: tetrahedral children at distance a (1 + s), s uniform in
/// [-spread, spread] drawn from rng; the centre of mass is recomputed after
/// the perturbation and the offsets rotated onto the principal axes.
ClumpGeometry makeClump(const GrainShape& shape, GrainShapeKind kind, double densityKgPerM3, std::mt19937_64& rng);

/// Same, from explicit offsets (for tests and hand-made clumps).
ClumpGeometry makeClumpFromOffsets(std::vector<Vec3d> offsets, double radiusM, double densityKgPerM3);

/// Radius of the sphere around the centre of mass that contains the clump.
double boundingRadius(const ClumpGeometry& c);

}  // namespace sp
