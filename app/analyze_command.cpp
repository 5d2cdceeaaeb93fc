#include "app/analyze_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "analysis/pooled_events.h"
#include "analysis/report.h"
#include "analysis/report_figures.h"
#include "analysis/run_folder.h"
#include "analysis/run_frames.h"
#include "analysis/tilt_report.h"
#include "io/atomic_file.h"
#include "io/scene_json.h"
#include "solver/fill.h"
#include "plot/render_png.h"

namespace sp {

namespace fs = std::filesystem;
using namespace sp::analysis;

int runAnalyzeCommand(const AnalyzeOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  auto say = [&](const std::string& s) {
    if (!options.quiet) std::cout << s << std::endl;
  };
  const fs::path dir(options.runDir);
  std::error_code ec;
  if (options.runDir.empty() || !fs::is_directory(dir, ec)) {
    std::cerr << "sandpile analyze: run folder '" << options.runDir << "' does not exist or is not a directory\n";
    return 2;
  }
  if (options.periodTimes.empty() && options.periods < 1) {
    std::cerr << "sandpile analyze: --periods must be at least 1 (got " << options.periods << ")\n";
    return 2;
  }
  if (options.periodTimes.size() == 1) {
    std::cerr << "sandpile analyze: --period-times needs at least 2 boundary times\n";
    return 2;
  }
  for (std::size_t i = 1; i < options.periodTimes.size(); ++i)
    if (!(options.periodTimes[i] > options.periodTimes[i - 1])) {
      std::cerr << "sandpile analyze: --period-times must increase strictly\n";
      return 2;
    }
  try {
    int code = 0;
    std::optional<EnergySeries> series;
    std::string energyError;
    try {
      series = readEnergyCsv(dir);
      say("read " + (dir / "energy.csv").string() + ": " + std::to_string(series->size()) + " samples");
    } catch (const InputError& e) {
      energyError = e.what();
      std::cerr << "sandpile analyze: " << e.what() << "\n";
      code = 2;
    }
    std::string grainsMessage;
    const std::optional<GrainPositions> grains = readFinalGrains(dir, grainsMessage);

    ReportOptions ro;
    ro.periods = options.periods;
    ro.periodTimes = options.periodTimes;
    // the avalanche size floor: grains' landing energies of the run's own scene
    double landingJ = 0;
    std::string landingNote;
    std::optional<Scene> runScene;
    if (fs::exists(dir / "scene.json", ec)) {
      const io::SceneParse scene = io::parseSceneFile((dir / "scene.json").string());
      if (scene.ok()) runScene = scene.scene;
      if (scene.ok()) landingJ = grainLandingEnergyJ(scene.scene);
      else landingNote = (dir / "scene.json").string() + " does not parse: no avalanche size floor";
    } else {
      landingNote = "no scene.json: no avalanche size floor (grains' landing energy unknown)";
    }
    ro.avalanche.grainLandingEnergyJ = landingJ;
    // Mass-loss events count from the end of a build layer fed faster than
    // the rest (fill.layers[0] with its own rate) plus a second to settle.
    if (runScene && runScene->fill.mode == FillMode::Continuous && runScene->fill.layers.size() > 1 &&
        runScene->fill.layers[0].insertionRateGrainsPerS > 0) {
      const Layer& build = runScene->fill.layers[0];
      ro.rimEvents.fromS = double(build.grainCount) / build.insertionRateGrainsPerS + 1.0;
    }
    if (runScene && runScene->fill.apexFeed()) {
      const FillResult fill = buildInitialGrains(*runScene);
      ro.feedUntilS = fill.grains.empty() ? 0.0 : std::max(fill.grains.back().dueTimeS, 1e-9);
    }
    if (runScene) ro.frameIntervalS = runScene->integration.frameIntervalS;
    // A grain pushed over a bounded plate's rim counts as the event's loss
    // until it has fallen out of the domain (with a 10 ms margin).
    if (runScene && runScene->plate.bounded()) {
      const double g = length(runScene->gravityMps2);
      if (g > 0) ro.rimFallS = std::sqrt(2 * std::max(0.0, -runScene->domain.minM.z) / g) + 0.01;
    }
    Report report = buildReport(series ? &*series : nullptr, energyError, grains ? &*grains : nullptr, grainsMessage, ro);
    report.runDir = dir.string();
    if (!landingNote.empty()) report.messages.push_back(landingNote);

    // the frames against the detected avalanches (docs/analysis-report.md, "Flank check")
    if (!options.flankCheck) {
      report.flank.error = "skipped: not asked for";
    } else if (!fs::exists(dir / "sandpile.pvd", ec)) {
      report.flank.error = "skipped: no sandpile.pvd (no frames)";
    } else if (!report.avalanches.ok()) {
      report.flank.error = "skipped: no avalanche detection (" + report.avalanches.error + ")";
    } else {
      say("flank check: reading the frames listed in " + (dir / "sandpile.pvd").string());
      try {
        const double p0 = report.pour.ok() ? report.pour.value->tStart : report.tStart;
        const double p1 = report.pour.ok() ? report.pour.value->tEnd : report.tEnd;
        // the wedges' local slopes serve only the mass-loss events (addRimSlopeChanges)
        analysis::FlankOptions flank = options.flank;
        if (!report.rimEvents.ok()) flank.wedges = 0;
        report.flank.value = checkFlankOfRunFolder(dir, report.avalanches.value->events, p0, p1, flank);
      } catch (const std::exception& e) {
        report.flank.error = e.what();
      }
    }
    if (!report.flank.ok() && report.flank.error.rfind("skipped", 0) != 0)
      report.messages.push_back("flank check: " + report.flank.error);
    addRimSlopeChanges(report);

    const fs::path out = ensureAnalysisDir(dir);
    for (const auto& f : reportFigures(report)) {
      try {
        const auto png = sp::plot::renderPlotPng(f.spec);
        writeFileAtomic(out / f.file, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
        report.figures.push_back({f.file, f.spec.title});
      } catch (const std::exception& e) {
        report.messages.push_back("figure " + f.file + ": " + e.what());
      }
    }
    // figures of an earlier analysis that this one does not make would be stale
    for (const auto& name : allFigureFiles()) {
      bool made = false;
      for (const auto& f : report.figures) made = made || f.file == name;
      std::error_code rmEc;
      if (!made && fs::remove(out / name, rmEc)) say("removed stale " + (out / name).string());
    }
    // A run whose gravity tilts: the hysteresis of its slope (tilt.json, tilt.md).
    if (runScene && runScene->gravityTilt.enabled() && series) {
      try {
        const TiltReport tilt = analyseTiltRun(dir, *series, *runScene);
        writeFileAtomic(out / "tilt.json", tiltReportJson(tilt));
        writeFileAtomic(out / "tilt.md", tiltReportMarkdown(tilt));
        say(tiltReportSummary(tilt));
      } catch (const std::exception& e) {
        report.messages.push_back(std::string("tilt hysteresis: ") + e.what());
      }
    }
    writeFileAtomic(out / "report.json", reportJson(report));
    writeFileAtomic(out / "report.md", reportMarkdown(report));
    for (const auto& m : report.messages) say("note: " + m);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    say("wrote " + out.string() + " (report.json, report.md, " + std::to_string(report.figures.size()) +
        " figures; status " + report.status() + ") in " + std::to_string(std::lround(secs * 10) / 10.0).substr(0, 4) + " s");
    return code;
  } catch (const std::exception& e) {
    std::cerr << "sandpile analyze: " << e.what() << "\n";
    return 1;
  }
}

int runPooledAnalyzeCommand(const AnalyzeOptions& options, const std::vector<std::string>& dirs, const std::string& pooledDir) {
  int worst = 0;
  std::vector<analysis::PooledRun> runs;
  for (const std::string& d : dirs) {
    AnalyzeOptions one = options;
    one.runDir = d;
    const int code = runAnalyzeCommand(one);
    if (code == 2) return 2;
    worst = std::max(worst, code);
    const fs::path reportPath = fs::path(d) / "analysis" / "report.json";
    nlohmann::json rep;
    try {
      std::ifstream in(reportPath);
      rep = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
      std::cerr << "sandpile analyze: " << reportPath.string() << ": cannot read it back (" << e.what() << ")\n";
      return 1;
    }
    if (!rep.contains("mass_loss") || !rep["mass_loss"].contains("events")) {
      std::cerr << "sandpile analyze: " << d << " has no mass-loss events (no grain fell over a bounded plate's rim): "
                   "pooling needs runs on a plate\n";
      return 2;
    }
    analysis::PooledRun r;
    r.dir = d;
    const nlohmann::json& m = rep["mass_loss"];
    r.removalRatePerS = m.value("removal_rate_grains_per_s", 0.0);
    r.fromS = m.value("from_s", 0.0);
    for (const auto& e : m["events"]) {
      analysis::RimEvent x;
      x.tStart = e.value("t_start", 0.0);
      x.tEnd = e.value("t_end", 0.0);
      x.duration = e.value("duration", 0.0);
      x.grainsLost = e.value("grains_lost", 0);
      x.potentialDropJ = e.value("potential_drop", 0.0);
      r.events.push_back(x);
    }
    // the local slope of the counted events (mass_loss.slope_drop.wedge)
    const auto finite = [](const nlohmann::json& e, const char* key) { return e.contains(key) && e[key].is_number(); };
    if (m.contains("slope_drop") && m["slope_drop"].contains("wedge")) {
      const nlohmann::json& w = m["slope_drop"]["wedge"];
      r.slopeMinGrains = m["slope_drop"].value("min_grains", 0);
      r.wedgeControl.n = w.value("control_pairs", std::size_t(0));
      r.wedgeControl.mean = w.value("control_mean_deg", 0.0);
      const double half = w.value("control_ci95_half_width_deg", 0.0);
      r.wedgeControl.low = r.wedgeControl.mean - half;
      r.wedgeControl.high = r.wedgeControl.mean + half;
      for (const auto& e : m["events"])
        if (e.value("grains_lost", 0) >= r.slopeMinGrains && finite(e, "wedge_slope_before_deg") && finite(e, "wedge_slope_after_deg")) {
          r.wedgeBeforeDeg.push_back(e["wedge_slope_before_deg"].get<double>());
          r.wedgeDropDeg.push_back(e["wedge_slope_before_deg"].get<double>() - e["wedge_slope_after_deg"].get<double>());
        }
    }
    if (rep.contains("avalanches") && rep["avalanches"].contains("count")) r.kineticAvalanches = rep["avalanches"]["count"].get<std::size_t>();
    runs.push_back(std::move(r));
  }
  const analysis::PooledEvents pooled = analysis::poolEvents(std::move(runs));
  std::error_code ec;
  fs::create_directories(pooledDir, ec);
  std::string error;
  if (!io::writeFileAtomically((fs::path(pooledDir) / "pooled.json").string(), analysis::pooledJson(pooled), error) ||
      !io::writeFileAtomically((fs::path(pooledDir) / "pooled.md").string(), analysis::pooledMarkdown(pooled), error)) {
    std::cerr << "sandpile analyze: " << error << "\n";
    return 1;
  }
  if (!options.quiet)
    std::cout << "wrote " << pooledDir << " (pooled.json, pooled.md): " << pooled.events << " mass-loss events of >= "
              << pooled.fitMinGrains << " grains from " << dirs.size() << " runs" << std::endl;
  return worst;
}

}  // namespace sp
