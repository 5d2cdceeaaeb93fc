// `sandpile bench`: cases, references, timing, error measures, table, plot.
#include "bench/harness/bench_command.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "analysis/number_format.h"
#include "analysis/pile_compare.h"
#include "bench/harness/bench_peers.h"
#include "io/atomic_file.h"
#include "io/scene_json.h"
#include "plot/render_png.h"
#include "solver/backend.h"
#include "solver/fill.h"
#include "solver/run_loop.h"
#ifdef SANDPILE_HAVE_GPU
#include "gpu/gpu_solver.h"
#endif

namespace sp {
namespace {

namespace fs = std::filesystem;
constexpr int kExitOk = 0, kExitOther = 1, kExitBadInput = 2;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One point of the sweep: a scene, how it is run, and what it is compared with.
struct Case {
  std::string name;
  std::string group;      // what the case varies
  std::string reference;  // name of the reference case ("" for a reference)
  Scene scene;
  Precision precision = Precision::Double;
  std::string backend = "cpu";
};

std::string fmt(double v, int digits = 3) { return analysis::formatNumber(v, digits); }

std::string microseconds(double s) { return fmt(s * 1e6, 3) + "us"; }

// The bench pour: the default scene with `grains` grains in 4 equal layers,
// the physics every case starts from (restitution damping: its coefficient
// does not depend on the time step, so a time-step reference converges).
Scene benchScene(const BenchOptions& o) {
  Scene s = io::defaultScene();
  s.name = "bench-pour";
  const int layers = int(s.fill.layers.size());
  for (int k = 0; k < layers; ++k) s.fill.layers[k].grainCount = o.grains / layers + (k < o.grains % layers ? 1 : 0);
  // Outlet 5 mm above the floor, not 20: at 1000 grains a 20 mm drop with
  // e_n = 0.5 spreads the pour into a monolayer (0.6 mm high), whose profile
  // and angle say little; from 5 mm it builds a heap.
  s.funnel.outletHeightM = 5e-3;
  s.integration.durationS = o.durationS;
  s.integration.scheme = Integrator::VelocityVerlet;
  s.integration.policy = TimeStepPolicy::Refuse;
  s.contact.damping = DampingSource::Restitution;
  // The baseline is the plain solver: every saving off, each case turns one on.
  s.savings.sleep = false;
  s.savings.wallCulling = false;
  s.savings.neighbourSkinRatio = 0;
  return s;
}

Case makeCase(std::string name, std::string group, std::string reference, Scene scene) {
  Case c;
  c.name = std::move(name);
  c.group = std::move(group);
  c.reference = std::move(reference);
  c.scene = std::move(scene);
  return c;
}

std::vector<Case> sweepCases(const BenchOptions& o) {
  const Scene base = benchScene(o);
  const double dt = base.integration.timeStepS;
  std::vector<Case> cases;
  const auto with = [&](auto edit) {
    Scene s = base;
    edit(s);
    return s;
  };
  // References use Verlet lists: exact (tests/solver/test_savings.cpp), and
  // 2-3x faster for the long reference runs.
  cases.push_back(makeCase("reference", "reference", "", with([&](Scene& s) {
                             s.integration.timeStepS = dt / o.referenceDivisor;
                             s.savings.neighbourSkinRatio = 1.0;
                           })));
  // Single spheres weigh a quarter of a clump: a quarter of the tangential
  // viscosity keeps its relaxation time m / k_t (and the stable step).
  const auto sphereGrains = [](Scene& s) {
    s.shape.kind = GrainShapeKind::Sphere;
    for (PairProperties* p : {&s.grainGrain, &s.grainFunnel, &s.grainFloor}) p->tangentialViscosityNsPerM *= 0.25;
  };
  cases.push_back(makeCase("sphere-reference", "reference", "", with([&](Scene& s) {
                             sphereGrains(s);
                             s.integration.timeStepS = dt / o.referenceDivisor;
                             s.savings.neighbourSkinRatio = 1.0;
                           })));
  cases.push_back(makeCase("baseline", "time step", "reference", base));
  for (std::uint64_t seed : {2, 3})
    cases.push_back(makeCase("seed-" + std::to_string(seed), "noise floor", "reference", with([&](Scene& s) { s.seed = seed; })));
  for (double f : {0.25, 0.5})
    cases.push_back(makeCase("dt-" + microseconds(dt * f), "time step", "reference",
                             with([&](Scene& s) { s.integration.timeStepS = dt * f; })));
  cases.push_back(makeCase("dt-" + microseconds(dt * 1.2), "time step", "reference", with([&](Scene& s) {
                             s.integration.timeStepS = dt * 1.2;
                             s.integration.policy = TimeStepPolicy::Warn;  // past the estimate on purpose
                           })));
  cases.push_back(makeCase("euler", "integrator", "reference", with([](Scene& s) { s.integration.scheme = Integrator::Euler; })));
  cases.push_back(makeCase("symplectic-euler", "integrator", "reference",
                           with([](Scene& s) { s.integration.scheme = Integrator::SymplecticEuler; })));
  {
    Case c = makeCase("float", "precision", "reference", base);
    c.precision = Precision::Float;
    cases.push_back(c);
  }
  // Single spheres have shorter contacts than clumps (a quarter of the mass):
  // their stable step is about 7 us, so they run at half the clump step.
  cases.push_back(makeCase("sphere-dt-" + microseconds(dt / 2), "grain shape", "sphere-reference", with([&](Scene& s) {
                             sphereGrains(s);
                             s.integration.timeStepS = dt / 2;
                           })));
  cases.push_back(makeCase("paper-damping", "damping source", "reference", with([](Scene& s) { s.contact.damping = DampingSource::Paper; })));
  cases.push_back(makeCase("paper-damping-dt-" + microseconds(dt * 0.5), "damping source", "reference", with([&](Scene& s) {
                             s.contact.damping = DampingSource::Paper;
                             s.integration.timeStepS = dt * 0.5;
                           })));
  cases.push_back(makeCase("wall-culling", "savings", "reference", with([](Scene& s) { s.savings.wallCulling = true; })));
  for (double skin : {0.5, 1.0})
    cases.push_back(makeCase("verlet-skin-" + fmt(skin, 2) + "R", "savings", "reference",
                             with([&](Scene& s) { s.savings.neighbourSkinRatio = skin; })));
  for (double v : {1e-3, 3e-3})
    cases.push_back(makeCase("sleep-" + fmt(v * 1e3, 2) + "mm/s", "savings", "reference", with([&](Scene& s) {
                               s.savings.sleep = true;
                               s.savings.sleepSpeedMps = v;
                             })));
  {
    Case c = makeCase("exact-savings", "savings", "reference", with([](Scene& s) {
      s.savings.wallCulling = true;
      s.savings.neighbourSkinRatio = 1.0;
    }));
    cases.push_back(c);
    c = makeCase("exact-savings+float", "savings", "reference", c.scene);
    c.precision = Precision::Float;
    cases.push_back(c);
    c = makeCase("all-savings+float", "savings", "reference", c.scene);
    c.scene.savings.sleep = true;
    c.precision = Precision::Float;
    cases.push_back(c);
  }
  if (std::find(o.backends.begin(), o.backends.end(), "gpu") != o.backends.end()) {
    Case c = makeCase("gpu", "backend", "reference", base);
    c.backend = "gpu";
    c.precision = Precision::Float;
    cases.push_back(c);
  }
  if (o.quick) {
    // The CLI test: a reference, the baseline and one case per kind of change.
    const std::vector<std::string> keep{"reference", "baseline", "euler", "float", "wall-culling", "verlet-skin-1R", "sleep-1mm/s", "gpu"};
    std::erase_if(cases, [&](const Case& c) { return std::find(keep.begin(), keep.end(), c.name) == keep.end(); });
  }
  if (!o.only.empty()) {
    std::vector<std::string> keep = o.only;
    for (const Case& c : cases)
      if (std::find(o.only.begin(), o.only.end(), c.name) != o.only.end() && !c.reference.empty()) keep.push_back(c.reference);
    std::erase_if(cases, [&](const Case& c) { return std::find(keep.begin(), keep.end(), c.name) == keep.end(); });
  }
  return cases;
}

struct CaseResult {
  const Case* spec = nullptr;
  std::string failure;   // non-empty: the case did not run to its end
  std::string device;
  double wallS = 0, sphereStepsPerS = 0, awakeFraction = 1, funnelTestsSkippedPerStep = 0;
  double stepS = 0, stableStepS = 0;
  int spheres = 0, grains = 0, removed = 0;
  std::int64_t steps = 0;
  double maxOverlapRatio = 0;
  analysis::PileOutcome outcome;
  analysis::PileErrors errors;
  analysis::PileMetrics metrics;
};

std::unique_ptr<Backend> makeBackendFor(const Case& c, const std::vector<GrainInit>& grains, const ResolvedModel& model,
                                        int threads, std::string& error) {
  if (c.backend == "gpu") {
#ifdef SANDPILE_HAVE_GPU
    return makeGpuBackend(c.scene, grains, model, error);
#else
    error = "this build has no GPU backend";
    return nullptr;
#endif
  }
  return makeCpuBackend(c.scene, grains, model, c.precision, threads);
}

CaseResult runCase(const Case& c, int threads) {
  CaseResult r;
  r.spec = &c;
  FillResult fill = buildInitialGrains(c.scene);
  if (!fill.error.empty() || fill.grains.empty()) {
    r.failure = "fill: " + (fill.error.empty() ? std::string("no grains") : fill.error);
    return r;
  }
  const ResolvedModel model = resolveModel(c.scene, fill.grains);
  r.stepS = model.stepS;
  r.stableStepS = model.stability.stableStepS;
  if (!model.refusal.empty()) {
    r.failure = "refused: " + model.refusal;
    return r;
  }
  std::string error;
  std::unique_ptr<Backend> backend = makeBackendFor(c, fill.grains, model, threads, error);
  if (!backend) {
    r.failure = "backend: " + error;
    return r;
  }
  r.device = backend->name() + " (" + backend->device() + ")";
  // The run loop of `sandpile run`: the same steps and samples; the timing
  // counts only Backend::step (one call per sample interval), not sampling.
  analysis::PileOutcome& o = r.outcome;
  RunLoopHooks hooks;
  hooks.sampleReady = [&o](const EnergySample& e) {
    o.timeS.push_back(e.timeS);
    o.kineticPileJ.push_back(e.kineticPileJ[0] + e.kineticPileJ[1] + e.kineticPileJ[2]);
    o.funnelGrains.push_back(e.grainsPerRegion[0]);
  };
  RunLoop loop(*backend, runSchedule(c.scene.integration), hooks);
  loop.run();
  const double wall = loop.steppingWallS();
  const RunStats st = backend->stats();
  if (backend->diagnostic().failed) {
    const Diagnostic& d = backend->diagnostic();
    r.failure = "watchdog at step " + std::to_string(d.step) + ": grain " + std::to_string(d.grainId) + " " + d.quantity;
  }
  r.wallS = wall;
  r.steps = st.steps;
  r.spheres = backend->sphereCount();
  r.grains = backend->grainCount();
  r.removed = st.removedGrains;
  r.maxOverlapRatio = st.maxOverlapRatio;
  r.sphereStepsPerS = wall > 0 ? double(st.sphereSteps) / wall : 0;
  r.awakeFraction = st.sphereSteps > 0 && st.awakeSphereSteps > 0 ? double(st.awakeSphereSteps) / double(st.sphereSteps) : 1.0;
  r.funnelTestsSkippedPerStep = st.steps > 0 ? double(st.funnelTestsSkipped) / double(st.steps * model.substeps) : 0;
  const Snapshot snap = backend->snapshot();
  o.x.resize(snap.grainPositionM.size());
  o.y.resize(o.x.size());
  o.z.resize(o.x.size());
  for (size_t g = 0; g < o.x.size(); ++g) {
    o.x[g] = snap.grainPositionM[g].x;
    o.y[g] = snap.grainPositionM[g].y;
    o.z[g] = snap.grainPositionM[g].z;
  }
  o.region = snap.grainRegion;
  o.massKg = fill.grains.front().clump.massKg;
  o.gravityMps2 = length(c.scene.gravityMps2);
  o.axisX = c.scene.funnel.centreXM;
  o.axisY = c.scene.funnel.centreYM;
  o.grainSizeM = c.scene.shape.sphereDiameterM;
  o.pourStartS = c.scene.fill.gateOpenTimeS;
  return r;
}

// Points on the speed-versus-error Pareto front: no other case is both
// faster and more accurate.
std::vector<size_t> paretoFront(const std::vector<double>& error, const std::vector<double>& speed) {
  std::vector<size_t> front;
  for (size_t i = 0; i < error.size(); ++i) {
    bool dominated = false;
    for (size_t j = 0; j < error.size() && !dominated; ++j)
      dominated = j != i && error[j] <= error[i] && speed[j] >= speed[i] && (error[j] < error[i] || speed[j] > speed[i]);
    if (!dominated) front.push_back(i);
  }
  std::sort(front.begin(), front.end(), [&](size_t a, size_t b) { return error[a] < error[b]; });
  return front;
}

std::string cpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

std::string nowUtc() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

std::string caseConfig(const Case& c, const CaseResult& r) {
  const Scene& s = c.scene;
  std::string t = std::string(io::toString(s.integration.scheme)) + ", " + (c.precision == Precision::Float ? "float" : "double") +
                  ", dt " + microseconds(r.stepS) + ", " + std::string(io::toString(s.shape.kind)) + ", " +
                  std::string(io::toString(s.contact.damping)) + " damping";
  if (s.savings.wallCulling) t += ", wall culling";
  if (s.savings.neighbourSkinRatio > 0) t += ", Verlet skin " + fmt(s.savings.neighbourSkinRatio, 2) + " R";
  if (s.savings.sleep) t += ", sleep < " + fmt(s.savings.sleepSpeedMps * 1e3, 2) + " mm/s";
  if (s.seed != 1) t += ", seed " + std::to_string(s.seed);
  return t;
}

}  // namespace

int printBenchCases(const BenchOptions& o) {
  for (const Case& c : sweepCases(o)) {
    CaseResult r;
    r.stepS = c.scene.integration.timeStepS;
    std::cout << c.name << "  [" << c.group << "]  " << caseConfig(c, r)
              << (c.reference.empty() ? "" : "  (compared with " + c.reference + ")") << "\n";
  }
  return kExitOk;
}

int runBenchCommand(const BenchOptions& o) {
  const auto bad = [](const std::string& m) {
    std::cerr << "sandpile bench: " << m << "\n";
    return kExitBadInput;
  };
  if (o.grains < 20 || o.grains > 200000) return bad("--grains must be in [20, 200000], got " + std::to_string(o.grains));
  if (!(o.durationS > 0 && o.durationS <= 10)) return bad("--duration must be > 0 and <= 10 s, got " + fmt(o.durationS));
  if (o.threads < 1 || o.threads > 1024) return bad("--threads must be in [1, 1024], got " + std::to_string(o.threads));
  if (o.referenceDivisor < 2 || o.referenceDivisor > 100)
    return bad("--reference-divisor must be in [2, 100], got " + std::to_string(o.referenceDivisor));
  for (const std::string& b : o.backends)
    if (b != "cpu" && b != "gpu") return bad("--backends takes cpu and/or gpu, got '" + b + "'");
  if ((o.peers || o.peersOnly) && (o.peerSpheres < 8 || o.peerSpheres > 1000000))
    return bad("--peer-spheres must be in [8, 1000000], got " + std::to_string(o.peerSpheres));
  if ((o.peers || o.peersOnly) && !(o.peerDurationS > 0 && o.peerDurationS <= 10))
    return bad("--peer-duration must be > 0 and <= 10 s, got " + fmt(o.peerDurationS));
  for (const std::string& c : o.peerCases)
    if (c != "block" && c != "dense") return bad("--peer-cases takes block and/or dense, got '" + c + "'");
  if (o.peerCases.empty()) return bad("--peer-cases takes block and/or dense, got nothing");
  if (o.peerDenseSpheres < 500 || o.peerDenseSpheres > 1000000)
    return bad("--peer-dense-spheres must be in [500, 1000000], got " + std::to_string(o.peerDenseSpheres));
  if (o.peerWarmupSteps < 1 || o.peerWarmupSteps > 1000000)
    return bad("--peer-warmup-steps must be in [1, 1000000], got " + std::to_string(o.peerWarmupSteps));
  if (o.peerTimedSteps < 1 || o.peerTimedSteps > 10000000)
    return bad("--peer-timed-steps must be in [1, 10000000], got " + std::to_string(o.peerTimedSteps));
  if (!o.peerDenseState.empty()) {
    DensePileState state;
    std::string why;
    if (!readDensePileState(o.peerDenseState, state, why)) return bad("--peer-dense-state: " + why);
  }
  std::vector<Case> cases = o.peersOnly ? std::vector<Case>{} : sweepCases(o);
  for (const std::string& name : o.only)
    if (std::none_of(cases.begin(), cases.end(), [&](const Case& c) { return c.name == name; }))
      return bad("--cases: no case named '" + name + "' (run with --list to see them)");
  {
    std::error_code ec;
    if (fs::exists(o.outputDir, ec) && !fs::is_empty(o.outputDir, ec) && !o.force)
      return bad("output folder " + o.outputDir + " exists and is not empty (use --force to overwrite it)");
    fs::create_directories(o.outputDir, ec);
    if (ec) return bad("cannot create " + o.outputDir + ": " + ec.message());
  }

  // References first: every other case is compared with one.
  std::stable_partition(cases.begin(), cases.end(), [](const Case& c) { return c.reference.empty(); });
  std::vector<CaseResult> results;
  std::map<std::string, size_t> byName;
  for (const Case& c : cases) {
    if (!o.quiet) std::cerr << "sandpile bench: " << c.name << " ... " << std::flush;
    results.push_back(runCase(c, o.threads));
    byName[c.name] = results.size() - 1;
    const CaseResult& r = results.back();
    if (!o.quiet) {
      if (!r.failure.empty()) std::cerr << r.failure << "\n";
      else std::cerr << fmt(r.wallS) << " s, " << fmt(r.sphereStepsPerS) << " sphere-steps/s\n";
    }
  }
  for (CaseResult& r : results) {
    if (r.spec->reference.empty() || !r.failure.empty()) continue;
    const CaseResult& ref = results[byName.at(r.spec->reference)];
    if (!ref.failure.empty()) {
      r.failure = "its reference failed";
      continue;
    }
    const double radius = analysis::comparisonRadius(r.outcome, ref.outcome);
    r.metrics = analysis::measurePile(r.outcome, radius);
    const analysis::PileMetrics refMetrics = analysis::measurePile(ref.outcome, radius);
    r.errors = analysis::comparePiles(r.metrics, refMetrics, r.outcome.pourStartS);
  }
  for (CaseResult& r : results)
    if (r.spec->reference.empty() && r.failure.empty()) r.metrics = analysis::measurePile(r.outcome);

  // Speed relative to the baseline case, measured in the same run.
  const double baseSpeed = byName.count("baseline") ? results[byName["baseline"]].sphereStepsPerS : kNaN;

  nlohmann::json j;
  j["program"] = "sandpile bench";
  j["version"] = SANDPILE_VERSION;
  j["date_utc"] = nowUtc();
  j["cpu"] = cpuModel();
  j["threads"] = o.threads;
  j["grains"] = o.grains;
  j["duration_s"] = o.durationS;
  j["reference_divisor"] = o.referenceDivisor;
  std::ostringstream csv, md;
  csv << "case,group,reference,config,device,time_step_s,stable_time_step_s,spheres,steps,wall_s,sphere_steps_per_s,"
         "speed_vs_baseline,awake_fraction,max_overlap_ratio,angle_of_repose_deg,profile_rms_error,angle_error_deg,"
         "potential_energy_rel_error,mean_pile_ke_rel_error,std_pile_ke_rel_error,half_discharge_time_rel_error,failure\n";
  md << "| case | varies | configuration | sphere-steps/s | speed vs baseline | awake | angle (deg) | profile err | angle err (deg) | E_p err | <E_k> err | sd(E_k) err | t_1/2 err |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const CaseResult& r : results) {
    const Case& c = *r.spec;
    const analysis::PileErrors& e = r.errors;
    const bool isRef = c.reference.empty();
    const auto err = [&](double v) { return isRef || !r.failure.empty() ? std::string("") : fmt(v); };
    const double rel = r.sphereStepsPerS / baseSpeed;
    csv << c.name << "," << c.group << "," << c.reference << ",\"" << caseConfig(c, r) << "\",\"" << r.device << "\"," << r.stepS << ","
        << r.stableStepS << "," << r.spheres << "," << r.steps << "," << r.wallS << "," << r.sphereStepsPerS << "," << rel << ","
        << r.awakeFraction << "," << r.maxOverlapRatio << "," << r.metrics.angleOfReposeDeg << "," << err(e.profileRms) << ","
        << err(e.angleOfReposeDeg) << "," << err(e.potentialEnergyRel) << "," << err(e.meanPileKineticRel) << ","
        << err(e.stdPileKineticRel) << "," << err(e.halfDischargeTimeRel) << ",\"" << r.failure << "\"\n";
    md << "| " << c.name << " | " << c.group << " | " << caseConfig(c, r) << " | "
       << (r.failure.empty() ? fmt(r.sphereStepsPerS) : "failed: " + r.failure) << " | " << fmt(rel, 3) << " | "
       << fmt(r.awakeFraction, 2) << " | " << fmt(r.metrics.angleOfReposeDeg, 3) << " | "
       << (isRef ? "(reference)" : err(e.profileRms)) << " | " << err(e.angleOfReposeDeg) << " | " << err(e.potentialEnergyRel)
       << " | " << err(e.meanPileKineticRel) << " | " << err(e.stdPileKineticRel) << " | " << err(e.halfDischargeTimeRel) << " |\n";
    nlohmann::json jc;
    jc["case"] = c.name;
    jc["group"] = c.group;
    jc["reference"] = c.reference;
    jc["config"] = caseConfig(c, r);
    jc["device"] = r.device;
    jc["failure"] = r.failure;
    jc["wall_s"] = r.wallS;
    jc["sphere_steps_per_s"] = r.sphereStepsPerS;
    jc["awake_fraction"] = r.awakeFraction;
    jc["funnel_tests_skipped_per_step"] = r.funnelTestsSkippedPerStep;
    jc["angle_of_repose_deg"] = std::isfinite(r.metrics.angleOfReposeDeg) ? nlohmann::json(r.metrics.angleOfReposeDeg) : nlohmann::json();
    jc["potential_energy_j"] = r.metrics.potentialEnergyJ;
    jc["pile_height_m"] = r.metrics.pileHeightM;
    if (!isRef && r.failure.empty()) {
      const auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
      jc["errors"] = {{"profile_rms", num(e.profileRms)},
                      {"angle_of_repose_deg", num(e.angleOfReposeDeg)},
                      {"potential_energy_rel", num(e.potentialEnergyRel)},
                      {"mean_pile_kinetic_rel", num(e.meanPileKineticRel)},
                      {"std_pile_kinetic_rel", num(e.stdPileKineticRel)},
                      {"half_discharge_time_rel", num(e.halfDischargeTimeRel)}};
    }
    j["cases"].push_back(jc);
  }

