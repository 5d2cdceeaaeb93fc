#include "solver/clump.h"

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

namespace sp {

std::array<double, 9> clumpInertiaTensor(const std::vector<Vec3d>& offsets, double sphereMassKg, double radiusM) {
  std::array<double, 9> inertia{};
  const double own = 0.4 * sphereMassKg * radiusM * radiusM;
  for (const Vec3d& r : offsets) {
    const double r2 = dot(r, r);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        inertia[3 * a + b] += sphereMassKg * ((a == b ? r2 : 0.0) - r[a] * r[b]);
    for (int a = 0; a < 3; ++a) inertia[4 * a] += own;
  }
  return inertia;
}

ClumpGeometry makeClumpFromOffsets(std::vector<Vec3d> offsets, double radiusM, double densityKgPerM3) {
  ClumpGeometry c;
  c.sphereRadiusM = radiusM;
  const double sphereMass = densityKgPerM3 * 4.0 / 3.0 * std::numbers::pi * radiusM * radiusM * radiusM;
  c.massKg = sphereMass * static_cast<double>(offsets.size());
  Vec3d centre;
  for (const Vec3d& r : offsets) centre += r;
  centre = centre / static_cast<double>(offsets.size());
  for (Vec3d& r : offsets) r -= centre;

  const auto tensor = clumpInertiaTensor(offsets, sphereMass, radiusM);
  Eigen::Matrix3d inertia;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) inertia(a, b) = tensor[3 * a + b];
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia);
  Eigen::Matrix3d axes = eig.eigenvectors();  // columns: principal axes in the nominal frame
  if (axes.determinant() < 0) axes.col(2) *= -1.0;
  c.principalInertiaKgM2 = {eig.eigenvalues()(0), eig.eigenvalues()(1), eig.eigenvalues()(2)};
  // Offsets in the principal frame: r_body = axes^T r.
  c.childOffsetsM.reserve(offsets.size());
  for (const Vec3d& r : offsets) {
    Eigen::Vector3d b = axes.transpose() * Eigen::Vector3d(r.x, r.y, r.z);
    c.childOffsetsM.push_back({b.x(), b.y(), b.z()});
  }
  Eigen::Quaterniond q(axes);  // principal -> nominal
  q = q.conjugate();
  c.principalFrame = {q.x(), q.y(), q.z(), q.w()};
  return c;
}

ClumpGeometry makeClump(const GrainShape& shape, GrainShapeKind kind, double densityKgPerM3, std::mt19937_64& rng) {
  const double radius = 0.5 * shape.sphereDiameterM;
  if (kind == GrainShapeKind::Sphere) return makeClumpFromOffsets({Vec3d{}}, radius, densityKgPerM3);
  const double a = shape.childDistanceRatio * shape.sphereDiameterM;
  std::uniform_real_distribution<double> spread(-shape.childDistanceSpread, shape.childDistanceSpread);
  const double k = 1.0 / std::sqrt(3.0);
  const Vec3d vertices[4] = {{k, k, k}, {k, -k, -k}, {-k, k, -k}, {-k, -k, k}};
  std::vector<Vec3d> offsets;
  for (const Vec3d& v : vertices) {
    const double s = shape.childDistanceSpread > 0 ? spread(rng) : 0.0;
    offsets.push_back(v * (a * (1.0 + s)));
  }
  return makeClumpFromOffsets(std::move(offsets), radius, densityKgPerM3);
}

double boundingRadius(const ClumpGeometry& c) {
  double r = 0;
  for (const Vec3d& o : c.childOffsetsM) r = std::max(r, length(o));
  return r + c.sphereRadiusM;
}

}  // namespace sp
