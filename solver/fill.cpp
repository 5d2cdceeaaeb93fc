#include "solver/fill.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "solver/contact_law.h"

namespace sp {

double Funnel::halfAngleDeg() const {
  return std::atan2(topRadiusM - outletRadiusM, coneHeightM) * 180.0 / std::numbers::pi;
}

double funnelInnerRadiusAt(const Funnel& f, double z) {
  const double z0 = f.outletHeightM;
  const double t = std::clamp((z - z0) / f.coneHeightM, 0.0, 1.0);
  return f.outletRadiusM + t * (f.topRadiusM - f.outletRadiusM);
}

int regionFromPosition(const Scene& scene, const Vec3d& p) {
  const Funnel& f = scene.funnel;
  if (!f.enabled || scene.hasExplicitGrains) return kRegionStream;
  const double rho = std::hypot(p.x - f.centreXM, p.y - f.centreYM);
  const double top = f.outletHeightM + f.coneHeightM + f.cylinderHeightM;
  if (p.z >= f.outletHeightM && p.z <= top + 0.5 * f.coneHeightM && rho <= funnelInnerRadiusAt(f, p.z)) return kRegionFunnel;
  return kRegionStream;
}

// Uniformly random rotation (Shoemake's method).
static Vec4d randomRotation(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double u1 = u(rng), u2 = u(rng), u3 = u(rng);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  const double t1 = 2 * std::numbers::pi * u2, t2 = 2 * std::numbers::pi * u3;
  return {a * std::sin(t1), a * std::cos(t1), b * std::sin(t2), b * std::cos(t2)};
}

static FillResult fromExplicit(const Scene& scene) {
  FillResult r;
  std::mt19937_64 rng(scene.seed);
  for (const ExplicitGrain& e : scene.grains) {
    GrainInit g;
    // Explicit grains use the nominal orientation of their shape; the body
    // frame is the principal frame, so compose the two rotations.
    g.clump = makeClump(scene.shape, e.shape, scene.grainMaterial.densityKgPerM3, rng);
    const Vec4d& p = g.clump.principalFrame;  // nominal -> principal
    const Vec4d conjP{-p.x, -p.y, -p.z, p.w};
    g.orientation = normalize(Law<double>::quaternionProduct(e.orientation, conjP));
    g.positionM = e.positionM;
    g.velocityMps = e.velocityMps;
    g.angularVelocityRadps = e.angularVelocityRadps;
    g.layer = e.layer;
    g.region = regionFromPosition(scene, e.positionM);
    r.grains.push_back(std::move(g));
  }
  return r;
}

FillResult buildInitialGrains(const Scene& scene) {
  if (scene.hasExplicitGrains) return fromExplicit(scene);
  FillResult r;
  const Funnel& f = scene.funnel;
  const GrainShape& shape = scene.shape;
  std::mt19937_64 rng(scene.seed);
  const double radius = 0.5 * shape.sphereDiameterM;
  const double childMax = shape.kind == GrainShapeKind::Tetrahedron
                              ? shape.childDistanceRatio * shape.sphereDiameterM * (1 + shape.childDistanceSpread)
                              : 0.0;
  const double bound = childMax + radius;
  const double spacing = 2 * bound * (1 + scene.fill.latticeGapRatio);
  const double clearance = bound * (1 + scene.fill.latticeGapRatio);
  const double cosTheta = std::cos(f.halfAngleDeg() * std::numbers::pi / 180.0);
  const double z0 = f.outletHeightM;
  const double zTop = z0 + f.coneHeightM + f.cylinderHeightM;

  // Hexagonal layers (ABC stacking offsets) of sites whose bounding sphere is
  // inside the inner surface and above the gate.
  std::vector<Vec3d> sites;
  const double layerDz = spacing * std::sqrt(2.0 / 3.0);
  int level = 0;
  for (double z = z0 + clearance; z <= zTop - bound; z += layerDz, ++level) {
    const double rIn = funnelInnerRadiusAt(f, z - bound);
    // Perpendicular distance to the cone wall is (rIn(z) - rho) cos(theta).
    const double rMax = z - bound > z0 + f.coneHeightM ? f.topRadiusM - clearance : funnelInnerRadiusAt(f, z) - clearance / cosTheta;
    if (rMax <= 0 || rIn <= 0) continue;
    const double ox = (level % 3) * 0.5 * spacing, oy = (level % 3) * spacing / (2 * std::sqrt(3.0));
    const double dy = spacing * std::sqrt(3.0) / 2;
    const int n = static_cast<int>(rMax / spacing) + 2;
    for (int j = -n; j <= n; ++j) {
      for (int i = -n; i <= n; ++i) {
        const double x = i * spacing + (j & 1) * 0.5 * spacing + ox, y = j * dy + oy;
        if (std::hypot(x, y) <= rMax) sites.push_back({f.centreXM + x, f.centreYM + y, z});
      }
    }
  }
  r.siteCapacity = static_cast<int>(sites.size());
  // Bottom-up, and within a level in a fixed order: layer 0 is poured first.
  std::stable_sort(sites.begin(), sites.end(), [](const Vec3d& a, const Vec3d& b) { return a.z < b.z; });

  size_t next = 0;
  for (size_t li = 0; li < scene.fill.layers.size(); ++li) {
    const Layer& layer = scene.fill.layers[li];
    size_t count = static_cast<size_t>(std::max(0, layer.grainCount));
    if (layer.grainCount <= 0 && layer.heightM > 0) {
      const double zStart = next < sites.size() ? sites[next].z : zTop;
      count = 0;
      while (next + count < sites.size() && sites[next + count].z < zStart + layer.heightM) ++count;
    }
    if (next + count > sites.size()) {
      r.error = "fill.layers[" + std::to_string(li) + "]: the funnel holds at most " + std::to_string(sites.size()) +
                " grains on the fill lattice, the layers ask for " + std::to_string(next + count) +
                " (make the funnel larger or the layers smaller)";
      r.grains.clear();
      return r;
    }
    for (size_t k = 0; k < count; ++k, ++next) {
      GrainInit g;
      g.clump = makeClump(shape, shape.kind, scene.grainMaterial.densityKgPerM3, rng);
      g.positionM = sites[next];
      g.orientation = randomRotation(rng);
      g.layer = static_cast<int>(li);
      g.region = kRegionFunnel;
      r.grains.push_back(std::move(g));
    }
  }
  return r;
}

}  // namespace sp
