#pragma once
// The batched pair stage (pair_kernel.h), written once for every
// instruction set: each pair_kernel_<isa>.cpp includes this and instantiates
// it for its xsimd architecture.
//
// The listed pairs of a range of owners are taken a block at a time: a
// first pass over the block's positions finds the pairs in contact (the
// others forget their history at once), then the touching pairs go W at a
// time in list order (a batch may span owners). Each lane gathers its two
// spheres' packed records and the pair's history, the shared law runs on
// the lanes, and the results go back as rows of four reals: the history
// beside the list entry (a vector store), and both sides' force, torque and
// flags summed lane by lane in list order, exactly as the scalar loop sums
// them: the owner's in registers, the partner's into its sums in memory (a
// window of a few thousand spheres ahead, in cache) or, past the chunk,
// into the chunk's spill rows (PairChunk).
#include <algorithm>
#include <bit>
#include <cstdint>
#include <type_traits>

#include "solver/simd/lanes.h"
#include "solver/simd/pair_kernel.h"
#include "solver/simd/pair_indices.h"
#include "solver/simd/record_loader.h"

namespace sp::simd {

// What a lane that continues its owner's sums reads in place of them (pairStageBatched).
template <class Real>
inline constexpr ContactSums<Real> kNothingTaken{};

/// `take ? a : b` computed with masks, behind an empty asm statement that
/// the optimiser cannot see through, so that it stays a conditional move of
/// addresses and is never made a branch.
template <class T>
[[gnu::always_inline]] inline T* chooseWithoutBranch(bool take, T* a, T* b) {
  std::uintptr_t mask = std::uintptr_t(0) - std::uintptr_t(take);
  asm("" : "+r"(mask));
  return reinterpret_cast<T*>((reinterpret_cast<std::uintptr_t>(a) & mask) | (reinterpret_cast<std::uintptr_t>(b) & ~mask));
}



template <class Real, class Arch>
void pairStageBatched(const PairStageArgs<Real>& a, PairChunk<Real>& chunk) {
  using Lanes = BatchLanes<Real, Arch>;
  using L = Law<Real, Lanes>;
  using lane = typename L::lane;
  using lane3 = typename L::lane3;
  constexpr int W = Lanes::kWidth;
  constexpr int kPrefetchBatches = 3;
  using Index = std::ptrdiff_t;  // a record's first real
  constexpr Index kStride = Index(sizeof(SphereState<Real>) / sizeof(Real));
  constexpr Index kHistoryStride = Index(sizeof(HistoryVector<Real>) / sizeof(Real));
  static_assert(kStride == 16 && kHistoryStride == 4, "records of 16 reals, histories of 4");
  static_assert(sizeof(typename L::PairLaw) == sizeof(a.law), "the same PairLaw layout on lanes");
  const typename L::PairLaw law = std::bit_cast<typename L::PairLaw>(a.law);
  // The arrays in locals: the stage stores through pointers, and the
  // compiler cannot know that they leave `a` alone (it reloaded a.sums
  // after every lane's store).
  const SphereState<Real>* const state = a.state;
  const int* const pairOwner = a.pairOwner;
  const int* const listPartner = a.listPartner;
  HistoryVector<Real>* const pairSpring = a.pairSpring;
  HistoryVector<Real>* const pairRolling = a.pairRolling;
  std::uint8_t* const pairHeld = a.pairHeld;
  ContactSums<Real>* const sums = a.sums;
  const Real* records = reinterpret_cast<const Real*>(state);
  Real* const springs = reinterpret_cast<Real*>(pairSpring);
  Real* const rollingSprings = reinterpret_cast<Real*>(pairRolling);
  const Real damping = a.damping, dt = a.dt;
  const bool history = a.history, rolling = a.rolling, rollingHistory = a.history && a.rollingHistory;

  const int ownerBegin = chunk.ownerBegin, ownerEnd = chunk.ownerEnd;
  ContactSums<Real>* const spillRows = chunk.spillRows;
  int* const spillTarget = chunk.spillTarget;
  unsigned spills = 0;
  const unsigned kBegin = a.listStart[ownerBegin], kEnd = a.listStart[ownerEnd];
  // The chunk's sums start from zero; the owners' are written after every
  // pair, and a pair of another owner than the one before takes up that
  // owner's sums as its partners left them (a select, not a branch: the
  // owner changes after a random count of pairs, and the branch
  // mispredicted on it). A partner is always past its owner, so no
  // partner side lands in the sums the registers hold.
  for (int o = ownerBegin; o < ownerEnd; ++o) sums[o] = ContactSums<Real>{};
  // The owner whose sums are open (none yet), and its sums as two rows
  // (the scalar loop's force and ratio, torque and pile flag).
  using Rows = StageRows<Real, Arch, std::is_same_v<Arch, xsimd::sse2> ? 16 : int(4 * sizeof(Real))>;
  int current = -1;
  typename Rows::row sumForce{}, sumTorque{};
  long contacts = 0;
  using Loader = RecordLoader<Real, Arch>;
  // The pairs are taken a block at a time in two passes: the first finds
  // which listed pairs touch (positions only; a third of a dense pile's
  // listed pairs are within the skin but apart) and lets the others forget,
  // the second runs the law on the touching ones only, W at a time, in list
  // order.
  constexpr int kBlock = 256;
  using Indices = PairIndices<Arch, W>;
  // The touching pairs of a block (their list entries, owners and
  // partners), and room for a batch's spare lanes past the last.
  alignas(64) unsigned touchingPairs[kBlock + W];
  alignas(64) int touchingOwners[kBlock + W], touchingPartners[kBlock + W];
  for (unsigned b0 = kBegin; b0 < kEnd; b0 += unsigned(kBlock)) {
    const unsigned b1 = std::min(kEnd, b0 + unsigned(kBlock));
    int m = 0;
    for (unsigned k0 = b0; k0 < b1; k0 += unsigned(W)) {
      const int count = int(std::min<unsigned>(unsigned(W), b1 - k0));
      alignas(64) int ownerAt[W], partnerAt[W];
      Indices::listed(pairOwner, listPartner, k0, count, ownerAt, partnerAt);
      // Partner records a few batches ahead (the second pass reads them too).
      Indices::prefetchAhead(listPartner, k0 + unsigned(kPrefetchBatches * W), kEnd, [&](int partner) {
        __builtin_prefetch(state + partner);
        if constexpr (sizeof(SphereState<Real>) > 64) __builtin_prefetch(reinterpret_cast<const char*>(state + partner) + 64);
      });
      lane3 xi, xj;
      lane ri, rj;
      Loader::load(records, ownerAt, 0, xi.x, xi.y, xi.z, ri);
      Loader::load(records, partnerAt, 0, xj.x, xj.y, xj.z, rj);
      const lane3 d(xj.x - xi.x, xj.y - xi.y, xj.z - xi.z);
      const lane reach = ri + rj;
      const unsigned lanes = count == W ? ~0u >> (32 - W) : (1u << count) - 1u;
      const unsigned touching = Lanes::bits(!(L::dot(d, d) >= reach * reach)) & lanes;
      // The touching pairs join the list without a branch: about a third of
      // a dense pile's listed pairs are apart, at random, and a branch on
      // it mispredicted (it was a fifth of the stage).
      m = Indices::keepTouching(touching, k0, count, pairOwner, listPartner, touchingPairs, touchingOwners, touchingPartners, m);
      // Not in contact: an open contact forgets its history. A pair apart
      // since it last did so has zero histories already, and they are
      // neither read nor written again (pairHeld is 0: only the pairs that
      // have just come apart are visited). Then pairHeld is 1 for exactly
      // the touching pairs, whose springs the second pass writes.
      if (history) {
        unsigned forget = Indices::held(pairHeld, k0, count) & ~touching;
        while (forget != 0) {
          const unsigned k = k0 + unsigned(std::countr_zero(forget));
          forget &= forget - 1u;
          forgetHistory(pairSpring[k]);
          if (rollingHistory) forgetHistory(pairRolling[k]);
        }
        Indices::setHeld(pairHeld, k0, count, touching);
      }
    }
    // A last batch's spare lanes repeat its last pair: they gather and
    // store the same springs to the same places again; their sums are not
    // added.
    if (m % W != 0)
      for (int q = m; q < (m / W + 1) * W; ++q) {
        touchingPairs[q] = touchingPairs[m - 1];
        touchingOwners[q] = touchingOwners[m - 1];
        touchingPartners[q] = touchingPartners[m - 1];
      }
    for (int q0 = 0; q0 < m; q0 += W) {
      const int count = std::min(W, m - q0);
      const int* const ownerOf = touchingOwners + q0;
      const int* const partnerOf = touchingPartners + q0;
      alignas(64) int ownerAt[W], partnerAt[W], historyAt[W];
      Indices::batch(touchingPairs + q0, ownerOf, partnerOf, ownerAt, partnerAt, historyAt);
      const RowsAt<Real> springAt{history ? springs : nullptr, historyAt};
      const RowsAt<Real> rollingSpringAt{rollingHistory ? rollingSprings : nullptr, historyAt};
      lane3 xi, xj, Xi, Xj, Vi, Vj, Wi, Wj;
      lane ri, rj, pileI, pileJ, unused;
      Loader::load(records, ownerAt, 0, xi.x, xi.y, xi.z, ri);
      Loader::load(records, partnerAt, 0, xj.x, xj.y, xj.z, rj);
      const lane3 d(xj.x - xi.x, xj.y - xi.y, xj.z - xi.z);
      const lane reach = ri + rj;
      const lane dist = Lanes::sqrt(L::dot(d, d));
      const lane3 normal = L::ifElse(dist > lane(Real(0)), d / dist, lane3(lane(Real(0)), lane(Real(0)), lane(Real(1))));  // owner < partner
      const lane overlap = reach - dist;
      const lane3 c = L::contactPoint(xi, ri, normal, overlap);
      Loader::load(records, ownerAt, 4, Vi.x, Vi.y, Vi.z, unused);
      Loader::load(records, ownerAt, 8, Wi.x, Wi.y, Wi.z, unused);
      Loader::load(records, ownerAt, 12, Xi.x, Xi.y, Xi.z, pileI);
      Loader::load(records, partnerAt, 4, Vj.x, Vj.y, Vj.z, unused);
      Loader::load(records, partnerAt, 8, Wj.x, Wj.y, Wj.z, unused);
      Loader::load(records, partnerAt, 12, Xj.x, Xj.y, Xj.z, pileJ);
      const lane3 vci = L::pointVelocity(Vi, Wi, Xi, c);
      const lane3 vcj = L::pointVelocity(Vj, Wj, Xj, c);
      // Each pair's results as rows of four reals: the owner's force with
      // the overlap ratio, its torque (and couple) with the partner's pile
      // flag, the partner's two rows and the springs to keep.
      alignas(64) Real ownForce[W][4], ownTorque[W][4], partnerForce[W][4], partnerTorque[W][4];
      lane3 F, couple(lane(Real(0)));
      if (history) {
        typename L::ContactHistory h;
        Loader::load(springs, historyAt, 0, h.spring.x, h.spring.y, h.spring.z, unused);
        if (rollingHistory)
          Loader::load(rollingSprings, historyAt, 0, h.rollingSpring.x, h.rollingSpring.y, h.rollingSpring.z, unused);
        else
          h.rollingSpring = lane3(lane(Real(0)));
        const typename L::ContactResult r = L::contactWithHistory(law, damping, normal, overlap, vcj - vci, Wi - Wj, h, dt);
        F = r.force;
        couple = r.couple;
        Loader::storeRows(r.history.spring.x, r.history.spring.y, r.history.spring.z, lane(Real(0)), springAt);
        if (rollingHistory)
          Loader::storeRows(r.history.rollingSpring.x, r.history.rollingSpring.y, r.history.rollingSpring.z, lane(Real(0)), rollingSpringAt);
      } else {
        F = L::contactForce(law, damping, normal, overlap, vcj - vci);
      }
      const lane pairRatio = overlap / Lanes::min(ri, rj);
      lane3 torque = L::cross(c - Xi, F);
      const lane3 Fj = F * lane(Real(-1));
      lane3 torqueJ = L::cross(c - Xj, Fj);
      if (rolling) {
        torque = torque + couple;
        torqueJ = torqueJ + couple * lane(Real(-1));
      }
      Loader::rows(F.x, F.y, F.z, pairRatio, ownForce);
      Loader::rows(torque.x, torque.y, torque.z, pileJ, ownTorque);
      Loader::rows(Fj.x, Fj.y, Fj.z, pairRatio, partnerForce);
      Loader::rows(torqueJ.x, torqueJ.y, torqueJ.z, pileI, partnerTorque);
      const auto sumLane = [&](int l) {
        const int owner = ownerOf[l];
        const bool fresh = owner != current;
        current = owner;
        // (the pile flags are 0 or 1, so the larger of two is their or)
        typename Rows::row forceRow, torqueRow, takenForce, takenTorque;
        // A lane of the same owner takes nothing up, and reads a row of
        // zeros instead of the sums the lane before it has just stored: a
        // load from there waited for that store, every lane (the select
        // needs both operands), which chained the lanes.
        // (The address is chosen by arithmetic, hidden from the optimiser:
        // GCC had turned the choice back into a branch, zeroing the rows
        // when the owner continues, and that branch is as random as the
        // owner's run of pairs.)
        const ContactSums<Real>* const taken = chooseWithoutBranch<const ContactSums<Real>>(fresh, &sums[owner], &kNothingTaken<Real>);
        Rows::load(takenForce, &taken->force.x);
        Rows::load(takenTorque, &taken->torque.x);
        Rows::select(sumForce, fresh, takenForce);
        Rows::select(sumTorque, fresh, takenTorque);
        Rows::load(forceRow, ownForce[l]);
        Rows::load(torqueRow, ownTorque[l]);
        Rows::add(sumForce, forceRow);
        Rows::add(sumTorque, torqueRow);
        Rows::store(&sums[owner].force.x, sumForce);
        Rows::store(&sums[owner].torque.x, sumTorque);
        const int partner = partnerOf[l];
        Rows::load(forceRow, partnerForce[l]);
        Rows::load(torqueRow, partnerTorque[l]);
        if (partner < ownerEnd) {
          typename Rows::row partnerSumForce, partnerSumTorque;
          Rows::load(partnerSumForce, &sums[partner].force.x);
          Rows::load(partnerSumTorque, &sums[partner].torque.x);
          Rows::add(partnerSumForce, forceRow);
          Rows::add(partnerSumTorque, torqueRow);
          Rows::store(&sums[partner].force.x, partnerSumForce);
          Rows::store(&sums[partner].torque.x, partnerSumTorque);
        } else {
          Rows::store(&spillRows[spills].force.x, forceRow);
          Rows::store(&spillRows[spills].torque.x, torqueRow);
          spillTarget[spills++] = partner;
        }
      };
      if (count == W) {
#pragma GCC unroll 8
        for (int l = 0; l < W; ++l) sumLane(l);
      } else {
        for (int l = 0; l < count; ++l) sumLane(l);
      }
      contacts += 2 * count;
    }
  }
  chunk.spills = spills;
  chunk.contacts = contacts;
}

}  // namespace sp::simd
