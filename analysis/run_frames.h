#pragma once
// The frames of a run folder for the flank check (analysis/flank_check.h):
// DIR/sandpile.pvd and the frames/*.vtu it lists, read with io/run_reader,
// one frame at a time (a paper-scale run's frames do not fit in memory
// together). Grain centres are the mean of each grain's sphere points
// (point array grain_id; region from the point array region).
#include <filesystem>
#include <span>
#include <string>

#include "analysis/flank_check.h"

namespace sp::analysis {

// One frame's grains. Throws AnalysisError naming the file when it cannot be
// read or lacks the grain_id or region point arrays.
FrameGrains readFrameGrains(const std::filesystem::path& vtu, double time);

// The flank check of a run folder against the given energy avalanches.
// Throws AnalysisError (naming the file) when sandpile.pvd or a frame cannot
// be read, when the frames are too few or the pile too small.
FlankCheck checkFlankOfRunFolder(const std::filesystem::path& runDir, std::span<const Avalanche> events, double pourStart,
                                 double pourEnd, const FlankOptions& opt = {});

}  // namespace sp::analysis
