#include "app/run_command.h"

#include <omp.h>
#include <unistd.h>

#include <csignal>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "io/checkpoint_file.h"
#include "io/run_writer.h"
#include "io/scene_json.h"
#include "solver/backend.h"
#include "solver/flow_monitor.h"
#include "solver/run_loop.h"
#ifdef SANDPILE_HAVE_GPU
#include "gpu/gpu_solver.h"
#endif

namespace sp {
namespace {

constexpr int kExitOk = 0, kExitOther = 1, kExitBadInput = 2, kExitNumerical = 3;
constexpr int kExitInterrupted = 4;      // SIGINT, SIGTERM or SIGUSR1: checkpointed, resume with --resume
constexpr int kExitStoppedForTest = 75;  // SANDPILE_STOP_AFTER_WRITE

// SIGINT, SIGTERM and SIGUSR1 (a batch system's preemption warning) ask the
// run to stop at the next sample boundary with a checkpoint; the handler
// only records the signal. It is installed once (SA_RESETHAND): a second
// signal of the same kind takes its default action, so a run that does not
// stop soon enough can still be killed with a second Ctrl-C.
volatile std::sig_atomic_t gStopSignal = 0;
extern "C" void recordStopSignal(int signal) { gStopSignal = signal; }
void installStopHandlers() {
  gStopSignal = 0;
  struct sigaction a {};
  a.sa_handler = recordStopSignal;
  sigemptyset(&a.sa_mask);
  a.sa_flags = SA_RESETHAND;
  for (int signal : {SIGINT, SIGTERM, SIGUSR1}) sigaction(signal, &a, nullptr);
}
const char* signalName(int signal) { return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "SIGUSR1"; }

struct WriteStop {
  std::string boundary;  // empty: never
  int count = 0;
};
WriteStop writeStopFromEnvironment() {
  const char* v = std::getenv("SANDPILE_STOP_AFTER_WRITE");
  if (!v || !*v) return {};
  const std::string text(v);
  const size_t colon = text.find(':');
  WriteStop w;
  w.boundary = text.substr(0, colon);
  w.count = colon == std::string::npos ? 1 : std::atoi(text.c_str() + colon + 1);
  if (w.count < 1 || (w.boundary != "energy" && w.boundary != "frame" && w.boundary != "pvd" && w.boundary != "checkpoint")) {
    std::fprintf(stderr, "sandpile: SANDPILE_STOP_AFTER_WRITE=%s ignored (allowed: energy|frame|pvd|checkpoint[:N], N >= 1)\n", v);
    return {};
  }
  return w;
}

struct Loaded {
  Scene scene;
  std::vector<GrainInit> grains;
  ResolvedModel model;
  std::vector<io::SceneIssue> issues;
};

// fill.mode "continuous" with a funnel fill (explicit grains ignore the mode).
bool continuousFill(const Scene& s) { return s.fill.mode == FillMode::Continuous && !s.hasExplicitGrains; }

// Parse, validate, fill and resolve: every problem is collected before anything is written.
Loaded load(const std::string& scenePath, const std::optional<double>& duration) {
  Loaded l;
  io::SceneParse parse = scenePath.empty() ? io::parseSceneText(io::defaultSceneText(), "built-in default scene")
                                           : io::parseSceneFile(scenePath);
  l.issues = parse.issues;
  l.scene = parse.scene;
  if (duration) {
    if (!(*duration > 0) || !std::isfinite(*duration) || *duration > 1e4)
      l.issues.push_back({"--duration", "must be > 0 and <= 1e4 s, got " + std::to_string(*duration)});
    else
      l.scene.integration.durationS = *duration;
  }
  if (!l.issues.empty()) return l;
  FillResult fill = buildInitialGrains(l.scene);
  if (!fill.error.empty()) {
    // The continuous fill's own refusals name their key first.
    const auto startsWith = [&](const char* key) { return fill.error.rfind(key, 0) == 0; };
    const char* key = startsWith("fill.mode") ? "fill.mode" : startsWith("fill.insertion_rate_grains_per_s") ? "fill.insertion_rate_grains_per_s" : "fill.layers";
    l.issues.push_back({key, fill.error});
    return l;
  }
  l.grains = std::move(fill.grains);
  if (l.grains.empty()) {
    l.issues.push_back({"fill.layers", "the scene has no grains"});
    return l;
  }
  l.model = resolveModel(l.scene, l.grains);
  if (!l.model.refusal.empty()) l.issues.push_back({"integration.time_step_s", l.model.refusal});
  // (resolveModel also refuses a `substep` policy that would need more than
  // kMaxSubsteps sub-steps: such a run would never finish.)
  return l;
}

void printIssues(const std::vector<io::SceneIssue>& issues, const std::string& source) {
  std::cerr << "sandpile: " << source << " has " << issues.size() << " problem" << (issues.size() == 1 ? "" : "s") << ":\n";
  for (const auto& i : issues) std::cerr << "  " << io::formatIssue(i) << "\n";
}

nlohmann::json stabilityJson(const ResolvedModel& m) {
  nlohmann::json j;
  j["estimated_stable_time_step_s"] = m.stability.stableStepS;
  j["limited_by"] = std::string(pairKindName(m.stability.limitingPair)) + " " + m.stability.limitedBy;
  j["max_impact_speed_mps"] = m.stability.maxImpactSpeedMps;
  j["rayleigh_time_step_s"] = m.stability.rayleighStepS;
  for (int k = 0; k < kPairKinds; ++k) {
    nlohmann::json p;
    p["contact_duration_s"] = m.stability.contactDurationS[k];
    p["peak_overlap_ratio_at_max_impact"] = m.stability.peakOverlapRatio[k];
    p["tangential_step_limit_s"] = m.stability.tangentialStepS[k];
    p["rolling_step_limit_s"] = m.stability.rollingStepS[k];
    p["elastic_stiffness"] = m.laws[k].elasticStiffness;
    p["damping_coefficient"] = m.laws[k].dampingCoefficient;
    j["pairs"][pairKindName(k)] = p;
  }
  return j;
}

std::string formatDuration(double s) {
  char buf[32];
  if (s < 60) std::snprintf(buf, sizeof buf, "%.0fs", s);
  else std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
  return buf;
}

std::unique_ptr<Backend> makeBackend(const RunOptions& o, const Loaded& l, std::string& error) {
  const int threads = o.threads > 0 ? o.threads : omp_get_num_procs();
  const Precision precision = o.precision == "float" ? Precision::Float : Precision::Double;
  if (o.backend == "gpu" || o.backend == "auto") {
#ifdef SANDPILE_HAVE_GPU
    std::string gpuError;
    auto gpu = makeGpuBackend(l.scene, l.grains, l.model, gpuError);
    if (gpu) {
      if (o.backend == "auto" && !o.quiet) std::cerr << "sandpile: --backend auto picked the GPU (" << gpu->device() << ")\n";
      // The savings are CPU-only; the exact ones change nothing but speed,
      // sleeping changes results, so say that it is not applied.
      if (l.scene.savings.sleep && !o.quiet)
        std::cerr << "sandpile: warning: savings.sleep is CPU-only; the GPU backend runs every grain\n";
      return gpu;
    }
    if (o.backend == "gpu") {
      error = "--backend gpu: " + gpuError;
      return nullptr;
    }
    if (!o.quiet) std::cerr << "sandpile: --backend auto picked the CPU (GPU unavailable: " << gpuError << ")\n";
#else
    if (o.backend == "gpu") {
      error = "--backend gpu: this build has no GPU backend (gpu/ was not built)";
      return nullptr;
    }
    if (!o.quiet) std::cerr << "sandpile: --backend auto picked the CPU (this build has no GPU backend)\n";
#endif
  }
  return makeCpuBackend(l.scene, l.grains, l.model, precision, threads);
}

// The frames of a run may fill a disk: 100 s at the 10 ms that suits a pour
// of 0.5 s is 10,000 frames. Past this many bytes, say so once.
constexpr double kFrameWarningBytes = 4e9;

// Bytes of the frame just written (its pieces too, for a .pvtu).
double lastFrameBytes(const io::RunFolder& folder) {
  if (folder.frames().empty()) return 0;
  namespace fs = std::filesystem;
  const fs::path file = fs::path(folder.dir()) / folder.frames().back().second;
  std::error_code ec;
  double bytes = double(fs::file_size(file, ec));
  if (ec) return 0;
  if (file.extension() == ".pvtu")
    for (const auto& e : fs::directory_iterator(file.parent_path(), ec))
      if (e.path().filename().string().rfind(file.stem().string() + "_", 0) == 0) bytes += double(fs::file_size(e.path(), ec));
  return bytes;
}

// After a frame: once there are grains to measure a frame by, the frames of
// the whole run (every planned frame with every planned grain) against
// kFrameWarningBytes; a warning (stderr and run.json) when they exceed it.
void checkFrameBudget(const io::RunFolder& folder, const Backend& backend, size_t plannedGrains, const RunSchedule& schedule,
                      bool quiet, nlohmann::json& info, bool& checked) {
  if (checked || backend.grainCount() == 0) return;
  checked = true;
  const double frames = double(schedule.totalSteps / std::max<std::int64_t>(1, schedule.stepsPerSample * schedule.samplesPerFrame) + 2);
  const double perFrame = lastFrameBytes(folder) * std::max(1.0, double(plannedGrains) / double(backend.grainCount()));
  const double total = frames * perFrame;
  if (total <= kFrameWarningBytes) return;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "the frames of this run will take %.1f GB or more (%.0f frames of ~%.1f MB by the first one; moving grains compress "
                "less); a larger integration.frame_interval_s "
                "(now %.3g s) or --per-grain frames take less (docs/checkpoint-resume.md, \"Disk budget\")",
                total / 1e9, frames, perFrame / 1e6, schedule.frameIntervalS());
  if (!quiet) std::cerr << "sandpile: warning: " << buf << "\n";
  info["warnings"].push_back(buf);
}

}  // namespace

