// Stages: the hashed grid (buildGrid), the Verlet lists and their pair-stage
// chunks (buildNeighbourLists), and the wall candidates of wall culling.
#include "solver/cpu/kernels.h"

namespace sp::cpu {

// Verlet lists hold every partner within reach + skin; they stay exact
// until some sphere has moved half the skin since they were built (two
// spheres closing in then cover at most the whole skin).
// (updateSpheres, which computeForces runs just before, tests each
// sphere as it moves it: movedHalfSkin_.)
template <class Real>
auto CpuSolver<Real>::listsStale() const -> bool {
  if (listStart_.size() != spherePos_.size() + 1 || listPos_.size() != spherePos_.size()) return true;
  return movedHalfSkin_;
}

// Stage (when the lists are stale): each sphere's partners within reach +
// skin from the grid, in grid order, as one CSR array. One scan: each
// chunk of spheres fills its own buffer (reused from build to build), and
// the buffers are laid end to end in sphere order.
template <class Real>
auto CpuSolver<Real>::buildNeighbourLists() -> void {
  activeOwnersDirty_ = true;
  harvestHistory();
  const int n = int(spherePos_.size());
  const int chunks = (n + kListChunk - 1) / kListChunk;
  if (int(chunkPartners_.size()) < chunks) chunkPartners_.resize(size_t(chunks));
  listStart_.assign(size_t(n) + 1, 0);
  pairCost_.resize(size_t(n));
  unsigned* count = listStart_.data() + 1;
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 1)
  for (int chunk = 0; chunk < chunks; ++chunk) {
    std::vector<int>& out = chunkPartners_[size_t(chunk)];
    out.clear();
    for (int s = chunk * kListChunk, e = std::min(n, s + kListChunk); s < e; ++s) {
      const real3 xi = spherePos_[s];
      const int gi = sphereGrain_[s];
      const Real ri = radius_[s];
      const size_t before = out.size();
      unsigned touching = 0;
      forEachGridNeighbour(xi, [&](unsigned k) {
        if (sortedGrain_[k] == gi) return;
        const int sj = int(sorted_[k]);
        if (sj <= s) return;  // each pair once, in the list of its lower-numbered sphere
        const real4 pj = sortedPos_[k];
        const real3 d(pj.x - xi.x, pj.y - xi.y, pj.z - xi.z);
        const Real near = ri + pj.w + skin_, reach = ri + pj.w;
        const Real dist2 = dot(d, d);
        if (dist2 < near * near) {
          out.push_back(sj);
          touching += dist2 < reach * reach ? 1u : 0u;
        }
      });
      count[s] = unsigned(out.size() - before);
      pairCost_[size_t(s)] = 1u + count[s] + kTouchingPairCost * touching;
    }
  }
  for (int s = 0; s < n; ++s) listStart_[size_t(s) + 1] += listStart_[size_t(s)];
  listPartner_.resize(listStart_[size_t(n)]);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int chunk = 0; chunk < chunks; ++chunk) {
    const std::vector<int>& in = chunkPartners_[size_t(chunk)];
    std::copy(in.begin(), in.end(), listPartner_.begin() + std::ptrdiff_t(listStart_[size_t(chunk) * kListChunk]));
  }
  // The owner of each listed pair, for the batched stage (its lanes span
  // owners), and the room each pair-stage chunk needs for its spilled
  // partner sides (its listed pairs whose partner lies past the chunk).
  pairOwner_.resize(listPartner_.size());
  choosePairChunks();
  const int pairChunks = int(pairChunkStart_.size()) - 1;
  spillStart_.assign(size_t(pairChunks) + 1, 0);
  spillReach_.assign(size_t(pairChunks), -1);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int c = 0; c < pairChunks; ++c) {
    const int end = pairChunkStart_[size_t(c) + 1];
    unsigned past = 0;
    int reach = -1;
    for (int s = pairChunkStart_[size_t(c)]; s < end; ++s)
      for (unsigned k = listStart_[size_t(s)]; k < listStart_[size_t(s) + 1]; ++k) {
        pairOwner_[k] = s;
        past += listPartner_[k] >= end ? 1u : 0u;
        reach = std::max(reach, listPartner_[k]);
      }
    spillStart_[size_t(c) + 1] = past;
    spillReach_[size_t(c)] = past ? reach : -1;
  }
  for (int c = 0; c < pairChunks; ++c) spillStart_[size_t(c) + 1] += spillStart_[size_t(c)];
  spillRows_.resize(spillStart_.back());
  spillTarget_.resize(spillStart_.back());
  pairChunks_.resize(size_t(pairChunks));
  planSpillJoins(pairChunks);
  if (pairPath_) restoreHistory();
  if (pairPath_) pairHeld_.assign(listPartner_.size(), std::uint8_t(1));  // any history may be non-zero until the batched stage looks
  listPos_ = spherePos_;
  listGateOpen_ = gateOpen_;
  buildWallCandidates();
  ++listBuilds_;
}

