// The dense pile's settled state (dense_pile.h): poured as random
// non-overlapping spheres into a cylinder, settled by our solver, cached by
// its recipe; read back, given to our solver as a scene, its contacts counted.
#include "bench/harness/dense_pile.h"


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
#include "io/atomic_file.h"
#include "io/scene_json.h"
#include "solver/backend.h"
#include "solver/fill.h"

namespace sp {
namespace dense {
namespace {

std::string fmt(double v, int digits = 3) { return analysis::formatNumber(v, digits); }

}  // namespace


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
bool positionsById(const Snapshot& snap, size_t n, std::vector<Vec3d>& pos, std::vector<Vec3d>* vel) {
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

}  // namespace dense

using namespace dense;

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

}  // namespace sp
