#pragma once
// A run folder (design.md section 3): scene.json, run.json, energy.csv,
// sandpile.pvd, frames/frame_NNNNNN.vtu, final_grains.csv, funnel.vtp. Every
// file is replaced atomically (io/atomic_file.h), so a run stopped at any
// point leaves only complete files. Write failures throw std::runtime_error
// naming the file.
#include <array>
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
  /// Reopens the run folder `dir` to go on from simulation time `timeS` (its
  /// checkpoint): keeps the energy.csv rows and the .pvd frames up to that
  /// time, removes the files of later frames and left-over temporaries, so
  /// the run goes on without a gap or a duplicate row. nullopt and `error`
  /// (naming the file) when the folder is not a run or its files are bad.
  static std::optional<RunFolder> resume(const std::string& dir, double timeS, std::string& error);

  const std::string& dir() const { return dir_; }
  /// dir/name
  std::string path(const std::string& name) const;

  void writeScene(const nlohmann::json& scene);   // scene.json
  void writeRunInfo(const nlohmann::json& info);  // run.json

  /// Keeps the row in memory; flushEnergy() rewrites energy.csv with all rows.
  /// A sample with a NaN or inf (the state a numerical failure stopped at) is
  /// left out, and so is such a snapshot by writeFrame() (which then returns
  /// "") and writeFinalGrains(): run.json's diagnostic describes that state.
  void appendEnergy(const EnergySample& sample);
  /// Samples and snapshots left out because they were not finite.
  int skippedNonFinite() const { return skippedNonFinite_; }
  void flushEnergy();
  size_t energyRows() const { return energy_.size(); }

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

  std::string dir_;
  std::vector<std::string> energy_;  // formatted rows
  std::vector<std::pair<double, std::string>> frames_;
  int skippedNonFinite_ = 0;
};

/// The layer colours of a scene, indexed by layer.
std::vector<std::array<double, 3>> layerColors(const Scene& scene);

}  // namespace sp::io
