#include "bench/harness/bench_peers.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include "analysis/number_format.h"
#include "analysis/pile_compare.h"
#include "io/atomic_file.h"
#include "io/scene_json.h"
#include "solver/backend.h"
#include "solver/fill.h"
#include "solver/run_loop.h"

namespace sp {

// Reads a CSV with a header into columns by name.
bool readPeerCsv(const std::string& path, std::vector<std::string>& names, std::vector<std::vector<double>>& cols) {
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return false;
  names.clear();
  std::stringstream h(line);
  for (std::string f; std::getline(h, f, ',');) names.push_back(f);
  cols.assign(names.size(), {});
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ls(line);
    size_t c = 0;
    for (std::string f; std::getline(ls, f, ',') && c < cols.size(); ++c) cols[c].push_back(std::strtod(f.c_str(), nullptr));
  }
  return true;
}

const std::vector<double>* peerCsvColumn(const std::vector<std::string>& names, const std::vector<std::vector<double>>& cols,
                                         const std::string& name) {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return &cols[i];
  return nullptr;
}

namespace {

namespace fs = std::filesystem;

std::string fmt(double v, int digits = 3) { return analysis::formatNumber(v, digits); }

// The sphere scene: a 10 x 10 x n block on a jittered cubic lattice (spacing
// 2.1 R) resting just above the floor; it collapses into a low heap. One set
// of pair properties for sphere-sphere and sphere-floor, so every code can
// be given the same numbers.
Scene sphereScene(const PeerBenchOptions& o) {
  Scene s = io::defaultScene();
  s.name = "peer-sphere-settle";
  s.funnel.enabled = false;
  s.fill.layers = {Layer{"spheres", {0.8, 0.7, 0.4}, 0, 0}};
  s.shape.kind = GrainShapeKind::Sphere;
  s.contact.damping = DampingSource::Restitution;
  s.contact.tangential = TangentialModel::RegularisedCoulomb;
  // k_t 1e-4 N s/m: a single sphere weighs a quarter of a clump, so the
  // clumps' 1e-3 would need a 3 us step (2/7 m_eff / k_t); LIGGGHTS's own
  // tangential damping is of this order (bench/peers/README.md).
  s.grainGrain = {0.5, 0.5, 1e-4};
  s.grainFloor = s.grainGrain;
  s.grainFunnel = s.grainGrain;
  s.floorMaterial = s.grainMaterial;
  s.integration.scheme = Integrator::VelocityVerlet;
  // 5 us: single spheres' contacts are shorter than the clumps' (about 95 us
  // at the block's 0.15 m/s landing speed, i.e. 19 steps).
  s.integration.timeStepS = 5e-6;
  s.integration.durationS = o.durationS;
  s.integration.sampleIntervalS = 100e-6;
  s.domain.minM = {-0.02, -0.02, -0.001};
  s.domain.maxM = {0.02, 0.02, 0.03};
  s.savings.sleep = false;
  s.savings.wallCulling = false;
  s.savings.neighbourSkinRatio = 1.0;  // Verlet lists, as the peers use (exact)
  s.hasExplicitGrains = true;
  const double r = 0.5 * s.shape.sphereDiameterM, a = 2.1 * r;
  const int side = 10, layers = (o.spheres + side * side - 1) / (side * side);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.02 * r, 0.02 * r);
  for (int k = 0, n = 0; k < layers; ++k)
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side && n < o.spheres; ++i, ++n) {
        ExplicitGrain g;
        g.positionM = {(i - 0.5 * (side - 1)) * a + jitter(rng), (j - 0.5 * (side - 1)) * a + jitter(rng), 1.05 * r + k * a};
        g.shape = GrainShapeKind::Sphere;
        s.grains.push_back(g);
      }
  return s;
}

struct Outcome {
  std::string failure;
  double sphereStepsPerS = 0, wallS = 0;
  long steps = 0;
  int spheres = 0;
  std::string version, contactModel;
  analysis::PileOutcome pile;
};

