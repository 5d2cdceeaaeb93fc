// The dense-pile peer case of `sandpile bench --peers` (bench_peers.h): a
// random pile poured into a cylinder and settled once by our solver, then
// timed in every code from exactly the same positions, history models on.
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include "analysis/number_format.h"
#include "analysis/stats.h"
#include "bench/harness/bench_peers.h"
#include "bench/harness/dense_pile.h"
#include "io/atomic_file.h"
#include "io/scene_json.h"
#include "solver/backend.h"
#include "solver/fill.h"

namespace sp {
namespace {

namespace fs = std::filesystem;

std::string fmt(double v, int digits = 3) { return analysis::formatNumber(v, digits); }

using namespace dense;

// One row of the dense table.
struct DenseRow {
  std::string code, label, version, contactModel, failure;
  std::string device;  // ours: the backend's device line (threads, the pair stage's instruction set)
  std::string precision = "double";
  int threads = 1;
  int spheres = 0;
  long steps = 0;
  double wallS = 0, sphereStepsPerS = 0, contactsPerSphere = NAN, initialMaxDiffM = NAN;
  double maxDisplacementM = NAN, medianDisplacementM = NAN;  // from the state, over warm-up + timed steps
};

double maxDiff(const std::vector<Vec3d>& a, const std::vector<Vec3d>& b) {
  if (a.size() != b.size()) return INFINITY;
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i)
    m = std::max({m, std::abs(a[i].x - b[i].x), std::abs(a[i].y - b[i].y), std::abs(a[i].z - b[i].z)});
  return m;
}

// Largest and median distance each sphere has moved from the state.
void setDisplacements(DenseRow& r, const std::vector<Vec3d>& now, const std::vector<Vec3d>& state) {
  if (now.size() != state.size() || now.empty()) return;
  std::vector<double> d(now.size());
  for (size_t i = 0; i < d.size(); ++i) d[i] = length(now[i] - state[i]);
  std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
  r.medianDisplacementM = d[d.size() / 2];
  r.maxDisplacementM = *std::max_element(d.begin(), d.end());
}

// A CPU backend of the dense pile's scene for a precision and thread
// count; nullptr with the model's refusal.
std::unique_ptr<Backend> denseBackend(const Scene& s, Precision precision, int threads, std::string& refusal) {
  FillResult fill = buildInitialGrains(s);
  const ResolvedModel model = resolveModel(s, fill.grains);
  refusal = model.refusal;
  if (!refusal.empty()) return nullptr;
  return makeCpuBackend(s, fill.grains, model, precision, threads);
}

DenseRow runOursDense(const Scene& s, const DensePileState& st, Precision precision, int threads, const DensePeerOptions& d) {
  DenseRow r;
  r.code = "sandpile";
  r.precision = precision == Precision::Float ? "float" : "double";
  r.threads = threads;
  r.label = "sandpile " + r.precision + ", " + std::to_string(threads) + " thread" + (threads > 1 ? "s" : "");
  r.version = "sandpile " SANDPILE_VERSION;
  r.contactModel = "hertz + restitution damping (Kuwabara-Kono form) + mindlin (k_t = 8 G* a, gamma_t = gamma_n sqrt(k_t/k_n), "
                   "capped at mu F_n), velocity-verlet, " + r.precision + ", Verlet lists (skin 0.2 R), wall culling";
  auto backend = denseBackend(s, precision, threads, r.failure);
  if (!backend) return r;
  r.device = backend->device();
  std::vector<Vec3d> pos;
  if (!positionsById(backend->snapshot(), st.positionM.size(), pos)) {
    r.failure = "grain ids are not 0..n-1";
    return r;
  }
  r.initialMaxDiffM = maxDiff(pos, st.positionM);
  backend->step(d.warmupSteps);
  const RunStats s0 = backend->stats();
  const auto t0 = std::chrono::steady_clock::now();
  backend->step(d.timedSteps);
  r.wallS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const RunStats s1 = backend->stats();
  if (backend->diagnostic().failed) r.failure = "watchdog: " + backend->diagnostic().message();
  r.spheres = backend->sphereCount();
  r.steps = long(s1.steps - s0.steps);
  r.sphereStepsPerS = r.wallS > 0 ? double(s1.sphereSteps - s0.sphereSteps) / r.wallS : 0;
  if (r.steps > 0 && r.spheres > 0)
    r.contactsPerSphere = (s1.contactsPerStep * double(s1.steps) - s0.contactsPerStep * double(s0.steps)) / double(r.steps) / r.spheres;
  if (positionsById(backend->snapshot(), st.positionM.size(), pos)) setDisplacements(r, pos, st.positionM);
  return r;
}

// The thread-scaling figure on a shared host: the second core may be busy
// for a minute and free the next, so one timed run of each says little (it
// read 1.24x on a minute when alternated runs read 1.24x-2.03x). Two
// backends of the same pile, one on 1 thread and one on `threads`, warmed
// alike, then timed in alternation over short segments: each pair's ratio
// (segments of equal length, the same pile), and their median.
struct ScalingSamples {
  std::vector<double> ratios;
  std::vector<double> oneThreadRates, manyThreadRates;  // sphere-steps/s of each pair's two segments
  double median = NAN;
  int segmentSteps = 0;
  std::string failure;
};

ScalingSamples alternatedScaling(const Scene& s, const DensePeerOptions& d) {
  ScalingSamples out;
  auto one = denseBackend(s, Precision::Double, 1, out.failure);
  if (!one) return out;
  auto many = denseBackend(s, Precision::Double, d.scalingThreads, out.failure);
  if (!many) return out;
  one->step(d.warmupSteps);
  many->step(d.warmupSteps);
  out.segmentSteps = std::max(10, d.timedSteps / 10);
  const auto rate = [&](Backend& b) {
    const std::int64_t before = b.stats().sphereSteps;
    const auto t0 = std::chrono::steady_clock::now();
    b.step(out.segmentSteps);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return wall > 0 ? double(b.stats().sphereSteps - before) / wall : 0.0;
  };
  for (int k = 0; k < d.scalingPairs; ++k) {
    const double r1 = rate(*one), r2 = rate(*many);
    out.oneThreadRates.push_back(r1);
    out.manyThreadRates.push_back(r2);
    if (r1 > 0) out.ratios.push_back(r2 / r1);
  }
  if (one->diagnostic().failed || many->diagnostic().failed) {
    out.failure = "watchdog: " + (one->diagnostic().failed ? one->diagnostic().message() : many->diagnostic().message());
    return out;
  }
  out.median = analysis::median(out.ratios);  // NaN without a sample
  return out;
}

nlohmann::json peerDenseSceneJson(const DensePileState& st, const DensePeerOptions& d) {
  double top = 0;
  for (const Vec3d& p : st.positionM) top = std::max(top, p.z);
  const double half = st.cylinderRadiusM + 1e-3;
  nlohmann::json j;
  j["name"] = "peer-dense-pile";
  j["case"] = "dense";
  nlohmann::json pts = nlohmann::json::array();
  for (const Vec3d& p : st.positionM) pts.push_back({p.x, p.y, p.z});
  j["spheres_m"] = std::move(pts);
  j["radius_m"] = st.radiusM;
  j["density_kg_per_m3"] = kDensityKgPerM3;
  j["youngs_modulus_pa"] = kYoungsModulusPa;
  j["poisson_ratio"] = kPoissonRatio;
  j["restitution"] = kRestitution;
  j["friction"] = kFriction;
  j["time_step_s"] = kTimeStepS;
  j["warmup_steps"] = d.warmupSteps;
  j["timed_steps"] = d.timedSteps;
  j["gravity_mps2"] = {0.0, 0.0, -9.81};
  j["cylinder_radius_m"] = st.cylinderRadiusM;
  j["box_min_m"] = {-half, -half, 0.0};
  j["box_max_m"] = {half, half, top + 5e-3};
  return j;
}

bool readPositions(const std::string& path, std::vector<Vec3d>& pos) {
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;
  if (!readPeerCsv(path, names, cols)) return false;
  const auto* x = peerCsvColumn(names, cols, "x_m");
  const auto* y = peerCsvColumn(names, cols, "y_m");
  const auto* z = peerCsvColumn(names, cols, "z_m");
  if (!x || !y || !z) return false;
  pos.resize(x->size());
  for (size_t i = 0; i < pos.size(); ++i) pos[i] = {(*x)[i], (*y)[i], (*z)[i]};
  return true;
}

DenseRow runPeerDense(const std::string& code, const DensePileState& st, const PeerBenchOptions& o, const std::string& sceneFile) {
  DenseRow r;
  r.code = code;
  r.label = code + " double, 1 thread";
  const std::string dir = o.outputDir + "/dense/" + code, log = o.outputDir + "/dense/" + code + ".log";
  const std::string script = o.peersDir + "/run_peer.py";
  if (!fs::exists(script)) {
    r.failure = script + " not found (--peers-dir)";
    return r;
  }
  const std::string cmd = "python3 '" + script + "' --case dense --code " + code + " --scene '" + sceneFile + "' --out '" + dir +
                          "' > '" + log + "' 2>&1";
  const int status = std::system(cmd.c_str());
  if (status != 0) {
    std::ifstream in(log);
    std::string line, last;
    while (std::getline(in, line))
      if (!line.empty()) last = line;
    const int code3 = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.failure = code3 == 3 ? last  // "<code>: '<binary>' is not installed ...; install it with bash bench/peers/install-peers.sh"
                           : code + " failed (exit " + std::to_string(code3) + ", see peers/dense/" + code + ".log): " + last;
    return r;
  }
  nlohmann::json result;
  if (!readPeerResult(dir + "/result.json", code, r, result)) return r;
  std::vector<Vec3d> pos;
  if (!readPositions(dir + "/initial.csv", pos)) {
    r.failure = "initial.csv missing or unreadable";
    return r;
  }
  r.initialMaxDiffM = maxDiff(pos, st.positionM);
  if (readPositions(dir + "/final.csv", pos)) setDisplacements(r, pos, st.positionM);
  if (result.value("lost_spheres", 0) > 0) r.failure = std::to_string(result.value("lost_spheres", 0)) + " spheres lost";
  return r;
}

std::vector<double> loadAverage() {
  std::ifstream in("/proc/loadavg");
  double a = NAN, b = NAN, c = NAN;
  in >> a >> b >> c;
  return {a, b, c};
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

bool runDensePeerCase(const PeerBenchOptions& o, nlohmann::json& out, std::string& mdOut, std::string& error) {
  const DensePeerOptions& d = o.denseOptions;
  const auto say = [&](const std::string& m) {
    if (!o.quiet) std::fprintf(stderr, "sandpile bench: peers: dense: %s\n", m.c_str());
  };
  const std::vector<double> loadStart = loadAverage();
  std::error_code ec;
  fs::create_directories(o.outputDir + "/dense", ec);
  if (ec) {
    error = "cannot create " + o.outputDir + "/dense: " + ec.message();
    return false;
  }
  // The settled state: given, cached by an earlier run of the same recipe, or poured now.
  DensePileState st;
  std::string stateFile = d.statePath, origin = "given (--peer-dense-state)";
  if (stateFile.empty()) {
    stateFile = o.outputDir + "/dense_state.json";
    std::string why;
    if (fs::exists(stateFile) && readDensePileState(stateFile, st, why) && st.recipe == recipeFor(d.spheres)) {
      origin = "cached (made by an earlier run, same recipe)";
    } else {
      if (!makeDenseState(o, st, error)) return false;
      if (!io::writeFileAtomically(stateFile, stateJson(st).dump() + "\n", error)) return false;
      origin = "poured and settled in this run";
    }
  } else if (!readDensePileState(stateFile, st, error)) {
    return false;
  }
  const int n = int(st.positionM.size());
  const DenseContactCount contacts = countDenseContacts(st);
  say(std::to_string(n) + " spheres, state " + origin + ": " + stateFile + "; " + fmt(contacts.sphereSpherePerSphere) +
      " sphere-sphere contacts per sphere (" + fmt(contacts.withWallsPerSphere) + " with walls)");

  const std::string sceneFile = o.outputDir + "/dense/peer_scene.json";
  if (!io::writeFileAtomically(sceneFile, peerDenseSceneJson(st, d).dump() + "\n", error)) return false;
  const Scene s = densePeerScene(st);

  std::vector<DenseRow> rows;
  const std::string steps = std::to_string(d.warmupSteps) + " + " + std::to_string(d.timedSteps) + " steps";
  say("sandpile double, 1 thread (" + steps + ") ...");
  rows.push_back(runOursDense(s, st, Precision::Double, 1, d));
  say("sandpile float, 1 thread ...");
  rows.push_back(runOursDense(s, st, Precision::Float, 1, d));
  say("sandpile double, " + std::to_string(d.scalingThreads) + " threads ...");
  rows.push_back(runOursDense(s, st, Precision::Double, d.scalingThreads, d));
  for (const DenseRow& r : rows)
    if (!r.failure.empty()) {
      error = "dense pile: our own run (" + r.label + ") failed: " + r.failure;
      return false;
    }
  for (const std::string code : {"liggghts", "lammps"}) {
    say(code + " ...");
    rows.push_back(runPeerDense(code, st, o, sceneFile));
    if (!rows.back().failure.empty()) say(code + ": " + rows.back().failure);
  }
  say("sandpile double, 1 and " + std::to_string(d.scalingThreads) + " threads alternated (" + std::to_string(d.scalingPairs) + " pairs) ...");
  const ScalingSamples alternated = alternatedScaling(s, d);
  if (!alternated.failure.empty()) {
    error = "dense pile: our alternated scaling runs failed: " + alternated.failure;
    return false;
  }
  const std::vector<double> loadEnd = loadAverage();

  const DenseRow &oursD = rows[0], &oursF = rows[1], &ours2 = rows[2], &lig = rows[3], &lmp = rows[4];
  const auto ratio = [](const DenseRow& a, const DenseRow& b) {
    return a.failure.empty() && b.failure.empty() && b.sphereStepsPerS > 0 ? a.sphereStepsPerS / b.sphereStepsPerS : NAN;
  };
  const double scaling = ratio(ours2, oursD);
  std::ostringstream md, csv;
  md << "## Dense pile: " << n << " spheres settled in a cylinder, " << d.warmupSteps << " warm-up + " << d.timedSteps
     << " timed steps, dt " << fmt(kTimeStepS * 1e6) << " us\n\n"
     << "d = " << fmt(kDiameterM * 1e6) << " um, E = " << fmt(kYoungsModulusPa) << " Pa, nu " << fmt(kPoissonRatio) << ", rho "
     << fmt(kDensityKgPerM3) << " kg/m3, mu " << fmt(kFriction) << ", e " << fmt(kRestitution) << ", cylinder radius "
     << fmt(st.cylinderRadiusM * 1e3) << " mm, floor z = 0. State: " << origin << ", `" << stateFile << "`; "
     << fmt(contacts.sphereSpherePerSphere) << " sphere-sphere contacts per sphere (" << fmt(contacts.withWallsPerSphere)
     << " with the floor and wall; " << contacts.rattlers << " spheres without any); every code starts at rest from these positions, "
     << "without contact history. Load average " << fmt(loadStart[0], 2) << " at the start, " << fmt(loadEnd[0], 2) << " at the end.\n\n"
     << "| code | precision, threads | sphere-steps/s | per core | ours (double, 1 thread) / this | ours (float, 1 thread) / this | "
        "timed wall s | contacts per sphere (ours: in the run, walls included) | initial positions max abs diff (m) | displacement median / max (m) |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  csv << "code,version,precision,threads,spheres,warmup_steps,timed_steps,wall_s,sphere_steps_per_s,sphere_steps_per_s_per_core,"
         "ours_double_over_this,ours_float_over_this,contacts_per_sphere_run,initial_max_abs_diff_m,median_displacement_m,max_displacement_m,"
         "contact_model,failure\n";
  nlohmann::json jd, jrows = nlohmann::json::array();
  for (const DenseRow& r : rows) {
    const double perCore = r.sphereStepsPerS / r.threads;
    const double rd = ratio(oursD, r), rf = ratio(oursF, r);
    md << "| " << (r.version.empty() ? r.code : r.version) << " | " << r.precision << ", " << r.threads << " | "
       << (r.failure.empty() ? fmt(r.sphereStepsPerS) : "failed: " + r.failure) << " | " << fmt(perCore) << " | " << fmt(rd) << " | "
       << fmt(rf) << " | " << fmt(r.wallS) << " | " << fmt(r.contactsPerSphere) << " | " << fmt(r.initialMaxDiffM) << " | "
       << fmt(r.medianDisplacementM) << " / " << fmt(r.maxDisplacementM) << " |\n";
    csv << r.code << ",\"" << r.version << "\"," << r.precision << "," << r.threads << "," << r.spheres << "," << d.warmupSteps << ","
        << r.steps << "," << r.wallS << "," << r.sphereStepsPerS << "," << perCore << "," << rd << "," << rf << "," << r.contactsPerSphere
        << "," << r.initialMaxDiffM << "," << r.medianDisplacementM << "," << r.maxDisplacementM << ",\"" << r.contactModel << "\",\"" << r.failure << "\"\n";
    jrows.push_back({{"code", r.code},
                     {"label", r.label},
                     {"version", r.version},
                     {"device", r.device},
                     {"precision", r.precision},
                     {"threads", r.threads},
                     {"spheres", r.spheres},
                     {"timed_steps", r.steps},
                     {"wall_s", r.wallS},
                     {"sphere_steps_per_s", r.sphereStepsPerS},
                     {"sphere_steps_per_s_per_core", perCore},
                     {"contacts_per_sphere_run", num(r.contactsPerSphere)},
                     {"initial_max_abs_diff_m", num(r.initialMaxDiffM)},
                     {"median_displacement_m", num(r.medianDisplacementM)},
                     {"max_displacement_m", num(r.maxDisplacementM)},
                     {"contact_model", r.contactModel},
                     {"failure", r.failure}});
  }
  md << "\nOurs / LIGGGHTS per core: " << fmt(ratio(oursD, lig)) << " (double), " << fmt(ratio(oursF, lig))
     << " (float); ours / LAMMPS: " << fmt(ratio(oursD, lmp)) << " (double), " << fmt(ratio(oursF, lmp)) << " (float); "
     << d.scalingThreads << " threads / 1 thread: " << fmt(alternated.median) << " (median of " << alternated.ratios.size()
     << " alternated pairs of " << alternated.segmentSteps << "-step runs:";
  for (const double r : alternated.ratios) md << " " << fmt(r);
  md << "; the single timed runs above: " << fmt(scaling) << ").\n";
  jd["spheres"] = n;
  jd["warmup_steps"] = d.warmupSteps;
  jd["timed_steps"] = d.timedSteps;
  jd["time_step_s"] = kTimeStepS;
  jd["cylinder_radius_m"] = st.cylinderRadiusM;
  jd["state_file"] = stateFile;
  jd["state_origin"] = origin;
  jd["state_recipe"] = st.recipe;
  jd["state_settle"] = st.settle;
  jd["contacts_per_sphere"] = contacts.sphereSpherePerSphere;
  jd["contacts_per_sphere_with_walls"] = contacts.withWallsPerSphere;
  jd["rattlers"] = contacts.rattlers;
  jd["load_average_start"] = loadStart;
  jd["load_average_end"] = loadEnd;
  jd["rows"] = jrows;
  jd["ratios"] = {{"ours_double_over_liggghts", num(ratio(oursD, lig))},
                  {"ours_float_over_liggghts", num(ratio(oursF, lig))},
                  {"ours_double_over_lammps", num(ratio(oursD, lmp))},
                  {"ours_float_over_lammps", num(ratio(oursF, lmp))},
                  {"threads_" + std::to_string(d.scalingThreads) + "_over_1", num(alternated.median)},
                  {"threads_" + std::to_string(d.scalingThreads) + "_over_1_single_runs", num(scaling)}};
  nlohmann::json samples = nlohmann::json::array();
  for (const double r : alternated.ratios) samples.push_back(num(r));
  nlohmann::json oneRates = nlohmann::json::array(), manyRates = nlohmann::json::array();
  for (const double r : alternated.oneThreadRates) oneRates.push_back(num(r));
  for (const double r : alternated.manyThreadRates) manyRates.push_back(num(r));
  jd["scaling_alternated"] = {{"threads", d.scalingThreads}, {"pairs", samples}, {"segment_steps", alternated.segmentSteps},
                              {"median", num(alternated.median)}, {"sphere_steps_per_s_1_thread", oneRates},
                              {"sphere_steps_per_s_threads", manyRates}};
  out["dense"] = jd;
  if (!io::writeFileAtomically(o.outputDir + "/peers_dense.csv", csv.str(), error)) return false;
  if (!io::writeFileAtomically(o.outputDir + "/dense.json", jd.dump(2) + "\n", error)) return false;
  mdOut += md.str();
  return true;
}

}  // namespace sp