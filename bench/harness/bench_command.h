#pragma once
// `sandpile bench`: the speed-against-error sweep (docs/speed-vs-error.md).
// Each case is the bench pour with one thing changed (time step, integrator,
// precision, grain shape, damping source, backend, a saving); it is timed and
// compared with a reference run of the same physics (double precision,
// velocity-verlet, time step / reference_divisor). Optionally the peers
// (LIGGGHTS, LAMMPS; bench/peers/) run two sphere scenes beside ours: the
// settling block and the settled dense pile (bench/harness/bench_peers.h).
#include <string>
#include <vector>

namespace sp {

struct BenchOptions {
  std::string outputDir = "bench-results";
  bool force = false;
  bool quiet = false;
  bool quick = false;            // a small scene and a few cases (the CLI test)
  int grains = 1000;             // grains in the bench pour (4 equal layers)
  double durationS = 0.25;       // simulated time of each case [s]
  int threads = 1;               // per-core figures by default
  std::vector<std::string> backends{"cpu"};  // cpu, gpu
  int referenceDivisor = 10;     // reference time step = case time step / this
  std::vector<std::string> only; // run only these cases (and their references)
  bool peers = false;            // run bench/peers/ on the sphere scene
  bool peersOnly = false;        // only the peer comparison, no sweep
  int peerSpheres = 2000;
  double peerDurationS = 0.06;   // [s]
  std::string peersDir;          // default: the source tree's bench/peers
  std::vector<std::string> peerCases{"block", "dense"};  // which peer cases run
  int peerDenseSpheres = 40000;  // spheres poured for the dense case
  int peerWarmupSteps = 500;     // dense case: untimed steps before the timed run
  int peerTimedSteps = 2000;     // dense case: timed steps
  std::string peerDenseState;    // dense case: use this settled state file
};

/// Exit codes: 0 ok, 2 bad options (nothing written), 1 other failure.
int runBenchCommand(const BenchOptions& options);
/// `sandpile bench --list`: the cases the options select, one per line.
int printBenchCases(const BenchOptions& options);

}  // namespace sp
