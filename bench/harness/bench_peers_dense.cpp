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
#include "io/atomic_file.h"
#include "io/scene_json.h"
#include "solver/backend.h"
#include "solver/fill.h"

namespace sp {
namespace {

namespace fs = std::filesystem;

std::string fmt(double v, int digits = 3) { return analysis::formatNumber(v, digits); }

// The material and contact law every code is given (bench/peers/README.md
// "Dense pile" maps them onto each code's model).
constexpr double kDiameterM = 250e-6;
constexpr double kYoungsModulusPa = 5e6;
constexpr double kPoissonRatio = 0.3;
constexpr double kDensityKgPerM3 = 2650.0;
constexpr double kFriction = 0.5;
constexpr double kRestitution = 0.5;
constexpr double kTimeStepS = 10e-6;
// Pouring: friction 0.1 while the spheres rain and settle packs them denser
// (more contacts per sphere) than the bench's 0.5; the settled state is then
// at rest under the bench's friction too. Restitution 0.3 settles it faster.
constexpr double kSettleFriction = 0.1;
constexpr double kSettleRestitution = 0.3;
constexpr double kRainVolumeFraction = 0.25;   // random non-overlapping centres at this packing
constexpr double kSettledVolumeFraction = 0.6; // to size the cylinder: settled height = its radius
constexpr std::uint64_t kSeed = 13;
constexpr double kSettleMaxSpeedMps = 1e-2;    // settled: every sphere slower than this
constexpr double kSettleMeanSpeedMps = 5e-4;   // and the mean speed below this
constexpr double kSettleMaxTimeS = 0.3;        // give up waiting after this long (recorded)
constexpr int kStateFormatVersion = 1;
constexpr int kRecipeVersion = 2;              // bump when the pouring or settling changes

double sphereVolumeM3(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }

// The recipe a state is made by: a cached state is reused only if it matches.
nlohmann::json recipeFor(int spheres) {
  const double r = 0.5 * kDiameterM;
  const double cylR = std::cbrt(spheres * sphereVolumeM3(r) / (kSettledVolumeFraction * std::numbers::pi));
  return {{"spheres", spheres},
          {"diameter_m", kDiameterM},
          {"youngs_modulus_pa", kYoungsModulusPa},
          {"poisson_ratio", kPoissonRatio},
          {"density_kg_per_m3", kDensityKgPerM3},
          {"settle_friction", kSettleFriction},
          {"settle_restitution", kSettleRestitution},
          {"settle_tangential", "mindlin"},
          {"rain_volume_fraction", kRainVolumeFraction},
          {"cylinder_radius_m", cylR},
          {"time_step_s", kTimeStepS},
          {"seed", kSeed},
          {"recipe_version", kRecipeVersion},
          {"sandpile_version", SANDPILE_VERSION}};
}

// Our scene of the dense case: spheres at `positions` at rest in the
// cylinder (our funnel with equal outlet and top radius reaching below the
// floor: a straight wall), Hertz, restitution damping, mindlin.
Scene denseScene(const std::vector<Vec3d>& positions, double cylR, double friction, double restitution) {
  Scene s = io::defaultScene();
  s.name = "peer-dense-pile";
  s.gravityMps2 = {0, 0, -9.81};
  s.fill.layers = {Layer{"spheres", {0.8, 0.7, 0.4}, 0, 0}};
  s.shape.kind = GrainShapeKind::Sphere;
  s.shape.sphereDiameterM = kDiameterM;
  s.grainMaterial = {"sand", kYoungsModulusPa, kPoissonRatio, kDensityKgPerM3};
  s.floorMaterial = s.grainMaterial;
  s.funnelMaterial = s.grainMaterial;
  s.contact.normal = NormalModel::Hertz;
  s.contact.elasticExponent = 1.5;
  s.contact.damping = DampingSource::Restitution;
  s.contact.tangential = TangentialModel::Mindlin;
  s.contact.rolling = RollingModel::None;
  PairProperties p;
  p.frictionCoefficient = friction;
  p.restitutionCoefficient = restitution;
  p.tangentialDampingRatio = 1.0;  // gamma_t = gamma_n sqrt(k_t / k_n), LIGGGHTS' form
  p.rollingFriction = 0.0;
  s.grainGrain = s.grainFloor = s.grainFunnel = p;
  double top = 0;
  for (const Vec3d& q : positions) top = std::max(top, q.z);
  s.funnel.enabled = true;
  s.funnel.centreXM = s.funnel.centreYM = 0;
  s.funnel.outletRadiusM = s.funnel.topRadiusM = cylR;
  s.funnel.outletHeightM = -1e-3;
  s.funnel.coneHeightM = top + 3e-3;
  s.funnel.cylinderHeightM = 0;
  s.funnel.wallThicknessM = 0.5e-3;
  s.domain.minM = {-cylR - 2e-3, -cylR - 2e-3, -1e-3};
  s.domain.maxM = {cylR + 2e-3, cylR + 2e-3, top + 5e-3};
  s.integration.scheme = Integrator::VelocityVerlet;
  s.integration.timeStepS = kTimeStepS;
  // Our stable-step estimate assumes the fastest free-fall impact (10 steps
  // per contact); a settled pile has none: run at the step the peers get.
  s.integration.policy = TimeStepPolicy::Warn;
  s.integration.sampleIntervalS = 100 * kTimeStepS;
  s.savings.sleep = false;
  s.savings.wallCulling = true;         // exact
  s.savings.neighbourSkinRatio = 0.2;   // exact; the peers' skin (0.1 d)
  s.hasExplicitGrains = true;
  s.grains.clear();
  for (const Vec3d& q : positions) {
    ExplicitGrain g;
    g.positionM = q;
    g.shape = GrainShapeKind::Sphere;
    s.grains.push_back(g);
  }
  return s;
}

// Random non-overlapping centres in the cylinder, filled to `fraction` of its
// volume from the floor up (random sequential addition on a cell grid).
bool rainPositions(int n, double r, double cylR, std::vector<Vec3d>& out, double& topZ, std::string& error) {
  const double inner = cylR - 1.02 * r;
  topZ = 1.02 * r + n * sphereVolumeM3(r) / (kRainVolumeFraction * std::numbers::pi * inner * inner);
  const double cell = 2 * r;
  const int nxy = int(std::ceil(2 * cylR / cell)) + 1, nz = int(std::ceil(topZ / cell)) + 1;
  std::vector<std::vector<int>> grid(size_t(nxy) * nxy * nz);
  const auto cellOf = [&](double v, double lo) { return int(std::floor((v - lo) / cell)); };
  std::mt19937_64 rng(kSeed);
  std::uniform_real_distribution<double> ux(-inner, inner), uz(1.02 * r, topZ);
  out.clear();
  long attempts = 0;
  while (int(out.size()) < n) {
    if (++attempts > 2000L * n) {
      error = "dense pile: could not place " + std::to_string(n) + " spheres without overlap";
      return false;
    }
    const Vec3d p{ux(rng), ux(rng), uz(rng)};
    if (p.x * p.x + p.y * p.y > inner * inner) continue;
    const int cx = cellOf(p.x, -cylR), cy = cellOf(p.y, -cylR), cz = cellOf(p.z, 0);
    bool free = true;
    for (int k = std::max(0, cz - 1); k <= std::min(nz - 1, cz + 1) && free; ++k)
      for (int j = std::max(0, cy - 1); j <= std::min(nxy - 1, cy + 1) && free; ++j)
        for (int i = std::max(0, cx - 1); i <= std::min(nxy - 1, cx + 1) && free; ++i)
          for (int q : grid[(size_t(k) * nxy + j) * nxy + i]) {
            const Vec3d d = out[q] - p;
            if (dot(d, d) < 4.04 * r * r) {
              free = false;
              break;
            }
          }
    if (!free) continue;
    grid[(size_t(cz) * nxy + cy) * nxy + cx].push_back(int(out.size()));
    out.push_back(p);
  }
  return true;
}

// Grain positions of a snapshot in grain-id order (ids are the explicit grains' order).
bool positionsById(const Snapshot& snap, size_t n, std::vector<Vec3d>& pos, std::vector<Vec3d>* vel = nullptr) {
  if (snap.grainId.size() != n) return false;
  pos.assign(n, Vec3d{});
  if (vel) vel->assign(n, Vec3d{});
  for (size_t g = 0; g < n; ++g) {
    const int id = snap.grainId[g];
    if (id < 0 || size_t(id) >= n) return false;
    pos[id] = snap.grainPositionM[g];
    if (vel) (*vel)[id] = snap.grainVelocityMps[g];
  }
  return true;
}

nlohmann::json stateJson(const DensePileState& st) {
  nlohmann::json j;
  j["format"] = "sandpile dense pile state";
  j["format_version"] = kStateFormatVersion;
  j["radius_m"] = st.radiusM;
  j["cylinder_radius_m"] = st.cylinderRadiusM;
  j["cylinder_axis"] = "z through (0, 0); floor z = 0";
  j["recipe"] = st.recipe;
  j["settle"] = st.settle;
  nlohmann::json pts = nlohmann::json::array();
  for (const Vec3d& p : st.positionM) pts.push_back({p.x, p.y, p.z});
  j["spheres_m"] = std::move(pts);
  return j;
}

// Pours and settles the pile with our solver (2 threads: it is done once).
bool makeDenseState(const PeerBenchOptions& o, DensePileState& st, std::string& error) {
  const auto say = [&](const std::string& m) {
    if (!o.quiet) std::fprintf(stderr, "sandpile bench: peers: dense: %s\n", m.c_str());
  };
  const int n = o.denseOptions.spheres;
  st.recipe = recipeFor(n);
  st.radiusM = 0.5 * kDiameterM;
  st.cylinderRadiusM = st.recipe["cylinder_radius_m"].get<double>();
  std::vector<Vec3d> rain;
  double topZ = 0;
  if (!rainPositions(n, st.radiusM, st.cylinderRadiusM, rain, topZ, error)) return false;
  say("pouring " + std::to_string(n) + " spheres into a cylinder of radius " + fmt(st.cylinderRadiusM * 1e3) +
      " mm from up to " + fmt(topZ * 1e3) + " mm (made once, then cached)");
  // Quench: once the spheres have landed, every chunk starts again from the
  // positions reached, at rest (a new backend); the pile is settled when,
  // one chunk after a quench, every sphere is still slow (a sphere without
  // support would have fallen at g for 10 ms, 0.1 m/s).
  const auto start = [&](const std::vector<Vec3d>& at, std::string& why) -> std::unique_ptr<Backend> {
    const Scene s = denseScene(at, st.cylinderRadiusM, kSettleFriction, kSettleRestitution);
    FillResult fill = buildInitialGrains(s);
    const ResolvedModel model = resolveModel(s, fill.grains);
    if (!model.refusal.empty()) {
      why = "dense pile settle: " + model.refusal;
      return nullptr;
    }
    return makeCpuBackend(s, fill.grains, model, Precision::Double, 2);
  };
  std::unique_ptr<Backend> backend = start(rain, error);
  if (!backend) return false;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::int64_t chunk = 1000;  // 10 ms
  const double fallS = std::sqrt(2 * topZ / 9.81);
  double maxSpeed = 0, meanSpeed = 0, simulatedS = 0;
  std::int64_t steps = 0;
  int quenches = 0;
  std::vector<Vec3d> pos, vel;
  bool settled = false;
  while (true) {
    backend->step(chunk);
    steps += chunk;
    simulatedS += chunk * kTimeStepS;
    if (backend->diagnostic().failed) {
      error = "dense pile settle: watchdog: " + backend->diagnostic().message();
      return false;
    }
    if (backend->stats().removedGrains > 0) {
      error = "dense pile settle: " + std::to_string(backend->stats().removedGrains) + " spheres left the box";
      return false;
    }
    if (!positionsById(backend->snapshot(), size_t(n), pos, &vel)) {
      error = "dense pile settle: grain ids are not 0..n-1";
      return false;
    }
    maxSpeed = meanSpeed = 0;
    for (const Vec3d& v : vel) {
      maxSpeed = std::max(maxSpeed, length(v));
      meanSpeed += length(v) / n;
    }
    say("t = " + fmt(simulatedS) + " s: max speed " + fmt(maxSpeed) + " m/s, mean " + fmt(meanSpeed) + " m/s" +
        (quenches > 0 ? " (10 ms after quench " + std::to_string(quenches) + ")" : ""));
    settled = quenches > 0 && maxSpeed < kSettleMaxSpeedMps && meanSpeed < kSettleMeanSpeedMps;
    if (settled || simulatedS >= kSettleMaxTimeS) break;
    if (simulatedS > fallS + 0.02) {
      backend = start(pos, error);
      if (!backend) return false;
      ++quenches;
    }
  }
  st.positionM = pos;
  st.settle = {{"simulated_s", simulatedS},
               {"steps", steps},
               {"quenches", quenches},
               {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count()},
               {"threads", 2},
               {"max_speed_mps", maxSpeed},
               {"mean_speed_mps", meanSpeed},
               {"settled", settled},
               {"criterion", "10 ms after a quench (velocities set to 0), max speed < " + fmt(kSettleMaxSpeedMps) +
                                 " m/s and mean < " + fmt(kSettleMeanSpeedMps) + " m/s; at most " + fmt(kSettleMaxTimeS) + " s"}};
  return true;
}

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

Scene densePeerScene(const DensePileState& state) {
  return denseScene(state.positionM, state.cylinderRadiusM, kFriction, kRestitution);
}

bool readDensePileState(const std::string& path, DensePileState& st, std::string& error) {
  nlohmann::json j;
  try {
    std::ifstream in(path);
    if (!in) {
      error = path + ": cannot be read";
      return false;
    }
    in >> j;
    if (j.value("format", std::string()) != "sandpile dense pile state" || j.value("format_version", 0) != kStateFormatVersion) {
      error = path + ": not a dense pile state (format \"sandpile dense pile state\", version " + std::to_string(kStateFormatVersion) + ")";
      return false;
    }
    st.radiusM = j.at("radius_m").get<double>();
    st.cylinderRadiusM = j.at("cylinder_radius_m").get<double>();
    st.recipe = j.value("recipe", nlohmann::json::object());
    st.settle = j.value("settle", nlohmann::json::object());
    st.positionM.clear();
    for (const auto& p : j.at("spheres_m")) st.positionM.push_back({p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>()});
  } catch (const std::exception& e) {
    error = path + ": " + e.what();
    return false;
  }
  if (std::abs(st.radiusM - 0.5 * kDiameterM) > 1e-12) {
    error = path + ": radius_m must be " + fmt(0.5 * kDiameterM) + " (the case's sphere size)";
    return false;
  }
  if (st.positionM.size() < 100 || st.positionM.size() > 1000000) {
    error = path + ": holds " + std::to_string(st.positionM.size()) + " spheres, must be in [100, 1000000]";
    return false;
  }
  for (size_t i = 0; i < st.positionM.size(); ++i) {
    const Vec3d& p = st.positionM[i];
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && p.z > 0 && p.z < 1.0 && std::hypot(p.x, p.y) < st.cylinderRadiusM)) {
      error = path + ": sphere " + std::to_string(i) + " is not inside the cylinder above the floor";
      return false;
    }
  }
  return true;
}

