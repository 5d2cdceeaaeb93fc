#pragma once
// A run folder (design.md section 3): scene.json, run.json, energy.csv,
// sandpile.pvd, frames/frame_NNNNNN.vtu, final_grains.csv, funnel.vtp. Every
// file is replaced atomically (io/atomic_file.h), so a run stopped at any
// point leaves only complete files. Write failures throw std::runtime_error
// naming the file.
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/backend.h"
#include "solver/scene.h"

namespace sp::io {

struct FrameOptions {
  bool force = false;        // adds the point array `force` (Snapshot::sphereForceN) [N]
  bool orientation = false;  // adds `orientation`: the grain's quaternion (x, y, z, w) per sphere
  // ParaView layouts (io/pvtu_writer.h, docs/paraview.md):
  int partitions = 1;        // > 1: frames/frame_NNNNNN.pvtu with this many spatial pieces frame_NNNNNN_K.vtu
  bool perGrain = false;     // one Float32 point per grain (orientation + child offsets) instead of per sphere
};

/// Every value finite (a run folder holds no NaN or inf: docs/bad-input.md).
bool finiteSample(const EnergySample& sample);
bool finiteSnapshot(const Snapshot& snapshot);

/// The energy.csv header (design.md section 3), without a newline.
const char* energyCsvHeader();
/// One energy.csv row, full precision, without a newline.
std::string energyCsvRow(const EnergySample& s);

class RunFolder {
 public:
  /// Makes (or reuses) `dir` and its `frames/` folder. An existing non-empty
  /// folder is refused unless `force`; with force the previous run's files
  /// (the ones listed above, frames/frame_*.vtu and analysis/) are removed and
  /// anything else is left alone. On failure returns nullopt and sets `error`.
  static std::optional<RunFolder> create(const std::string& dir, bool force, std::string& error);
  /// Reopens the run folder `dir` to go on from its checkpoint at
  /// simulation time `timeS`, keeping exactly what the checkpoint says
  /// belongs to it: the first `energyBytes` of energy.csv (`energyRows`
  /// rows, the last at `timeS`; later bytes, a row cut by a kill among them,
  /// are truncated) and the first `frames` frames of the .pvd (later frames'
  /// files go, also ones written before a kill stopped the .pvd), and
  /// removing left-over temporaries, so the run goes on without a gap or a
  /// duplicate row. nullopt and `error` (naming the file) when the folder is
  /// not a run or its files do not belong to the checkpoint.
  static std::optional<RunFolder> resume(const std::string& dir, double timeS, std::int64_t energyBytes, std::int64_t energyRows,
                                         std::int64_t frames, std::string& error);

  const std::string& dir() const { return dir_; }
  /// dir/name
  std::string path(const std::string& name) const;

  void writeScene(const nlohmann::json& scene);   // scene.json
  void writeRunInfo(const nlohmann::json& info);  // run.json

  /// Keeps the row until flushEnergy(), which appends the rows kept since
  /// the last flush to energy.csv and syncs it to disk: the writer holds at
  /// most one frame interval of rows, and a run's writing costs the same
  /// per row however long it is. (energy.csv is made, with its header,
  /// when the first row is flushed.) A sample with a NaN or inf (the state
  /// a numerical failure stopped at) is left out, and so is such a snapshot
  /// by writeFrame() (which then returns "") and writeFinalGrains():
  /// run.json's diagnostic describes that state.
  void appendEnergy(const EnergySample& sample);
  /// Samples and snapshots left out because they were not finite.
  int skippedNonFinite() const { return skippedNonFinite_; }
  void flushEnergy();
  /// Rows appended (flushed or not), and the bytes and rows on disk.
  size_t energyRows() const { return size_t(energyRowsOnDisk_ + pendingRows_); }
  std::int64_t energyBytesOnDisk() const { return energyBytesOnDisk_; }
  std::int64_t energyRowsOnDisk() const { return energyRowsOnDisk_; }

  /// Called after each write that a stop may fall behind: "energy" (rows
  /// flushed), "frame" (a frame's files), "pvd" (the .pvd rewritten). For
  /// the tests that stop a run at each write boundary in turn.
  void setWriteHook(std::function<void(const char* boundary)> hook) { writeHook_ = std::move(hook); }

  /// Writes frames/frame_NNNNNN.vtu (N = frames written so far; .pvtu plus
  /// pieces when options.partitions > 1) and rewrites sandpile.pvd listing
  /// every frame. layerColors[layer] is the RGB (0..1) of
  /// a layer; grains of other layers are grey. Returns the frame's path.
  std::string writeFrame(const Snapshot& snapshot, const std::vector<std::array<double, 3>>& layerColors,
                         const FrameOptions& options = {});
  /// (simulation time, path relative to dir) of every frame written so far.
  const std::vector<std::pair<double, std::string>>& frames() const { return frames_; }

  /// final_grains.csv: grain_id,x,y,z,layer,region of every grain centre.
  void writeFinalGrains(const Snapshot& snapshot);
  /// funnel.vtp: funnel wall (part 0) and floor square (part 1).
  void writeFunnelGeometry(const Scene& scene);

 private:
  explicit RunFolder(std::string dir) : dir_(std::move(dir)) {}
  void writeText(const std::string& name, const std::string& text);
  void writePvd();

  void wrote(const char* boundary) {
    if (writeHook_) writeHook_(boundary);
  }

  std::string dir_;
  std::string pendingEnergy_;  // formatted rows not yet appended to energy.csv
  std::int64_t pendingRows_ = 0, energyRowsOnDisk_ = 0, energyBytesOnDisk_ = 0;
  std::function<void(const char*)> writeHook_;
  std::vector<std::pair<double, std::string>> frames_;
  int skippedNonFinite_ = 0;
};

/// The layer colours of a scene, indexed by layer.
std::vector<std::array<double, 3>> layerColors(const Scene& scene);

}  // namespace sp::io
