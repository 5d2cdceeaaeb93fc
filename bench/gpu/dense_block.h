#pragma once
// A settled-pile-like benchmark scene: a dense block of grains resting on the
// floor, neighbours slightly overlapping, under gravity, for the GPU benches.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "solver/backend.h"
#include "solver/clump.h"

namespace sp::bench {

struct DenseBlock {
  Scene scene;
  std::vector<GrainInit> grains;
  ResolvedModel model;
};

/// About `spheres` spheres on a cubic lattice, a block 8 times wider than
/// tall, on the floor. Single spheres (the default of the benches): spacing
/// 0.995 d, so every sphere has its 6 neighbours in contact (a settled random
/// pile has about 6 too). Tetrahedral clumps (4 spheres each, random
/// orientations): spacing 0.94 of the clump's bounding diameter, a looser
/// block with fewer contacts.
inline DenseBlock denseBlock(long spheres, bool tetrahedra, std::uint64_t seed = 1) {
  DenseBlock b;
  Scene& s = b.scene;
  s.name = "dense-block";
  s.hasExplicitGrains = true;
  s.funnel.enabled = false;
  s.fill.layers.clear();
  s.integration.policy = TimeStepPolicy::Warn;
  s.integration.scheme = Integrator::SymplecticEuler;
  const double d = s.shape.sphereDiameterM, r = 0.5 * d;
  std::mt19937_64 rng(seed);
  const long grains = tetrahedra ? std::max(1L, spheres / 4) : std::max(1L, spheres);
  ClumpGeometry single = makeClumpFromOffsets({Vec3d(0, 0, 0)}, r, s.grainMaterial.densityKgPerM3);
  // Clumps: their bounding diameter less a little, so some neighbours touch.
  double spacing = 0.995 * d;
  if (tetrahedra) {
    const ClumpGeometry probe = makeClump(s.shape, GrainShapeKind::Tetrahedron, s.grainMaterial.densityKgPerM3, rng);
    spacing = 0.94 * 2 * boundingRadius(probe);
  }
  const long side = std::max(1L, long(std::ceil(std::sqrt(double(grains) / 8.0))));  // a block 8x wider than tall
  const long perLayer = side * side;
  const long layers = (grains + perLayer - 1) / perLayer;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (long g = 0; g < grains; ++g) {
    const long layer = g / perLayer, i = (g % perLayer) % side, j = (g % perLayer) / side;
    GrainInit gi;
    gi.clump = tetrahedra ? makeClump(s.shape, GrainShapeKind::Tetrahedron, s.grainMaterial.densityKgPerM3, rng) : single;
    gi.positionM = {(double(i) - 0.5 * double(side)) * spacing, (double(j) - 0.5 * double(side)) * spacing,
                    0.5 * spacing + double(layer) * spacing};
    const double u1 = u(rng), u2 = u(rng) * 6.283185307179586, u3 = u(rng) * 6.283185307179586;
    gi.orientation = {std::sqrt(1 - u1) * std::sin(u2), std::sqrt(1 - u1) * std::cos(u2), std::sqrt(u1) * std::sin(u3),
                      std::sqrt(u1) * std::cos(u3)};
    gi.region = kRegionPile;
    b.grains.push_back(std::move(gi));
  }
  const double half = 0.5 * double(side) * spacing + 10 * d;
  s.domain.minM = {-half, -half, -5 * d};
  s.domain.maxM = {half, half, double(layers) * spacing + 20 * d};
  b.model = resolveModel(s, b.grains);
  return b;
}

}  // namespace sp::bench
