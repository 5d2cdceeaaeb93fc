#pragma once
// Host-side conversion of resolved parameters into the structs the kernels
// of solver/shared/contact_law.glsl read, for any precision. One copy, used
// by the CPU backend, the GPU backend and the tests.
#include <cmath>
#include <cstddef>

#include "solver/contact_law.h"
#include "solver/contact_model.h"
#include "solver/scene.h"

namespace sp {

/// Grains are renumbered along the grid every this many integration steps
/// (both backends), so partners' data are near in memory and both backends
/// sum each sphere's partners in the same order.
constexpr int kReorderInterval = 200;

/// Entries of the spatial hash's bucket table for n spheres (both backends):
/// a power of two, at least 64 and at least 4 n, so that few cells share a
/// bucket.
constexpr std::size_t bucketTableEntries(std::size_t n) {
  std::size_t table = 64;
  while (table < 4 * n) table <<= 1;
  return table;
}

template <class Real>
typename Law<Real>::PairLaw convertLaw(const PairLawD& d) {
  typename Law<Real>::PairLaw l;
  l.elasticStiffness = Real(d.elasticStiffness);
  l.elasticExponent = Real(d.elasticExponent);
  l.dampingCoefficient = Real(d.dampingCoefficient);
  l.dampingExponent = Real(d.dampingExponent);
  l.dampingMassExponent = Real(d.dampingMassExponent);
  l.referenceReducedMass = Real(d.referenceReducedMass);
  l.friction = Real(d.friction);
  l.tangentialViscosity = Real(d.tangentialViscosity);
  l.clampAttraction = d.clampAttraction;
  l.tangentialModel = d.tangentialModel;
  l.tangentialStiffness = Real(d.tangentialStiffness);
  l.tangentialDampingRatio = Real(d.tangentialDampingRatio);
  l.rollingModel = d.rollingModel;
  l.rollingFriction = Real(d.rollingFriction);
  l.effectiveRadius = Real(d.effectiveRadius);
  l.rollingStiffnessFactor = Real(d.rollingStiffnessFactor);
  l.rollingDampingRatio = Real(d.rollingDampingRatio);
  l.rollingInertia = Real(d.rollingInertia);
  l.rollingRegularisation = Real(d.rollingRegularisation);
  return l;
}

/// The funnel wall's centre line: the inner surface line moved outwards
/// (along its outward normal in the meridional plane) by half the wall
/// thickness, so the wall is that line thickened by halfThickness.
template <class Real>
typename Law<Real>::FunnelShape funnelShapeFor(const Funnel& f) {
  typename Law<Real>::FunnelShape s{};
  const double h = 0.5 * f.wallThicknessM;
  const double dr = f.topRadiusM - f.outletRadiusM, dz = f.coneHeightM;
  const double len = std::hypot(dr, dz);
  const double nr = dz / len, nz = -dr / len;
  s.centreX = Real(f.centreXM);
  s.centreY = Real(f.centreYM);
  s.lowerR = Real(f.outletRadiusM + nr * h);
  s.lowerZ = Real(f.outletHeightM + nz * h);
  s.upperR = Real(f.topRadiusM + nr * h);
  s.upperZ = Real(f.outletHeightM + f.coneHeightM + nz * h);
  s.topZ = f.cylinderHeightM > 0 ? Real(f.outletHeightM + f.coneHeightM + f.cylinderHeightM) : s.upperZ;
  if (f.cylinderHeightM > 0) s.upperR = Real(f.topRadiusM + h);
  s.halfThickness = Real(h);
  s.enabled = f.enabled ? 1 : 0;
  return s;
}

/// scene.plate as the contact law's PlateShape (meaningful when bounded).
template <class Real>
typename Law<Real>::PlateShape plateShapeFor(const Plate& p) {
  typename Law<Real>::PlateShape s{};
  s.centreX = Real(p.centreXM);
  s.centreY = Real(p.centreYM);
  s.radius = Real(p.radiusM);
  return s;
}

}  // namespace sp
