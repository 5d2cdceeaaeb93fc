#pragma once
// Frame layouts for ParaView beyond the plain per-sphere .vtu of
// io/vtk_output.h (docs/paraview.md):
//  - per-grain frames: one point per grain (Float32) with the grain's
//    orientation quaternion and its clump's child offsets in the body frame,
//    so that ParaView rebuilds every sphere (resources/paraview/open_run.py);
//  - partitioned frames: frame_NNNNNN.pvtu plus N pieces frame_NNNNNN_K.vtu,
//    one per spatial block, for MPI-parallel pvbatch / pvserver.
// Every file is written atomically; the .pvtu last, after all its pieces.
#include <array>
#include <string>
#include <vector>

#include "io/run_writer.h"

namespace sp::io {

/// One point per grain at grainPositionM, VTK_VERTEX cells, Float32 point
/// arrays: grain_id (Int32), layer (Int32), color (UInt8 RGB), region (Int32),
/// radius (sphere radius), velocity, angular_velocity, orientation (x, y, z,
/// w: body to world), child_count (UInt8), child_offsets (Int16, 3 * max
/// children components: child k's offset from the grain centre in the body
/// frame in units of the field data CHILD_OFFSET_SCALE [m], world = centre +
/// R(orientation) offset * scale; grains with fewer children repeat child 0),
/// and `force` (sum over the grain's spheres) when options.force. Field data
/// TIME, STEP, SPHERES (sphere count), CHILD_OFFSET_SCALE. Returns false and sets
/// `error` on failure.
bool writeGrainVtu(const std::string& path, const Snapshot& snapshot,
                   const std::vector<std::array<double, 3>>& layerColors, const FrameOptions& options,
                   std::string& error);

/// The piece (0 .. parts-1) of every grain: grains sorted by centre along the
/// longest axis of the spheres' bounding box and cut at sphere-count
/// quantiles, so each piece holds about spheres/parts spheres and a clump is
/// never split.
std::vector<int> partitionGrains(const Snapshot& snapshot, int parts);

/// The grains with piece[g] == k and their spheres (grain indices renumbered).
Snapshot selectPiece(const Snapshot& snapshot, const std::vector<int>& piece, int k);

/// Writes `pvtuPath` (…/frame_NNNNNN.pvtu) and options.partitions pieces
/// next to it (…/frame_NNNNNN_K.vtu), each per sphere or per grain as
/// options.perGrain says. Returns false and sets `error` on failure.
bool writePartitionedFrame(const std::string& pvtuPath, const Snapshot& snapshot,
                           const std::vector<std::array<double, 3>>& layerColors, const FrameOptions& options,
                           std::string& error);

}  // namespace sp::io
