#pragma once
// The hysteresis of a slope, from a run whose gravity tilts slowly
// (scene.gravity_tilt, docs/calibration.md "Hysteresis"). The tilt steepens
// the pile's flank that faces +x by the tilt angle; it flows when it reaches
// the angle at which a slope starts to flow, theta_m, and stops at the
// angle at which it stops, theta_r. Each flow is an event of the pile's
// kinetic energy; between two events the tilt must restore the gap
// delta = theta_m - theta_r, so the tilt added from one onset to the next
// measures delta (as the rotation between avalanches does in a slowly
// rotating drum). The first increment, from the tilt's start, measures
// theta_m - theta_0 for the pile as it was built, and is kept apart.
// The frames, where given, measure the flank itself: its angle to the
// tilted gravity before and after each event.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "analysis/stats.h"
#include "solver/scene.h"

namespace sp::analysis {

struct TiltEvent {
  double onsetS = 0, endS = 0;   // E_k above the threshold from onset to end [s]
  double tiltAtOnsetDeg = 0;     // the tilt angle at the onset [deg]
  double peakKineticJ = 0;       // [J]
  double kineticIntegralJs = 0;  // the integral of E_k over the event [J s]
  double flankBeforeDeg = 0, flankAfterDeg = 0;  // the downhill flank's angle to gravity (NaN: no frames)
};

struct TiltOptions {
  double thresholdJ = 0;       // E_k that makes an event (0: one grain's weight times its size)
  double mergeGapS = 0.05;     // events closer than this are one
  double minDurationS = 0.005; // shorter excursions are noise
};

struct TiltHysteresis {
  GravityTilt tilt;  // the run's (scene.gravity_tilt)
  double thresholdJ = 0;
  std::vector<TiltEvent> events;
  std::vector<double> tiltIncrementsDeg;  // onset to onset; [0] from the tilt's start
  MeanInterval delta;                     // over tiltIncrementsDeg[1..]
  MeanInterval flankDrop;                 // over the events' flankBefore - flankAfter (frames)
  MeanInterval thetaM, thetaR;            // over the events' flankBefore and flankAfter (frames)
  // per frame: time, tilt, and the downhill flank's angle to the tilted gravity
  std::vector<double> frameTimeS, frameTiltDeg, frameFlankDeg;
  std::vector<std::string> notes;
};


/// Events of E_k (time, kinetic: the energy.csv columns) during the tilt.
/// grainWeightTimesSizeJ sets the default threshold. Throws AnalysisError
/// when the scene does not tilt or the series is too short.
TiltHysteresis detectTiltEvents(std::span<const double> timeS, std::span<const double> kineticJ, const GravityTilt& tilt,
                                double grainWeightTimesSizeJ, const TiltOptions& options = {});

/// Adds the frames' flank angles (frameTimeS, frameFlankDeg: the angle of
/// the flank facing +x to the tilted gravity, one per frame) and each
/// event's angle before and after it (the last frame before the onset, the
/// first after the end), and their intervals.
void addFlankAngles(TiltHysteresis& h, std::span<const double> frameTimeS, std::span<const double> frameFlankDeg);

}  // namespace sp::analysis
