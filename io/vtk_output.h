#pragma once
// VTK XML output (binary, zlib-compressed, appended), each file written to a
// temporary name in its folder and renamed into place.
#include <array>
#include <string>
#include <vector>

#include "io/funnel_mesh.h"
#include "io/run_writer.h"

namespace sp::io {

/// One point per sphere, VTK_VERTEX cells, point arrays grain_id, layer,
/// color (RGB unsigned char), radius, velocity, angular_velocity, speed,
/// region (+ force, orientation by option); field data TIME and STEP.
/// Returns false and sets `error` on failure (nothing is left at `path`).
bool writeSnapshotVtu(const std::string& path, const Snapshot& snapshot,
                      const std::vector<std::array<double, 3>>& layerColors, const FrameOptions& options,
                      std::string& error);

/// The mesh's triangles as polygons plus the floor as one quad (part 1), cell
/// array `part`.
bool writeGeometryVtp(const std::string& path, const TriangleMesh& funnel,
                      const std::array<std::array<double, 3>, 4>& floor, std::string& error);

}  // namespace sp::io
