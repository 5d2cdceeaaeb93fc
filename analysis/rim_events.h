#pragma once
// Mass-loss events of a pile on a bounded plate (Held et al., PRL 65, 1990,
// weighed the plate and saw its mass fall in discrete events): from
// energy.csv's removed_grains, the grains that have fallen over the rim and
// left the domain. Removals closer in time than the gap belong to one event
// (a slide pushes its grains over the rim over a few tens of ms); an event's
// size is the number of grains it lost, and with potential_pile the pile's
// potential energy drop over it. The waiting time is the quiet time since
// the previous event's last removal.
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "analysis/power_law_fit.h"
#include "analysis/stats.h"
#include "analysis/truncated_pareto_fit.h"

namespace sp::analysis {

struct RimEventOptions {
  double gapS = 0.1;          // removals at most this far apart are one event [s]
  double fromS = 0;           // events before this time are left out (the pile's build-up) [s]
  std::size_t minGrains = 1;  // events that lost fewer grains are left out
};

struct RimEvent {
  double tStart = 0, tEnd = 0;  // first and last removal [s]
  double duration = 0;          // tEnd - tStart [s]
  double waitingS = 0;          // since the previous event's end (or fromS) [s], among the events kept
  int grainsLost = 0;
  double potentialDropJ = 0;    // potential_pile just before minus the least until the end + gap [J]; 0 without it
};

struct RimEventResult {
  RimEventOptions options;
  std::vector<RimEvent> events;
  double removalRatePerS = 0;  // grains lost per second over [fromS, end]
};

// Throws AnalysisError when the series lengths differ or time is not increasing.
RimEventResult detectRimEvents(std::span<const double> time, std::span<const double> removedGrains,
                               std::span<const double> potentialPile, const RimEventOptions& opt = {});

/// The events of `all` that lost at least `minGrains`, their waiting times
/// taken again between the events kept (the first from fromS): how the
/// count, the sizes and the waits move with the detection threshold.
std::vector<RimEvent> eventsOfAtLeast(const std::vector<RimEvent>& all, int minGrains, double fromS);

/// The size thresholds (grains) at which reports count the events.
inline constexpr int kMassLossThresholds[] = {1, 2, 3, 5, 10, 20};
/// (threshold, events of at least that many grains) at each of kMassLossThresholds.
std::vector<std::pair<int, std::size_t>> countsByThreshold(const std::vector<RimEvent>& all);

/// The fits of the sizes of `events` (the ones to fit, e.g. eventsOfAtLeast
/// 2 grains): the continuous power law and the upper-truncated Pareto law of
/// the grains lost, and the power law of the positive potential drops; at
/// least 10 events in a tail, bootstrap intervals; seeds seed, seed + 100
/// and seed + 200 (sizes, drops, truncated).
struct MassLossFits {
  Outcome<PowerLawFit> size;
  Outcome<TruncatedParetoFit> truncated;
  Outcome<PowerLawFit> potentialDrop;
};
MassLossFits fitMassLoss(const std::vector<RimEvent>& events, std::size_t bootstrap, std::uint64_t seed);

/// The frames (frame k at k * frameIntervalS) that bracket an event: one
/// gap before its first removal (the slide that pushed the grains over the
/// rim has begun by then) and the first frame after its last.
std::pair<long, long> eventFrames(const RimEvent& e, double gapS, double frameIntervalS);

}  // namespace sp::analysis
