// Persistent contacts: the grain-grain histories beside the list entries,
// parked before a rebuild or a renumbering and taken back after it, or kept by
// stable key.
#include "solver/cpu/kernels.h"

namespace sp::cpu {

// The pairs' histories by stable key (sorted), seen from the lower
// identity: of the lists as they stand, or of the parked ones. Every
// entry whose springs are not both +0 bit for bit is kept (a -0 or a
// spring too small to square is a value too), so restoring them by key
// gives each entry its bits back (times the sign twice: exact).
template <class Real>
auto CpuSolver<Real>::keyedHistories() const -> std::vector<CarriedContact> {
  std::vector<CarriedContact> out;
  if (carriedPending_) {
    // parked, not yet taken back: the keyed form of the parked lists
    if (carriedReady_) return carried_;
    for (size_t s = 0; s < parkedUid_.size(); ++s)
      for (unsigned k = parkedStart_[s], e = parkedStart_[s + 1]; k < e; ++k)
        addKeyed(out, parkedUid_[s], parkedUid_[size_t(parkedPartner_[k])], parkedSpring_[k].v, parkedRolling_[k].v);
  } else if (listsBuilt() && pairSpring_.size() == listPartner_.size()) {
    for (size_t s = 0; s + 1 < listStart_.size(); ++s)
      for (unsigned k = listStart_[s], e = listStart_[s + 1]; k < e; ++k)
        addKeyed(out, sphereUid(int(s)), sphereUid(listPartner_[k]), pairSpring_[k].v, pairRolling_[k].v);
  }
  std::sort(out.begin(), out.end());
  return out;
}

template <class Real>
auto CpuSolver<Real>::addKeyed(std::vector<CarriedContact>& out, std::uint32_t a, std::uint32_t b, const real3& spring, const real3& rollingSpring) -> void {
  static constexpr real3 kZero{};
  if (std::memcmp(&spring, &kZero, sizeof kZero) == 0 && std::memcmp(&rollingSpring, &kZero, sizeof kZero) == 0) return;
  const Real sign = a < b ? Real(1) : Real(-1);
  out.push_back({pairKey(a, b), spring * sign, rollingSpring * sign});
}

// Before the lists are rebuilt or the spheres renumbered, the lists and
// their histories are parked as they are, with each sphere's stable
// identity. The next build takes them back directly when the numbering of
// the parked spheres has not changed (a rebuild for the skin, appended
// grains): a short scan of the sphere's old list. After a renumbering (or
// for a checkpoint) they are keyed by identity instead (ensureCarried).
template <class Real>
auto CpuSolver<Real>::harvestHistory() -> void {
  if (!history_ || carriedPending_) return;
  carried_.clear();
  carriedPending_ = true;
  carriedReady_ = false;
  parkedUid_.clear();
  parkedSphereOf_.clear();
  parkedSphereOfValid_ = false;
  const int n = int(spherePos_.size());
  if (listStart_.size() != size_t(n) + 1 || pairSpring_.size() != listPartner_.size()) {
    carriedReady_ = true;  // nothing to carry
    return;
  }
  std::swap(parkedStart_, listStart_);
  std::swap(parkedPartner_, listPartner_);
  std::swap(parkedSpring_, pairSpring_);
  std::swap(parkedRolling_, pairRolling_);
  listStart_.clear();  // the lists are gone until the next build
  parkedUid_.resize(size_t(n));
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int s = 0; s < n; ++s) parkedUid_[size_t(s)] = sphereUid(s);
}

// The parked histories that are not zero, by stable key (sorted).
template <class Real>
auto CpuSolver<Real>::ensureCarried() -> void {
  if (carriedReady_) return;
  carriedReady_ = true;
  carried_.clear();
  const int n = int(parkedUid_.size());
  for (int s = 0; s < n; ++s) {
    const std::uint32_t a = parkedUid_[size_t(s)];
    for (unsigned k = parkedStart_[size_t(s)], e = parkedStart_[size_t(s) + 1]; k < e; ++k) {
      const real3 spring = parkedSpring_[k].v, rollingSpring = parkedRolling_[k].v;
      if (dot(spring, spring) == Real(0) && dot(rollingSpring, rollingSpring) == Real(0)) continue;
      const std::uint32_t b = parkedUid_[size_t(parkedPartner_[k])];
      const Real sign = a < b ? Real(1) : Real(-1);
      carried_.push_back({pairKey(a, b), spring * sign, rollingSpring * sign});
    }
  }
  std::sort(carried_.begin(), carried_.end());
}

// True when every parked sphere still has its index (only appends since).
template <class Real>
auto CpuSolver<Real>::parkedNumberingHolds() -> bool {
  const int parked = int(parkedUid_.size());
  if (carriedReady_ || parked == 0 || parked > int(spherePos_.size())) return false;
  int moved = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : moved)
  for (int s = 0; s < parked; ++s)
    if (sphereUid(s) != parkedUid_[size_t(s)]) moved = 1;
  return moved == 0;
}

