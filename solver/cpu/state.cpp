// The per-grain and per-sphere arrays: loading grains, appending one, sizing
// the per-sphere arrays, the awake lists, renumbering (permuteGrains).
#include "solver/cpu/kernels.h"

namespace sp::cpu {

template <class Real>
auto CpuSolver<Real>::load(const std::vector<GrainInit>& grains) -> void {
  for (const GrainInit& g : grains) appendGrain(g);
  resizeSphereArrays();
}

// Appends one grain (and its spheres) at the end of the arrays, under a
// fresh id; the caller re-sizes the per-sphere arrays afterwards.
template <class Real>
auto CpuSolver<Real>::appendGrain(const GrainInit& g) -> void {
  const int gi = int(pos_.size());
  escapeKnown_ = false;
  {
    pos_.push_back(real3(g.positionM));
    vel_.push_back(real3(g.velocityMps));
    quat_.push_back(real4(normalize(g.orientation)));
    const Vec3d& I = g.clump.principalInertiaKgM2;
    const real3 invI(Real(1.0 / I.x), Real(1.0 / I.y), Real(1.0 / I.z));
    invInertia_.push_back(invI);
    // L = R I R^T omega
    const Vec4d q = normalize(g.orientation);
    const Vec3d wb = Law<double>::rotateVectorInverse(q, g.angularVelocityRadps);
    angMom_.push_back(real3(Law<double>::rotateVector(q, Vec3d(wb.x * I.x, wb.y * I.y, wb.z * I.z))));
    omega_.push_back(real3(g.angularVelocityRadps));
    mass_.push_back(Real(g.clump.massKg));
    // Gravity is the whole force on a grain that touches nothing (what
    // velocity-verlet's first half-kick uses before its first force pass).
    force_.push_back(gravity_ * Real(g.clump.massKg));
    torque_.push_back(real3(Real(0)));
    layer_.push_back(g.layer);
    region_.push_back(g.region);
    id_.push_back(nextId_++);
    firstSphere_.push_back(int(bodyOffset_.size()));
    sphereCountOf_.push_back(int(g.clump.childOffsetsM.size()));
    double reach = 0;
    for (const Vec3d& o : g.clump.childOffsetsM) reach = std::max(reach, length(o) + g.clump.sphereRadiusM);
    boundingRadius_.push_back(Real(reach));
    asleep_.push_back(0);
    stillTime_.push_back(Real(0));
    for (const Vec3d& o : g.clump.childOffsetsM) {
      bodyOffset_.push_back(real3(o));
      radius_.push_back(Real(g.clump.sphereRadiusM));
      sphereGrain_.push_back(gi);
    }
  }
}

template <class Real>
auto CpuSolver<Real>::resizeSphereArrays() -> void {
  const size_t n = bodyOffset_.size();
  sleepersCurrent_ = false;
  activeOwnersDirty_ = true;
  spherePos_.assign(n, real3(Real(0)));
  lever_.assign(n, real3(Real(0)));
  sphereSums_.assign(n, ContactSums{});
  sphereKey_.assign(n, 0);
  sphereBucket_.assign(n, 0);
  sorted_.assign(n, 0);
  sortedPos_.assign(n, real4(Real(0)));
  sortedGrain_.assign(n, 0);
  sortedKey_.assign(n, 0);
  const size_t table = bucketTableEntries(n);
  bucketStart_.assign(table + 1, 0);
  tableMask_ = unsigned(table - 1);
  touchedPile_.assign(pos_.size(), 0);
  wake_.assign(pos_.size(), 0);
  wallCheckPos_.assign(n, real3(Real(0)));
  wallGap_.assign(n, Real(-1));  // unknown: test at once
  listStart_.clear();             // sphere indices changed: lists are rebuilt
  if (pairPath_ && wallSpring_.size() != size_t(kWallParts) * n) {
    wallHeld_.clear();
    wallSpring_.assign(size_t(kWallParts) * n, real3(Real(0)));
    wallRolling_.assign(size_t(kWallParts) * n, real3(Real(0)));
  }
  rebuildAwakeList();
}

// The spheres and grains the force loop and the integrator walk: all of
// them unless some sleep.
template <class Real>
auto CpuSolver<Real>::rebuildAwakeList() -> void {
  activeOwnersDirty_ = true;
  awakeSpheres_.clear();
  awakeGrains_.clear();
  for (int g = 0; g < int(pos_.size()); ++g) {
    if (asleep_[g]) continue;
    awakeGrains_.push_back(g);
    for (int s = firstSphere_[g], e = firstSphere_[g] + sphereCountOf_[g]; s < e; ++s) awakeSpheres_.push_back(s);
  }
  awakeGrainCount_ = int(awakeGrains_.size());
}

// Rebuilds the grain and sphere arrays in the order given (a subset drops grains).
template <class Real>
auto CpuSolver<Real>::permuteGrains(const std::vector<int>& order) -> void {
  const bool parkedAlready = carriedPending_;
  sleepersCurrent_ = false;  // the sphere records move with their grains
  activeOwnersDirty_ = true;
  harvestHistory();  // while the lists still match the old numbering
  // Where each new sphere's parked record is (restoreFromParked):
  // through the mapping of an earlier renumbering since the parking, or
  // straight when the lists were parked just now.
  if (carriedPending_ && !carriedReady_ && (!parkedAlready || parkedSphereOfValid_)) {
    std::vector<int> parkedOf;
    const int mapped = int(parkedSphereOf_.size());
    for (int g : order)
      for (int k = 0; k < sphereCountOf_[size_t(g)]; ++k) {
        const int old = firstSphere_[size_t(g)] + k;
        parkedOf.push_back(!parkedAlready ? old : old < mapped ? parkedSphereOf_[size_t(old)] : -1);
      }
    parkedSphereOf_.swap(parkedOf);
    parkedSphereOfValid_ = true;
  } else {
    parkedSphereOf_.clear();
    parkedSphereOfValid_ = false;
  }
  const auto gather = [&](auto& v) {
    std::remove_reference_t<decltype(v)> out;
    out.reserve(order.size());
    for (int g : order) out.push_back(v[g]);
    v.swap(out);
  };
  std::vector<real3> offsets;
  std::vector<Real> radii;
  std::vector<int> owner, first, count;
  std::vector<real3> wallSpring, wallRolling;
  for (size_t w = 0; w < order.size(); ++w) {
    const int g = order[w];
    first.push_back(int(offsets.size()));
    count.push_back(sphereCountOf_[g]);
    for (int k = 0; k < sphereCountOf_[g]; ++k) {
      const int s = firstSphere_[g] + k;
      offsets.push_back(bodyOffset_[s]);
      radii.push_back(radius_[s]);
      owner.push_back(int(w));
      if (pairPath_)
        for (int part = 0; part < kWallParts; ++part) {
          wallSpring.push_back(wallSpring_[size_t(s) * kWallParts + size_t(part)]);
          wallRolling.push_back(wallRolling_[size_t(s) * kWallParts + size_t(part)]);
        }
    }
  }
  wallSpring_.swap(wallSpring);
  wallRolling_.swap(wallRolling);
  wallHeld_.clear();
  forEachGrainField(*this, [&gather](auto& v, auto) { gather(v); });
  firstSphere_.swap(first);
  sphereCountOf_.swap(count);
  bodyOffset_.swap(offsets);
  radius_.swap(radii);
  sphereGrain_.swap(owner);
  resizeSphereArrays();
}

#define SANDPILE_CPU_INSTANTIATE(Real) \
  template auto CpuSolver<Real>::load(const std::vector<GrainInit>& grains) -> void; \
  template auto CpuSolver<Real>::appendGrain(const GrainInit& g) -> void; \
  template auto CpuSolver<Real>::resizeSphereArrays() -> void; \
  template auto CpuSolver<Real>::rebuildAwakeList() -> void; \
  template auto CpuSolver<Real>::permuteGrains(const std::vector<int>& order) -> void;
SANDPILE_CPU_FOR_EACH_REAL(SANDPILE_CPU_INSTANTIATE)
#undef SANDPILE_CPU_INSTANTIATE

}  // namespace sp::cpu
