#pragma once
// Initial grains of a scene: the funnel filled layer by layer on a lattice of
// non-overlapping sites, or the scene's explicit grain list.
#include <string>
#include <vector>

#include "solver/clump.h"
#include "solver/scene.h"

namespace sp {

enum Region : int { kRegionFunnel = 0, kRegionStream = 1, kRegionPile = 2 };

struct GrainInit {
  ClumpGeometry clump;
  Vec3d positionM, velocityMps, angularVelocityRadps;
  Vec4d orientation{0, 0, 0, 1};  // principal body frame -> world
  int layer = 0;
  int region = kRegionStream;
};

struct FillResult {
  std::vector<GrainInit> grains;
  std::string error;        // non-empty: the scene cannot be filled (names the key)
  int siteCapacity = 0;     // lattice sites available in the funnel
};

/// Builds the initial grains, reproducibly from scene.seed.
FillResult buildInitialGrains(const Scene& scene);

/// Inner radius of the funnel at height z (cone, then cylinder) [m].
double funnelInnerRadiusAt(const Funnel& f, double z);

/// Region of a grain from its position (pile is sticky and set by contacts).
int regionFromPosition(const Scene& scene, const Vec3d& p);

}  // namespace sp
