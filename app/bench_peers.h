#pragma once
// The peer comparison of `sandpile bench --peers`: one sphere scene (a block
// of spheres collapsing into a heap on the floor) run by our CPU backend and
// by LIGGGHTS and LAMMPS (bench/peers/run_peer.py), each at the bench time
// step and at time step / reference divisor, so that each code's error is
// measured against its own converged run, and ours also against our reference.
#include <nlohmann/json.hpp>
#include <string>

namespace sp {

struct PeerBenchOptions {
  int spheres = 2000;
  double durationS = 0.06;
  int referenceDivisor = 10;
  int threads = 1;
  std::string peersDir;   // bench/peers (empty: the source tree's)
  std::string outputDir;  // <bench folder>/peers
  bool quiet = false;
};

/// Runs the comparison, writes outputDir/peers.md and peers.csv, fills `out`.
/// Returns false with `error` set when the scene cannot be written or our
/// own runs fail; a missing or failing peer is a row with its failure.
bool runPeerBench(const PeerBenchOptions& options, nlohmann::json& out, std::string& error);

}  // namespace sp
