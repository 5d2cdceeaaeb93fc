// Stages: the spheres' world positions and packed records (updateSpheres), and
// the grain-grain law once per listed pair, both sides at once (pairForces).
#include "solver/cpu/kernels.h"

namespace sp::cpu {

// A chunk's pairs are done: each chunk it feeds (itself included) has one
// thing less to wait for, and the thread that does the last one joins
// that chunk's spilled rows, chunk after chunk in chunk order (the
// acquire-release count makes every row it reads visible to it). So each
// sum takes its own chunk's pairs, then the earlier chunks' rows in chunk
// order, whatever thread does the join; and the joins run while other
// chunks are still running, on the thread that has just written the rows
// or the sums, instead of in a stage of their own after a barrier (on two
// threads the first one waited there for the second, and slept).
template <class Real>
auto CpuSolver<Real>::pairChunkDone(int c) -> void {
  const SpillJoinPlan& plan = spillJoins_;
  for (int q = plan.feedsStart[size_t(c)]; q < plan.feedsStart[size_t(c) + 1]; ++q) {
    const int t = plan.feeds[size_t(q)];
    if (joinPending_[size_t(t)].fetch_sub(1, std::memory_order_acq_rel) != 1) continue;
    const int lo = pairChunkStart_[size_t(t)], hi = pairChunkStart_[size_t(t) + 1];
    for (int f = plan.joinFromStart[size_t(t)]; f < plan.joinFromStart[size_t(t) + 1]; ++f)
      simd::joinSpills(pairChunks_[size_t(plan.joinFrom[size_t(f)])], sphereSums_.data(), lo, hi);
  }
}

// Stage (with Verlet lists): the grain-grain law once per listed pair,
// both sides at once (Newton's third law): each touching pair adds the
// owner's side (the lower-numbered sphere) and the partner's (-F, its
// torque about the partner's centre) into the two spheres' sums, in pair
// order, awake spheres only (a sleeper keeps its last forces for the
// frames). The owners go in chunks of equal cost (simd::PairChunk,
// choosePairChunks): a partner past its owner's chunk gets its side as a
// spilled row, joined once the chunks it waits for are done, in chunk
// order (pairChunkDone), so the sums do not depend on the thread count. The
// partners' kinematics come packed, one record per sphere
// (updateSpheres), so a partner costs one cache-line read. Pairs of two
// sleepers are skipped; a sleeper next to a moving sphere is woken.
template <class Real>
auto CpuSolver<Real>::pairForces() -> void {
  if (scene_.savings.sleep && activeOwnersDirty_) findActiveOwners();
  const int chunks = int(pairChunks_.size());
  for (int c = 0; c < chunks; ++c) {
    simd::PairChunk<Real>& chunk = pairChunks_[size_t(c)];
    chunk.ownerBegin = pairChunkStart_[size_t(c)];
    chunk.ownerEnd = pairChunkStart_[size_t(c) + 1];
    chunk.spillRows = spillRows_.data() + spillStart_[size_t(c)];
    chunk.spillTarget = spillTarget_.data() + spillStart_[size_t(c)];
  }
  // Each chunk waits for the chunks that spill into it and for itself
  // (pairChunkDone).
  for (int t = 0; t < chunks; ++t) joinPending_[size_t(t)].store(spillJoins_.waitsFor(t), std::memory_order_relaxed);
  // The batched stage computes the same thing (bit for bit) where it
  // applies: one damping coefficient, no sleepers (it has no wake test).
  timed(kStagePairStage, [&] {
    if (batchedPairApplies()) {
      pairForcesBatched();
    } else {
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 1)
      for (int c = 0; c < chunks; ++c) {
        pairChunkScalar(pairChunks_[size_t(c)]);
        pairChunkDone(c);
      }
    }
  });
  long contacts = 0;
  for (int c = 0; c < chunks; ++c) contacts += pairChunks_[size_t(c)].contacts;
  pairContacts_ = contacts;
}

template <class Real>
auto CpuSolver<Real>::findActiveOwners() -> void {
  activeOwners_.clear();
  const int n = int(listStart_.size()) - 1;
  for (int s = 0; s < n; ++s) {
    bool active = !sphereAsleep_[size_t(s)];
    for (unsigned k = listStart_[size_t(s)], e = listStart_[size_t(s) + 1]; !active && k < e; ++k)
      active = !sphereAsleep_[size_t(listPartner_[k])];
    if (active) activeOwners_.push_back(s);
  }
  activeOwnersDirty_ = false;
}

