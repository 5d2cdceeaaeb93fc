#pragma once
// The per-grain and per-sphere kernels of CpuSolver that several stages call
// once per grain or sphere in their loops (the fused passes, the integrators,
// the sphere update, the pair and wall stages, the domain test): defined in
// a header so that every stage inlines them, as when they were one file.
#include "solver/cpu/cpu_solver.h"

namespace sp::cpu {

// An open wall contact forgets its history: sphere s's slot of wall part
// `part`, if `held` (the sphere's wallHeld_ bits, updated) says it may be
// non-zero.
template <class Real>
auto CpuSolver<Real>::forgetWall(int s, int part, std::uint8_t& held, bool rollingHistory) -> void {
  if (!(held & (1u << part))) return;
  const size_t slot = size_t(s) * kWallParts + size_t(part);
  simd::forgetHistory(wallSpring_[slot]);
  if (rollingHistory) simd::forgetHistory(wallRolling_[slot]);
  held = std::uint8_t(held & ~(1u << part));
}

// ---- persistent contacts ----------------------------------------------------------
// A sphere's stable identity: grain id and child index.
template <class Real>
auto CpuSolver<Real>::sphereUid(int s) const -> std::uint32_t {
  const int g = sphereGrain_[s];
  return std::uint32_t(id_[g]) * 4u + std::uint32_t(s - firstSphere_[g]);
}

// The pair key orders the two identities, and the history is stored as
// seen from the lower one (sign -1 when the list owner is the higher).
template <class Real>
auto CpuSolver<Real>::pairKey(std::uint32_t a, std::uint32_t b) -> std::uint64_t {
  return a < b ? (std::uint64_t(a) << 32) | b : (std::uint64_t(b) << 32) | a;
}

// A sleeper (s or sj) is woken when the moving one of the pair comes
// within the wake margin of it (arriving, pushing or leaving).
template <class Real>
auto CpuSolver<Real>::wakeTest(int s, int sj, bool iAsleep, Real near, Real dist2, Real wake2) -> void {
  if (!(dist2 < near * near)) return;
  const int gi = sphereGrain_[s], gj = sphereGrain_[sj];
  const int mover = iAsleep ? gj : gi;
  const real3 at = iAsleep ? spherePos_[sj] : spherePos_[s];
  const real3 rel = vel_[mover] + cross(omega_[mover], at - pos_[mover]);
  if (dot(rel, rel) > wake2) {
#pragma omp atomic write
    wake_[iAsleep ? gi : gj] = std::uint8_t(1);
  }
}

template <class Real>
auto CpuSolver<Real>::sphereUpdate() -> SphereUpdate {
  const int n = int(spherePos_.size());
  SphereUpdate u;
  u.pack = useLists_;
  if (u.pack) sphereState_.resize(size_t(n));
  u.sleeping = scene_.savings.sleep;
  // listsStale's test, made as each sphere's new position is (one pass
  // over the spheres and one parallel stage fewer), where it applies.
  u.testStale = useLists_ && listStart_.size() == size_t(n) + 1 && listPos_.size() == size_t(n);
  u.limit2 = Real(0.25) * skin_ * skin_;
  return u;
}

// Sphere s's position and lever, and its packed record; true if it has
// moved more than half the skin since the lists were built.
template <class Real>
auto CpuSolver<Real>::updateSphere(const SphereUpdate& u, int s) -> bool {
  const int g = sphereGrain_[s];
  // A sphere at its grain's centre (a one-sphere grain: its offset is
  // +0, bit for bit) has the lever +0 whatever the orientation, which is
  // what the rotation computes for it (its terms are products of +0);
  // skipping the rotation gives the same bits (the drop of a sphere
  // pile's updateSpheres: ~0.07 ms a step of 40,000).
  static constexpr real3 kCentre{};
  lever_[s] = std::memcmp(&bodyOffset_[s], &kCentre, sizeof kCentre) == 0 ? kCentre : L::rotateVector(quat_[g], bodyOffset_[s]);
  spherePos_[s] = pos_[g] + lever_[s];
  bool stale = false;
  if (u.testStale) {
    const real3 d = spherePos_[s] - listPos_[s];
    stale = dot(d, d) > u.limit2;
  }
  if (!u.pack) return stale;
  SphereState& st = sphereState_[size_t(s)];
  st.position = real4(spherePos_[s], radius_[s]);
  st.velocity = real4(vel_[g], mass_[g]);
  st.spin = real4(omega_[g], u.sleeping && asleep_[g] ? Real(1) : Real(0));
  if (u.sleeping) sphereAsleep_[size_t(s)] = asleep_[g];
  st.centre = real4(pos_[g], region_[g] == kRegionPile ? Real(1) : Real(0));
  return stale;
}

template <class Real>
auto CpuSolver<Real>::cellCoord(Real x, Real o) const -> int {
  const Real c = std::floor((x - o) / cellSize_);
  return int(std::clamp(c, Real(-1e6), Real(1e6)));
}

// Grain g's force (gravity first, then its spheres' sums), torque and
// pile contact; returns its spheres' largest overlap ratio.
template <class Real>
auto CpuSolver<Real>::reduceGrain(int g) -> Real {
  real3 f = gravity_ * mass_[g], t(Real(0));
  int pile = 0;
  Real maxRatio = 0;
  for (int s = firstSphere_[g], e = firstSphere_[g] + sphereCountOf_[g]; s < e; ++s) {
    f += sphereSums_[s].force;
    t += sphereSums_[s].torque;
    pile |= sphereSums_[s].touchesPile != Real(0) ? 1 : 0;
    maxRatio = std::max(maxRatio, sphereSums_[s].overlapRatio);
  }
  force_[g] = f;
  torque_[g] = t;
  touchedPile_[g] = std::uint8_t(pile);
  return maxRatio;
}

template <class Real>
auto CpuSolver<Real>::kickGrain(int g) -> void {
  const Real h = Real(0.5) * dt_;
  vel_[g] += force_[g] * (h / mass_[g]);
  pos_[g] += vel_[g] * dt_;
  angMom_[g] += torque_[g] * h;
  const real3 w = L::angularVelocityFromMomentum(quat_[g], invInertia_[g], angMom_[g]);
  quat_[g] = L::integrateOrientation(quat_[g], w, dt_);
  omega_[g] = L::angularVelocityFromMomentum(quat_[g], invInertia_[g], angMom_[g]);
}

// velocity-verlet second half: the kick by the new forces.
template <class Real>
auto CpuSolver<Real>::closingKickGrain(int g) -> void {
  const Real h = Real(0.5) * dt_;
  const real3 a = force_[g] / mass_[g];
  vel_[g] += a * h;
  angMom_[g] += torque_[g] * h;
  omega_[g] = L::angularVelocityFromMomentum(quat_[g], invInertia_[g], angMom_[g]);
}

// One grain's (forward or symplectic) Euler step.
template <class Real>
auto CpuSolver<Real>::eulerGrain(int g, Integrator scheme, Real dt) -> void {
  const real3 a = force_[g] / mass_[g];
  if (scheme == Integrator::Euler) {
    // Forward Euler: positions move with the old velocities.
    pos_[g] += vel_[g] * dt;
    quat_[g] = L::integrateOrientation(quat_[g], omega_[g], dt);
    vel_[g] += a * dt;
    angMom_[g] += torque_[g] * dt;
  } else {
    // Symplectic Euler: kick, then drift with the new velocities.
    vel_[g] += a * dt;
    pos_[g] += vel_[g] * dt;
    angMom_[g] += torque_[g] * dt;
    const real3 w = L::angularVelocityFromMomentum(quat_[g], invInertia_[g], angMom_[g]);
    quat_[g] = L::integrateOrientation(quat_[g], w, dt);
  }
  omega_[g] = L::angularVelocityFromMomentum(quat_[g], invInertia_[g], angMom_[g]);
}

template <class Real>
auto CpuSolver<Real>::regionUpdate() const -> RegionUpdate {
  return {scene_.funnel.enabled && !scene_.hasExplicitGrains, Real(scene_.funnel.outletHeightM)};
}

template <class Real>
auto CpuSolver<Real>::updateRegion(const RegionUpdate& r, int g) -> void {
  if (region_[g] == kRegionPile) return;
  if (touchedPile_[g]) {
    region_[g] = kRegionPile;
    return;
  }
  if (region_[g] == kRegionFunnel && r.funnelScene && pos_[g].z < r.outletZ) region_[g] = kRegionStream;
}

template <class Real>
auto CpuSolver<Real>::nonFiniteBits(const real3& v) -> Bits {
  const Real zeroIfFinite[3] = {v.x - v.x, v.y - v.y, v.z - v.z};
  Bits bits[3];
  std::memcpy(bits, zeroIfFinite, sizeof bits);
  return bits[0] | bits[1] | bits[2];
}

// A centre outside [lo, hi] (a NaN is not: the watchdog names it).
template <class Real>
auto CpuSolver<Real>::outsideBox(const real3& p, const real3& lo, const real3& hi) -> bool {
  return p.x < lo.x || p.y < lo.y || p.z < lo.z || p.x > hi.x || p.y > hi.y || p.z > hi.z;
}

// The same test without a branch: 1 if outside.
template <class Real>
auto CpuSolver<Real>::outsideBoxBits(const real3& p, const real3& lo, const real3& hi) -> int {
  return int(p.x < lo.x) | int(p.y < lo.y) | int(p.z < lo.z) | int(p.x > hi.x) | int(p.y > hi.y) | int(p.z > hi.z);
}

}  // namespace sp::cpu
