#pragma once
// The watch block (GpuWatch; common.glsl's WatchBlock): what the kernels
// count over the run and the watchdog's latched failure, read back lazily
// by the backend and turned here into the Backend's RunStats and Diagnostic.
#include <cstdint>

#include "gpu/gpu_layout.h"
#include "solver/backend.h"

namespace sp::gpu {

float bitsToFloat(std::uint32_t bits);

// The run's counters in w into s: sphere-steps, contacts per step, removed
// grains, the largest overlap ratio and the contact-slot overflows.
void addWatchStats(const GpuWatch& w, RunStats& s);

// The watchdog's failure in w (w.failed) as a Diagnostic, for the grain of
// id grainId; maxOverlapRatio is the scene's limit (named in the message).
Diagnostic diagnosticOf(const GpuWatch& w, int grainId, double maxOverlapRatio);

}  // namespace sp::gpu