analysis::PileOutcome pileBase(const Scene& s) {
  analysis::PileOutcome p;
  const double r = 0.5 * s.shape.sphereDiameterM;
  p.massKg = 4.0 / 3.0 * std::numbers::pi * r * r * r * s.grainMaterial.densityKgPerM3;
  p.gravityMps2 = length(s.gravityMps2);
  p.grainSizeM = s.shape.sphereDiameterM;
  return p;
}

// Ours at time step dt * multiplier / divisor. A multiplier > 1 runs past
// the stable estimate on purpose (policy warn): the time step at which our
// error still matches a peer's at the scene's step is what "speed at equal
// error" compares.
Outcome runOurs(const Scene& base, int divisor, int threads, int multiplier = 1) {
  Outcome out;
  Scene s = base;
  s.integration.timeStepS = s.integration.timeStepS * multiplier / divisor;
  if (multiplier > 1) s.integration.policy = TimeStepPolicy::Warn;
  FillResult fill = buildInitialGrains(s);
  const ResolvedModel model = resolveModel(s, fill.grains);
  if (!model.refusal.empty()) {
    out.failure = model.refusal;
    return out;
  }
  auto backend = makeCpuBackend(s, fill.grains, model, Precision::Double, threads);
  out.pile = pileBase(s);
  RunLoopHooks hooks;
  hooks.sampleReady = [&out](const EnergySample& e) {
    out.pile.timeS.push_back(e.timeS);
    out.pile.kineticPileJ.push_back(e.kineticJ);
  };
  const RunSchedule schedule = runSchedule(s.integration);
  RunLoop loop(*backend, schedule, hooks);
  loop.run();
  const double wall = loop.steppingWallS();  // Backend::step only, as for the sweep's cases
  if (backend->diagnostic().failed) out.failure = "watchdog: " + backend->diagnostic().quantity;
  const Snapshot snap = backend->snapshot();
  for (const Vec3d& p : snap.grainPositionM) {
    out.pile.x.push_back(p.x);
    out.pile.y.push_back(p.y);
    out.pile.z.push_back(p.z);
  }
  out.steps = schedule.totalSteps;
  out.spheres = backend->sphereCount();
  out.wallS = wall;
  out.sphereStepsPerS = double(backend->stats().sphereSteps) / wall;
  out.version = "sandpile " SANDPILE_VERSION;
  out.contactModel = "hertz + restitution damping (Kuwabara-Kono form) + regularised Coulomb, velocity-verlet, double, Verlet lists (skin 1 R)";
  return out;
}

nlohmann::json peerSceneJson(const Scene& s) {
  nlohmann::json j;
  j["name"] = s.name;
  for (const ExplicitGrain& g : s.grains) j["spheres_m"].push_back({g.positionM.x, g.positionM.y, g.positionM.z});
  j["radius_m"] = 0.5 * s.shape.sphereDiameterM;
  j["density_kg_per_m3"] = s.grainMaterial.densityKgPerM3;
  j["youngs_modulus_pa"] = s.grainMaterial.youngsModulusPa;
  j["poisson_ratio"] = s.grainMaterial.poissonRatio;
  j["restitution"] = s.grainGrain.restitutionCoefficient;
  j["friction"] = s.grainGrain.frictionCoefficient;
  j["tangential_viscosity_ns_per_m"] = s.grainGrain.tangentialViscosityNsPerM;
  j["time_step_s"] = s.integration.timeStepS;
  j["steps"] = std::lround(s.integration.durationS / s.integration.timeStepS);
  j["sample_steps"] = std::max<long>(1, std::lround(s.integration.sampleIntervalS / s.integration.timeStepS));
  j["gravity_mps2"] = {s.gravityMps2.x, s.gravityMps2.y, s.gravityMps2.z};
  j["box_min_m"] = {s.domain.minM.x, s.domain.minM.y, 0.0};
  j["box_max_m"] = {s.domain.maxM.x, s.domain.maxM.y, s.domain.maxM.z};
  return j;
}

