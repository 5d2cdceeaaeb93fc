// Stage: grains that leave the domain box are removed, and every so often the
// grains are renumbered along the grid.
#include "solver/cpu/kernels.h"

namespace sp::cpu {

template <class Real>
auto CpuSolver<Real>::anyOutside(const real3& lo, const real3& hi) const -> bool {
  static_assert(sizeof(real3) == 3 * sizeof(Real), "centres packed as x, y, z");
  const int ng = int(pos_.size());
  int any = 0;
  // With grains asleep, only the awake ones can have left: a sleeper does
  // not move, and it was inside the box at every step while it was awake.
  if (awakeGrains_.size() < pos_.size()) {
    for (const int g : awakeGrains_) any |= int(outsideBox(pos_[size_t(g)], lo, hi));
    return any != 0;
  }
  if constexpr (sizeof(Real) == 4) {
    const int blocks = ng / kGrainsABlock;
    constexpr int kReals = 3 * kGrainsABlock;
    Real low[kReals], high[kReals];
    for (int j = 0; j < kReals; ++j) {
      low[j] = j % 3 == 0 ? lo.x : j % 3 == 1 ? lo.y : lo.z;
      high[j] = j % 3 == 0 ? hi.x : j % 3 == 1 ? hi.y : hi.z;
    }
    const Real* centres = &pos_.data()->x;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(| : any) if (ng > kParallelGrainPass)
    for (int b = 0; b < blocks; ++b) {
      const Real* block = centres + size_t(b) * kReals;
      int out = 0;
      for (int j = 0; j < kReals; ++j) out |= int(block[j] < low[j]) | int(block[j] > high[j]);
      any |= out;
    }
    for (int g = blocks * kGrainsABlock; g < ng; ++g) any |= int(outsideBox(pos_[size_t(g)], lo, hi));
  } else {
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(| : any) if (ng > kParallelGrainPass)
    for (int g = 0; g < ng; ++g)
      if (outsideBox(pos_[size_t(g)], lo, hi)) any = 1;
  }
  return any != 0;
}

// Stage: grains whose centre left the domain box are removed and counted.
template <class Real>
auto CpuSolver<Real>::removeEscaped() -> void {
  const real3 lo(scene_.domain.minM), hi(scene_.domain.maxM);
  const int ng = int(pos_.size());
  std::vector<int> keep;
  const bool any = escapeKnown_ ? escapeAny_ : anyOutside(lo, hi);
  escapeKnown_ = false;
  if (any) {
    for (int g = 0; g < ng; ++g) {
      if (outsideBox(pos_[g], lo, hi)) ++removed_;
      else keep.push_back(g);
    }
    permuteGrains(keep);
    return;
  }
  // Every so often, renumber grains along the grid so that neighbours in
  // space are neighbours in memory (the contact stage reads partners'
  // grain data at random otherwise). Results do not depend on the order.
  // (Halves west and east of the median x, each from the floor up, were
  // tried: they balance two threads' pair work, but gave
  // +2 % on one thread and nothing measurable on two, and the GPU
  // backend renumbers as this does, its tests grain for grain.)
  if (++stepsSinceReorder_ >= kReorderInterval) {
    stepsSinceReorder_ = 0;
    std::vector<std::pair<unsigned, int>> order(ng);
    for (int g = 0; g < ng; ++g) {
      const int ix = cellCoord(pos_[g].x, origin_.x), iy = cellCoord(pos_[g].y, origin_.y), iz = cellCoord(pos_[g].z, origin_.z);
      order[g] = {(unsigned(iz) << 20) ^ (unsigned(iy) << 10) ^ unsigned(ix), g};
    }
    std::stable_sort(order.begin(), order.end());
    for (int g = 0; g < ng; ++g) keep.push_back(order[g].second);
    permuteGrains(keep);
  }
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::anyOutside(const real3& lo, const real3& hi) const -> bool; \
  template auto CpuSolver<Real>::removeEscaped() -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
