#pragma once
// Surface geometry of the funnel and the floor as plain triangles (no VTK),
// for funnel.vtp and for the GUI. The funnel wall is the solid the solver's
// contact sees: the meridional centre line (cone, then the optional cylinder)
// thickened by half the wall thickness on each side, with rounded rims,
// revolved around the funnel axis.
#include <array>
#include <vector>

#include "solver/scene.h"

namespace sp::io {

struct TriangleMesh {
  std::vector<std::array<double, 3>> points;   // [m]
  std::vector<std::array<int, 3>> triangles;   // counter-clockwise seen from outside the solid
  std::vector<int> part;                       // per triangle: 0 funnel, 1 floor
};

/// The closed meridional outline (r, z) of the funnel wall: inner surface
/// upwards, the top rim, the outer surface downwards, the outlet rim.
std::vector<std::array<double, 2>> funnelProfile(const Funnel& funnel, int rimSegments = 8);

/// The funnel wall revolved with `segments` around its axis (part 0). Empty when disabled.
TriangleMesh funnelMesh(const Funnel& funnel, int segments = 64, int rimSegments = 8);

/// The four corners (counter-clockwise seen from above) of the floor square
/// at z = 0 spanning the domain's x/y.
std::array<std::array<double, 3>, 4> floorQuad(const DomainBox& domain);

/// funnelMesh plus the floor as two triangles (part 1), or a bounded plate
/// (scene.plate) as a disc of `segments` triangles.
TriangleMesh sceneGeometryMesh(const Scene& scene, int segments = 64);

}  // namespace sp::io
