#pragma once
// A settled-pile stand-in for benchmarks: spheres (or tetrahedral clumps) on
// an FCC lattice resting on the floor, spaced so neighbours just touch, at
// rest under gravity. Every sphere has its full set of contacts, which is
// the work a settled pile costs per step.
#include <cmath>

#include "solver/backend.h"

namespace sp::bench {

// Offset of lattice site (i, j, k): square layers, every other layer shifted
// by half a spacing in x and y and stacked at spacing / sqrt 2 (body-centred).
inline Vec3d latticeSite(int i, int j, int k, double spacing) {
  const double shift = (k & 1) ? 0.5 * spacing : 0.0;
  return {i * spacing + shift, j * spacing + shift, k * spacing / std::sqrt(2.0)};
}

// The lattice spacing at which identically oriented clumps' nearest spheres
// are 0.999 diameters apart (found by bisection over the 26 neighbours).
inline double touchingSpacing(const ClumpGeometry& c, double diameter) {
  const auto closest = [&](double spacing) {
    double best = 1e30;
    for (int k = -1; k <= 1; ++k)
      for (int j = -1; j <= 1; ++j)
        for (int i = -1; i <= 1; ++i) {
          if (!i && !j && !k) continue;
          const Vec3d o = latticeSite(i, j, k, spacing) - latticeSite(0, 0, 0, spacing);
          for (const Vec3d& a : c.childOffsetsM)
            for (const Vec3d& b : c.childOffsetsM) best = std::min(best, length(o + b - a));
        }
    return best;
  };
  double lo = 0.5 * diameter, hi = 4 * diameter;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (closest(mid) < 0.999 * diameter ? lo : hi) = mid;
  }
  return hi;
}

inline Scene settledPileScene(int spheres, GrainShapeKind shape) {
  Scene s;
  s.name = "bench-pile";
  s.hasExplicitGrains = true;
  s.funnel.enabled = false;
  s.integration.policy = TimeStepPolicy::Warn;
  s.integration.timeStepS = 1e-5;
  for (auto* m : {&s.grainMaterial, &s.floorMaterial, &s.funnelMaterial}) m->youngsModulusPa = 1e6;
  const int perGrain = shape == GrainShapeKind::Sphere ? 1 : 4;
  const int grains = spheres / perGrain;
  const double d = s.shape.sphereDiameterM;
  s.shape.childDistanceSpread = 0.0;  // identical clumps, so one spacing makes them all touch
  std::mt19937_64 rng(1);
  const ClumpGeometry clump = makeClump(s.shape, shape, s.grainMaterial.densityKgPerM3, rng);
  const double spacing = shape == GrainShapeKind::Sphere ? 0.999 * d : touchingSpacing(clump, d);
  // Explicit grains are given in the nominal frame; the lattice above was
  // measured in the principal frame, so undo that rotation.
  const Vec4d& p = clump.principalFrame;
  const int side = int(std::ceil(std::cbrt(double(grains) / 0.5)));  // footprint side, height about half
  int placed = 0;
  for (int k = 0; placed < grains; ++k)
    for (int j = 0; j < side && placed < grains; ++j)
      for (int i = 0; i < side && placed < grains; ++i, ++placed) {
        ExplicitGrain g;
        g.positionM = latticeSite(i, j, k, spacing) + Vec3d{0, 0, boundingRadius(clump) * 0.999};
        g.shape = shape;
        g.orientation = p;
        s.grains.push_back(g);
      }
  const double extent = side * spacing + 0.01;
  s.domain.minM = {-0.01, -0.01, -0.005};
  s.domain.maxM = {extent, extent, extent};
  return s;
}

}  // namespace sp::bench
