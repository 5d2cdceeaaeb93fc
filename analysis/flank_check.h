#pragma once
// The frame-based check of the avalanche detector: what the
// frames show on the cone's flank, compared with the avalanches that
// detectPourAvalanches finds in the pile kinetic energy.
//
// Per frame: the pile grains' slope angle (fitAngleOfRepose, the analysis'
// angle of repose; none for piles of fewer than 1,000 grains or flatter than
// 15 degrees: no cone yet). Between consecutive frames: the pile grains present in
// both (matched by grain id) whose displacement along the cone's generatrix,
// outward and down (s = dr cos(theta) - dz sin(theta), r from the frame's
// apex axis, theta its fitted angle), exceeds a threshold (one grain spacing
// by default): the grains that slid or rolled down the flank. An interval is
// a flank event when that count is above its baseline + k * sigma (the
// baseline a running median over baselineIntervals intervals, truncated at
// the ends, since the steady surface flow grows with the pile; sigma =
// max(1.4826 MAD of the differences of consecutive counts / sqrt(2),
// sqrt(baseline)): the counting noise of a steady flow is at least Poisson,
// and differences do not see a smooth trend; a first pass against
// sqrt(baseline) alone flags the intervals that the second leaves out of the
// running median and the differences), or
// when the slope drops by more
// than max(minSlopeDropDeg, slopeDropSigmas * the two fits' combined
// standard error). Consecutive flank intervals are one flank event.
//
// An energy avalanche is "seen on the flank" when a flank-event interval
// overlaps it in time; a flank event inside the pour that overlaps no energy
// avalanche is one the energy detector missed. The frames are far coarser in
// time than the energy samples (e.g. 20 ms against 0.1 ms), so this is a check
// at the frames' resolution: several energy events can share one interval.
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "analysis/angle_of_repose.h"
#include "analysis/avalanches.h"