Outcome runPeer(const std::string& code, const Scene& s, int divisor, const PeerBenchOptions& o) {
  Outcome out;
  const std::string dir = o.outputDir + "/" + code + (divisor > 1 ? "-reference" : "");
  const std::string script = o.peersDir + "/run_peer.py";
  if (!fs::exists(script)) {
    out.failure = script + " not found (--peers-dir)";
    return out;
  }
  std::string cmd = "python3 '" + script + "' --code " + code + " --scene '" + o.outputDir + "/peer_scene.json' --out '" + dir + "'";
  if (divisor > 1) cmd += " --time-step-divisor " + std::to_string(divisor);
  cmd += " > '" + o.outputDir + "/" + code + (divisor > 1 ? "-reference" : "") + ".log' 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    out.failure = code + " failed (see peers/" + code + (divisor > 1 ? "-reference" : "") + ".log)";
    return out;
  }
  nlohmann::json result;
  if (!readPeerResult(dir + "/result.json", code, out, result)) return out;
  out.pile = pileBase(s);
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;
  if (!readPeerCsv(dir + "/final.csv", names, cols) || !peerCsvColumn(names, cols, "z_m")) {
    out.failure = "final.csv missing or without z_m";
    return out;
  }
  out.pile.x = *peerCsvColumn(names, cols, "x_m");
  out.pile.y = *peerCsvColumn(names, cols, "y_m");
  out.pile.z = *peerCsvColumn(names, cols, "z_m");
  if (readPeerCsv(dir + "/energy.csv", names, cols) && peerCsvColumn(names, cols, "kinetic_j")) {
    out.pile.timeS = *peerCsvColumn(names, cols, "time_s");
    out.pile.kineticPileJ = *peerCsvColumn(names, cols, "kinetic_j");
  }
  return out;
}

