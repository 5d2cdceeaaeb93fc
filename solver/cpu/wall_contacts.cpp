// Stage: everything that acts on each sphere besides the listed pairs: other
// grains' spheres without lists, the floor, the funnel and the gate.
#include "solver/cpu/kernels.h"

namespace sp::cpu {

// Stage: everything that acts on each sphere: other grains' spheres, then
// floor, funnel and gate. Writes only sphere s's own slots.
template <class Real>
auto CpuSolver<Real>::sphereContacts() -> void {
  // With wall culling and lists, only the spheres near a wall (the rest
  // have their pair sums as they stand, and skip the funnel's test).
  const bool candidatesOnly = wallCandidatesValid_ && wallCandidatesApply();
  const std::vector<int>& visit = candidatesOnly ? wallCandidates_ : awakeSpheres_;
  const int n = int(visit.size());
  const bool sleeping = scene_.savings.sleep;
  const bool culling = scene_.savings.wallCulling && funnel_.enabled;
  const bool pairPath = pairPath_, rollingHistory = rollingHistory_;
  if (pairPath && wallHeld_.size() != spherePos_.size()) wallHeld_.assign(spherePos_.size(), std::uint8_t((1u << kWallParts) - 1));
  const Real dt = dt_;
  const Real wake2 = wakeSpeed_ * wakeSpeed_;
  long contacts = 0, skipped = candidatesOnly && funnel_.enabled ? long(awakeSpheres_.size() - visit.size()) : 0;
  const PairLaw lawGG = laws_[kGrainGrain], lawGW = laws_[kGrainFunnel], lawGF = laws_[kGrainFloor];
  const bool gateClosed = !gateOpen_;
  const Real gateZ = Real(scene_.funnel.outletHeightM);
  const Real gateR = Real(scene_.funnel.outletRadiusM + scene_.funnel.wallThicknessM);
  // (static, for the cache: see pairForcesBatched)
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(+ : contacts, skipped)
  for (int a = 0; a < n; ++a) {
    const int s = visit[a];
    // The wall springs of a sphere a few ahead that touches a wall: they
    // are read once a step and scattered over the sphere array, so without
    // this each wall contact waited on a miss.
    if (pairPath && a + kWallPrefetchSpheres < n) {
      const int ahead = visit[a + kWallPrefetchSpheres];
      const unsigned aheadHeld = wallHeld_[size_t(ahead)];
      if (aheadHeld) __builtin_prefetch(&wallSpring_[size_t(ahead) * kWallParts + size_t(std::countr_zero(aheadHeld))]);
    }
    const int gi = sphereGrain_[s];
    const real3 xi = spherePos_[s];
    const Real ri = radius_[s];
    real3 f(Real(0)), t(Real(0));
    int pile = 0;
    Real ratio = 0;
    long localContacts = 0;
    if (useLists_) {
      // Pair forces, both sides, summed by pairForces (its contacts are
      // counted there).
      const ContactSums& sums = sphereSums_[s];
      f = sums.force;
      ratio = sums.overlapRatio;
      t = sums.torque;
      pile = sums.touchesPile != Real(0) ? 1 : 0;
    } else {
      const real3 Xi = pos_[gi], Vi = vel_[gi], Wi = omega_[gi];
      const Real mi = mass_[gi];
      // One partner sphere sj (of grain gj, centre and radius pj): the
      // grain-grain law, and the wake test of a sleeping partner.
      const auto partner = [&](const real4& pj, int gj, int sj) {
        const real3 d(pj.x - xi.x, pj.y - xi.y, pj.z - xi.z);
        const Real reach = ri + pj.w;
        const Real dist2 = dot(d, d);
        if (sleeping && asleep_[gj]) wakeTest(s, sj, false, reach + wakeMargin_, dist2, wake2);  // this sphere is awake
        if (dist2 >= reach * reach) return;
        const Real dist = std::sqrt(dist2);
        // Coincident centres: any normal will do, as long as i and j
        // use opposite ones (ordered by sphere index).
        const real3 normal = dist > Real(0) ? d / dist : real3(Real(0), Real(0), s < sj ? Real(1) : Real(-1));
        const Real overlap = reach - dist;
        const real3 c = L::contactPoint(xi, ri, normal, overlap);
        const real3 vci = L::pointVelocity(Vi, Wi, Xi, c);
        const real3 vcj = L::pointVelocity(vel_[gj], omega_[gj], pos_[gj], c);
        const Real mj = mass_[gj];
        const Real damping = L::dampingFor(lawGG, mi * mj / (mi + mj));
        const real3 F = L::contactForce(lawGG, damping, normal, overlap, vcj - vci);
        f += F;
        t += cross(c - Xi, F);
        pile |= region_[gj] == kRegionPile ? 1 : 0;
        ratio = std::max(ratio, overlap / std::min(ri, pj.w));
        ++localContacts;
      };
      forEachGridNeighbour(xi, [&](unsigned k) {
        const int gj = sortedGrain_[k];
        if (gj != gi) partner(sortedPos_[k], gj, int(sorted_[k]));
      });
    }
    contacts += localContacts;
    std::uint8_t held = pairPath ? wallHeld_[size_t(s)] : std::uint8_t(0);
    // Most spheres of a pile are away from every wall and have nothing of
    // a wall to forget: their sums are pairForces' as they stand, and
    // their grain's pose and velocities are not read (the wall tests
    // below, the same ones, would find nothing to do). The floor by its
    // overlap (the infinite floor's: a plate's rim overlap is never
    // larger); the funnel only where culling shows it out of reach; the
    // gate only open.
    if (useLists_ && !gateClosed && !(held & ((1u << kWallFloor) | (1u << kWallGate))) && !(L::floorContact(xi, ri).overlap > Real(0))) {
      bool funnelOutOfReach = !funnel_.enabled;
      if (culling && wallGap_[s] > Real(0)) {
        const real3 moved = xi - wallCheckPos_[s];
        funnelOutOfReach = dot(moved, moved) < wallGap_[s] * wallGap_[s];
      }
      if (funnelOutOfReach) {
        if (funnel_.enabled) ++skipped;
        continue;
      }
    }
    // The grain's pose and velocities: with lists, from the sphere's packed
    // record (the same values, copied by updateSpheres this step), one
    // line in sphere order instead of four arrays by grain.
    real3 Xi, Vi, Wi;
    Real mi;
    if (useLists_) {
      const SphereState& st = sphereState_[size_t(s)];
      Xi = real3(st.centre.x, st.centre.y, st.centre.z);
      Vi = real3(st.velocity.x, st.velocity.y, st.velocity.z);
      Wi = real3(st.spin.x, st.spin.y, st.spin.z);
      mi = st.velocity.w;
    } else {
      Xi = pos_[gi];
      Vi = vel_[gi];
      Wi = omega_[gi];
      mi = mass_[gi];
    }
    // Walls (static, so the partner's velocity is zero).
    const auto forgetWall = [&](int part) { this->forgetWall(s, part, held, rollingHistory); };
    // A wall contact (apart from the test, which `wall` below makes
    // inline: nine in ten of the three tests per sphere find no contact).
    const auto wallContact = [&](const typename L::WallHit& hit, const PairLaw& law, int kind, int part) {
      const size_t slot = size_t(s) * kWallParts + size_t(part);
      const real3 normal = -hit.normal;  // sphere -> wall
      // (dampingFor calls pow for a grain's mass against the law's reference)
      const Real damping = uniformMass_ ? uniformWallDamping_[kind] : L::dampingFor(law, mi);
      const real3 c = L::contactPoint(xi, ri, normal, hit.overlap);
      const real3 vci = L::pointVelocity(Vi, Wi, Xi, c);
      real3 F;
      if (pairPath) {
        typename L::ContactHistory h;
        h.spring = wallSpring_[slot];
        // Without an epsd law every rolling spring stays +0: not read, not written.
        h.rollingSpring = rollingHistory ? wallRolling_[slot] : real3(Real(0));
        const typename L::ContactResult r = L::contactWithHistory(law, damping, normal, hit.overlap, -vci, Wi, h, dt);
        F = r.force;
        t += r.couple;
        wallSpring_[slot] = r.history.spring;
        if (rollingHistory) wallRolling_[slot] = r.history.rollingSpring;
        held = std::uint8_t(held | (1u << part));
      } else {
        F = L::contactForce(law, damping, normal, hit.overlap, -vci);
      }
      f += F;
      t += cross(c - Xi, F);
      ratio = std::max(ratio, hit.overlap / ri);
      ++contacts;
    };
    const auto wall = [&](const typename L::WallHit& hit, const PairLaw& law, int kind, int part) {
      if (!(hit.overlap > Real(0))) {
        forgetWall(part);
        return false;
      }
      wallContact(hit, law, kind, part);
      return true;
    };
    // The floor, or a bounded plate (whose test is the floor's over the disc).
    const typename L::WallHit floorHit = plateBounded_ ? L::plateContact(plate_, xi, ri) : L::floorContact(xi, ri);
    if (wall(floorHit, lawGF, kGrainFloor, kWallFloor)) pile = 1;
    if (culling) {
      // The funnel is fixed: a sphere that has moved less than the gap it
      // had when last tested cannot have reached it.
      const real3 moved = xi - wallCheckPos_[s];
      if (wallGap_[s] > Real(0) && dot(moved, moved) < wallGap_[s] * wallGap_[s]) {
        ++skipped;
      } else {
        const typename L::WallHit hit = L::funnelContact(funnel_, xi, ri);
        wall(hit, lawGW, kGrainFunnel, kWallFunnel);
        wallCheckPos_[s] = xi;
        wallGap_[s] = -hit.overlap * Real(0.999);  // a hair under the gap: rounding never lets a contact through
      }
    } else if (funnel_.enabled) {
      wall(L::funnelContact(funnel_, xi, ri), lawGW, kGrainFunnel, kWallFunnel);
    }
    if (gateClosed) {
      wall(L::gateContact(xi, ri, funnel_.centreX, funnel_.centreY, gateZ, gateR), lawGW, kGrainFunnel, kWallGate);
    } else {
      forgetWall(kWallGate);  // the gate has gone
    }
    if (pairPath) wallHeld_[size_t(s)] = held;
    sphereSums_[s] = ContactSums{f, ratio, t, pile ? Real(1) : Real(0)};
  }
  if (useLists_) contacts += pairContacts_;  // both sides of the pairs (their overlap ratios are in sphereSums_ already)
  contactSum_ += contacts;
  funnelSkipped_ += skipped;
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::sphereContacts() -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
