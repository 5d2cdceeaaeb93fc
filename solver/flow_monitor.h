#pragma once
// Watches the outflow of a gate-filled funnel from the energy series (grains
// per region, sample by sample) and reports a jammed outlet: grains remain in
// the funnel after the gate opened, but none has left it for a stated window.
// A report, not a stop: the run goes on to its duration.
#include <optional>
#include <string>

#include "solver/backend.h"

namespace sp {

/// How long the funnel may hold grains without one leaving it before the
/// outlet is reported jammed [s]. Scene-independent: the default scene pours
/// a grain through its outlet every few tens of microseconds.
inline constexpr double kOutletJamWindowS = 0.05;

struct FlowEvent {
  std::string kind;          // "outlet_jammed"
  double timeS = 0;          // sample time at which it was detected
  double sinceS = 0;         // last time a grain left the funnel (or the gate opened)
  int grainsInFunnel = 0;
  double outletRadiusM = 0;
  double outletRadiusInGrainSizes = 0;
  std::string message;
};

/// Largest extent of one grain of the scene's shape (the diameter of its
/// bounding sphere) [m]: the "grain size" outlet widths are compared with.
double grainSizeM(const GrainShape& shape);

class FlowMonitor {
 public:
  /// Active only for a funnel filled by the gate (the regions count funnel grains then).
  explicit FlowMonitor(const Scene& scene, double windowS = kOutletJamWindowS);

  /// Feed the samples in time order. Returns the event once, at the first
  /// sample at which the outlet counts as jammed; nothing afterwards.
  std::optional<FlowEvent> observe(const EnergySample& sample);

  bool active() const { return active_; }
  bool reported() const { return reported_; }

  /// What it has seen so far, for a checkpoint: a resumed run's monitor
  /// goes on from it (a jam that began before the checkpoint is reported
  /// when it would have been without the stop).
  struct State {
    bool reported = false, opened = false;
    double lastLeftS = 0;
    int lastInFunnel = -1;
  };
  State state() const { return {reported_, opened_, lastLeftS_, lastInFunnel_}; }
  void restore(const State& s) {
    reported_ = s.reported;
    opened_ = s.opened;
    lastLeftS_ = s.lastLeftS;
    lastInFunnel_ = s.lastInFunnel;
  }

 private:
  bool active_ = false, reported_ = false, opened_ = false;
  double windowS_, gateOpenS_ = 0, outletRadiusM_ = 0, grainSizeM_ = 0;
  double lastLeftS_ = 0;
  int lastInFunnel_ = -1;
};

}  // namespace sp
