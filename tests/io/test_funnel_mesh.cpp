// Funnel surface mesh: the solid the solver's contact sees, closed and outward.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "io/funnel_mesh.h"

using namespace sp;
using namespace sp::io;

namespace {

double distanceToSegment(double r, double z, double ar, double az, double br, double bz) {
  const double dr = br - ar, dz = bz - az;
  const double t = std::clamp(((r - ar) * dr + (z - az) * dz) / (dr * dr + dz * dz), 0.0, 1.0);
  return std::hypot(r - (ar + t * dr), z - (az + t * dz));
}

/// Signed volume by the divergence theorem: positive when triangles face outwards.
double signedVolume(const TriangleMesh& m, int part) {
  double v = 0;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    if (m.part[t] != part) continue;
    const auto& a = m.points[size_t(m.triangles[t][0])];
    const auto& b = m.points[size_t(m.triangles[t][1])];
    const auto& c = m.points[size_t(m.triangles[t][2])];
    v += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6;
  }
  return v;
}

/// Pappus: volume of the profile polygon revolved about the axis.
double revolvedVolume(const std::vector<std::array<double, 2>>& p) {
  double area = 0, moment = 0;  // signed area and its first moment in r
  for (size_t i = 0; i < p.size(); ++i) {
    const auto& a = p[i];
    const auto& b = p[(i + 1) % p.size()];
    const double cr = a[0] * b[1] - b[0] * a[1];
    area += cr / 2;
    moment += (a[0] + b[0]) * cr / 6;
  }
  (void)area;
  return std::abs(2 * std::numbers::pi * moment);
}

}  // namespace

TEST(FunnelMesh, ProfileIsTheThickenedCentreLine) {
  Funnel f;  // cone only
  const double h = 0.5 * f.wallThicknessM;
  const double dr = f.topRadiusM - f.outletRadiusM, dz = f.coneHeightM, len = std::hypot(dr, dz);
  const double ar = f.outletRadiusM + dz / len * h, az = f.outletHeightM - dr / len * h;
  const double br = f.topRadiusM + dz / len * h, bz = f.outletHeightM + f.coneHeightM - dr / len * h;
  const auto profile = funnelProfile(f);
  ASSERT_GT(profile.size(), 10u);
  for (const auto& p : profile) EXPECT_NEAR(distanceToSegment(p[0], p[1], ar, az, br, bz), h, 1e-12);
  // The first point is the inner surface at the outlet.
  EXPECT_NEAR(profile[0][0], f.outletRadiusM, 1e-12);
  EXPECT_NEAR(profile[0][1], f.outletHeightM, 1e-12);
}

TEST(FunnelMesh, ClosedOutwardSolid) {
  Funnel f;
  const TriangleMesh m = funnelMesh(f, 64);
  const auto profile = funnelProfile(f);
  EXPECT_EQ(m.points.size(), profile.size() * 64);
  EXPECT_EQ(m.triangles.size(), profile.size() * 64 * 2);
  const double v = signedVolume(m, 0);
  const double expected = revolvedVolume(profile);
  EXPECT_GT(v, 0) << "triangles must face outwards";
  EXPECT_NEAR(v / expected, 1.0, 0.01);
  // Every edge is shared by exactly two triangles (watertight).
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++edges[{std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])}];
  for (const auto& [e, n] : edges) EXPECT_EQ(n, 2);
}

TEST(FunnelMesh, CylinderAndCentre) {
  Funnel f;
  f.cylinderHeightM = 5e-3;
  f.centreXM = 0.01;
  f.centreYM = -0.02;
  const TriangleMesh m = funnelMesh(f, 32);
  double zMax = -1, xMin = 1, xMax = -1;
  for (const auto& p : m.points) {
    zMax = std::max(zMax, p[2]);
    xMin = std::min(xMin, p[0]);
    xMax = std::max(xMax, p[0]);
  }
  const double h = 0.5 * f.wallThicknessM;
  EXPECT_NEAR(zMax, f.outletHeightM + f.coneHeightM + f.cylinderHeightM + h, 1e-9);
  EXPECT_NEAR(0.5 * (xMin + xMax), f.centreXM, 1e-9);
  EXPECT_NEAR(xMax - f.centreXM, f.topRadiusM + f.wallThicknessM, 1e-9);
  EXPECT_GT(signedVolume(m, 0), 0);
}

TEST(FunnelMesh, SceneGeometryHasFloor) {
  Scene s;
  const TriangleMesh m = sceneGeometryMesh(s);
  const long floorTriangles = std::count(m.part.begin(), m.part.end(), 1);
  EXPECT_EQ(floorTriangles, 2);
  EXPECT_EQ(m.part.size(), m.triangles.size());
  const auto q = floorQuad(s.domain);
  EXPECT_EQ(q[0][0], s.domain.minM.x);
  EXPECT_EQ(q[2][1], s.domain.maxM.y);
  for (const auto& p : q) EXPECT_EQ(p[2], 0.0);
  s.funnel.enabled = false;
  EXPECT_TRUE(funnelMesh(s.funnel).points.empty());
  EXPECT_EQ(sceneGeometryMesh(s).triangles.size(), 2u);
}

TEST(FunnelMesh, ABoundedPlateIsADiscOfItsRadius) {
  Scene s;
  s.funnel.enabled = false;
  s.plate.radiusM = 4e-3;
  s.plate.centreXM = 1e-3;
  const TriangleMesh m = sceneGeometryMesh(s, 48);
  EXPECT_EQ(m.triangles.size(), 48u);
  EXPECT_EQ(std::count(m.part.begin(), m.part.end(), 1), 48);
  for (size_t k = 1; k < m.points.size(); ++k) {
    EXPECT_NEAR(std::hypot(m.points[k][0] - 1e-3, m.points[k][1]), 4e-3, 1e-15);
    EXPECT_EQ(m.points[k][2], 0.0);
  }
}
