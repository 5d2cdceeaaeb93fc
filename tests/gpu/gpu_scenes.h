#pragma once
// Scenes built in code for the GPU tests, and the CPU/GPU pair that runs them.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "gpu/gl_context.h"
#include "gpu/gpu_solver.h"
#include "solver/backend.h"

namespace sp::gputest {

inline Scene explicitScene(double e) {
  Scene s;
  s.hasExplicitGrains = true;
  s.funnel.enabled = false;
  s.fill.layers.clear();
  s.gravityMps2 = {0, 0, 0};
  s.grainMaterial = {"sand", 1e7, 0.3, 2650};
  s.floorMaterial = {"floor", 1e7, 0.3, 2650};
  s.funnelMaterial = s.floorMaterial;
  s.grainGrain = {0.0, e, 0.0};
  s.grainFloor = {0.0, e, 0.0};
  s.grainFunnel = {0.0, e, 0.0};
  s.contact.damping = DampingSource::Restitution;
  s.contact.tangential = TangentialModel::None;
  s.integration.policy = TimeStepPolicy::Warn;
  s.integration.maxOverlapRatio = 0.9;
  s.domain.minM = {-1, -1, -1};
  s.domain.maxM = {1, 1, 1};
  return s;
}

inline ExplicitGrain sphereAt(Vec3d p, Vec3d v = {}, Vec3d w = {}) {
  ExplicitGrain g;
  g.positionM = p;
  g.velocityMps = v;
  g.angularVelocityRadps = w;
  g.shape = GrainShapeKind::Sphere;
  return g;
}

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
