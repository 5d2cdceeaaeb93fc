#pragma once
// checkpoint.bin of a run folder: a SolverCheckpoint in a small versioned
// binary format (magic, version, then length-prefixed little-endian arrays
// and a trailing FNV-1a checksum of everything before it), written
// atomically, so a run killed at any moment leaves either the previous
// checkpoint or the new one, never a part.
#include <cstdint>
#include <optional>
#include <string>

#include "solver/checkpoint.h"

namespace sp::io {

/// What of the run folder belongs to a checkpoint (the run command's side):
/// resume keeps exactly this much of energy.csv and of the .pvd's frames
/// and drops the rest, and the jammed-outlet monitor goes on where it was.
struct RunProgress {
  std::int64_t energyBytes = 0;  // energy.csv's length, header included [bytes]
  std::int64_t energyRows = 0;   // its rows after the header
  std::int64_t frames = 0;       // frames listed in sandpile.pvd
  // FlowMonitor::State
  std::uint8_t flowReported = 0, flowOpened = 0;
  double flowLastLeftS = 0;
  std::int32_t flowLastInFunnel = -1;
  std::string eventsJson = "[]";  // run.json's "events" so far
};

/// The bytes of a checkpoint file.
std::string encodeCheckpoint(const SolverCheckpoint& c, const RunProgress& progress = {});
/// Parses them; on a bad, truncated or corrupted file returns nullopt and
/// sets `error` (what is wrong, and at which byte). `progress`, if given,
/// receives the run folder's side.
std::optional<SolverCheckpoint> decodeCheckpoint(const std::string& bytes, std::string& error, RunProgress* progress = nullptr);

/// Writes path atomically (throws std::runtime_error naming the file).
void writeCheckpointFile(const std::string& path, const SolverCheckpoint& c, const RunProgress& progress = {});
/// Reads and checks path; nullopt and `error` ("PATH: message") on failure.
std::optional<SolverCheckpoint> readCheckpointFile(const std::string& path, std::string& error, RunProgress* progress = nullptr);

}  // namespace sp::io
