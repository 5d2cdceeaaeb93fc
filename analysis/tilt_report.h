#pragma once
// `sandpile analyze` of a run whose gravity tilts (scene.gravity_tilt):
// the events of its kinetic energy during the tilt, the tilt between them,
// and the downhill flank's angle in every frame (analysis/tilt_hysteresis.h),
// written as analysis/tilt.json and tilt.md.
#include <filesystem>
#include <string>

#include "analysis/energy_series.h"
#include "analysis/tilt_hysteresis.h"
#include "solver/scene.h"

namespace sp::analysis {

struct TiltReport {
  TiltHysteresis result;
  double grainMassKg = 0, grainSizeM = 0;
  double thetaStartDeg = 0, thetaStartErrDeg = 0;  // the whole pile's angle of repose at the tilt's start (frames)
  bool thetaStartKnown = false;
  // the results at a third and at three times the threshold
  std::size_t eventsAtThirdThreshold = 0, eventsAtTripleThreshold = 0;
  MeanInterval deltaAtThirdThreshold, deltaAtTripleThreshold;
};

/// Throws AnalysisError (what is missing) when the run cannot be analysed.
TiltReport analyseTiltRun(const std::filesystem::path& runDir, const EnergySeries& series, const Scene& scene);
std::string tiltReportJson(const TiltReport& r);
std::string tiltReportMarkdown(const TiltReport& r);
std::string tiltReportSummary(const TiltReport& r);

}  // namespace sp::analysis
