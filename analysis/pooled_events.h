#pragma once
// Mass-loss events of several runs pooled (`sandpile analyze DIR DIR ...`):
// the same scene with different seeds is one statistical sample, and a
// size-distribution fit needs more events than one run gives. Each run's
// events come from its own analysis (report.json's mass_loss section); the
// pooled sizes get the fits of analysis/rim_events.h's single run, with
// bootstrap intervals over the pooled events.
#include <string>
#include <vector>

#include "analysis/rim_events.h"
#include "analysis/stats.h"

namespace sp::analysis {

struct PooledRun {
  std::string dir;
  std::vector<RimEvent> events;       // every size, as its report.json lists them
  double fromS = 0;                   // where its events were counted from
  double removalRatePerS = 0;
  std::size_t kineticAvalanches = 0;  // the kinetic-energy definition's events
  // The local slope of its events of >= slopeMinGrains (report.json
  // mass_loss.slope_drop.wedge, Report::rimWedge*): per event with a
  // measured wedge, the angle before (theta_m) and the drop (delta); and the
  // run's control (mean, 95 % half width, pairs).
  int slopeMinGrains = 0;
  std::vector<double> wedgeBeforeDeg, wedgeDropDeg;
  MeanInterval wedgeControl;
};


struct PooledEvents {
  std::vector<PooledRun> runs;
  int fitMinGrains = 2;
  std::vector<std::pair<int, std::size_t>> countsByThreshold;  // pooled (min grains, events)
  std::size_t events = 0;               // pooled events of >= fitMinGrains
  // between a run's events of >= fitMinGrains (eventsOfAtLeast), pooled
  double meanWaitingS = 0, medianWaitingS = 0;
  MassLossFits fits;                    // of the pooled events of >= fitMinGrains
  // the runs' local slopes pooled: theta_m, theta_r = theta_m - delta, delta,
  // and the controls pooled (their pairs' mean and spread recombined)
  MeanInterval wedgeBefore, wedgeAfter, wedgeDrop, wedgeControl;
};

PooledEvents poolEvents(std::vector<PooledRun> runs, int fitMinGrains = 2, std::size_t bootstrap = 200,
                        std::uint64_t seed = 20240601);

std::string pooledJson(const PooledEvents& p);
std::string pooledMarkdown(const PooledEvents& p);

}  // namespace sp::analysis
