#pragma once
// Scenes built in code for the GPU tests, and the CPU/GPU pair that runs them.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "gpu/gl_context.h"
#include "gpu/gpu_solver.h"
#include "solver/backend.h"
#include "tests/solver/scene_builders.h"

namespace sp::gputest {

// The same small explicit scenes as the CPU physics tests.
using test::explicitScene;
using test::sphereAt;

/// The default funnel scene with two 100-grain layers (200 tetrahedral
/// grains, 800 spheres) in a smaller, lower funnel so the pour reaches the
/// floor within a short test.
inline Scene smallFunnelScene() {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 100, 0.0}, Layer{"b", {0, 0, 1}, 100, 0.0}};
  s.funnel.outletRadiusM = 2.0e-3;
  s.funnel.topRadiusM = 4e-3;
  s.funnel.coneHeightM = 6e-3;
  s.funnel.outletHeightM = 2.5e-3;
  s.fill.gateOpenTimeS = 0.002;
  s.integration.policy = TimeStepPolicy::Warn;
  return s;
}

struct Pair {
  std::vector<GrainInit> grains;
  ResolvedModel model;
  std::unique_ptr<Backend> cpu, gpu;
};

/// Skips the test (GTEST_SKIP) only when no EGL display at all can be opened;
/// otherwise the GPU backend must build.
#define SP_REQUIRE_EGL_DISPLAY()                                                    \
  do {                                                                              \
    std::string why_;                                                               \
    if (!::sp::gpu::GlContext::anyEglDisplay(why_)) GTEST_SKIP() << why_;           \
  } while (0)

inline std::unique_ptr<Backend> makeGpu(const Scene& s, const std::vector<GrainInit>& grains, const ResolvedModel& m) {
  std::string error;
  std::unique_ptr<Backend> b = makeGpuBackend(s, grains, m, error);
  EXPECT_TRUE(b) << error;
  return b;
}

inline Pair buildPair(const Scene& s, bool withCpu = true) {
  Pair p;
  const FillResult fill = buildInitialGrains(s);
  EXPECT_TRUE(fill.error.empty()) << fill.error;
  p.grains = fill.grains;
  p.model = resolveModel(s, p.grains);
  EXPECT_TRUE(p.model.refusal.empty()) << p.model.refusal;
  if (withCpu) p.cpu = makeCpuBackend(s, p.grains, p.model, Precision::Float, 1);
  p.gpu = makeGpu(s, p.grains, p.model);
  return p;
}

}  // namespace sp::gputest
