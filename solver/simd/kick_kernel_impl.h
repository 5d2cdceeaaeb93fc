#pragma once
// The batched kick (kick_kernel.h), written once for every instruction set:
// each pair_kernel_<isa>.cpp includes this and instantiates it for its
// xsimd architecture (built without FMA contraction, like the pair stage).
#include <xsimd/xsimd.hpp>

#include "solver/contact_law.h"
#include "solver/simd/kick_kernel.h"
#include "solver/simd/lanes.h"

namespace sp::simd {

template <class Real, class Arch>
int kickBatched(const KickArgs<Real>& a, int begin, int end) {
  using Lanes = BatchLanes<Real, Arch>;
  using L = Law<Real, Lanes>;
  using lane = typename L::lane;
  using lane3 = typename L::lane3;
  using lane4 = typename L::lane4;
  using mask = typename L::lmask;
  constexpr int W = Lanes::kWidth;
  // half a step: the kick's, and integrateOrientation's halfDt
  const Real dt = a.dt, h = Real(0.5) * a.dt;
  int scalar = 0;
  // Lanes from the grains' array entries (through an aligned buffer: the
  // arrays are of Vec3, 12 or 24 bytes apart) and back.
  const auto gather3 = [&](const Vec3<Real>* v, const int* g) {
    alignas(64) Real b[3][W];
    for (int l = 0; l < W; ++l) {
      b[0][l] = v[g[l]].x;
      b[1][l] = v[g[l]].y;
      b[2][l] = v[g[l]].z;
    }
    return lane3(lane::load_aligned(b[0]), lane::load_aligned(b[1]), lane::load_aligned(b[2]));
  };
  const auto scatter3 = [&](const lane3& x, Vec3<Real>* v, const int* g) {
    alignas(64) Real b[3][W];
    x.x.store_aligned(b[0]);
    x.y.store_aligned(b[1]);
    x.z.store_aligned(b[2]);
    for (int l = 0; l < W; ++l) v[g[l]] = Vec3<Real>(b[0][l], b[1][l], b[2][l]);
  };
  int k = begin;
  for (; k + W <= end; k += W) {
    const int* g = a.grains + k;
    alignas(64) Real massBuffer[W], q[4][W];
    for (int l = 0; l < W; ++l) {
      massBuffer[l] = a.mass[g[l]];
      const Vec4<Real>& o = a.orientation[g[l]];
      q[0][l] = o.x;
      q[1][l] = o.y;
      q[2][l] = o.z;
      q[3][l] = o.w;
    }
    const lane3 inverseInertia = gather3(a.inverseInertia, g);
    // (the scalar kick: vel += force * (h / mass), pos += vel * dt, L += torque * h)
    const lane3 force = gather3(a.force, g);
    const lane kickScale = lane(h) / lane::load_aligned(massBuffer);
    const lane3 velocity = gather3(a.velocity, g) + force * kickScale;
    const lane3 position = gather3(a.position, g) + velocity * lane(dt);
    const lane3 angularMomentum = gather3(a.angularMomentum, g) + gather3(a.torque, g) * lane(h);
    // angularVelocityFromMomentum for equal principal moments: L / I
    const mask isotropic = (inverseInertia.x == inverseInertia.y) && (inverseInertia.y == inverseInertia.z);
    const lane3 spin = angularMomentum * inverseInertia.x;
    // integrateOrientation's series path, then renormalise's near-unit one
    const lane x2 = L::dot(spin, spin) * lane(h * h);
    const lane4 previous(lane::load_aligned(q[0]), lane::load_aligned(q[1]), lane::load_aligned(q[2]), lane::load_aligned(q[3]));
    const lane4 turned = L::quaternionProduct(L::orientationIncrementSeries(spin, x2, h), previous);
    const lane norm2 = L::dot(turned, turned);
    const mask common = isotropic && (x2 > lane(Real(1e-24))) && (x2 < lane(Real(0.0025))) &&
                        (L::abs(norm2 - lane(Real(1))) < lane(Real(1e-6)));
    if (!xsimd::all(common)) {
      for (int l = 0; l < W; ++l) a.scalarKick(a.context, g[l]);
      scalar += W;
      continue;
    }
    const lane4 orientation = L::renormaliseNearUnit(turned, norm2);
    scatter3(velocity, a.velocity, g);
    scatter3(position, a.position, g);
    scatter3(angularMomentum, a.angularMomentum, g);
    orientation.x.store_aligned(q[0]);
    orientation.y.store_aligned(q[1]);
    orientation.z.store_aligned(q[2]);
    orientation.w.store_aligned(q[3]);
    for (int l = 0; l < W; ++l) a.orientation[g[l]] = Vec4<Real>(q[0][l], q[1][l], q[2][l], q[3][l]);
    // omega from the new orientation: L / I again for equal moments
    scatter3(angularMomentum * inverseInertia.x, a.angularVelocity, g);
  }
  for (; k < end; ++k, ++scalar) a.scalarKick(a.context, a.grains[k]);
  return scalar;
}

}  // namespace sp::simd
