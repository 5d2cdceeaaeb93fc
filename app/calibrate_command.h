#pragma once
// `sandpile calibrate`: the angle of repose against the contact parameters.
// Every point is a real pour of the base scene (CPU) with one combination of
// tangential sub-model, grain-grain friction mu, rolling friction mu_r
// (all pairs) and grain shape, measured on the final pile by the same fit as
// `sandpile analyze` (analysis/angle_of_repose.h). Writes DIR/calibration.csv,
// calibration.md and calibration.png (docs/calibration.md).
#include <string>
#include <vector>

namespace sp {

struct CalibrateOptions {
  std::string scenePath;                  // empty: the built-in default scene
  std::string outputDir = "calibration";
  std::vector<std::string> tangential = {"mindlin"};
  std::vector<double> friction;           // grain-grain mu; empty: the scene's
  std::vector<double> rollingFriction;    // mu_r of every pair; empty: the scene's
  std::string rolling;                    // rolling sub-model for the points with mu_r > 0; empty: the scene's (none -> epsd)
  std::vector<std::string> shapes = {"tetrahedron"};
  double durationS = 0;                   // 0: the scene's
  int grains = 0;                         // 0: the scene's layers; else the layers scaled to this total
  int threads = 0;                        // 0: all cores
  bool force = false;
  bool quiet = false;
};

/// Exit codes: 0 ok, 2 bad input (nothing run), 1 other (a point that fails
/// numerically is recorded as such and the sweep goes on).
int runCalibrateCommand(const CalibrateOptions& options);

}  // namespace sp
