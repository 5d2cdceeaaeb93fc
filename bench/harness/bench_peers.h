#pragma once
// The peer comparison of `sandpile bench --peers`, two cases:
// - block: a block of spheres collapsing into a heap on the floor, run by our
//   CPU backend and by LIGGGHTS and LAMMPS (bench/peers/run_peer.py), each at
//   the bench time step and at time step / reference divisor, so that each
//   code's error is measured against its own converged run, and ours also
//   against our reference;
// - dense: a random pile of spheres poured into a cylinder and settled by our
//   solver once (cached as a file), then given to every code at rest: W
//   warm-up steps, T timed steps, history tangential models on
//   (bench_peers_dense.cpp).
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "solver/scene.h"
#include "solver/vec.h"

namespace sp {

struct DensePeerOptions {
  int spheres = 40000;     // spheres poured when the state is made here
  int warmupSteps = 500;   // untimed steps before the timed run
  int timedSteps = 2000;   // the timed run
  int scalingThreads = 2;  // our extra run for the thread-scaling figure
  int scalingPairs = 5;    // alternated 1-thread / scalingThreads runs of timedSteps / 10 steps whose median ratio is the figure
  /// A settled state to use (`--peer-dense-state`); empty: outputDir's
  /// dense_state.json when it was made by the same recipe, else pour one.
  std::string statePath;
};

struct PeerBenchOptions {
  int spheres = 2000;
  double durationS = 0.06;
  int referenceDivisor = 10;
  int threads = 1;
  std::string peersDir;   // bench/peers (empty: the source tree's)
  std::string outputDir;  // <bench folder>/peers
  bool quiet = false;
  bool block = true;      // the block case
  bool dense = true;      // the dense-pile case
  DensePeerOptions denseOptions;
};

/// Runs the selected cases, writes outputDir/peers.md, peers.csv (block) and
/// peers_dense.csv (dense), fills `out` ("rows": block, "dense": dense).
/// Returns false with `error` set when a scene cannot be written or our own
/// runs fail; a missing or failing peer is a row with its failure.
bool runPeerBench(const PeerBenchOptions& options, nlohmann::json& out, std::string& error);

/// A settled dense pile: sphere centres in a cylinder of radius
/// cylinderRadiusM about the z axis, on the floor z = 0.
struct DensePileState {
  double radiusM = 0;
  double cylinderRadiusM = 0;
  std::vector<Vec3d> positionM;
  nlohmann::json recipe;  // how it was made (a cached state is reused only for the same recipe)
  nlohmann::json settle;  // settling time, steps, speeds at the end
};

/// Reads a state file written by the dense case; false and `error` (what is
/// wrong, with the file name) when it is not one.
bool readDensePileState(const std::string& path, DensePileState& state, std::string& error);

/// Our scene of the dense case at the bench's friction and restitution:
/// the state's spheres at rest in its cylinder (bench/dense_benchmark.cpp
/// times the same scene).
Scene densePeerScene(const DensePileState& state);

/// Contacts of a state by geometry (centre distance < 2 R; a wall contact
/// when a sphere reaches the floor or the cylinder): mean contacts per sphere,
/// sphere-sphere contacts counted once for each of the two spheres.
struct DenseContactCount {
  double sphereSpherePerSphere = 0;
  double withWallsPerSphere = 0;
  int rattlers = 0;  // spheres without any contact
};
DenseContactCount countDenseContacts(const DensePileState& state);

/// The dense case (runPeerBench calls it): fills `out`, appends its
/// markdown section to `md`.
bool runDensePeerCase(const PeerBenchOptions& options, nlohmann::json& out, std::string& md, std::string& error);

/// The timing fields of a peer's result.json (bench/peers/run_peer.py writes
/// it for both cases) into any row with these members; false, with `failure`
/// set, when the file is missing or not JSON.
template <class Row>
bool readPeerResult(const std::string& path, const std::string& code, Row& row, nlohmann::json& result) {
  try {
    std::ifstream(path) >> result;
  } catch (const std::exception& e) {
    row.failure = "result.json: " + std::string(e.what());
    return false;
  }
  row.sphereStepsPerS = result.value("sphere_steps_per_s", 0.0);
  row.wallS = result.value("wall_s", 0.0);
  row.steps = result.value("steps", 0L);
  row.spheres = result.value("spheres", 0);
  row.version = code + " " + result.value("version", std::string("?"));
  row.contactModel = result.value("contact_model", std::string("?"));
  return true;
}

/// A CSV with a header row, as columns by name (bench_peers.cpp).
bool readPeerCsv(const std::string& path, std::vector<std::string>& names, std::vector<std::vector<double>>& cols);
const std::vector<double>* peerCsvColumn(const std::vector<std::string>& names, const std::vector<std::vector<double>>& cols,
                                         const std::string& name);

}  // namespace sp
