#pragma once
// What the GPU backend runs: the scene features it refuses, each named with
// its key, checked before any OpenGL call (so a test needs no context).
#include <string>
#include <vector>

#include "solver/backend.h"
#include "solver/fill.h"
#include "solver/scene.h"

namespace sp::gpu {

// Why the GPU backend cannot run this scene (empty: it can).
std::string gpuRefusal(const Scene& scene, const std::vector<GrainInit>& grains, const ResolvedModel& model);

}  // namespace sp::gpu
