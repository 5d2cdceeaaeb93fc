// The batched (SIMD) pair stage against the scalar pair loop (issue 13): the
// same run, bit for bit, on every instruction set this CPU has, in both
// precisions, for the history models and the history-free law.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "scene_builders.h"

namespace sp::test {
namespace {

// Builds with SANDPILE_SIMD set to `stage` (the choice is made when the
// backend is made), then puts the default back.
Built buildWithStage(const Scene& s, Precision p, int threads, const char* stage) {
  setenv("SANDPILE_SIMD", stage, 1);
  Built b = build(s, p, threads);
  unsetenv("SANDPILE_SIMD");
  return b;
}

Scene pouringScene(TangentialModel tangential, RollingModel rolling) {
  Scene s;
  s.fill.layers = {Layer{"a", {1, 0, 0}, 150}, Layer{"b", {0, 0, 1}, 150}};
  s.integration.policy = TimeStepPolicy::Warn;
  s.contact.tangential = tangential;
  s.contact.rolling = rolling;
  s.contact.damping = DampingSource::Restitution;
  return s;
}

void expectSameRun(Backend& a, Backend& b, const std::string& what) {
  EXPECT_EQ(a.stats().contactsPerStep, b.stats().contactsPerStep) << what;
  const Snapshot x = a.snapshot(), y = b.snapshot();
  ASSERT_EQ(x.grainPositionM.size(), y.grainPositionM.size()) << what;
  int differing = 0;
  for (size_t i = 0; i < x.grainPositionM.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      differing += x.grainPositionM[i][c] != y.grainPositionM[i][c];
      differing += x.grainVelocityMps[i][c] != y.grainVelocityMps[i][c];
      differing += x.grainAngularVelocityRadps[i][c] != y.grainAngularVelocityRadps[i][c];
    }
  EXPECT_EQ(differing, 0) << what << ": components that differ from the scalar loop's";
}

TEST(PairStage, BatchedStageIsBitIdenticalToTheScalarLoop) {
  struct Model {
    TangentialModel tangential;
    RollingModel rolling;
    const char* name;
  };
  const Model models[] = {{TangentialModel::Mindlin, RollingModel::Epsd, "mindlin + epsd"},
                          {TangentialModel::LinearSpring, RollingModel::ConstantTorque, "linear-spring + constant-torque"},
                          {TangentialModel::RegularisedCoulomb, RollingModel::None, "regularised-coulomb"}};
  int compared = 0;
  for (const char* isa : {"avx512", "avx2", "sse2"}) {
    for (const Model& m : models)
      for (Precision p : {Precision::Double, Precision::Float}) {
        const Scene s = pouringScene(m.tangential, m.rolling);
        Built scalar = buildWithStage(s, p, 1, "off"), batched = buildWithStage(s, p, 2, isa);
        const std::string device = batched.backend->device();
        if (device.find(std::string("pair stage ") + isa) == std::string::npos) {
          std::printf("[ pair stage ] %s not on this CPU (%s)\n", isa, device.c_str());
          break;
        }
        EXPECT_NE(scalar.backend->device().find("pair stage scalar"), std::string::npos) << scalar.backend->device();
        scalar.backend->step(600);  // past three renumberings and several list rebuilds
        batched.backend->step(600);
        expectSameRun(*scalar.backend, *batched.backend, std::string(isa) + ", " + m.name + ", " + batched.backend->name());
        ++compared;
      }
  }
  // SSE2 is on every x86-64 CPU: at least its six runs were compared there.
#if defined(__x86_64__)
  EXPECT_GE(compared, 6);
#endif
}

TEST(PairStage, SleepingSetsUseTheScalarLoop) {
  Scene s = pouringScene(TangentialModel::Mindlin, RollingModel::Epsd);
  s.savings.sleep = true;
  Built b = build(s, Precision::Double, 1);
  EXPECT_NE(b.backend->device().find("pair stage scalar"), std::string::npos) << b.backend->device();
}

}  // namespace
}  // namespace sp::test
