#include "solver/run_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace sp {

RunSchedule runSchedule(const Integration& in) {
  // The same rounding as the run folders written before this loop existed:
  // energy.csv keeps its rows.
  RunSchedule s;
  s.timeStepS = in.timeStepS;
  s.stepsPerSample = std::max<std::int64_t>(1, std::llround(in.sampleIntervalS / in.timeStepS));
  s.samplesPerFrame = std::max<std::int64_t>(1, std::llround(in.frameIntervalS / (double(s.stepsPerSample) * in.timeStepS)));
  s.totalSteps = std::max<std::int64_t>(0, std::llround(in.durationS / in.timeStepS));
  return s;
}

RunLoop::RunLoop(Backend& backend, const RunSchedule& schedule, RunLoopHooks hooks)
    : backend_(backend), schedule_(schedule), hooks_(std::move(hooks)) {
  // A backend resumed from a checkpoint (always at a sample) has taken the
  // samples and frames of the steps it has done.
  samples_ = backend_.stepCount() / schedule_.stepsPerSample;
  frames_ = samples_ / schedule_.samplesPerFrame;
}

std::int64_t RunLoop::stepsToNextSample() const {
  const std::int64_t now = backend_.stepCount();
  if (now >= schedule_.totalSteps) return 0;
  const std::int64_t next = std::min((now / schedule_.stepsPerSample + 1) * schedule_.stepsPerSample, schedule_.totalSteps);
  return next - now;
}

RunEnd RunLoop::advance(std::int64_t steps) {
  if (backend_.diagnostic().failed) return RunEnd::Watchdog;  // a stopped run does not go on
  const std::int64_t target = std::min(schedule_.totalSteps, backend_.stepCount() + std::max<std::int64_t>(0, steps));
  while (backend_.stepCount() < target) {
    if (hooks_.stopRequested && hooks_.stopRequested()) return RunEnd::StopRequested;
    const std::int64_t toSample = stepsToNextSample();
    const std::int64_t n = std::min(toSample, target - backend_.stepCount());
    // One call per stretch: the backend's inner loop runs undisturbed, and
    // only its own time counts for the speed.
    const auto t0 = std::chrono::steady_clock::now();
    backend_.step(n);
    steppingWallS_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const bool failed = backend_.diagnostic().failed;
    if (!failed && n < toSample) break;  // stopped between samples: `steps` are done
    const EnergySample sample = backend_.sample();
    ++samples_;
    if (hooks_.sampleReady) hooks_.sampleReady(sample);
    if (failed || finished() || samples_ % schedule_.samplesPerFrame == 0) {
      ++frames_;
      if (hooks_.frameDue) hooks_.frameDue();
    }
    if (failed) return RunEnd::Watchdog;
    if (hooks_.progress) hooks_.progress();
  }
  return finished() ? RunEnd::Finished : RunEnd::StepsDone;
}

}  // namespace sp