// Gives each entry of the new lists its pair's parked history (zero for a
// pair that was not in contact).
template <class Real>
auto CpuSolver<Real>::restoreHistory() -> void {
  const size_t m = listPartner_.size();
  pairSpring_.assign(m, HistoryVector{});
  pairRolling_.assign(m, HistoryVector{});
  if (!history_ || !carriedPending_) {
    carriedPending_ = false;
    return;
  }
  const int n = int(spherePos_.size());
  if (parkedNumberingHolds()) {
    const int parked = int(parkedUid_.size());
    restoreFromParked([parked](int s) { return s < parked ? s : -1; }, false);
  } else if (parkedSphereOfValid_ && !carriedReady_ && !options_.keyedHistory) {
    const int mapped = int(parkedSphereOf_.size());
    restoreFromParked([this, mapped](int s) { return s < mapped ? parkedSphereOf_[size_t(s)] : -1; }, true);
  } else {
    ensureCarried();
    if (!carried_.empty()) {
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 256)
      for (int s = 0; s < n; ++s) {
        const std::uint32_t a = sphereUid(s);
        for (unsigned k = listStart_[size_t(s)], e = listStart_[size_t(s) + 1]; k < e; ++k) {
          const std::uint32_t b = sphereUid(listPartner_[k]);
          const CarriedContact probe{pairKey(a, b), real3(Real(0)), real3(Real(0))};
          const auto it = std::lower_bound(carried_.begin(), carried_.end(), probe);
          if (it == carried_.end() || it->key != probe.key) continue;
          const Real sign = a < b ? Real(1) : Real(-1);
          pairSpring_[k].v = it->spring * sign;
          pairRolling_[k].v = it->rollingSpring * sign;
        }
      }
    }
  }
  carried_.clear();
  parkedUid_.clear();
  parkedSphereOf_.clear();
  parkedSphereOfValid_ = false;
  carriedPending_ = false;
  carriedReady_ = false;
}

// Each entry of the new lists takes its pair's parked history: the list
// of the pair's parked owner (the lower of its two spheres' indices in the
// parked lists, by parkedOf; -1 for a sphere appended since) is scanned
// for the other, a short scan. Without a renumbering (parkedOf the
// identity) the history is copied as it is. After one (permuteGrains,
// parkedSphereOf_), this takes the place of sorting every parked history
// by the pair's stable key and a binary search per entry (ensureCarried;
// serial, and a third of a rebuild's time on a dense pile, which renumbers
// every 200 steps), and gives the same values bit for bit: the keyed way
// stores a history as seen from the lower identity and gives it back as
// seen from the new owner, which multiplies it by +1 or -1 twice (exact):
// +1 when the new owner was the parked owner, -1 when it was the partner;
// and it carries only the histories that are not zero by that test, the
// others stay +0.
template <class Real>
template <class ParkedOf>
auto CpuSolver<Real>::restoreFromParked(ParkedOf parkedOf, bool renumbered) -> void {
  const int n = int(spherePos_.size());
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 256)
  for (int s = 0; s < n; ++s) {
    const int a = parkedOf(s);
    if (a < 0) continue;
    for (unsigned k = listStart_[size_t(s)], e = listStart_[size_t(s) + 1]; k < e; ++k) {
      const int b = parkedOf(listPartner_[k]);
      if (b < 0) continue;
      const int owner = std::min(a, b), partner = std::max(a, b);
      for (unsigned q = parkedStart_[size_t(owner)], qe = parkedStart_[size_t(owner) + 1]; q < qe; ++q) {
        if (parkedPartner_[q] != partner) continue;
        if (!renumbered) {
          pairSpring_[k] = parkedSpring_[q];
          pairRolling_[k] = parkedRolling_[q];
          break;
        }
        const real3 spring = parkedSpring_[q].v, rollingSpring = parkedRolling_[q].v;
        if (!(dot(spring, spring) == Real(0) && dot(rollingSpring, rollingSpring) == Real(0))) {
          const Real sign = a < b ? Real(1) : Real(-1);
          pairSpring_[k].v = spring * sign;
          pairRolling_[k].v = rollingSpring * sign;
        }
        break;
      }
    }
  }
}

template <class Real>
auto CpuSolver<Real>::clearHistory() -> void {
  std::fill(pairSpring_.begin(), pairSpring_.end(), HistoryVector{});
  std::fill(pairRolling_.begin(), pairRolling_.end(), HistoryVector{});
  std::fill(wallSpring_.begin(), wallSpring_.end(), real3(Real(0)));
  std::fill(wallRolling_.begin(), wallRolling_.end(), real3(Real(0)));
  wallHeld_.clear();
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::keyedHistories() const -> std::vector<CarriedContact>; \
  template auto CpuSolver<Real>::addKeyed(std::vector<CarriedContact>& out, std::uint32_t a, std::uint32_t b, const real3& spring, const real3& rollingSpring) -> void; \
  template auto CpuSolver<Real>::harvestHistory() -> void; \
  template auto CpuSolver<Real>::ensureCarried() -> void; \
  template auto CpuSolver<Real>::parkedNumberingHolds() -> bool; \
  template auto CpuSolver<Real>::restoreHistory() -> void; \
  template auto CpuSolver<Real>::clearHistory() -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
