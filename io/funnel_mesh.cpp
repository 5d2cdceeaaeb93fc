#include "io/funnel_mesh.h"

#include <cmath>
#include <numbers>

namespace sp::io {

namespace {

using P2 = std::array<double, 2>;

P2 add(P2 a, P2 b, double s = 1) { return {a[0] + s * b[0], a[1] + s * b[1]}; }

/// Unit normal of the segment a->b pointing to its right (outwards for an upward segment).
P2 rightNormal(P2 a, P2 b) {
  const double dr = b[0] - a[0], dz = b[1] - a[1];
  const double len = std::hypot(dr, dz);
  return {dz / len, -dr / len};
}

/// Intersection of the lines p + t u and q + s v (offset lines at a joint); p if parallel.
P2 meet(P2 p, P2 u, P2 q, P2 v) {
  const double det = u[0] * (-v[1]) - u[1] * (-v[0]);
  if (std::abs(det) < 1e-15) return p;
  const double t = ((q[0] - p[0]) * (-v[1]) - (q[1] - p[1]) * (-v[0])) / det;
  return {p[0] + t * u[0], p[1] + t * u[1]};
}

}  // namespace

std::vector<P2> funnelProfile(const Funnel& f, int rimSegments) {
  // Centre line: the inner surface moved outwards by half the wall thickness,
  // exactly as the solver's FunnelShape (solver/shared/contact_law.glsl).
  const double h = 0.5 * f.wallThicknessM;
  const P2 innerLow{f.outletRadiusM, f.outletHeightM};
  const P2 innerTop{f.topRadiusM, f.outletHeightM + f.coneHeightM};
  const P2 n = rightNormal(innerLow, innerTop);
  std::vector<P2> centre{add(innerLow, n, h), add(innerTop, n, h)};
  if (f.cylinderHeightM > 0) {
    centre.back() = {f.topRadiusM + h, f.outletHeightM + f.coneHeightM + n[1] * h};
    centre.push_back({f.topRadiusM + h, f.outletHeightM + f.coneHeightM + f.cylinderHeightM});
  }
  const size_t m = centre.size();
  std::vector<P2> normals;  // per segment, pointing outwards (away from the axis)
  for (size_t i = 0; i + 1 < m; ++i) normals.push_back(rightNormal(centre[i], centre[i + 1]));

  // Offset polyline on one side (sign -1 inner, +1 outer), mitred at the joints.
  const auto offset = [&](double sign) {
    std::vector<P2> line;
    line.push_back(add(centre[0], normals[0], sign * h));
    for (size_t i = 1; i + 1 < m; ++i) {
      const P2 u{centre[i][0] - centre[i - 1][0], centre[i][1] - centre[i - 1][1]};
      const P2 v{centre[i + 1][0] - centre[i][0], centre[i + 1][1] - centre[i][1]};
      line.push_back(meet(add(centre[i - 1], normals[i - 1], sign * h), u, add(centre[i], normals[i], sign * h), v));
    }
    line.push_back(add(centre[m - 1], normals[m - 2], sign * h));
    return line;
  };
  const std::vector<P2> inner = offset(-1), outer = offset(+1);

  // Half circle of radius h around `c` from direction `from` (unit) turning clockwise
  // (inner -> outer at the top, outer -> inner at the outlet); ends excluded.
  const auto rim = [&](P2 c, P2 from, std::vector<P2>& out) {
    const double a0 = std::atan2(from[1], from[0]);
    for (int k = 1; k < rimSegments; ++k) {
      const double a = a0 - std::numbers::pi * k / rimSegments;
      out.push_back({c[0] + h * std::cos(a), c[1] + h * std::sin(a)});
    }
  };
  std::vector<P2> profile(inner.begin(), inner.end());
  const P2 nTop = normals.back(), nLow = normals.front();
  rim(centre.back(), {-nTop[0], -nTop[1]}, profile);
  profile.insert(profile.end(), outer.rbegin(), outer.rend());
  rim(centre.front(), nLow, profile);
  return profile;
}

TriangleMesh funnelMesh(const Funnel& f, int segments, int rimSegments) {
  TriangleMesh mesh;
  if (!f.enabled) return mesh;
  const std::vector<P2> profile = funnelProfile(f, rimSegments);
  const int np = int(profile.size());
  for (int s = 0; s < segments; ++s) {
    const double phi = 2 * std::numbers::pi * s / segments;
    const double c = std::cos(phi), sn = std::sin(phi);
    for (const P2& p : profile) mesh.points.push_back({f.centreXM + p[0] * c, f.centreYM + p[0] * sn, p[1]});
  }
  // The profile runs clockwise in the (r, z) half-plane; the quad
  // (s, i) -> (s, i+1) -> (s+1, i+1) -> (s+1, i) then faces out of the solid.
  for (int s = 0; s < segments; ++s) {
    const int s1 = (s + 1) % segments;
    for (int i = 0; i < np; ++i) {
      const int i1 = (i + 1) % np;
      const int a = s * np + i, b = s * np + i1, c = s1 * np + i1, d = s1 * np + i;
      mesh.triangles.push_back({a, b, c});
      mesh.triangles.push_back({a, c, d});
      mesh.part.push_back(0);
      mesh.part.push_back(0);
    }
  }
  return mesh;
}

std::array<std::array<double, 3>, 4> floorQuad(const DomainBox& d) {
  return {{{d.minM.x, d.minM.y, 0.0}, {d.maxM.x, d.minM.y, 0.0}, {d.maxM.x, d.maxM.y, 0.0}, {d.minM.x, d.maxM.y, 0.0}}};
}

TriangleMesh sceneGeometryMesh(const Scene& scene, int segments) {
  TriangleMesh mesh = funnelMesh(scene.funnel, segments);
  const int base = int(mesh.points.size());
  if (scene.plate.bounded()) {
    // A bounded plate: a disc of `segments` triangles around its centre.
    const Plate& p = scene.plate;
    mesh.points.push_back({p.centreXM, p.centreYM, 0.0});
    for (int k = 0; k < segments; ++k) {
      const double a = 2 * M_PI * k / segments;
      mesh.points.push_back({p.centreXM + p.radiusM * std::cos(a), p.centreYM + p.radiusM * std::sin(a), 0.0});
    }
    for (int k = 0; k < segments; ++k) {
      mesh.triangles.push_back({base, base + 1 + k, base + 1 + (k + 1) % segments});
      mesh.part.push_back(1);
    }
    return mesh;
  }
  for (const auto& p : floorQuad(scene.domain)) mesh.points.push_back(p);
  mesh.triangles.push_back({base, base + 1, base + 2});
  mesh.triangles.push_back({base, base + 2, base + 3});
  mesh.part.push_back(1);
  mesh.part.push_back(1);
  return mesh;
}

}  // namespace sp::io