  // The plots: speed against an error measure, the front joined, the noise
  // floor (the largest error of runs that differ only in the fill's random
  // seed) marked. One for the height profile, one for the potential energy.
  const auto paretoPlot = [&](auto errorOf, const std::string& label, const std::string& key, plot::PlotSpec& spec) {
    spec.title = "Speed against " + label.substr(0, label.find(" vs")) + ": " + std::to_string(o.grains) + "-grain pour, " +
                 fmt(o.durationS) + " s, " + std::to_string(o.threads) + " thread(s), " + cpuModel();
    spec.x.label = label;
    spec.x.log = true;
    spec.y.label = "sphere-steps per second";
    spec.y.log = true;
    spec.legend = plot::LegendPosition::Right;
    spec.width = 1200;
    spec.height = 700;
    std::vector<double> ex, sy;
    std::vector<const CaseResult*> plotted;
    for (const CaseResult& r : results) {
      if (r.spec->reference.empty() || !r.failure.empty() || !(errorOf(r) > 0) || !(r.sphereStepsPerS > 0)) continue;
      ex.push_back(errorOf(r));
      sy.push_back(r.sphereStepsPerS);
      plotted.push_back(&r);
    }
    std::map<std::string, size_t> groupSeries;
    for (size_t i = 0; i < plotted.size(); ++i) {
      const std::string& g = plotted[i]->spec->group;
      if (!groupSeries.count(g)) {
        plot::Series ser;
        ser.name = g;
        ser.style = plot::SeriesStyle::Scatter;
        ser.markerSize = 11;
        ser.color = plot::paletteColor(groupSeries.size());
        groupSeries[g] = spec.series.size();
        spec.series.push_back(ser);
      }
      spec.series[groupSeries[g]].x.push_back(ex[i]);
      spec.series[groupSeries[g]].y.push_back(sy[i]);
      spec.annotations.push_back({ex[i], sy[i], plotted[i]->spec->name});
    }
    if (!ex.empty()) {  // frame the points, a factor of 2 (x) and 1.5 (y) around them
      spec.x.min = *std::min_element(ex.begin(), ex.end()) / 2;
      spec.x.max = *std::max_element(ex.begin(), ex.end()) * 2;
      spec.y.min = *std::min_element(sy.begin(), sy.end()) / 1.5;
      spec.y.max = *std::max_element(sy.begin(), sy.end()) * 1.5;
    }
    const std::vector<size_t> front = paretoFront(ex, sy);
    if (front.size() > 1) {
      plot::Series line;
      line.name = "Pareto front";
      line.style = plot::SeriesStyle::DashedLine;
      line.color = "#444444";
      for (size_t i : front) {
        line.x.push_back(ex[i]);
        line.y.push_back(sy[i]);
      }
      spec.series.push_back(line);
    }
    for (size_t i : front) j["pareto_front_" + key].push_back(plotted[i]->spec->name);
    double noise = 0;
    for (const char* name : {"seed-2", "seed-3"})
      if (byName.count(name) && results[byName[name]].failure.empty()) noise = std::max(noise, errorOf(results[byName[name]]));
    if (noise > 0) {
      spec.verticalLines.push_back({noise, "#999999"});
      spec.verticalLinesName = "noise floor (other fill seeds)";
      j["noise_floor_" + key] = noise;
    }
    return !ex.empty();
  };
  plot::PlotSpec profileSpec, energySpec;
  const bool haveProfile = paretoPlot([](const CaseResult& r) { return r.errors.profileRms; },
                                      "height-profile error vs reference (RMS / pile height)", "profile_rms", profileSpec);
  const bool haveEnergy = paretoPlot([](const CaseResult& r) { return r.errors.potentialEnergyRel; },
                                     "potential-energy error vs reference (relative)", "potential_energy_rel", energySpec);

