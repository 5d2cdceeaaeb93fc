#pragma once
// The one run loop of `sandpile run`, `sandpile bench` and the GUI's worker:
// step, sample, frame, watchdog. It counts in scene time steps
// (integration.time_step_s), the unit of Backend::step(n); a scene under the
// `substep` policy takes model.substeps integration substeps inside each of
// them, which the loop never sees. It knows no files and no Qt: whoever runs
// it writes samples and frames in its hooks.
#include <cstdint>
#include <functional>

#include "solver/backend.h"
#include "solver/scene.h"

namespace sp {

/// How a run's duration, sample interval and frame interval fall on the grid
/// of scene time steps. Samples sit at multiples of stepsPerSample (and at
/// the last step); a frame is due every samplesPerFrame samples.
struct RunSchedule {
  double timeStepS = 0;               // integration.time_step_s: one Backend::step
  std::int64_t stepsPerSample = 1;
  std::int64_t samplesPerFrame = 1;
  std::int64_t totalSteps = 0;        // duration_s / time_step_s
  double sampleIntervalS() const { return double(stepsPerSample) * timeStepS; }
  double frameIntervalS() const { return double(samplesPerFrame * stepsPerSample) * timeStepS; }
  /// Samples after t = 0 in a full run (energy.csv has one more, the initial row).
  std::int64_t sampleCount() const { return (totalSteps + stepsPerSample - 1) / stepsPerSample; }
};

RunSchedule runSchedule(const Integration& in);

/// What the loop tells its owner. Every hook may be empty.
struct RunLoopHooks {
  std::function<void(const EnergySample&)> sampleReady;  // every sample interval, after a watchdog stop too
  std::function<void()> frameDue;                        // every frame interval, the last sample, a watchdog stop
  std::function<void()> progress;                        // after each sample that goes on (not after a watchdog stop)
  std::function<bool()> stopRequested;                   // asked before each stretch of steps up to the next sample
};

enum class RunEnd {
  StepsDone,       // advance(n) did its n steps before the end of the duration
  Finished,        // reached duration_s
  Watchdog,        // the backend's numerical watchdog stopped it: diagnostic() says why
  StopRequested,   // the stopRequested hook said so
};

class RunLoop {
 public:
  RunLoop(Backend& backend, const RunSchedule& schedule, RunLoopHooks hooks);

  /// Runs to the end of the duration, a watchdog stop or a stop request.
  RunEnd run() { return advance(schedule_.totalSteps); }
  /// At most `steps` more scene steps (never past the duration), sampling on
  /// the schedule's grid of absolute steps: an interrupted stretch resumes
  /// where it stopped, so the samples are those of an uninterrupted run.
  RunEnd advance(std::int64_t steps);

  bool finished() const { return backend_.stepCount() >= schedule_.totalSteps; }
  /// Scene steps from now to the next sample (0 at the end of the duration).
  std::int64_t stepsToNextSample() const;
  const RunSchedule& schedule() const { return schedule_; }
  const Diagnostic& diagnostic() const { return backend_.diagnostic(); }
  std::int64_t samplesTaken() const { return samples_; }
  std::int64_t framesDue() const { return frames_; }
  /// Wall time spent inside Backend::step only, for speeds free of the hooks' I/O.
  double steppingWallS() const { return steppingWallS_; }

 private:
  Backend& backend_;
  RunSchedule schedule_;
  RunLoopHooks hooks_;
  std::int64_t samples_ = 0, frames_ = 0;
  double steppingWallS_ = 0;
};

}  // namespace sp