int runValidateCommand(const std::string& scenePath) {
  const Loaded l = load(scenePath, std::nullopt);
  if (!l.issues.empty()) {
    printIssues(l.issues, scenePath);
    return kExitBadInput;
  }
  std::cout << scenePath << ": ok (" << l.grains.size() << " grains" << (continuousFill(l.scene) ? " to insert" : "")
            << ", time step " << l.model.stepS << " s, estimated stable step " << l.model.stability.stableStepS << " s)\n";
  for (const auto& w : l.model.warnings) std::cout << "warning: " << w << "\n";
  return kExitOk;
}

int runRunCommand(const RunOptions& o) {
  if (o.backend != "cpu" && o.backend != "gpu" && o.backend != "auto") {
    std::cerr << "sandpile: --backend must be cpu, gpu or auto, got '" << o.backend << "'\n";
    return kExitBadInput;
  }
  if (o.precision != "double" && o.precision != "float") {
    std::cerr << "sandpile: --precision must be double or float, got '" << o.precision << "'\n";
    return kExitBadInput;
  }
  if (o.partitions < 1 || o.partitions > 4096) {
    std::cerr << "sandpile: --partitions must be in [1, 4096], got " << o.partitions << "\n";
    return kExitBadInput;
  }
  if (o.threads < 0 || o.threads > 1024) {
    std::cerr << "sandpile: --threads must be in [0, 1024] (0: all cores), got " << o.threads << "\n";
    return kExitBadInput;
  }
  // --resume DIR: the scene is DIR/scene.json (the resolved scene the run
  // wrote), the state DIR/checkpoint.bin, the folder DIR itself.
  const bool resuming = !o.resumeDir.empty();
  if (resuming && (!o.scenePath.empty() || !o.outputDir.empty() || o.force)) {
    std::cerr << "sandpile: --resume DIR takes the scene and the output folder from DIR: give no SCENE, -o or --force\n";
    return kExitBadInput;
  }
  if (resuming && o.backend == "gpu") {
    std::cerr << "sandpile: --resume: only CPU runs write checkpoints (the GPU backend does not yet); use --backend cpu\n";
    return kExitBadInput;
  }
  const std::string scenePath = resuming ? o.resumeDir + "/scene.json" : o.scenePath;
  Loaded l = load(scenePath, o.durationS);
  if (!l.issues.empty()) {
    printIssues(l.issues, scenePath.empty() ? "the built-in default scene" : scenePath);
    return kExitBadInput;
  }
  std::string error;
  std::unique_ptr<Backend> backend;
  nlohmann::json previousInfo;
  io::RunProgress progress;  // what of the folder the checkpoint holds (resume)
  if (resuming) {
    const std::optional<SolverCheckpoint> checkpoint = io::readCheckpointFile(o.resumeDir + "/checkpoint.bin", error, &progress);
    if (!checkpoint) {
      // A folder the GPU backend wrote has no checkpoint.bin: say so, not just "cannot open".
      std::string backendName;
      try {
        std::ifstream in(o.resumeDir + "/run.json");
        backendName = nlohmann::json::parse(in).value("backend", std::string());
      } catch (const std::exception&) {
      }
      if (backendName.rfind("gpu", 0) == 0 && !std::filesystem::exists(o.resumeDir + "/checkpoint.bin"))
        error = o.resumeDir + " was run on the GPU backend (" + backendName +
                "), which writes no checkpoint.bin: --resume continues CPU runs only (docs/checkpoint-resume.md)";
      std::cerr << "sandpile: --resume: " << error << "\n";
      return kExitBadInput;
    }
    const int threads = o.threads > 0 ? o.threads : omp_get_num_procs();
    backend = makeCpuBackendFromCheckpoint(l.scene, l.grains, l.model, *checkpoint, threads, error);
    if (backend && backend->time() > l.scene.integration.durationS * (1 + 1e-12)) {
      error = "the checkpoint is at t = " + std::to_string(backend->time()) + " s, past the duration " +
              std::to_string(l.scene.integration.durationS) + " s (give a longer --duration)";
      backend.reset();
    }
    std::ifstream runJson(o.resumeDir + "/run.json");
    previousInfo = nlohmann::json::parse(runJson, nullptr, false);
    if (previousInfo.is_discarded() || !previousInfo.is_object()) previousInfo = nlohmann::json::object();
  } else {
    backend = makeBackend(o, l, error);
  }
  if (!backend) {
    std::cerr << "sandpile: " << (resuming ? "--resume: " : "") << error << "\n";
    return kExitBadInput;
  }
  const std::string dir = resuming ? o.resumeDir : o.outputDir.empty() ? "runs/" + l.scene.name : o.outputDir;
  std::optional<io::RunFolder> folder =
      resuming ? io::RunFolder::resume(dir, backend->time(), progress.energyBytes, progress.energyRows, progress.frames, error)
               : io::RunFolder::create(dir, o.force, error);
  if (!folder) {
    std::cerr << "sandpile: " << (resuming ? "--resume: " : "") << error << "\n";
    return kExitBadInput;
  }
  const bool tty = !o.quiet && isatty(STDERR_FILENO);
  for (const auto& w : l.model.warnings)
    if (!o.quiet) std::cerr << "sandpile: warning: " << w << "\n";

  std::vector<std::array<double, 3>> colors = io::layerColors(l.scene);
  if (colors.empty()) colors.push_back({0.8, 0.7, 0.4});
  int maxLayer = 0;
  for (const GrainInit& g : l.grains) maxLayer = std::max(maxLayer, g.layer);
  while (int(colors.size()) <= maxLayer) colors.push_back(colors.back());
  io::FrameOptions frameOptions;
  frameOptions.force = o.frameForces;
  frameOptions.orientation = o.frameOrientation;
  frameOptions.partitions = o.partitions;
  frameOptions.perGrain = o.perGrain;
  if (resuming && previousInfo.contains("frame_options")) {  // the frames go on in the run's own layout
    const nlohmann::json& f = previousInfo["frame_options"];
    frameOptions.force = f.value("force", frameOptions.force);
    frameOptions.orientation = f.value("orientation", frameOptions.orientation);
    frameOptions.partitions = std::clamp(f.value("partitions", frameOptions.partitions), 1, 4096);
    frameOptions.perGrain = f.value("per_grain", frameOptions.perGrain);
  }

  const Integration& in = l.scene.integration;
  const RunSchedule schedule = runSchedule(in);

  nlohmann::json info;
  info["program"] = "sandpile";
  info["version"] = SANDPILE_VERSION;
  info["backend"] = backend->name();
  info["device"] = backend->device();
  info["scene"] = o.scenePath.empty() ? "built-in default" : o.scenePath;
  info["grains"] = backend->grainCount();
  info["spheres"] = backend->sphereCount();
  info["time_step_s"] = in.timeStepS;
  info["integration_step_s"] = l.model.stepS;
  info["substeps"] = l.model.substeps;
  info["sample_interval_s"] = schedule.sampleIntervalS();
  info["frame_interval_s"] = schedule.frameIntervalS();
  info["stability"] = stabilityJson(l.model);
  info["warnings"] = l.model.warnings;
  info["frame_options"] = {{"force", frameOptions.force}, {"orientation", frameOptions.orientation},
                           {"partitions", frameOptions.partitions}, {"per_grain", frameOptions.perGrain}};
  // Each resume is recorded; earlier ones are kept.
  info["resumes"] = previousInfo.contains("resumes") && previousInfo["resumes"].is_array() ? previousInfo["resumes"] : nlohmann::json::array();
  if (resuming) info["resumes"].push_back({{"from_step", backend->stepCount()}, {"from_time_s", backend->time()}});

  // Reports (a jammed outlet) go to stderr once and into run.json's
  // "events" and "warnings"; the run goes on to its duration. A resumed run
  // goes on with the monitor and the events its checkpoint holds.
  FlowMonitor flow(l.scene);
  nlohmann::json events = nlohmann::json::array();
  if (resuming) {
    flow.restore({progress.flowReported != 0, progress.flowOpened != 0, progress.flowLastLeftS, progress.flowLastInFunnel});
    events = nlohmann::json::parse(progress.eventsJson, nullptr, false);
    if (!events.is_array()) events = nlohmann::json::array();
    for (const nlohmann::json& ev : events)
      if (ev.contains("message")) info["warnings"].push_back(ev["message"]);
  }

  // For tests: SANDPILE_STOP_AFTER_WRITE=BOUNDARY:N ends the process
  // (_exit, as a kill would) right after the N-th write of BOUNDARY
  // (energy, frame, pvd, checkpoint): a stop at each boundary in turn.
  const WriteStop stop = writeStopFromEnvironment();
  int writesSeen = 0;
  const auto wrote = [&](const char* boundary) {
    if (stop.boundary == boundary && ++writesSeen == stop.count) std::_Exit(kExitStoppedForTest);
  };
  if (!stop.boundary.empty()) folder->setWriteHook(wrote);

  // A checkpoint with every frame (CPU): `sandpile run --resume DIR` goes on
  // from the last one, bit-identically. It is the last file to change at a
  // frame (energy rows, the frame and the .pvd come first), and it counts
  // the energy.csv bytes and the frames that belong to it: resume drops
  // whatever came after.
  bool frameBudgetChecked = resuming;
  const auto writeCheckpoint = [&] {
    SolverCheckpoint c;
    if (!backend->checkpoint(c)) return;
    io::RunProgress p;
    p.energyBytes = folder->energyBytesOnDisk();
    p.energyRows = folder->energyRowsOnDisk();
    p.frames = std::int64_t(folder->frames().size());
    const FlowMonitor::State f = flow.state();
    p.flowReported = f.reported ? 1 : 0;
    p.flowOpened = f.opened ? 1 : 0;
    p.flowLastLeftS = f.lastLeftS;
    p.flowLastInFunnel = f.lastInFunnel;
    p.eventsJson = events.dump();
    io::writeCheckpointFile(folder->path("checkpoint.bin"), c, p);
    wrote("checkpoint");
  };
  try {
    if (!resuming) {
      folder->writeScene(io::sceneToJson(l.scene));
      folder->writeFunnelGeometry(l.scene);
      folder->appendEnergy(backend->sample());
      folder->flushEnergy();
      folder->writeFrame(backend->snapshot(), colors, frameOptions);
      checkFrameBudget(*folder, *backend, l.grains.size(), schedule, o.quiet, info, frameBudgetChecked);
      writeCheckpoint();
    }
    info["status"] = "running";
    folder->writeRunInfo(info);
  } catch (const std::exception& e) {
    std::cerr << "sandpile: cannot write the run folder " << dir << ": " << e.what() << "\n";
    return kExitOther;
  }

  const auto watchFlow = [&](const EnergySample& e, bool progressLine) {  // every sample after t = 0
    const std::optional<FlowEvent> ev = flow.observe(e);
    if (!ev) return;
    if (!o.quiet) std::cerr << (progressLine ? "\n" : "") << "sandpile: warning: " << ev->message << "; the run goes on\n";
    events.push_back({{"kind", ev->kind}, {"time_s", ev->timeS}, {"since_s", ev->sinceS}, {"grains_in_funnel", ev->grainsInFunnel},
                      {"outlet_radius_m", ev->outletRadiusM}, {"outlet_radius_grain_sizes", ev->outletRadiusInGrainSizes},
                      {"message", ev->message}});
    info["warnings"].push_back(ev->message);
  };

  // The run loop shared with bench and the GUI; here its hooks write the folder.
  const auto start = std::chrono::steady_clock::now();
  auto lastPrint = start;
  const std::int64_t stepsAtStart = backend->stepCount(), sphereStepsAtStart = backend->stats().sphereSteps;
  RunLoopHooks hooks;
  int peakGrains = backend->grainCount();
  hooks.sampleReady = [&](const EnergySample& sample) {
    peakGrains = std::max(peakGrains, sample.grainsPerRegion[0] + sample.grainsPerRegion[1] + sample.grainsPerRegion[2]);
    folder->appendEnergy(sample);
    watchFlow(sample, tty);
  };
  hooks.frameDue = [&] {
    folder->flushEnergy();
    folder->writeFrame(backend->snapshot(), colors, frameOptions);
    checkFrameBudget(*folder, *backend, l.grains.size(), schedule, o.quiet, info, frameBudgetChecked);
    writeCheckpoint();
  };
  hooks.progress = [&] {
    const auto now = std::chrono::steady_clock::now();
    const bool last = backend->stepCount() >= schedule.totalSteps;
    if (!tty || (now - lastPrint <= std::chrono::milliseconds(500) && !last)) return;
    lastPrint = now;
    const double wall = std::chrono::duration<double>(now - start).count();
    const double done = double(backend->stepCount()) / double(schedule.totalSteps);
    const double doneHere = double(backend->stepCount() - stepsAtStart) / double(std::max<std::int64_t>(1, schedule.totalSteps - stepsAtStart));
    const double rate = double(backend->stats().sphereSteps - sphereStepsAtStart) / std::max(wall, 1e-9);
    std::fprintf(stderr, "\r  t = %.4f / %.4f s  %5.1f%%  ETA %s  %.3g sphere-steps/s  grains %d   ", backend->time(), in.durationS,
                 100 * done, formatDuration(wall * (1 - doneHere) / std::max(doneHere, 1e-9)).c_str(), rate, backend->grainCount());
  };
  hooks.stopRequested = [] { return gStopSignal != 0; };
  installStopHandlers();
  RunLoop loop(*backend, schedule, hooks);
  int exitCode = kExitOk;
  try {
    const RunEnd end = loop.run();
    if (end == RunEnd::StopRequested) {
      // At a sample boundary: the energy rows so far, then the checkpoint
      // that counts them (resume goes on from here, bit-identically).
      folder->flushEnergy();
      writeCheckpoint();
      const bool resumable = std::filesystem::exists(folder->path("checkpoint.bin"));
      std::cerr << (tty ? "\n" : "") << "sandpile: " << signalName(gStopSignal) << ": stopped at t = " << backend->time() << " s"
                << (resumable ? "; go on with: sandpile run --resume " + dir
                              : std::string("; this backend writes no checkpoint, the run cannot be resumed"))
                << "\n";
      info["status"] = "interrupted";
      info["interrupted"] = {{"signal", signalName(gStopSignal)}, {"time_s", backend->time()}, {"step", backend->stepCount()},
                             {"resumable", resumable}};
      info["simulated_time_s"] = backend->time();
      info["frames"] = folder->frames().size();
      info["events"] = events;
      folder->writeRunInfo(info);
      return kExitInterrupted;
    }
    if (end == RunEnd::Watchdog) {
      const Diagnostic& d = loop.diagnostic();
      std::cerr << "\nsandpile: " << d.message() << "; stopped, frames so far kept in " << dir << "\n";
      info["diagnostic"] = {{"step", d.step}, {"grain_id", d.grainId}, {"quantity", d.quantity}, {"value", std::isfinite(d.value) ? nlohmann::json(d.value) : nlohmann::json("nan")}, {"message", d.message()}};
      exitCode = kExitNumerical;
    }
    if (tty) std::fprintf(stderr, "\n");
    const Snapshot last = backend->snapshot();
    folder->writeFinalGrains(last);
    folder->flushEnergy();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const RunStats st = backend->stats();
    info["status"] = exitCode == kExitOk ? "finished" : "numerical failure";
    info["steps"] = st.steps;
    info["simulated_time_s"] = backend->time();
    info["wall_time_s"] = wall;
    info["sphere_steps_per_s"] = double(st.sphereSteps - sphereStepsAtStart) / std::max(wall, 1e-9);  // this process's share
    info["contacts_per_step"] = st.contactsPerStep;
    info["removed_grains"] = st.removedGrains;
    // "grains" and "spheres" are the run's start (0 for a continuous fill); these its end and its most.
    info["final_grains"] = backend->grainCount();
    info["final_spheres"] = backend->sphereCount();
    info["peak_grains"] = peakGrains;
    info["neighbour_list_builds"] = st.neighbourListBuilds;  // CPU Verlet-list rebuilds over the whole run (0: grid every step)
    if (l.scene.savings.sleep)  // over the whole run, resumes included
      info["sleep"] = {{"awake_sphere_step_fraction", st.sphereSteps > 0 ? double(st.awakeSphereSteps) / double(st.sphereSteps) : 1.0},
                       {"sleeping_grains", st.sleepingGrains},
                       {"wake_ups", st.wakeUps}};
    if (!st.stageWallS.empty()) {  // SANDPILE_STAGE_TIMES=1: wall seconds per stage, this process
      nlohmann::json stages = nlohmann::json::object();
      for (const auto& [name, seconds] : st.stageWallS) stages[name] = seconds;
      info["stage_wall_s"] = stages;
    }
    if (continuousFill(l.scene)) {
      // The pour: how much of it went in, and when the last grain did.
      info["insertion"] = {{"rate_grains_per_s", l.scene.fill.insertionRateGrainsPerS},
                           {"planned_grains", st.plannedInsertions},
                           {"inserted_grains", st.insertedGrains},
                           {"last_insertion_time_s", st.insertedGrains > 0 ? nlohmann::json(st.lastInsertionTimeS) : nlohmann::json()},
                           {"waiting_steps", st.insertionWaitSteps},
                           {"grains_in_domain", backend->grainCount()}};
    }
    info["max_overlap_ratio"] = st.maxOverlapRatio;
    info["contact_slot_overflows"] = st.contactSlotOverflows;  // GPU: contacts that found no history slot
    info["frames"] = folder->frames().size();
    info["events"] = events;
    folder->writeRunInfo(info);
    if (!o.quiet) {
      std::printf("sandpile: %s in %s: %lld steps, %.4f s simulated, %.1f s wall, %.3g sphere-steps/s, %d grains removed\n",
                  exitCode == kExitOk ? "finished" : "stopped", dir.c_str(), static_cast<long long>(st.steps), backend->time(),
                  wall, double(st.sphereSteps) / std::max(wall, 1e-9), st.removedGrains);
      std::printf("  open in ParaView:  paraview %s/sandpile.pvd   (funnel: %s/funnel.vtp)\n", dir.c_str(), dir.c_str());
      std::printf("  analyse:           sandpile analyze %s\n", dir.c_str());
    }
  } catch (const std::exception& e) {
    std::cerr << "sandpile: writing " << dir << " failed: " << e.what() << "\n";
    return kExitOther;
  }
  return exitCode;
}

}  // namespace sp
