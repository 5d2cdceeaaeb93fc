#include "solver/pair_chunks.h"

namespace sp {

using std::size_t;

std::vector<int> cutPairChunks(const std::vector<unsigned>& ownerCost, int leastOwners, int maxChunks) {
  const int n = int(ownerCost.size());
  int chunks = 1;
  while (chunks < maxChunks && n / (2 * chunks) >= leastOwners) chunks *= 2;
  std::vector<int> start(size_t(chunks) + 1, n);
  start[0] = 0;
  std::uint64_t total = 0;
  for (const unsigned cost : ownerCost) total += cost;
  std::uint64_t before = 0;
  int c = 1;
  for (int s = 0; s < n && c < chunks; ++s) {
    before += ownerCost[size_t(s)];
    // chunk c starts past the first owner that takes the cost before it to
    // c / chunks of the total (in integers: the same cut on every machine)
    while (c < chunks && before * std::uint64_t(chunks) >= total * std::uint64_t(c)) start[size_t(c++)] = s + 1;
  }
  return start;
}

void SpillJoinPlan::plan(const std::vector<int>& chunkStart, const std::vector<int>& spillReach) {
  const int chunks = int(spillReach.size());
  joinFromStart.assign(size_t(chunks) + 1, 0);
  joinFrom.clear();
  feedsStart.assign(size_t(chunks) + 1, 0);
  feeds.clear();
  for (int t = 0; t < chunks; ++t) {
    for (int c = 0; c < t; ++c)
      if (spillReach[size_t(c)] >= chunkStart[size_t(t)]) joinFrom.push_back(c);
    joinFromStart[size_t(t) + 1] = int(joinFrom.size());
  }
  for (int c = 0; c < chunks; ++c) {
    feeds.push_back(c);
    // (an empty chunk t, start[t] == start[t + 1], may lie inside the reach:
    // it waits for c too, and joins nothing)
    for (int t = c + 1; t < chunks && chunkStart[size_t(t)] <= spillReach[size_t(c)]; ++t) feeds.push_back(t);
    feedsStart[size_t(c) + 1] = int(feeds.size());
  }
}

}  // namespace sp