DenseContactCount countDenseContacts(const DensePileState& st) {
  DenseContactCount c;
  const double r = st.radiusM, cell = 2 * r;
  const size_t n = st.positionM.size();
  if (n == 0) return c;
  Vec3d lo = st.positionM[0], hi = lo;
  for (const Vec3d& p : st.positionM) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  const int nx = int((hi.x - lo.x) / cell) + 1, ny = int((hi.y - lo.y) / cell) + 1, nz = int((hi.z - lo.z) / cell) + 1;
  std::vector<std::vector<int>> grid(size_t(nx) * ny * nz);
  const auto idx = [&](const Vec3d& p, int& i, int& j, int& k) {
    i = int((p.x - lo.x) / cell);
    j = int((p.y - lo.y) / cell);
    k = int((p.z - lo.z) / cell);
  };
  for (size_t s = 0; s < n; ++s) {
    int i, j, k;
    idx(st.positionM[s], i, j, k);
    grid[(size_t(k) * ny + j) * nx + i].push_back(int(s));
  }
  std::vector<int> contacts(n, 0), walls(n, 0);
  long pairs = 0;
  for (size_t s = 0; s < n; ++s) {
    const Vec3d& p = st.positionM[s];
    int i, j, k;
    idx(p, i, j, k);
    for (int kk = std::max(0, k - 1); kk <= std::min(nz - 1, k + 1); ++kk)
      for (int jj = std::max(0, j - 1); jj <= std::min(ny - 1, j + 1); ++jj)
        for (int ii = std::max(0, i - 1); ii <= std::min(nx - 1, i + 1); ++ii)
          for (int q : grid[(size_t(kk) * ny + jj) * nx + ii]) {
            if (size_t(q) <= s) continue;
            const Vec3d d = st.positionM[q] - p;
            if (dot(d, d) < 4 * r * r) {
              ++pairs;
              ++contacts[s];
              ++contacts[q];
            }
          }
    if (p.z < r) ++walls[s];
    if (std::hypot(p.x, p.y) > st.cylinderRadiusM - r) ++walls[s];
  }
  long wallContacts = 0;
  for (size_t s = 0; s < n; ++s) {
    wallContacts += walls[s];
    if (contacts[s] + walls[s] == 0) ++c.rattlers;
  }
  c.sphereSpherePerSphere = 2.0 * double(pairs) / double(n);
  c.withWallsPerSphere = (2.0 * double(pairs) + double(wallContacts)) / double(n);
  return c;
}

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
