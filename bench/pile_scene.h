#pragma once
// A settled-pile stand-in for benchmarks: spheres (or tetrahedral clumps) on
// an FCC lattice resting on the floor, spaced so neighbours just touch, at
// rest under gravity. Every sphere has its full set of contacts, which is
// the work a settled pile costs per step.
#include <cmath>

#include "solver/backend.h"

namespace sp::bench {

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
  // Clumps need their bounding size as lattice spacing; spheres touch at 0.999 d.
  const double spacing = shape == GrainShapeKind::Sphere ? 0.999 * d : 2.0 * (s.shape.childDistanceRatio * d + 0.5 * d) * 0.98;
  const int side = int(std::ceil(std::cbrt(double(grains) / 0.5)));  // footprint side, height about half
  int placed = 0;
  for (int k = 0; placed < grains; ++k)
    for (int j = 0; j < side && placed < grains; ++j)
      for (int i = 0; i < side && placed < grains; ++i, ++placed) {
        ExplicitGrain g;
        const double ox = (k % 2) * 0.5 * spacing, oy = (k % 2) * 0.5 * spacing;
        g.positionM = {i * spacing + ox, j * spacing + oy, 0.5 * d * 0.999 + k * spacing / std::sqrt(2.0)};
        g.shape = shape;
        s.grains.push_back(g);
      }
  const double extent = side * spacing + 0.01;
  s.domain.minM = {-0.01, -0.01, -0.005};
  s.domain.maxM = {extent, extent, extent};
  return s;
}

}  // namespace sp::bench
