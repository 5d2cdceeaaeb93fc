#include "app/calibrate_command.h"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>

#include "analysis/angle_of_repose.h"
#include "io/atomic_file.h"
#include "io/scene_enums.h"
#include "io/scene_json.h"
#include "plot/plot_spec.h"
#include "plot/render_png.h"
#include "solver/backend.h"
#include "solver/run_loop.h"

namespace sp {
namespace {

namespace fs = std::filesystem;
constexpr int kExitOk = 0, kExitOther = 1, kExitBadInput = 2;

struct Point {
  std::string tangential, shape;
  double friction = 0, rollingFriction = 0;
  std::string rolling;
  // results
  bool ok = false;
  std::string note;
  double angleDeg = NAN, stdErrDeg = NAN, sectorSpreadDeg = NAN, heightM = NAN, radiusM = NAN;
  int pileGrains = 0, otherGrains = 0;
  double wallS = 0;
};

std::string fmt(double v, int digits = 4) {
  if (!std::isfinite(v)) return "";
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

// A tangential model by its scene-file name (io/scene_enums.h); "none" is not swept.
bool parseTangential(const std::string& s, TangentialModel& m) {
  for (const auto& [name, value] : io::kTangentialModels)
    if (s == name && value != TangentialModel::None) {
      m = value;
      return true;
    }
  return false;
}

// One pour with the point's parameters; the angle from the final pile.
void runPoint(const Scene& base, const CalibrateOptions& o, Point& p) {
  Scene s = base;
  parseTangential(p.tangential, s.contact.tangential);
  s.shape.kind = p.shape == "sphere" ? GrainShapeKind::Sphere : GrainShapeKind::Tetrahedron;
  s.grainGrain.frictionCoefficient = p.friction;
  for (PairProperties* q : {&s.grainGrain, &s.grainFunnel, &s.grainFloor}) q->rollingFriction = p.rollingFriction;
  s.contact.rolling = p.rollingFriction > 0 ? (p.rolling == "constant-torque" ? RollingModel::ConstantTorque : RollingModel::Epsd)
                                            : RollingModel::None;
  s.integration.policy = s.integration.policy == TimeStepPolicy::Refuse ? TimeStepPolicy::Substep : s.integration.policy;
  if (const auto issues = io::validateScene(s); !issues.empty()) {
    p.note = io::formatIssues(issues);
    return;
  }
  const FillResult fill = buildInitialGrains(s);
  if (!fill.error.empty()) {
    p.note = fill.error;
    return;
  }
  const ResolvedModel model = resolveModel(s, fill.grains);
  if (!model.refusal.empty()) {
    p.note = model.refusal;
    return;
  }
  const int threads = o.threads > 0 ? o.threads : omp_get_num_procs();
  std::unique_ptr<Backend> backend = makeCpuBackend(s, fill.grains, model, Precision::Double, threads);
  RunLoop loop(*backend, runSchedule(s.integration), {});
  const auto t0 = std::chrono::steady_clock::now();
  const RunEnd end = loop.run();
  p.wallS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (end == RunEnd::Watchdog) {
    p.note = backend->diagnostic().message();
    return;
  }
  const Snapshot snap = backend->snapshot();
  analysis::GrainPositions g;
  for (size_t i = 0; i < snap.grainPositionM.size(); ++i) {
    g.x.push_back(snap.grainPositionM[i].x);
    g.y.push_back(snap.grainPositionM[i].y);
    g.z.push_back(snap.grainPositionM[i].z);
    g.region.push_back(snap.grainRegion[i]);
    (snap.grainRegion[i] == kRegionPile ? p.pileGrains : p.otherGrains)++;
  }
  try {
    const analysis::AngleOfRepose a = analysis::fitAngleOfRepose(g);
    p.angleDeg = a.angleDeg;
    p.stdErrDeg = a.stdErrDeg;
    p.sectorSpreadDeg = a.sectorSpreadDeg;
    p.heightM = a.height;
    p.radiusM = a.radius;
    p.ok = true;
    if (p.otherGrains > 0) p.note = std::to_string(p.otherGrains) + " grains not yet in the pile at the end";
  } catch (const std::exception& e) {
    p.note = e.what();
  }
}

std::string csv(const std::vector<Point>& points) {
  std::string t = "tangential,shape,friction,rolling,rolling_friction,angle_deg,angle_std_err_deg,sector_spread_deg,"
                  "pile_height_m,pile_radius_m,pile_grains,other_grains,wall_s,note\n";
  for (const Point& p : points) {
    std::string note = p.note;
    for (char& c : note)
      if (c == ',' || c == '\n' || c == '"') c = ';';
    t += p.tangential + "," + p.shape + "," + fmt(p.friction) + "," + (p.rollingFriction > 0 ? p.rolling : "none") + "," +
         fmt(p.rollingFriction) + "," + fmt(p.angleDeg) + "," + fmt(p.stdErrDeg) + "," + fmt(p.sectorSpreadDeg) + "," +
         fmt(p.heightM) + "," + fmt(p.radiusM) + "," + std::to_string(p.pileGrains) + "," + std::to_string(p.otherGrains) + "," +
         fmt(p.wallS, 3) + "," + note + "\n";
  }
  return t;
}

std::string markdown(const std::vector<Point>& points, const std::string& sceneName) {
  std::ostringstream m;
  m << "# Angle of repose against the contact parameters\n\n"
    << "Base scene: " << sceneName << ". Each row is one pour on the CPU; the angle is the fit of `sandpile analyze` "
    << "(analysis/angle_of_repose.h) on the final pile, ± its standard error; the sector spread is the standard "
       "deviation over 8 azimuthal sectors.\n\n"
    << "| tangential | shape | μ | rolling | μ_r | angle (°) | sector SD (°) | pile grains | in 34 ± 3° | note |\n"
    << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Point& p : points)
    m << "| " << p.tangential << " | " << p.shape << " | " << fmt(p.friction) << " | "
      << (p.rollingFriction > 0 ? p.rolling : "none") << " | " << fmt(p.rollingFriction) << " | "
      << (p.ok ? fmt(p.angleDeg, 3) + " ± " + fmt(p.stdErrDeg, 2) : "–") << " | " << fmt(p.sectorSpreadDeg, 2) << " | "
      << p.pileGrains << " | " << (p.ok && std::abs(p.angleDeg - 34) <= 3 ? "yes" : "no") << " | " << p.note << " |\n";
  return m.str();
}

plot::PlotSpec figure(const std::vector<Point>& points) {
  plot::PlotSpec spec;
  spec.title = "Angle of repose against rolling friction";
  spec.x.label = "rolling friction μ_r (-)";
  spec.y.label = "angle of repose (deg)";
  std::map<std::string, plot::Series> groups;
  double xmax = 0;
  for (const Point& p : points) {
    if (!p.ok) continue;
    const std::string key = p.tangential + ", " + p.shape + ", μ " + fmt(p.friction, 3);
    plot::Series& s = groups[key];
    s.name = key;
    s.style = plot::SeriesStyle::Line;
    s.x.push_back(p.rollingFriction);
    s.y.push_back(p.angleDeg);
    xmax = std::max(xmax, p.rollingFriction);
  }
  size_t i = 0;
  for (auto& [key, s] : groups) {
    s.color = plot::paletteColor(i++);
    s.markerSize = 8;
    spec.series.push_back(s);
    plot::Series dots = s;
    dots.style = plot::SeriesStyle::Scatter;
    dots.inLegend = false;
    spec.series.push_back(dots);
  }
  for (double a : {31.0, 34.0, 37.0}) {
    plot::Series band;
    band.name = a == 34.0 ? "paper 34° (± 3°)" : "";
    band.inLegend = a == 34.0;
    band.style = plot::SeriesStyle::DashedLine;
    band.color = "#777777";
    band.width = a == 34.0 ? 2 : 1;
    band.x = {0, std::max(xmax, 0.05)};
    band.y = {a, a};
    spec.series.push_back(band);
  }
  return spec;
}

}  // namespace

int runCalibrateCommand(const CalibrateOptions& o) {
  io::SceneParse parse = o.scenePath.empty() ? io::parseSceneText(io::defaultSceneText(), "built-in default scene")
                                             : io::parseSceneFile(o.scenePath);
  if (!parse.issues.empty()) {
    std::cerr << "sandpile calibrate: " << (o.scenePath.empty() ? "the default scene" : o.scenePath) << ":\n"
              << io::formatIssues(parse.issues) << "\n";
    return kExitBadInput;
  }
  Scene base = parse.scene;
  const auto bad = [](const std::string& what) {
    std::cerr << "sandpile calibrate: " << what << "\n";
    return kExitBadInput;
  };
  for (const std::string& t : o.tangential) {
    TangentialModel m;
    if (!parseTangential(t, m)) return bad("--tangential: '" + t + "' is not mindlin, linear-spring or regularised-coulomb");
  }
  for (const std::string& s : o.shapes)
    if (s != "tetrahedron" && s != "sphere") return bad("--shapes: '" + s + "' is not tetrahedron or sphere");
  for (double mu : o.friction)
    if (!(mu >= 0 && mu <= 2)) return bad("--friction: " + fmt(mu) + " is outside [0, 2]");
  for (double mr : o.rollingFriction)
    if (!(mr >= 0 && mr <= 1)) return bad("--rolling-friction: " + fmt(mr) + " is outside [0, 1]");
  if (!o.rolling.empty() && o.rolling != "epsd" && o.rolling != "constant-torque")
    return bad("--rolling: '" + o.rolling + "' is not epsd or constant-torque");
  if (o.durationS < 0 || o.durationS > 1e3) return bad("--duration must be in (0, 1000] s");
  if (o.grains < 0 || o.grains > 2000000) return bad("--grains must be in [20, 2000000]");
  if (o.grains > 0 && o.grains < 20) return bad("--grains must be in [20, 2000000]");
  if (o.threads < 0 || o.threads > 1024) return bad("--threads must be in [0, 1024]");
  if (o.durationS > 0) base.integration.durationS = o.durationS;
  if (o.grains > 0 && !base.hasExplicitGrains) {
    int total = 0;
    for (const Layer& l : base.fill.layers) total += l.grainCount;
    if (total <= 0) return bad("--grains needs a scene whose layers give grain_count");
    int given = 0;
    for (size_t i = 0; i < base.fill.layers.size(); ++i) {
      Layer& l = base.fill.layers[i];
      l.grainCount = i + 1 == base.fill.layers.size() ? o.grains - given
                                                      : int(std::lround(double(l.grainCount) * o.grains / total));
      given += l.grainCount;
    }
  }
  std::error_code ec;
  if (fs::exists(o.outputDir, ec) && !fs::is_empty(o.outputDir, ec) && !o.force)
    return bad("output folder " + o.outputDir + " exists and is not empty; use --force");
  fs::create_directories(o.outputDir, ec);
  if (ec) return bad("cannot create " + o.outputDir + ": " + ec.message());

  std::vector<Point> points;
  const std::vector<double> mus = o.friction.empty() ? std::vector<double>{base.grainGrain.frictionCoefficient} : o.friction;
  const std::vector<double> mrs = o.rollingFriction.empty() ? std::vector<double>{base.grainGrain.rollingFriction} : o.rollingFriction;
  const std::string rolling = !o.rolling.empty() ? o.rolling : base.contact.rolling == RollingModel::ConstantTorque ? "constant-torque" : "epsd";
  for (const std::string& t : o.tangential)
    for (const std::string& shape : o.shapes)
      for (double mu : mus)
        for (double mr : mrs) {
          Point p;
          p.tangential = t;
          p.shape = shape;
          p.friction = mu;
          p.rollingFriction = mr;
          p.rolling = rolling;
          points.push_back(p);
        }
  const std::string dir = o.outputDir;
  int index = 0;
  for (Point& p : points) {
    ++index;
    if (!o.quiet)
      std::printf("[%d/%zu] %s, %s, mu %.3g, mu_r %.3g ...\n", index, points.size(), p.tangential.c_str(), p.shape.c_str(),
                  p.friction, p.rollingFriction);
    std::fflush(stdout);
    runPoint(base, o, p);
    if (!o.quiet) std::printf("        %s (%.0f s)\n", p.ok ? ("angle " + fmt(p.angleDeg, 3) + " deg").c_str() : p.note.c_str(), p.wallS);
    // Written after every point: a sweep stopped half-way keeps what it measured.
    try {
      io::writeFileAtomically(dir + "/calibration.csv", csv(points));
      io::writeFileAtomically(dir + "/calibration.md", markdown(points, base.name));
    } catch (const std::exception& e) {
      std::cerr << "sandpile calibrate: " << e.what() << "\n";
      return kExitOther;
    }
  }
  try {
    plot::renderLinePlot(figure(points), dir + "/calibration.png");
  } catch (const std::exception& e) {
    std::cerr << "sandpile calibrate: cannot draw calibration.png: " << e.what() << "\n";
    return kExitOther;
  }
  if (!o.quiet) std::printf("sandpile calibrate: wrote %s/calibration.csv, calibration.md, calibration.png\n", dir.c_str());
  return kExitOk;
}

}  // namespace sp
