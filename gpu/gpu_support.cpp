#include "gpu/gpu_support.h"

#include <algorithm>

#include "solver/insertion.h"

namespace sp::gpu {

std::string gpuRefusal(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model) {
  if (!model.refusal.empty()) return model.refusal;
  if (scene.gravityTilt.enabled()) return "GPU backend: gravity_tilt is CPU-only (run it with --backend cpu)";
  if (scene.plate.bounded())
    return "GPU backend: a bounded plate (plate.radius_m > 0) is CPU-only (run it with --backend cpu)";
  if (scene.fill.apexFeed()) return "GPU backend: fill.source.kind \"apex\" is CPU-only (run it with --backend cpu)";
  if (grains.empty()) return "GPU backend: the scene has no grains";
  if (std::any_of(grains.begin(), grains.end(), [](const GrainInit& g) { return g.queued; }))
    if (const InsertionRegion r = insertionRegion(scene); !r.error.empty()) return r.error;
  return {};
}

}  // namespace sp::gpu
