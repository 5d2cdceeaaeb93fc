#pragma once
// File reading and writing for the analysis of a run folder (design.md
// section 3): DIR/energy.csv and DIR/final_grains.csv in, DIR/analysis/ out.
// Writes are atomic: a temporary file in the same directory, then rename.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "analysis/angle_of_repose.h"
#include "analysis/energy_series.h"

namespace sp::analysis {

// Throws InputError(path, 0, 0, ...) when the file is missing or unreadable.
std::string readTextFile(const std::filesystem::path& path);

// DIR/energy.csv parsed; throws InputError naming the file, line and column.
EnergySeries readEnergyCsv(const std::filesystem::path& runDir);

// Parses final_grains.csv text (header grain_id,x,y,z,layer,region; parsed
// by name, unknown columns ignored). Throws InputError.
GrainPositions parseFinalGrainsCsv(std::string_view text, const std::string& source = "final_grains.csv");
// DIR/final_grains.csv, or nullopt with message saying why (missing file or
// the parse error).
std::optional<GrainPositions> readFinalGrains(const std::filesystem::path& runDir, std::string& message);

// Writes bytes to path through a temporary file in the same directory and a
// rename, so readers never see a half-written file. Throws std::runtime_error.
void writeFileAtomic(const std::filesystem::path& path, std::string_view bytes);

// DIR/analysis, created if needed. Throws std::runtime_error.
std::filesystem::path ensureAnalysisDir(const std::filesystem::path& runDir);

}  // namespace sp::analysis
