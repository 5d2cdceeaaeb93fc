// The pair stage's chunks of owners and the order their spilled rows join
// in (CpuSolver's pair stage, simd::PairChunk).
//
// Each chunk zeroes and sums its own owners; a partner past the chunk gets
// its side as a spilled row, which joins the partner's sums after the
// partner's own chunk, the earlier chunks' rows in chunk order. The chunks
// are cut from the state alone (the owners' costs), never from the thread
// count, so each sum is added in one order on any number of threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sp {

/// The first owner of each chunk, then the owner count n = ownerCost.size():
/// a power of two of chunks, as many as keep at least leastOwners owners a
/// chunk on average (at most maxChunks, at least one), cut where the cost
/// before them (the sum of ownerCost) first reaches c / chunks of the total.
/// So every chunk costs the total / chunks to within one owner's cost, and
/// a thread count that divides the chunk count gives each thread consecutive
/// chunks of equal cost. A chunk may be empty where one owner costs more
/// than a chunk's share.
std::vector<int> cutPairChunks(const std::vector<unsigned>& ownerCost, int leastOwners, int maxChunks);

/// Which chunks spill into which: a partner is past its owner, so a chunk
/// spills only into later ones, as far as its highest partner (spillReach,
/// -1 when none lies past the chunk).
struct SpillJoinPlan {
  /// Chunk t takes the rows of chunks joinFrom[joinFromStart[t] ..
  /// joinFromStart[t + 1]), in chunk order.
  std::vector<int> joinFromStart, joinFrom;
  /// Chunk c's rows go into chunks feeds[feedsStart[c] .. feedsStart[c + 1]):
  /// c itself first (its targets wait for its own pairs too), then the later
  /// ones it reaches.
  std::vector<int> feedsStart, feeds;

  /// chunkStart: cutPairChunks' answer; spillReach: one per chunk.
  void plan(const std::vector<int>& chunkStart, const std::vector<int>& spillReach);
  /// What chunk t waits for before its rows can join: the chunks it takes
  /// rows from, and itself.
  int waitsFor(int t) const { return joinFromStart[size_t(t) + 1] - joinFromStart[size_t(t)] + 1; }
};

}  // namespace sp
