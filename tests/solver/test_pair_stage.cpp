// The batched (SIMD) pair stage against the scalar pair loop: the
// same run, bit for bit, on every instruction set this CPU has, in both
// precisions, for the history models and the history-free law.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "resting_pile.h"
#include "scene_builders.h"

namespace sp::test {
namespace {

// Builds with SANDPILE_SIMD set to `stage` (the choice is made when the
// backend is made), then puts the default back.
Built buildWithStage(const Scene& s, Precision p, int threads, const char* stage, const CpuOptions& options = {}) {
  setenv("SANDPILE_SIMD", stage, 1);
  Built b = build(s, p, threads, options);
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
  EXPECT_EQ(differingGrainComponents(x, y), 0) << what << ": components that differ from the scalar loop's";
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

// Builds with SANDPILE_SIMD set and CpuOptions::pairChunkOwners (the pair
// stage's chunk length: owners whose partners lie past it spill their sides).
Built buildWithChunk(const Scene& s, Precision p, int threads, const char* stage, int chunkOwners) {
  CpuOptions o;
  o.pairChunkOwners = chunkOwners;
  return buildWithStage(s, p, threads, stage, o);
}

// A block of 1,200 spheres on a cubic lattice, each pressed 0.5 % of a
// diameter into its six neighbours and the bottom layer into the floor, so
// that every sphere has contacts from the first step (a pour's grains touch
// only once they land: its first 300 steps had none, and a test of spills
// on them compared nothing). The default sand's parameters (resting_pile.h).
Scene pressedBlock() {
  Scene s = floorPileScene(0.5, DampingSource::Restitution);
  s.contact.tangential = TangentialModel::Mindlin;
  s.contact.rolling = RollingModel::Epsd;
  const double d = s.shape.sphereDiameterM, pitch = 0.9995 * d;
  for (int iz = 0; iz < 12; ++iz)
    for (int iy = 0; iy < 10; ++iy)
      for (int ix = 0; ix < 10; ++ix) {
        // (a small shear, so that the tangential springs and the rolling
        // springs are loaded too)
        s.grains.push_back(sphereAt({(ix - 4.5) * pitch, (iy - 4.5) * pitch, 0.49975 * d + iz * pitch}, {0.01 * iz, 0, 0}, {0, 5.0 * iy, 0}));
      }
  return s;
}

// Short chunks: most partner sides spill, some past several chunks (at
// least 37 owners a chunk: 32 chunks; 1: 1,024 chunks of one or two
// owners, so nearly every side spills), and each chunk's rows join when the
// chunks they wait for are done, on whichever thread finishes last, in
// chunk order; with at least 300 owners (4 chunks) every spill lands in the
// next chunk.
// The scalar loop and the batched stage, on one thread and on two, still
// agree bit for bit, and the contacts are counted once per side as before.
TEST(PairStage, SpilledPartnerSidesAreJoinedInOneOrder) {
  const Scene s = pressedBlock();
  constexpr int kSteps = 300;
  for (int chunk : {1, 37, 300})
    for (Precision p : {Precision::Double, Precision::Float}) {
      Built reference = buildWithChunk(s, p, 1, "off", chunk);
      reference.backend->step(kSteps);
      // (three touching pairs a sphere at first, more than one on average
      // over the run: both sides of each are counted)
      ASSERT_GT(reference.backend->stats().contactsPerStep, 2400) << "chunk " << chunk;
      for (const char* stage : {"off", "auto"})
        for (int threads : {1, 2}) {
          if (std::string(stage) == "off" && threads == 1) continue;
          Built b = buildWithChunk(s, p, threads, stage, chunk);
          b.backend->step(kSteps);
          expectSameRun(*reference.backend, *b.backend,
                        "chunk " + std::to_string(chunk) + ", " + stage + ", " + std::to_string(threads) + " thread(s), " + b.backend->name());
        }
    }
}

// After a renumbering (every 200 steps, and when grains leave), each entry
// of the rebuilt lists takes its pair's history through the renumbering,
// from the old owner's parked list (CpuSolver::restoreFromParked),
// where it was taken by the pair's stable key (CpuOptions::keyedHistory
// still does): the same run bit for bit. The pressed block's grains are
// given in reverse order, so that the first renumbering moves every one of
// them and half of the pairs change owner (their springs change sign).
TEST(ContactHistory, RenumberedListsTakeTheSameHistoriesAsByKey) {
  Scene s = pressedBlock();
  std::reverse(s.grains.begin(), s.grains.end());
  constexpr int kSteps = 450;  // two renumberings
  for (Precision p : {Precision::Double, Precision::Float}) {
    CpuOptions byKey;
    byKey.keyedHistory = true;
    Built keyed = build(s, p, 1, byKey);
    keyed.backend->step(kSteps);
    ASSERT_GT(keyed.backend->stats().contactsPerStep, 2400);
    for (int threads : {1, 2}) {
      Built b = build(s, p, threads);
      b.backend->step(kSteps);
      expectSameRun(*keyed.backend, *b.backend, std::to_string(threads) + " thread(s), " + b.backend->name());
    }
  }
}

// The chunk length changes only the order in which a sphere's contacts are
// added: the same pour with every side spilled and with none (one chunk)
// stays within rounding of itself (the pour is chaotic, so not for long:
// 2,000 steps in double precision, 1e-14 m apart; by 5,000 steps the two
// pours have parted by millimetres, as any two roundings of a pour do).
TEST(PairStage, ChunkLengthChangesOnlyTheRounding) {
  const Scene s = pouringScene(TangentialModel::Mindlin, RollingModel::Epsd);
  Built spilled = buildWithChunk(s, Precision::Double, 1, "auto", 1), whole = buildWithChunk(s, Precision::Double, 1, "auto", 1 << 20);
  spilled.backend->step(2000);
  whole.backend->step(2000);
  EXPECT_EQ(spilled.backend->stats().contactsPerStep, whole.backend->stats().contactsPerStep);
  const Snapshot x = spilled.backend->snapshot(), y = whole.backend->snapshot();
  ASSERT_EQ(x.grainPositionM.size(), y.grainPositionM.size());
  double largest = 0, differing = 0;
  for (size_t i = 0; i < x.grainPositionM.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      largest = std::max(largest, std::abs(x.grainPositionM[i][c] - y.grainPositionM[i][c]));
      differing += x.grainPositionM[i][c] != y.grainPositionM[i][c];
    }
  std::printf("[ chunk length ] %g position components differ, by at most %.3g m\n", differing, largest);
  EXPECT_GT(differing, 0) << "the spilled sides were added in another order: some rounding should differ";
  EXPECT_LT(largest, 1e-12);  // 250 um grains: a quarter of a billionth of a diameter
}

// CpuOptions::stageTimes reports each stage's wall time and the pair
// stage's per-thread busy time, and changes nothing in the run.
TEST(PairStage, StageTimesAreReportedAndChangeNothing) {
  const Scene s = pouringScene(TangentialModel::Mindlin, RollingModel::Epsd);
  Built plain = build(s, Precision::Double, 2);
  CpuOptions timing;
  timing.stageTimes = true;
  Built timed = build(s, Precision::Double, 2, timing);
  plain.backend->step(300);
  timed.backend->step(300);
  expectSameRun(*plain.backend, *timed.backend, "stage times on");
  EXPECT_TRUE(plain.backend->stats().stageWallS.empty());
  const RunStats st = timed.backend->stats();
  double pairStage = -1, integrate = -1, total = 0;
  for (const auto& [name, seconds] : st.stageWallS) {
    EXPECT_GE(seconds, 0.0) << name;
    total += seconds;
    if (name == "pairStage") pairStage = seconds;
    if (name == "reduceAndIntegrate") integrate = seconds;  // (every grain awake: the fused end of the step)
  }
  EXPECT_GT(pairStage, 0.0);
  EXPECT_GT(integrate, 0.0);
  EXPECT_GT(total, pairStage);
  ASSERT_EQ(st.pairStageThreadBusyS.size(), 2u);
  for (double busy : st.pairStageThreadBusyS) {
    EXPECT_GT(busy, 0.0);
    EXPECT_LE(busy, pairStage * 1.01 + 1e-4);  // a thread is busy within the stage's wall time
  }
}

TEST(PairStage, SleepingSetsUseTheScalarLoop) {
  Scene s = pouringScene(TangentialModel::Mindlin, RollingModel::Epsd);
  s.savings.sleep = true;
  Built b = build(s, Precision::Double, 1);
  EXPECT_NE(b.backend->device().find("pair stage scalar"), std::string::npos) << b.backend->device();
}

}  // namespace
}  // namespace sp::test