// Which chunks wait for which before their spilled rows join
// (pairChunkDone).
template <class Real>
auto CpuSolver<Real>::planSpillJoins(int chunks) -> void {
  spillJoins_.plan(pairChunkStart_, spillReach_);
  if (joinPendingSize_ < chunks) {
    joinPending_ = std::make_unique<std::atomic<int>[]>(size_t(chunks));
    joinPendingSize_ = chunks;
  }
}

// With wall culling: the spheres that may touch a wall before the lists
// go stale, the only ones sphereContacts visits (LAMMPS' neighbour lists
// for fix wall/gran, in effect). Until then no sphere moves more than half
// the skin from where it is now, and a wall's overlap changes no faster
// than the sphere moves (the floor's and the funnel's are a distance), so
// a sphere whose overlap with every wall is below minus half the skin
// cannot touch one. The gate's overlap jumps at its rim, so its test is a
// box around the disc. A sphere left out forgets its wall histories now,
// as sphereContacts would have at this step (it touches no wall here) and
// at every step to the next build.
template <class Real>
auto CpuSolver<Real>::buildWallCandidates() -> void {
  wallCandidatesValid_ = false;
  if (!wallCandidatesApply()) return;
  const int n = int(spherePos_.size());
  if (pairPath_ && wallHeld_.size() != size_t(n)) wallHeld_.assign(size_t(n), std::uint8_t((1u << kWallParts) - 1));
  wallCandidate_.resize(size_t(n));
  const Real margin = Real(0.5) * skin_ * Real(1.01);  // a hair over half the skin: rounding never lets a contact through
  const bool gateClosed = !gateOpen_, rollingHistory = rollingHistory_, pairPath = pairPath_;
  const Real gateZ = Real(scene_.funnel.outletHeightM);
  const Real gateR = Real(scene_.funnel.outletRadiusM + scene_.funnel.wallThicknessM) + margin;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int s = 0; s < n; ++s) {
    const real3 xi = spherePos_[s];
    const Real ri = radius_[s];
    // (A bounded plate: the infinite floor's test is a superset of its own.)
    bool near = L::floorContact(xi, ri).overlap > -margin;
    if (funnel_.enabled) near = near || L::funnelContact(funnel_, xi, ri).overlap > -margin;
    if (gateClosed) {
      const Real dx = xi.x - funnel_.centreX, dy = xi.y - funnel_.centreY;
      near = near || (dx * dx + dy * dy <= gateR * gateR && xi.z >= gateZ - margin && xi.z - gateZ < ri + margin);
    }
    wallCandidate_[size_t(s)] = near ? 1 : 0;
    if (near || !pairPath) continue;
    std::uint8_t held = wallHeld_[size_t(s)];
    for (int part = 0; part < kWallParts; ++part) forgetWall(s, part, held, rollingHistory);
    wallHeld_[size_t(s)] = held;
  }
  wallCandidates_.clear();
  for (int s = 0; s < n; ++s)
    if (wallCandidate_[size_t(s)]) wallCandidates_.push_back(s);
  wallCandidatesValid_ = true;
}

// Stage: counting sort of spheres into hashed grid buckets (stable, serial:
// a few ns per sphere, far below the contact stage).
template <class Real>
auto CpuSolver<Real>::buildGrid() -> void {
  const int n = int(spherePos_.size());
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int s = 0; s < n; ++s) {
    const real3& p = spherePos_[s];
    const int ix = cellCoord(p.x, origin_.x), iy = cellCoord(p.y, origin_.y), iz = cellCoord(p.z, origin_.z);
    sphereKey_[s] = L::cellKey(ix, iy, iz);
    sphereBucket_[s] = L::hashCell(ix, iy, iz) & tableMask_;
  }
  // The histogram and the slot assignment stay serial: they are a few
  // increments per sphere, and their order makes the sort stable.
  std::fill(bucketStart_.begin(), bucketStart_.end(), 0u);
  for (int s = 0; s < n; ++s) bucketStart_[sphereBucket_[s] + 1]++;
  for (size_t b = 1; b < bucketStart_.size(); ++b) bucketStart_[b] += bucketStart_[b - 1];
  cursor_.assign(bucketStart_.begin(), bucketStart_.end() - 1);
  for (int s = 0; s < n; ++s) sorted_[cursor_[sphereBucket_[s]]++] = s;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int k = 0; k < n; ++k) {
    const int s = int(sorted_[k]);
    sortedPos_[k] = real4(spherePos_[s], radius_[s]);
    sortedGrain_[k] = sphereGrain_[s];
    sortedKey_[k] = sphereKey_[s];
  }
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::listsStale() const -> bool; \
  template auto CpuSolver<Real>::buildNeighbourLists() -> void; \
  template auto CpuSolver<Real>::planSpillJoins(int chunks) -> void; \
  template auto CpuSolver<Real>::buildWallCandidates() -> void; \
  template auto CpuSolver<Real>::buildGrid() -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