namespace sp::analysis {

// The grains of one frame (centres), as read from frames/*.vtu.
struct FrameGrains {
  double time = 0;
  std::vector<long long> id;
  std::vector<double> x, y, z;
  std::vector<int> region;  // 0 funnel, 1 stream, 2 pile
};

struct FlankOptions {
  double moveThresholdSpacings = 1.0;  // downslope displacement that counts as moved, in grain spacings
  double k = 3.0;                      // moved-count threshold: running median + k * sigma
  std::size_t baselineIntervals = 7;   // the running median's window, in frame intervals
  std::size_t wedges = 16;       // azimuthal wedges for the local slope (FlankFrame::wedgeAnglesDeg)
  double wedgeWidthDeg = 90;     // each wedge's width
  double minSlopeDropDeg = 0.5;
  double slopeDropSigmas = 2.0;
  // the per-frame angle fit (pile grains: region 2); a pile of fewer grains
  // has no reliable slope (it is a heap a few grains high), so no measure
  double minConeAngleDeg = 15;  // a frame whose pile is flatter has no cone yet (grains spreading on the floor): no angle
  AngleOptions angle = [] {
    AngleOptions a;
    a.minGrains = 1000;
    return a;
  }();
};

inline constexpr double kFlankNaN = std::numeric_limits<double>::quiet_NaN();

struct FlankFrame {
  double time = 0;
  std::size_t pileGrains = 0;
  bool angleOk = false;
  double angleDeg = kFlankNaN, angleStdErrDeg = kFlankNaN;
  double apexX = kFlankNaN, apexY = kFlankNaN, grainSpacing = kFlankNaN, radius = kFlankNaN, height = kFlankNaN;
  // the flank's angle in FlankOptions::wedges azimuthal wedges with this
  // fit's geometry (wedgeAnglesDeg), NaN where too few points: the local
  // slope a slide changes
  std::vector<double> wedgeAnglesDeg;
  std::string angleError;  // why there is no angle
};

struct FlankInterval {
  double t0 = 0, t1 = 0;
  bool measured = false;          // a frame of the pair had an angle fit (an axis, a spacing)
  std::size_t compared = 0;       // pile grains in both frames
  std::size_t movedDown = 0;      // of them, moved down the flank by more than moveThreshold
  double moveThreshold = kFlankNaN;  // m
  double movedBaseline = kFlankNaN, movedThreshold = kFlankNaN;  // the running median and the event threshold
  // Pile grains above the floor (z >= 0) at t0 that at t1 have left it (fallen
  // below z = 0 or removed): on a plate, the grains lost over its rim; with
  // the sum of their azimuths' unit vectors about t0's axis (the reference
  // frame's), whose direction says from which side of the pile they went.
  std::size_t lostGrains = 0;
  double lostCos = 0, lostSin = 0;
  // per wedge, its angle at t1 minus at t0, both measured with the reference
  // frame's geometry (one set of surface cells; NaN where either has no fit)
  std::vector<double> wedgeChangeDeg;
  double slopeChangeDeg = kFlankNaN;     // angle(t1) - angle(t0), when both were fitted
  double slopeDropLimitDeg = kFlankNaN;  // a drop larger than this is a slope event
  bool massEvent = false, slopeDrop = false;
  bool event() const { return massEvent || slopeDrop; }
};

struct FlankEvent {
  double tStart = 0, tEnd = 0;
  std::size_t first = 0, last = 0;      // interval indices, inclusive
  std::size_t movedDown = 0;            // sum over its intervals
  double slopeChangeDeg = 0;            // sum of the fitted changes over its intervals
  bool slopeDrop = false, massEvent = false;
  bool inPour = false;
  std::vector<std::size_t> energyEvents;  // indices of the energy avalanches it overlaps
};

struct EnergyEventOnFlank {
  std::size_t event = 0;  // index in the avalanche list
  double tStart = 0, tEnd = 0, release = 0;
  bool checkable = false;  // inside the frames' time span, overlapping a measured interval
  bool seen = false;       // a flank-event interval overlaps it
  std::vector<std::size_t> intervals;  // measured intervals it overlaps
  std::size_t movedDown = 0;           // largest count over those intervals
  double slopeChangeDeg = kFlankNaN;   // most negative change over those intervals
};

struct FlankCheck {
  std::vector<FlankFrame> frames;
  std::vector<FlankInterval> intervals;
  std::size_t measuredIntervals = 0;
  double movedMedian = 0;     // of the counts over the pour's measured intervals
  double movedSigma = 0;      // 1.4826 MAD / sqrt(2) of the differences of consecutive unflagged counts
  double movedThreshold = 0;  // median of the intervals' thresholds
  std::vector<FlankEvent> flankEvents;
  std::vector<EnergyEventOnFlank> energyEvents;
  std::size_t checkable = 0, seen = 0;  // energy events checkable / seen on the flank
  std::size_t flankEventsInPour = 0, missed = 0;  // flank events in the pour / with no energy event
  // The share of the pour's measured intervals that are flank events: an
  // energy event placed at random would be "seen" this often.
  double chanceSeen = 0;
};

// One frame's flank: the angle fit of its pile grains (an error is kept, not thrown).
FlankFrame measureFlankFrame(const FrameGrains& g, const FlankOptions& opt = {});

// The grains that moved down the flank between frames a and b (measured from
// a's axis and angle, b's where a has none). Does not set the event flags.
FlankInterval compareFlankFrames(const FrameGrains& a, const FlankFrame& fa, const FrameGrains& b, const FlankFrame& fb,
                                 const FlankOptions& opt = {});

// Thresholds, flank events and the matching with the energy avalanches
// (times absolute). Throws AnalysisError with fewer than 3 measured
// intervals or when frames and intervals do not fit together.
FlankCheck classifyFlank(std::vector<FlankFrame> frames, std::vector<FlankInterval> intervals,
                         std::span<const Avalanche> events, double pourStart, double pourEnd, const FlankOptions& opt = {});

// All of the above on frames held in memory (the tests; the report streams
// frames through measureFlankFrame and compareFlankFrames instead).
FlankCheck checkFlank(const std::vector<FrameGrains>& frames, std::span<const Avalanche> events, double pourStart,
                      double pourEnd, const FlankOptions& opt = {});

}  // namespace sp::analysis