bool runBlockCase(const PeerBenchOptions& o, nlohmann::json& out, std::string& mdOut, std::string& error) {
  const Scene s = sphereScene(o);
  if (!io::writeFileAtomically(o.outputDir + "/peer_scene.json", peerSceneJson(s).dump() + "\n", error)) return false;
  if (!io::writeFileAtomically(o.outputDir + "/sandpile_scene.json", io::sceneToJson(s).dump(2) + "\n", error)) return false;

  struct Row {
    std::string code;
    Outcome run, reference;
  };
  std::vector<Row> rows;
  const auto say = [&](const std::string& m) {
    if (!o.quiet) std::fprintf(stderr, "sandpile bench: peers: %s\n", m.c_str());
  };
  say("sandpile (" + std::to_string(o.spheres) + " spheres) ...");
  rows.push_back({"sandpile", runOurs(s, 1, o.threads), runOurs(s, o.referenceDivisor, o.threads)});
  if (!rows[0].run.failure.empty() || !rows[0].reference.failure.empty()) {
    error = "peer sphere scene: our own run failed: " + rows[0].run.failure + rows[0].reference.failure;
    return false;
  }
  for (const std::string code : {"liggghts", "lammps"}) {
    say(code + " ...");
    rows.push_back({code, runPeer(code, s, 1, o), runPeer(code, s, o.referenceDivisor, o)});
  }
  for (int multiplier : {2, 4}) {
    say("sandpile at " + std::to_string(multiplier) + "x the time step ...");
    rows.push_back({"sandpile-dt-x" + std::to_string(multiplier), runOurs(s, 1, o.threads, multiplier), rows[0].reference});
    rows.back().run.version += " (dt x" + std::to_string(multiplier) + ")";
  }
  const Outcome& ourRef = rows[0].reference;  // rows is complete: no reallocation below
  std::ostringstream md, csv;
  md << "| code | model | dt | sphere-steps/s per core | ours / theirs | wall s for the scene | profile err (own ref) | E_p err (own ref) | <E_k> err (own ref) | profile err (our ref) | E_p err (our ref) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n";
  csv << "code,version,contact_model,spheres,steps,wall_s,sphere_steps_per_s,ours_over_theirs,profile_rms_own_ref,"
         "potential_energy_rel_own_ref,mean_ke_rel_own_ref,profile_rms_our_ref,potential_energy_rel_our_ref,failure\n";
  const double ours = rows[0].run.sphereStepsPerS;
  for (const Row& r : rows) {
    nlohmann::json jr;
    jr["code"] = r.code;
    std::string failure = r.run.failure.empty() ? r.reference.failure : r.run.failure;
    analysis::PileErrors own, vsOurs;
    if (r.run.failure.empty()) {
      const auto cmp = [](const analysis::PileOutcome& a, const analysis::PileOutcome& b) {
        const double radius = analysis::comparisonRadius(a, b);
        return analysis::comparePiles(analysis::measurePile(a, radius), analysis::measurePile(b, radius), 0.0);
      };
      if (r.reference.failure.empty()) own = cmp(r.run.pile, r.reference.pile);
      vsOurs = cmp(r.run.pile, ourRef.pile);
    }
    const double ratio = r.run.sphereStepsPerS > 0 ? ours / r.run.sphereStepsPerS : NAN;
    const double dtUsed = r.run.steps > 0 ? o.durationS / double(r.run.steps) : NAN;
    md << "| " << r.run.version << " | " << r.run.contactModel << " | " << fmt(dtUsed * 1e6) << " us | "
       << (r.run.failure.empty() ? fmt(r.run.sphereStepsPerS) : "failed: " + r.run.failure) << " | " << fmt(ratio) << " | "
       << fmt(r.run.wallS) << " | " << fmt(own.profileRms) << " | " << fmt(own.potentialEnergyRel) << " | "
       << fmt(own.meanPileKineticRel) << " | " << fmt(vsOurs.profileRms) << " | " << fmt(vsOurs.potentialEnergyRel) << " |\n";
    csv << r.code << ",\"" << r.run.version << "\",\"" << r.run.contactModel << "\"," << r.run.spheres << "," << r.run.steps << ","
        << r.run.wallS << "," << r.run.sphereStepsPerS << "," << ratio << "," << own.profileRms << "," << own.potentialEnergyRel
        << "," << own.meanPileKineticRel << "," << vsOurs.profileRms << "," << vsOurs.potentialEnergyRel << ",\"" << failure << "\"\n";
    jr["version"] = r.run.version;
    jr["contact_model"] = r.run.contactModel;
    jr["sphere_steps_per_s"] = r.run.sphereStepsPerS;
    jr["wall_s"] = r.run.wallS;
    jr["time_step_s"] = dtUsed;
    jr["ours_over_theirs"] = std::isfinite(ratio) ? nlohmann::json(ratio) : nlohmann::json();
    jr["failure"] = failure;
    const auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    jr["errors_own_reference"] = {{"profile_rms", num(own.profileRms)},
                                  {"potential_energy_rel", num(own.potentialEnergyRel)},
                                  {"mean_kinetic_rel", num(own.meanPileKineticRel)}};
    jr["errors_our_reference"] = {{"profile_rms", num(vsOurs.profileRms)}, {"potential_energy_rel", num(vsOurs.potentialEnergyRel)}};
    out["rows"].push_back(jr);
  }
  out["spheres"] = o.spheres;
  out["duration_s"] = o.durationS;
  out["time_step_s"] = s.integration.timeStepS;
  if (!io::writeFileAtomically(o.outputDir + "/peers.csv", csv.str(), error)) return false;
  mdOut += "## Block: " + std::to_string(o.spheres) + " spheres settling on the floor, " + fmt(o.durationS) + " s\n\n" + md.str() + "\n";
  return true;
}

}  // namespace

bool runPeerBench(const PeerBenchOptions& opt, nlohmann::json& out, std::string& error) {
  PeerBenchOptions o = opt;
  if (o.peersDir.empty()) o.peersDir = std::string(SANDPILE_SOURCE_DIR) + "/bench/peers";
  std::error_code ec;
  fs::create_directories(o.outputDir, ec);
  if (ec) {
    error = "cannot create " + o.outputDir + ": " + ec.message();
    return false;
  }
  std::string md;
  if (o.block && !runBlockCase(o, out, md, error)) return false;
  if (o.dense && !runDensePeerCase(o, out, md, error)) return false;
  if (!io::writeFileAtomically(o.outputDir + "/peers.md", md, error)) return false;
  if (!o.quiet) std::fprintf(stderr, "%s", md.c_str());
  return true;
}

}  // namespace sp
