#include "solver/fill.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "solver/contact_law.h"

namespace sp {

// Bounding radius of a fill grain: the largest child distance plus the
// sphere radius (the spread can only push a child out to a (1 + spread)).
static double fillGrainBound(const GrainShape& shape) {
  const double radius = 0.5 * shape.sphereDiameterM;
  const double childMax = shape.kind == GrainShapeKind::Tetrahedron
                              ? shape.childDistanceRatio * shape.sphereDiameterM * (1 + shape.childDistanceSpread)
                              : 0.0;
  return childMax + radius;
}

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

ImpactZone impactZone(const Scene& scene) {
  ImpactZone z;
  if (scene.fill.apexFeed() && !scene.hasExplicitGrains) {
    // A released grain lands on the apex and comes to rest within a grain
    // size or two of it.
    z.centreXM = scene.fill.source.centreXM;
    z.centreYM = scene.fill.source.centreYM;
    z.radiusM = scene.fill.source.radiusM + kImpactZoneApexBounds * fillGrainBound(scene.shape);
    return z;
  }
  const Funnel& f = scene.funnel;
  if (!f.enabled || scene.hasExplicitGrains) return z;
  z.centreXM = f.centreXM;
  z.centreYM = f.centreYM;
  z.radiusM = kImpactZoneOutletRadii * f.outletRadiusM;
  return z;
}

double grainLandingEnergyJ(const Scene& scene) {
  const Funnel& f = scene.funnel;
  const bool apex = scene.fill.apexFeed();
  if ((!f.enabled && !apex) || scene.hasExplicitGrains) return 0;
  std::mt19937_64 rng(scene.seed);
  const ClumpGeometry c = makeClump(scene.shape, scene.shape.kind, scene.grainMaterial.densityKgPerM3, rng);
  const Vec3d& g = scene.gravityMps2;
  // The apex source: the drop plus a grain size of roll before it stops.
  const double h = apex ? scene.fill.source.dropHeightM + 2 * fillGrainBound(scene.shape) : f.outletHeightM;
  return c.massKg * std::sqrt(g.x * g.x + g.y * g.y + g.z * g.z) * h;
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

InsertionRegion insertionRegion(const Scene& scene) {
  InsertionRegion r;
  const Funnel& f = scene.funnel;
  r.centreXM = f.centreXM;
  r.centreYM = f.centreYM;
  r.grainBoundM = fillGrainBound(scene.shape);
  const double b = r.grainBoundM;
  if (scene.fill.source.kind == FillSourceKind::Apex) {
    const FillSource& src = scene.fill.source;
    r.centreXM = src.centreXM;
    r.centreYM = src.centreYM;
    r.radiusM = src.radiusM;
    r.followsApex = true;
    r.dropHeightM = src.dropHeightM;
    r.apexSearchRadiusM = src.radiusM + 2 * b;
    if (f.enabled)
      r.error = "fill.source.kind \"apex\" drops grains onto the pile from above: funnel.enabled must be false";
    setApexBand(r, 0.0);
    return r;
  }
  if (!f.enabled) {
    r.error = "fill.mode \"continuous\" inserts grains at the top of the funnel: funnel.enabled must be true";
    return r;
  }
  const double z0 = f.outletHeightM;
  const double zTop = z0 + f.coneHeightM + f.cylinderHeightM;
  // The band's top keeps the bounding sphere below the funnel top; its
  // bottom is kInsertionBandDiameters grain sizes lower, but never below
  // one bounding radius above the outlet.
  r.zHighM = zTop - b;
  r.zLowM = std::max(r.zHighM - kInsertionBandDiameters * 2 * b, z0 + b);
  // A centre at radius rho and height z is (R(z) - rho) cos(theta) from the
  // cone's inner surface (and topRadius - rho from a cylinder above it);
  // R grows with z, so the radius at the band's bottom holds for all of it.
  const double cosTheta = std::cos(f.halfAngleDeg() * std::numbers::pi / 180.0);
  r.radiusM = funnelInnerRadiusAt(f, r.zLowM) - b / cosTheta;
  if (!(r.zHighM >= r.zLowM) || !(r.radiusM >= 0)) {
    r.error = "fill.mode \"continuous\": the top of the funnel cannot hold one grain (bounding radius " + std::to_string(b) +
              " m; inner radius " + std::to_string(funnelInnerRadiusAt(f, r.zHighM)) + " m at z = " + std::to_string(r.zHighM) +
              " m, funnel.cone_height_m + cylinder_height_m = " + std::to_string(f.coneHeightM + f.cylinderHeightM) +
              " m); make funnel.top_radius_m or the funnel taller, or the grains smaller";
    r.radiusM = 0;
  }
  r.radiusM = std::max(r.radiusM, 0.0);
  return r;
}

void setApexBand(InsertionRegion& region, double apexTopM) {
  region.zLowM = apexTopM + region.dropHeightM + region.grainBoundM;
  region.zHighM = region.zLowM + region.grainBoundM;
}

double apexReleaseCeilingM(const Scene& scene) {
  const double top = scene.plate.bounded() ? scene.plate.radiusM : scene.domain.maxM.z;
  const double b = fillGrainBound(scene.shape);
  return top + scene.fill.source.dropHeightM + 2 * b;
}

bool Fill::layerRates() const {
  for (const Layer& l : layers)
    if (l.insertionRateGrainsPerS > 0) return true;
  return false;
}

// Hexagonal layers (ABC stacking offsets) of sites whose bounding sphere
// (radius bound) is inside the funnel's inner surface and above the gate,
// bottom-up and within a level in a fixed order: layer 0 is poured first.
// The continuous fill uses them only to turn a layer's height_m into a
// grain count.
static std::vector<Vec3d> fillLattice(const Funnel& f, double bound, double latticeGapRatio) {
  const double spacing = 2 * bound * (1 + latticeGapRatio);
  const double clearance = bound * (1 + latticeGapRatio);
  const double cosTheta = std::cos(f.halfAngleDeg() * std::numbers::pi / 180.0);
  const double z0 = f.outletHeightM;
  const double zTop = z0 + f.coneHeightM + f.cylinderHeightM;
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
  std::stable_sort(sites.begin(), sites.end(), [](const Vec3d& a, const Vec3d& b) { return a.z < b.z; });
  return sites;
}

FillResult buildInitialGrains(const Scene& scene) {
  if (scene.hasExplicitGrains) return fromExplicit(scene);
  FillResult r;
  const Funnel& f = scene.funnel;
  const GrainShape& shape = scene.shape;
  const bool continuous = scene.fill.mode == FillMode::Continuous;
  std::mt19937_64 rng(scene.seed);
  const double bound = fillGrainBound(shape);
  const double zTop = f.outletHeightM + f.coneHeightM + f.cylinderHeightM;
  InsertionRegion region;
  if (continuous) {
    region = insertionRegion(scene);
    if (!region.error.empty()) {
      r.error = region.error;
      return r;
    }
    if (!(scene.fill.insertionRateGrainsPerS > 0)) {
      r.error = "fill.insertion_rate_grains_per_s must be > 0 in \"continuous\" mode";
      return r;
    }
  }

  const std::vector<Vec3d> sites = fillLattice(f, bound, scene.fill.latticeGapRatio);
  r.siteCapacity = static_cast<int>(sites.size());

  size_t next = 0;  // lattice sites used so far (gate; continuous: by height_m layers)
  const bool apex = continuous && region.followsApex;
  // With layers of their own rates, grain k of layer l is due at the layer's
  // start plus k / its rate; otherwise at (its place in the pour) / rate.
  const bool layerRates = scene.fill.layerRates();
  double layerStartS = 0;
  for (size_t li = 0; li < scene.fill.layers.size(); ++li) {
    const Layer& layer = scene.fill.layers[li];
    const double layerRate = layer.insertionRateGrainsPerS > 0 ? layer.insertionRateGrainsPerS : scene.fill.insertionRateGrainsPerS;
    if (apex && layer.grainCount <= 0) {
      r.error = "fill.layers[" + std::to_string(li) + "].height_m: the apex source has no funnel to measure a height in; "
                "give the layer a grain_count";
      r.grains.clear();
      return r;
    }
    size_t count = static_cast<size_t>(std::max(0, layer.grainCount));
    if (layer.grainCount <= 0 && layer.heightM > 0) {
      const double zStart = next < sites.size() ? sites[next].z : zTop;
      count = 0;
      while (next + count < sites.size() && sites[next + count].z < zStart + layer.heightM) ++count;
    }
    // A continuous pour may hold more grains than the funnel: only the
    // height_m layers, measured on the lattice, are bounded by it.
    const bool onLattice = !continuous || (layer.grainCount <= 0 && layer.heightM > 0);
    if (onLattice && next + count > sites.size()) {
      r.error = "fill.layers[" + std::to_string(li) + "]: the funnel holds at most " + std::to_string(sites.size()) +
                " grains on the fill lattice, the layers ask for " + std::to_string(next + count) +
                " (make the funnel larger or the layers smaller)";
      r.grains.clear();
      return r;
    }
    if (continuous && !onLattice) {
      // The pour has no lattice, but a height_m layer above this one is
      // measured as the gate fill measures it: from where this one ends.
      next = std::min(next + count, sites.size());
    } else if (continuous && count == 0) {
      r.error = "fill.layers[" + std::to_string(li) + "].height_m: the funnel's fill lattice has no room left for it above the "
                "layers below (" + std::to_string(sites.size()) + " sites); give the layer a grain_count instead";
      r.grains.clear();
      return r;
    }
    for (size_t k = 0; k < count; ++k) {
      GrainInit g;
      g.clump = makeClump(shape, shape.kind, scene.grainMaterial.densityKgPerM3, rng);
      if (continuous) {
        // Grain k of the pour is due at k / rate; its position is drawn when
        // it goes in (the backend), its orientation now (seeded, uniform).
        g.queued = true;
        g.dueTimeS = layerRates ? layerStartS + double(k) / layerRate
                                : double(r.grains.size()) / scene.fill.insertionRateGrainsPerS;
        g.positionM = {region.centreXM, region.centreYM, apex ? apexReleaseCeilingM(scene) : region.zHighM};
        g.velocityMps = {0, 0, apex ? 0.0 : -kInsertionSpeedMps};  // the apex source releases at rest
        if (onLattice) ++next;
      } else {
        g.positionM = sites[next++];
      }
      g.orientation = randomRotation(rng);
      g.layer = static_cast<int>(li);
      g.region = apex ? kRegionStream : kRegionFunnel;
      r.grains.push_back(std::move(g));
    }
    if (layerRates) layerStartS += double(count) / layerRate;
  }
  return r;
}

}  // namespace sp
