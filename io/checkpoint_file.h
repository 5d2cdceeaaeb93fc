#pragma once
// checkpoint.bin of a run folder: a SolverCheckpoint in a small versioned
// binary format (magic, version, then length-prefixed little-endian arrays
// and a trailing FNV-1a checksum of everything before it), written
// atomically, so a run killed at any moment leaves either the previous
// checkpoint or the new one, never a part.
#include <optional>
#include <string>

#include "solver/checkpoint.h"

namespace sp::io {

/// The bytes of a checkpoint file.
std::string encodeCheckpoint(const SolverCheckpoint& c);
/// Parses them; on a bad, truncated or corrupted file returns nullopt and
/// sets `error` (what is wrong, and at which byte).
std::optional<SolverCheckpoint> decodeCheckpoint(const std::string& bytes, std::string& error);

/// Writes path atomically (throws std::runtime_error naming the file).
void writeCheckpointFile(const std::string& path, const SolverCheckpoint& c);
/// Reads and checks path; nullopt and `error` ("PATH: message") on failure.
std::optional<SolverCheckpoint> readCheckpointFile(const std::string& path, std::string& error);

}  // namespace sp::io
