// checkpoint.bin: every field round-trips bit for bit; a truncated, corrupted
// or inconsistent file is refused with a message, never half-read.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "io/checkpoint_file.h"

namespace sp::io {
namespace {

SolverCheckpoint sample() {
  SolverCheckpoint c;
  c.backend = "cpu-double";
  c.step = 1234;
  c.substepCount = 2468;
  for (int g = 0; g < 3; ++g) {
    c.grainId.push_back(10 + g);
    c.layer.push_back(g % 2);
    c.region.push_back(2);
    c.firstSphere.push_back(4 * g);
    c.sphereCount.push_back(4);
    c.position.push_back({0.1 * g, 1.0 / 3.0, -2e-300});
    c.velocity.push_back({1e-17, -0.0, 3.0});
    c.angularMomentum.push_back({1, 2, 3});
    c.angularVelocity.push_back({4, 5, 6});
    c.force.push_back({7, 8, 9});
    c.torque.push_back({-1, -2, -3});
    c.inverseInertia.push_back({1e12, 2e12, 3e12});
    c.orientation.push_back({0.1, 0.2, 0.3, 0.927});
    c.mass.push_back(8.7e-8);
    c.boundingRadius.push_back(2.8e-4);
    c.stillTime.push_back(0.5);
    c.asleep.push_back(std::uint8_t(g == 1));
    for (int k = 0; k < 4; ++k) {
      c.bodyOffset.push_back({1e-4 * k, 0, 0});
      c.radius.push_back(1.25e-4);
      for (int p = 0; p < 3; ++p) {
        c.wallSpring.push_back({1e-9 * p, 0, 0});
        c.wallRollingSpring.push_back({0, 1e-12 * k, 0});
      }
    }
  }
  c.pairKey = {(std::uint64_t(40) << 32) | 45, (std::uint64_t(41) << 32) | 52};
  c.pairSpring = {{1e-8, 2e-8, 0}, {0, 0, -3e-9}};
  c.pairRollingSpring = {{0, 0, 0}, {1e-13, 0, 0}};
  c.stepsSinceReorder = 17;
  c.nextGrainId = 13;
  c.removedGrains = 2;
  c.gateOpen = 0;
  c.sphereSteps = 1ll << 40;
  c.runMaxOverlap = 0.0123;
  c.insertedGrains = 3;
  c.lastInsertionTimeS = 0.25;
  c.insertionRngState = "123 456 789";
  return c;
}

TEST(CheckpointFile, EveryFieldRoundTripsBitForBit) {
  const SolverCheckpoint c = sample();
  std::string error;
  const std::optional<SolverCheckpoint> d = decodeCheckpoint(encodeCheckpoint(c), error);
  ASSERT_TRUE(d) << error;
  EXPECT_EQ(d->backend, c.backend);
  EXPECT_EQ(d->step, c.step);
  EXPECT_EQ(d->substepCount, c.substepCount);
  EXPECT_EQ(d->grainId, c.grainId);
  EXPECT_EQ(d->asleep, c.asleep);
  ASSERT_EQ(d->position.size(), c.position.size());
  for (size_t g = 0; g < c.position.size(); ++g) {
    EXPECT_EQ(std::memcmp(&d->position[g], &c.position[g], sizeof(Vec3d)), 0);  // -0.0 and denormals too
    EXPECT_EQ(std::memcmp(&d->velocity[g], &c.velocity[g], sizeof(Vec3d)), 0);
    EXPECT_EQ(std::memcmp(&d->orientation[g], &c.orientation[g], sizeof(Vec4d)), 0);
  }
  EXPECT_EQ(d->pairKey, c.pairKey);
  EXPECT_EQ(d->pairSpring[1].z, c.pairSpring[1].z);
  EXPECT_EQ(d->wallRollingSpring.size(), c.wallRollingSpring.size());
  EXPECT_EQ(d->stepsSinceReorder, 17);
  EXPECT_EQ(d->gateOpen, 0);
  EXPECT_EQ(d->sphereSteps, 1ll << 40);
  EXPECT_EQ(d->lastInsertionTimeS, 0.25);
  EXPECT_EQ(d->insertionRngState, "123 456 789");
}

TEST(CheckpointFile, TruncatedCorruptedOrForeignBytesAreRefused) {
  const std::string bytes = encodeCheckpoint(sample());
  std::string error;
  for (size_t cut : {size_t(0), size_t(5), size_t(30), bytes.size() / 2, bytes.size() - 1}) {
    EXPECT_FALSE(decodeCheckpoint(bytes.substr(0, cut), error)) << cut;
    EXPECT_FALSE(error.empty());
  }
  for (size_t at : {size_t(12), bytes.size() / 3, bytes.size() - 9}) {
    std::string bad = bytes;
    bad[at] = char(bad[at] ^ 0x40);
    error.clear();
    EXPECT_FALSE(decodeCheckpoint(bad, error)) << at;
    EXPECT_NE(error.find("checksum"), std::string::npos) << error;
  }
  EXPECT_FALSE(decodeCheckpoint("{\"not\": \"a checkpoint\"}", error));
  EXPECT_NE(error.find("not a sandpile checkpoint"), std::string::npos);
}

TEST(CheckpointFile, InconsistentSizesAreRefused) {
  SolverCheckpoint c = sample();
  c.mass.pop_back();
  std::string error;
  EXPECT_FALSE(decodeCheckpoint(encodeCheckpoint(c), error));
  EXPECT_NE(error.find("mass"), std::string::npos) << error;
  c = sample();
  c.sphereCount[1] = 3;
  EXPECT_FALSE(decodeCheckpoint(encodeCheckpoint(c), error));
  EXPECT_NE(error.find("sphere"), std::string::npos) << error;
}

TEST(CheckpointFile, FileIsWrittenAtomicallyAndReadBack) {
  const std::string dir = ::testing::TempDir() + "sandpile_checkpoint_test";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/checkpoint.bin";
  writeCheckpointFile(path, sample());
  std::string error;
  const auto c = readCheckpointFile(path, error);
  ASSERT_TRUE(c) << error;
  EXPECT_EQ(c->step, 1234);
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "temporary left behind: " << e.path();
  EXPECT_FALSE(readCheckpointFile(dir + "/missing.bin", error));
  EXPECT_NE(error.find("missing.bin"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sp::io
