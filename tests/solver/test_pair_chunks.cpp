// The pair stage's chunks are cut where they cost the same, from
// the owners' costs alone, and each chunk's spilled rows wait for the right
// chunks (solver/pair_chunks.h).
#include <gtest/gtest.h>

#include <numeric>
#include <vector>

#include "solver/pair_chunks.h"

namespace sp {
namespace {

std::uint64_t chunkCost(const std::vector<unsigned>& cost, const std::vector<int>& start, size_t c) {
  return std::accumulate(cost.begin() + start[c], cost.begin() + start[c + 1], std::uint64_t(0));
}

// The dense bench pile's shape: 40,000 owners, at least 4,096 a chunk.
TEST(PairChunks, APowerOfTwoOfChunksKeepsTheLeastOwnersOnAverage) {
  const std::vector<unsigned> even(40000, 5u);
  const std::vector<int> start = cutPairChunks(even, 4096, 1024);
  ASSERT_EQ(start.size(), 9u);  // 8 chunks of 5,000 (16 would be 2,500 each)
  for (size_t c = 0; c <= 8; ++c) EXPECT_EQ(start[c], int(c) * 5000) << c;
  EXPECT_EQ(cutPairChunks(even, 40000, 1024).size(), 2u);  // one chunk: fewer than twice the least
  EXPECT_EQ(cutPairChunks(even, 20000, 1024).size(), 3u);
  EXPECT_EQ(cutPairChunks(even, 1, 1024).size(), 1025u);  // the cap
  EXPECT_EQ(cutPairChunks(std::vector<unsigned>{}, 4096, 1024), (std::vector<int>{0, 0}));
}

// A pile's bottom has more contacts than its top: with costs falling from
// the first owner to the last (40 to 10), equal owners would give the
// first half of the chunks nearly twice the cost of the second; the cut
// gives each chunk the total / chunks to within one owner's cost.
TEST(PairChunks, ChunksCostTheSameWhereTheOwnersDoNot) {
  std::vector<unsigned> falling(40000);
  for (size_t s = 0; s < falling.size(); ++s) falling[s] = unsigned(40 - (30 * s) / falling.size());
  const std::vector<int> start = cutPairChunks(falling, 4096, 1024);
  ASSERT_EQ(start.size(), 9u);
  const std::uint64_t total = std::accumulate(falling.begin(), falling.end(), std::uint64_t(0));
  for (size_t c = 0; c < 8; ++c) {
    EXPECT_LT(start[c], start[c + 1]);
    EXPECT_NEAR(double(chunkCost(falling, start, c)), double(total) / 8, 40.0) << "chunk " << c;
  }
  EXPECT_EQ(start.back(), 40000);
  // (the first chunk has fewer owners than the last: they cost more)
  EXPECT_LT(start[1] - start[0], start[8] - start[7]);
}

// One owner that costs more than a chunk's share leaves the chunks after it
// empty, in order, and nothing is lost.
TEST(PairChunks, AnOwnerCostlierThanAChunkLeavesEmptyChunks) {
  std::vector<unsigned> cost(64, 1u);
  cost[10] = 1000;
  const std::vector<int> start = cutPairChunks(cost, 8, 1024);
  ASSERT_EQ(start.size(), 9u);
  EXPECT_EQ(start[0], 0);
  for (size_t c = 1; c < start.size(); ++c) EXPECT_LE(start[c - 1], start[c]);
  EXPECT_EQ(start.back(), 64);
  EXPECT_EQ(start[1], 11);  // owner 10 takes the first chunk past its share
  EXPECT_EQ(start[2], 11);  // and the next ones are empty
}

// Chunk 0 reaches into chunk 2, chunk 1 into chunk 2 only, chunk 2 spills
// nothing (the last never does).
TEST(PairChunks, EachChunkWaitsForTheChunksThatReachIt) {
  const std::vector<int> start{0, 100, 200, 300};
  SpillJoinPlan plan;
  plan.plan(start, {250, 299, -1});
  EXPECT_EQ(plan.joinFrom, (std::vector<int>{0, 0, 1}));
  EXPECT_EQ(plan.joinFromStart, (std::vector<int>{0, 0, 1, 3}));
  EXPECT_EQ(plan.feeds, (std::vector<int>{0, 1, 2, 1, 2, 2}));
  EXPECT_EQ(plan.feedsStart, (std::vector<int>{0, 3, 5, 6}));
  EXPECT_EQ(plan.waitsFor(0), 1);
  EXPECT_EQ(plan.waitsFor(1), 2);
  EXPECT_EQ(plan.waitsFor(2), 3);
  // Each chunk waits for exactly the chunks that name it among their feeds.
  for (int t = 0; t < 3; ++t) {
    int named = 0;
    for (int c = 0; c < 3; ++c)
      for (int q = plan.feedsStart[size_t(c)]; q < plan.feedsStart[size_t(c) + 1]; ++q) named += plan.feeds[size_t(q)] == t ? 1 : 0;
    EXPECT_EQ(named, plan.waitsFor(t)) << "chunk " << t;
  }
  // A reach that ends just before a chunk leaves it out.
  plan.plan(start, {199, -1, -1});
  EXPECT_EQ(plan.joinFrom, (std::vector<int>{0}));
  EXPECT_EQ(plan.feeds, (std::vector<int>{0, 1, 1, 2}));
}

}  // namespace
}  // namespace sp