  std::string error;
  bool ok = o.peersOnly || (io::writeFileAtomically(o.outputDir + "/sweep.csv", csv.str(), error) &&
                            io::writeFileAtomically(o.outputDir + "/sweep.md", md.str(), error));
  try {
    if (ok && haveProfile) plot::renderLinePlot(profileSpec, o.outputDir + "/pareto.png");
    if (ok && haveEnergy) plot::renderLinePlot(energySpec, o.outputDir + "/pareto_potential_energy.png");
  } catch (const std::exception& ex) {
    error = std::string("plot: ") + ex.what();
    ok = false;
  }

  if (ok && (o.peers || o.peersOnly)) {
    PeerBenchOptions po;
    po.spheres = o.peerSpheres;
    po.durationS = o.peerDurationS;
    po.referenceDivisor = o.referenceDivisor;
    po.peersDir = o.peersDir;
    po.outputDir = o.outputDir + "/peers";
    po.threads = o.threads;
    po.quiet = o.quiet;
    const auto selected = [&](const char* c) { return std::find(o.peerCases.begin(), o.peerCases.end(), c) != o.peerCases.end(); };
    po.block = selected("block");
    po.dense = selected("dense");
    po.denseOptions.spheres = o.peerDenseSpheres;
    po.denseOptions.warmupSteps = o.peerWarmupSteps;
    po.denseOptions.timedSteps = o.peerTimedSteps;
    po.denseOptions.statePath = o.peerDenseState;
    nlohmann::json peers;
    ok = runPeerBench(po, peers, error);
    j["peers"] = peers;
  }
  if (ok) ok = io::writeFileAtomically(o.outputDir + "/bench.json", j.dump(2) + "\n", error);
  if (!ok) {
    std::cerr << "sandpile bench: " << error << "\n";
    return kExitOther;
  }
  if (!o.quiet && !o.peersOnly) {
    std::cout << md.str();
    std::cout << "sandpile bench: wrote " << o.outputDir << "/sweep.md, sweep.csv, pareto.png, bench.json\n";
  }
  return kExitOk;
}

}  // namespace sp
