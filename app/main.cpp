// sandpile: the command-line front end (design.md section 3).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>
#include <new>
#include <nlohmann/json.hpp>

#include "app/run_command.h"
#ifdef SANDPILE_HAVE_ANALYSIS
#include "app/analyze_command.h"
#endif
#ifdef SANDPILE_HAVE_BENCH
#include "bench/harness/bench_command.h"
#include "app/calibrate_command.h"
#endif

// Under -DSANDPILE_SANITIZE=ON: fontconfig (loaded by Qt's font database
// when `analyze` draws its figures) keeps a few hundred bytes to the end of
// the process; not ours (the tests that draw carry the same suppression).
extern "C" const char* __lsan_default_suppressions() { return "leak:libfontconfig\n"; }

int main(int argc, char** argv) {
  // libgomp reads OMP_WAIT_POLICY and GOMP_SPINCOUNT when it loads, before
  // main. Its default spins 300,000 times at every barrier, which on a
  // shared 2-core machine (CI, a laptop running anything else) makes 2
  // threads several times slower than 1. Not spinning at all (passive) cost
  // 11 % on 2 free cores once a step took ~2 ms: a step has a dozen
  // parallel stages, and a thread that sleeps between two of them is woken
  // by an interrupt to its core (dense pile, 2 threads: 16.7e6
  // sphere-steps/s passive, 18.0e6 spinning 300 times, 18.5e6 spinning
  // without end; with a busy loop on the other core 9.7e6 passive, 9.5e6
  // at 300, 7.6e6 at 3,000; docs/performance.md). So a short spin that
  // bridges the gaps between stages, then sleep; set by re-executing once,
  // and a user's own setting of either wins.
  if (std::getenv("OMP_WAIT_POLICY") == nullptr && std::getenv("GOMP_SPINCOUNT") == nullptr) {
    setenv("GOMP_SPINCOUNT", "300", 1);
    execv("/proc/self/exe", argv);  // returns only on failure: carry on as we are
  }
  CLI::App app{"Sandpile: DEM simulation of a sand pile poured from a funnel"};
  app.require_subcommand(1);
  app.set_version_flag("--version", SANDPILE_VERSION);

  sp::RunOptions run;
  CLI::App* runCmd = app.add_subcommand("run", "simulate a scene and write a run folder (VTU/PVD frames, energy.csv, run.json)");
  runCmd->add_option("scene", run.scenePath, "scene JSON file (default: the built-in funnel scene)");
  runCmd->add_option("-o,--output", run.outputDir, "run folder (default: runs/<scene name>)");
  runCmd->add_option("--backend", run.backend, "cpu | gpu | auto");
  runCmd->add_option("--precision", run.precision, "CPU precision: double | float");
  runCmd->add_option("--duration", run.durationS, "simulated time [s], overrides integration.duration_s");
  runCmd->add_option("--threads", run.threads, "CPU threads (0: all cores)");
  runCmd->add_flag("--force", run.force, "overwrite an existing run folder");
  runCmd->add_flag("-q,--quiet", run.quiet, "no progress or summary output");
  runCmd->add_flag("--frame-forces", run.frameForces, "add the per-sphere contact force array to the frames");
  runCmd->add_flag("--frame-orientation", run.frameOrientation, "add the grain orientation quaternion to the frames");
  runCmd->add_option("--partitions", run.partitions, "write each frame as a .pvtu with N spatial pieces (parallel ParaView), 1..4096");
  runCmd->add_flag("--per-grain", run.perGrain, "one point per grain (orientation + child offsets): about 3x smaller frames");
  runCmd->add_option("--resume", run.resumeDir, "go on with this run folder from its last checkpoint (CPU); --duration may extend it");

  std::string validatePath;
  CLI::App* validateCmd = app.add_subcommand("validate", "check a scene file and list every problem");
  validateCmd->add_option("scene", validatePath, "scene JSON file")->required();

#ifdef SANDPILE_HAVE_ANALYSIS
  sp::AnalyzeOptions analyze;
  std::vector<double> periodTimes;
  CLI::App* analyzeCmd = app.add_subcommand("analyze", "energy, avalanche, power-law and spectrum analysis of a run folder");
  std::vector<std::string> analyzeDirs;
  std::string pooledDir = "pooled-analysis";
  analyzeCmd->add_option("dir", analyzeDirs, "run folder(s); several: each is analysed and their mass-loss events pooled")->required();
  analyzeCmd->add_option("--pooled", pooledDir, "with several folders: where the pooled report goes (default: pooled-analysis)");
  auto* periodsOpt = analyzeCmd->add_option("--periods", analyze.periods, "number of equal periods of the pour")->check(CLI::Range(1, 100));
  analyzeCmd->add_option("--period-times", periodTimes, "period boundary times [s], comma separated")->delimiter(',')->excludes(periodsOpt);
  analyzeCmd->add_flag("-q,--quiet", analyze.quiet, "no progress output");
#endif

#ifdef SANDPILE_HAVE_BENCH
  sp::BenchOptions bench;
  CLI::App* benchCmd = app.add_subcommand("bench", "speed against error sweep: table, Pareto plot, peers (docs/speed-vs-error.md)");
  benchCmd->add_option("-o,--output", bench.outputDir, "output folder (default: bench-results)");
  benchCmd->add_flag("--force", bench.force, "overwrite a non-empty output folder");
  benchCmd->add_flag("-q,--quiet", bench.quiet, "no progress output");
  benchCmd->add_flag("--quick", bench.quick, "few cases on a small pour: 150 grains, 0.15 s, reference divisor 4 unless given");
  benchCmd->add_option("--grains", bench.grains, "grains in the bench pour (20..200000)");
  benchCmd->add_option("--duration", bench.durationS, "simulated time of each case [s]");
  benchCmd->add_option("--threads", bench.threads, "CPU threads (default 1: per-core figures)");
  benchCmd->add_option("--backends", bench.backends, "cpu and/or gpu, comma separated")->delimiter(',');
  benchCmd->add_option("--reference-divisor", bench.referenceDivisor, "reference time step = case time step / this (2..100)");
  benchCmd->add_option("--cases", bench.only, "run only these cases (and their references), comma separated")->delimiter(',');
  bool listCases = false;
  benchCmd->add_flag("--list", listCases, "list the cases and exit");
  benchCmd->add_flag("--peers", bench.peers, "also run LIGGGHTS and LAMMPS on the peer scenes: the settling block and the dense pile (bench/peers/)");
  benchCmd->add_flag("--peers-only", bench.peersOnly, "only the peer comparison, no sweep");
  benchCmd->add_option("--peer-spheres", bench.peerSpheres, "spheres in the block peer scene");
  benchCmd->add_option("--peer-duration", bench.peerDurationS, "simulated time of the block peer scene [s]");
  benchCmd->add_option("--peers-dir", bench.peersDir, "folder with run_peer.py (default: the source tree's bench/peers)");
  benchCmd->add_option("--peer-cases", bench.peerCases, "peer cases: block and/or dense, comma separated (default both)")->delimiter(',');
  benchCmd->add_option("--peer-dense-spheres", bench.peerDenseSpheres, "spheres poured for the dense peer case (500..1000000; default 40000)");
  benchCmd->add_option("--peer-warmup-steps", bench.peerWarmupSteps, "dense peer case: untimed warm-up steps (1..1000000; default 500)");
  benchCmd->add_option("--peer-timed-steps", bench.peerTimedSteps, "dense peer case: timed steps (1..10000000; default 2000)");
  benchCmd->add_option("--peer-dense-state", bench.peerDenseState, "dense peer case: start from this settled state file (default: pour one, cached as <out>/peers/dense_state.json)");
  sp::CalibrateOptions calibrate;
  CLI::App* calibrateCmd = app.add_subcommand("calibrate", "angle of repose against mu, mu_r, tangential model and shape (docs/calibration.md)");
  calibrateCmd->add_option("scene", calibrate.scenePath, "base scene (default: the built-in default scene)");
  calibrateCmd->add_option("-o,--output", calibrate.outputDir, "output folder (default: calibration)");
  calibrateCmd->add_option("--tangential", calibrate.tangential, "tangential sub-models, comma separated")->delimiter(',');
  calibrateCmd->add_option("--friction", calibrate.friction, "grain-grain friction coefficients, comma separated")->delimiter(',');
  calibrateCmd->add_option("--rolling-friction", calibrate.rollingFriction, "rolling friction mu_r of every pair, comma separated (0: no rolling resistance)")->delimiter(',');
  calibrateCmd->add_option("--rolling", calibrate.rolling, "rolling sub-model where mu_r > 0: epsd | constant-torque");
  calibrateCmd->add_option("--shapes", calibrate.shapes, "tetrahedron and/or sphere, comma separated")->delimiter(',');
  calibrateCmd->add_option("--duration", calibrate.durationS, "simulated time of each pour [s]");
  calibrateCmd->add_option("--grains", calibrate.grains, "scale the layers to this many grains");
  calibrateCmd->add_option("--threads", calibrate.threads, "CPU threads (0: all cores)");
  calibrateCmd->add_flag("--force", calibrate.force, "overwrite a non-empty output folder");
  calibrateCmd->add_flag("-q,--quiet", calibrate.quiet, "no progress output");
#else
  CLI::App* benchCmd = app.add_subcommand("bench", "speed against error sweep (this build has no analysis/plot layer)");
  benchCmd->allow_extras();
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    // CLI11 returns 0 for --help/--version, non-zero for bad flags: those are bad input (exit 2).
    return code == 0 ? 0 : 2;
  }
  // The commands report bad input themselves (exit 2); an exception that gets
  // this far still ends with a message and an exit code, never an abort.
  try {
    if (*runCmd) return sp::runRunCommand(run);
    if (*validateCmd) return sp::runValidateCommand(validatePath);
#ifdef SANDPILE_HAVE_ANALYSIS
    if (*analyzeCmd) {
      analyze.periodTimes = periodTimes;
      if (analyzeDirs.size() == 1) {
        analyze.runDir = analyzeDirs.front();
        return sp::runAnalyzeCommand(analyze);
      }
      return sp::runPooledAnalyzeCommand(analyze, analyzeDirs, pooledDir);
    }
#endif
#ifdef SANDPILE_HAVE_BENCH
    if (*calibrateCmd) return sp::runCalibrateCommand(calibrate);
#endif
  } catch (const nlohmann::json::exception& e) {  // a file's JSON that a reader did not check
    std::cerr << "sandpile: bad input: " << e.what() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "sandpile: out of memory (is the scene much larger than intended?)\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "sandpile: error: " << e.what() << "\n";
    return 1;
  }
  if (*benchCmd) {
#ifdef SANDPILE_HAVE_BENCH
    if (bench.quick) {  // smaller defaults, unless given
      if (benchCmd->count("--grains") == 0) bench.grains = 150;
      if (benchCmd->count("--duration") == 0) bench.durationS = 0.15;
      if (benchCmd->count("--reference-divisor") == 0) bench.referenceDivisor = 4;
    }
    if (listCases) return sp::printBenchCases(bench);
    return sp::runBenchCommand(bench);
#endif
    std::cerr << "sandpile bench: this build has no analysis/plot layer (Qt6 Charts); rebuild with them\n";
    return 1;
  }
  return 1;
}