// The scalar loop over one chunk of owners (what the batched stage does,
// plus sleepers and a damping coefficient per pair).
template <class Real>
auto CpuSolver<Real>::pairChunkScalar(simd::PairChunk<Real>& chunk) -> void {
  const int ownerBegin = chunk.ownerBegin, ownerEnd = chunk.ownerEnd;
  const bool rolling = rolling_, pairPath = pairPath_;
  const Real wake2 = wakeSpeed_ * wakeSpeed_;
  const Real wakeMargin = wakeMargin_;
  const Real dt = dt_;
  const PairLaw lawGG = laws_[kGrainGrain];
  const bool uniformMass = uniformMass_;
  const Real uniformDamping = uniformDamping_;
  const SphereState* state = sphereState_.data();
  const unsigned* listStart = listStart_.data();
  const int* listPartner = listPartner_.data();
  const unsigned pairCount = unsigned(listPartner_.size());
  HistoryVector* pairSpring = pairSpring_.data();
  HistoryVector* pairRolling = pairRolling_.data();
  ContactSums* sums = sphereSums_.data();
  const std::uint8_t* sphereAsleep = scene_.savings.sleep ? sphereAsleep_.data() : nullptr;
  unsigned spills = 0;
  long contacts = 0;
  // While some grains sleep, only the active owners (findActiveOwners):
  // the others' pairs are all pairs of sleepers.
  const int* active = sphereAsleep ? activeOwners_.data() : nullptr;
  const int first = active ? int(std::lower_bound(activeOwners_.begin(), activeOwners_.end(), ownerBegin) - activeOwners_.begin())
                           : ownerBegin;
  const int last = active ? int(std::lower_bound(activeOwners_.begin(), activeOwners_.end(), ownerEnd) - activeOwners_.begin())
                          : ownerEnd;
  for (int a = first; a < last; ++a) {
    const int s = active ? active[a] : a;
    if (state[s].spin.w == Real(0)) sums[s] = ContactSums{};
  }
  for (int a = first; a < last; ++a) {
    const int s = active ? active[a] : a;
    const SphereState& si = state[s];
    const real3 xi(si.position.x, si.position.y, si.position.z);
    const Real ri = si.position.w;
    const real3 Xi(si.centre.x, si.centre.y, si.centre.z);
    const real3 Vi(si.velocity.x, si.velocity.y, si.velocity.z);
    const real3 Wi(si.spin.x, si.spin.y, si.spin.z);
    const Real mi = si.velocity.w;
    const bool iAsleep = si.spin.w != Real(0);
    const Real iPile = si.centre.w != Real(0) ? Real(1) : Real(0);
    for (unsigned k = listStart[s], e = listStart[s + 1]; k < e; ++k) {
      const int sj = listPartner[k];
      // A pair of sleepers is skipped on their bytes (sphereAsleep_), before
      // the partner's record is asked for: in a resting pile, most pairs.
      if (iAsleep && sphereAsleep[sj]) continue;  // a resting pair keeps its history
      // The partners' records are scattered: ask for the ones a few pairs
      // ahead now, so they are in cache when their turn comes (the loop
      // waited a quarter of its time on these loads).
      if (!iAsleep && k + kPrefetchPairs < pairCount) {
        const char* ahead = reinterpret_cast<const char*>(state + listPartner[k + kPrefetchPairs]);
        __builtin_prefetch(ahead);
        if constexpr (sizeof(SphereState) > 64) __builtin_prefetch(ahead + 64);
      }
      const SphereState& sjs = state[sj];
      const bool jAsleep = sjs.spin.w != Real(0);
      const real3 d(sjs.position.x - xi.x, sjs.position.y - xi.y, sjs.position.z - xi.z);
      const Real rj = sjs.position.w;
      const Real reach = ri + rj;
      const Real dist2 = dot(d, d);
      if (iAsleep != jAsleep) wakeTest(s, sj, iAsleep, reach + wakeMargin, dist2, wake2);
      if (dist2 >= reach * reach) {
        if (pairPath) {  // an open contact forgets its history
          simd::forgetHistory(pairSpring[k]);
          simd::forgetHistory(pairRolling[k]);
        }
        continue;
      }
      const Real dist = std::sqrt(dist2);
      const real3 normal = dist > Real(0) ? d / dist : real3(Real(0), Real(0), Real(1));  // s < sj
      const Real overlap = reach - dist;
      const real3 c = L::contactPoint(xi, ri, normal, overlap);
      const real3 Xj(sjs.centre.x, sjs.centre.y, sjs.centre.z);
      const real3 Wj(sjs.spin.x, sjs.spin.y, sjs.spin.z);
      const real3 vci = L::pointVelocity(Vi, Wi, Xi, c);
      const real3 vcj = L::pointVelocity(real3(sjs.velocity.x, sjs.velocity.y, sjs.velocity.z), Wj, Xj, c);
      const Real mj = sjs.velocity.w;
      const Real damping = uniformMass ? uniformDamping : L::dampingFor(lawGG, mi * mj / (mi + mj));
      real3 F, couple(Real(0));
      if (pairPath) {
        typename L::ContactHistory h;
        h.spring = pairSpring[k].v;
        h.rollingSpring = pairRolling[k].v;
        const typename L::ContactResult r = L::contactWithHistory(lawGG, damping, normal, overlap, vcj - vci, Wi - Wj, h, dt);
        F = r.force;
        couple = r.couple;
        pairSpring[k].v = r.history.spring;
        pairRolling[k].v = r.history.rollingSpring;
      } else {
        F = L::contactForce(lawGG, damping, normal, overlap, vcj - vci);
      }
      const Real pairRatio = overlap / std::min(ri, rj);
      // Each side's torque and rolling couple are added together before
      // they join the sphere's sum (the batched stage's order).
      if (!iAsleep) {
        const real3 torque = rolling ? cross(c - Xi, F) + couple : cross(c - Xi, F);
        simd::addSide(sums[s], ContactSums{F, pairRatio, torque, sjs.centre.w != Real(0) ? Real(1) : Real(0)});
        ++contacts;
      }
      if (!jAsleep) {
        const real3 Fj = F * Real(-1);
        const real3 torque = rolling ? cross(c - Xj, Fj) + couple * Real(-1) : cross(c - Xj, Fj);
        const ContactSums side{Fj, pairRatio, torque, iPile};
        if (sj < ownerEnd) {
          simd::addSide(sums[sj], side);
        } else {
          chunk.spillRows[spills] = side;
          chunk.spillTarget[spills++] = sj;
        }
        ++contacts;
      }
    }
  }
  chunk.spills = spills;
  chunk.contacts = contacts;
}

// (The batched stage addresses records and histories by int offsets in
// reals, 16 a sphere and 4 a listed pair: below 2^27 spheres and 2^29
// listed pairs, a hundred million spheres; beyond, the scalar loop.)
template <class Real>
auto CpuSolver<Real>::batchedPairApplies() const -> bool {
  return batchedPairStage_ && uniformMass_ && !scene_.savings.sleep && spherePos_.size() < (size_t(1) << 27) &&
         listPartner_.size() < (size_t(1) << 29);
}

template <class Real>
auto CpuSolver<Real>::pairForcesBatched() -> void {
  simd::PairStageArgs<Real> args;
  args.state = sphereState_.data();
  args.listStart = listStart_.data();
  args.listPartner = listPartner_.data();
  args.pairOwner = pairOwner_.data();
  args.pairSpring = pairSpring_.data();
  args.pairRolling = pairRolling_.data();
  args.pairHeld = pairHeld_.data();
  args.sums = sphereSums_.data();
  args.law = laws_[kGrainGrain];
  args.damping = uniformDamping_;
  args.dt = dt_;
  args.history = pairPath_;
  args.rolling = rolling_;
  args.rollingHistory = rollingHistory_;
  const simd::PairStage<Real> stage = batchedPairStage_;
  const int chunks = int(pairChunks_.size());
  // Static: each thread takes about the owners it takes in the per-sphere
  // passes around it (updateSpheres, sphereContacts; the chunks of equal
  // cost move the split a few % of the spheres), whose records and sums
  // are then still in its core's L2; handing chunks out as threads
  // came for them measured 7 % slower on two threads (dense pile), and
  // letting a thread done with its own chunks take the others' last
  // ones did not pay either.
  if (options_.stageTimes) pairThreadBusyS_.resize(size_t(threads_), 0.0);
#pragma omp parallel num_threads(threads_)
  {
    const double start = options_.stageTimes ? omp_get_wtime() : 0.0;
#pragma omp for schedule(static) nowait
    for (int c = 0; c < chunks; ++c) {
      stage(args, pairChunks_[size_t(c)]);
      pairChunkDone(c);
    }
    if (options_.stageTimes) pairThreadBusyS_[size_t(omp_get_thread_num())] += omp_get_wtime() - start;
  }
}

// Stage: world positions and levers of the child spheres from grain poses;
// with lists, also the packed record of the kinematics pairForces reads of
// both spheres of a pair (its grain's velocity, spin, centre and mass;
// sleep and pile flags), so that a partner is one cache-line read instead
// of seven scattered ones.
template <class Real>
auto CpuSolver<Real>::updateSpheres() -> void {
  const int n = int(spherePos_.size());
  const SphereUpdate update = sphereUpdate();
  if (update.sleeping) sphereAsleep_.resize(size_t(n));
  int stale = 0;
  if (update.sleeping && sleepersCurrent_) {
    // The sleepers' records are as they were: only the awake spheres move,
    // and those of the grains that have just fallen asleep, a last time.
    for (int g : fellAsleep_)
      for (int k = firstSphere_[g], e = firstSphere_[g] + sphereCountOf_[g]; k < e; ++k) stale |= updateSphere(update, k) ? 1 : 0;
    const int m = int(awakeSpheres_.size());
    const int* awake = awakeSpheres_.data();
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(| : stale)
    for (int a = 0; a < m; ++a) stale |= updateSphere(update, awake[a]) ? 1 : 0;
  } else {
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(| : stale)
    for (int s = 0; s < n; ++s) stale |= updateSphere(update, s) ? 1 : 0;
    sleepersCurrent_ = update.sleeping;
  }
  fellAsleep_.clear();
  movedHalfSkin_ = stale != 0;
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::pairChunkDone(int c) -> void; \
  template auto CpuSolver<Real>::pairForces() -> void; \
  template auto CpuSolver<Real>::findActiveOwners() -> void; \
  template auto CpuSolver<Real>::pairChunkScalar(simd::PairChunk<Real>& chunk) -> void; \
  template auto CpuSolver<Real>::batchedPairApplies() const -> bool; \
  template auto CpuSolver<Real>::pairForcesBatched() -> void; \
  template auto CpuSolver<Real>::updateSpheres() -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
