#pragma once
// Resting piles and columns for the long hard cases: build a pile,
// settle it, restart it with other contact parameters, and watch a resting
// phase sample by sample against stated bounds.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "scene_builders.h"
#include "solver/contact_law.h"

namespace sp::test {

inline double totalRotational(const EnergySample& e) { return e.rotationalJ[0] + e.rotationalJ[1] + e.rotationalJ[2]; }

/// Potential + translational + rotational kinetic energy (no elastic part).
inline double mechanicalEnergy(const EnergySample& e) { return e.potentialJ + e.kineticJ + totalRotational(e); }

inline bool finiteSnapshot(const Snapshot& s) {
  const auto ok = [](const Vec3d& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); };
  for (const auto* arr : {&s.grainPositionM, &s.grainVelocityMps, &s.grainAngularVelocityRadps, &s.sphereForceN})
    for (const Vec3d& v : *arr)
      if (!ok(v)) return false;
  return true;
}

/// Grain centres keyed by grain id (the solver reorders grains along its grid).
inline std::map<int, Vec3d> centresById(const Snapshot& s) {
  std::map<int, Vec3d> m;
  for (size_t i = 0; i < s.grainId.size(); ++i) m[s.grainId[i]] = s.grainPositionM[i];
  return m;
}

/// Largest displacement of a grain centre between two snapshots of the same grains.
inline double maxDisplacement(const Snapshot& a, const Snapshot& b) {
  const std::map<int, Vec3d> pa = centresById(a), pb = centresById(b);
  double worst = 0;
  for (const auto& [id, p] : pa) {
    const auto it = pb.find(id);
    if (it == pb.end()) return INFINITY;
    worst = std::max(worst, length(it->second - p));
  }
  return worst;
}

/// The default sand (E = 1 MPa, tetrahedral clumps of 250 um spheres, the
/// default pair properties) on the floor, no funnel, Δt = 10 us: the default
/// scene's parameters, as explicit grains.
inline Scene floorPileScene(double restitution, DampingSource damping) {
  Scene s;
  s.name = "resting-pile";
  s.hasExplicitGrains = true;
  s.funnel.enabled = false;
  s.fill.layers.clear();
  s.contact.damping = damping;
  s.grainGrain.restitutionCoefficient = restitution;
  s.grainFloor.restitutionCoefficient = restitution;
  s.grainFunnel.restitutionCoefficient = restitution;
  s.integration.timeStepS = 10e-6;
  s.integration.policy = TimeStepPolicy::Warn;
  s.domain.minM = {-0.02, -0.02, -0.005};
  s.domain.maxM = {0.02, 0.02, 0.02};
  return s;
}

/// n tetrahedral grains on a loose square lattice (pitch 0.6 mm, `side` per
/// row) just above the floor, random orientations from the scene seed.
inline void dropLattice(Scene& s, int n, int side) {
  std::mt19937_64 rng(s.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double pitch = 0.6e-3;
  for (int i = 0; i < n; ++i) {
    const int ix = i % side, iy = (i / side) % side, iz = i / (side * side);
    ExplicitGrain g = sphereAt({(ix - 0.5 * (side - 1)) * pitch, (iy - 0.5 * (side - 1)) * pitch, 0.35e-3 + iz * pitch});
    g.shape = GrainShapeKind::Tetrahedron;
    const Vec4d q{u(rng), u(rng), u(rng), u(rng)};
    g.orientation = normalize(q);
    s.grains.push_back(g);
  }
}

/// The scene's explicit grains replaced by the state of a snapshot of it, so
/// that a settled pile restarts with other contact parameters. Grains keep
/// their order (by id) and so the clumps drawn from the seed; the explicit
/// orientation is the nominal frame, hence the principal frame put back.
inline Scene restartFrom(Scene s, const Built& settled) {
  const Snapshot snap = settled.backend->snapshot();
  std::vector<ExplicitGrain> grains(s.grains.size());
  for (size_t k = 0; k < snap.grainId.size(); ++k) {
    const int id = snap.grainId[k];
    ExplicitGrain& g = grains[size_t(id)];
    g = s.grains[size_t(id)];
    g.positionM = snap.grainPositionM[k];
    g.velocityMps = snap.grainVelocityMps[k];
    g.angularVelocityRadps = snap.grainAngularVelocityRadps[k];
    g.orientation = normalize(Law<double>::quaternionProduct(snap.grainOrientation[k], settled.grains[size_t(id)].clump.principalFrame));
  }
  s.grains = grains;
  return s;
}

/// Sum of the sphere centres' heights: the same for two snapshots of one
/// state whatever the sphere order.
inline double sphereHeightSum(const Snapshot& s) {
  double z = 0;
  for (const Vec3d& p : s.spherePositionM) z += p.z;
  return z;
}

/// Kinetic energy (translational + rotational) of a sample.
inline double kineticTotal(const EnergySample& e) { return e.kineticJ + totalRotational(e); }

/// Steps in chunks of 1000 until the kinetic energy is below `belowJ` or
/// `maxSteps` steps have run; returns the last kinetic energy.
inline double settle(Backend& b, double belowJ, std::int64_t maxSteps) {
  double kin = INFINITY;
  while (b.stepCount() < maxSteps && kin > belowJ && !b.diagnostic().failed) {
    b.step(1000);
    kin = kineticTotal(b.sample());
  }
  return kin;
}

/// What a resting phase showed.
struct RestingRecord {
  double startMechanicalJ = 0;
  double maxRiseJ = -INFINITY;       // max over samples of E_mech(t) - E_mech(start)
  double maxKineticJ = 0;            // translational + rotational, max over samples
  double kineticLastTenthJ = 0;      // max over the last tenth of the phase
  double maxOverlapRatio = 0;
  double maxDisplacementM = 0;       // grain centres, start to end of the phase
  double wallS = 0;
  std::int64_t steps = 0;
  bool finite = true;
  Diagnostic diagnostic;
};

/// Runs `steps` steps in chunks of `chunk`, sampling after each chunk.
inline RestingRecord watchResting(Backend& b, std::int64_t steps, std::int64_t chunk) {
  RestingRecord r;
  const Snapshot first = b.snapshot();
  r.startMechanicalJ = mechanicalEnergy(b.sample());
  const auto start = std::chrono::steady_clock::now();
  const std::int64_t chunks = steps / chunk;
  for (std::int64_t c = 0; c < chunks; ++c) {
    b.step(chunk);
    r.steps += chunk;
    const EnergySample e = b.sample();
    const double kin = kineticTotal(e);
    if (!std::isfinite(mechanicalEnergy(e))) r.finite = false;
    r.maxRiseJ = std::max(r.maxRiseJ, mechanicalEnergy(e) - r.startMechanicalJ);
    r.maxKineticJ = std::max(r.maxKineticJ, kin);
    if (c >= chunks - chunks / 10) r.kineticLastTenthJ = std::max(r.kineticLastTenthJ, kin);
    r.maxOverlapRatio = std::max(r.maxOverlapRatio, e.maxOverlapRatio);
    if (b.diagnostic().failed || !r.finite) break;
  }
  r.wallS = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const Snapshot last = b.snapshot();
  r.finite = r.finite && finiteSnapshot(last);
  r.maxDisplacementM = maxDisplacement(first, last);
  r.diagnostic = b.diagnostic();
  return r;
}

inline void printRecord(const char* what, const RestingRecord& r, double energyScaleJ) {
  std::printf("[ resting ] %s: %lld steps in %.1f s wall; E_mech rise max %.3g J (%.3g of the scale %.3g J), "
              "kinetic max %.3g J, last tenth %.3g J, overlap/R max %.3g, centre displacement max %.3g m\n",
              what, static_cast<long long>(r.steps), r.wallS, r.maxRiseJ, r.maxRiseJ / energyScaleJ, energyScaleJ, r.maxKineticJ,
              r.kineticLastTenthJ, r.maxOverlapRatio, r.maxDisplacementM);
}

inline constexpr double kSphereDiameterM = 250e-6;
inline constexpr double kGravity = 9.81;
/// The paper's friction law has no tangential spring: a contact holding a
/// tangential load F slides at F / k_t. At the default k_t = 1e-3 N s/m one
/// grain's weight (8.5e-7 N) is 0.85 mm/s, so a column whose walls carry part
/// of its weight creeps. Resting-phase displacements are bounded by this speed.
inline constexpr double kCreepBoundMps = 3e-3;

// Energy to lift every grain by one sphere diameter: the scale the energy
// bounds are stated in.
inline double liftScaleJ(const Built& b) {
  double m = 0;
  for (const GrainInit& g : b.grains) m += g.clump.massKg;
  return m * kGravity * kSphereDiameterM;
}

// Kinetic energy of the grains moving, all of them, at `speed`.
inline double kineticAtSpeedJ(const Built& b, double speed) {
  double m = 0;
  for (const GrainInit& g : b.grains) m += g.clump.massKg;
  return 0.5 * m * speed * speed;
}

// ---- columns in the closed funnel ------------------------------------------

/// n tetrahedral grains filled into the default funnel (outlet radius 2.5 mm,
/// half-angle 30.6 deg, the default sand) under a gate that never opens.
inline Scene closedFunnelColumn(int n) {
  Scene s;
  s.name = "closed-column";
  s.fill.layers = {Layer{"a", {0.8, 0.7, 0.4}, n}};
  s.fill.gateOpenTimeS = 1e9;  // far beyond any test's duration
  s.integration.policy = TimeStepPolicy::Warn;
  return s;
}

struct ColumnRun {
  double settlePeakKineticJ = 0, settleEndKineticJ = 0, settleWallS = 0;
  RestingRecord rest;
  double scaleJ = 0;
  Built built;
};

/// Fills the column, lets it collapse and settle for `settleSteps`, then
/// watches `restSteps` of resting phase.
inline ColumnRun columnAtRest(int n, std::int64_t settleSteps, std::int64_t restSteps, std::int64_t chunk, int threads = 1) {
  ColumnRun r;
  r.built = build(closedFunnelColumn(n), Precision::Double, threads);
  Backend& b = *r.built.backend;
  r.scaleJ = liftScaleJ(r.built);
  const auto t0 = std::chrono::steady_clock::now();
  while (b.stepCount() < settleSteps && !b.diagnostic().failed) {
    b.step(std::min<std::int64_t>(chunk, settleSteps - b.stepCount()));
    r.settleEndKineticJ = kineticTotal(b.sample());
    r.settlePeakKineticJ = std::max(r.settlePeakKineticJ, r.settleEndKineticJ);
  }
  r.settleWallS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ column ] %d grains: settle %lld steps in %.1f s wall, kinetic peak %.3g J, at its end %.3g J\n", n,
              static_cast<long long>(b.stepCount()), r.settleWallS, r.settlePeakKineticJ, r.settleEndKineticJ);
  r.rest = watchResting(b, restSteps, chunk);
  return r;
}

/// The bounds of a large column's resting phase (docs/hard-cases.md): no
/// watchdog stop, finite; mechanical energy never above its start by 1e-3 of
/// the lift scale; kinetic energy below 1/10 of the collapse's peak and below
/// the whole column at 2 mm/s (no jitter heating); centres move less than the
/// creep bound over the phase; overlap below 5 % of a radius; every grain
/// still in the funnel.
inline void expectColumnBounds(const ColumnRun& r, int n, std::int64_t restSteps) {
  EXPECT_FALSE(r.rest.diagnostic.failed) << r.rest.diagnostic.message();
  EXPECT_TRUE(r.rest.finite);
  EXPECT_EQ(r.rest.steps, restSteps);
  EXPECT_LT(r.rest.maxRiseJ, 1e-3 * r.scaleJ);
  EXPECT_LT(r.rest.maxKineticJ, 0.1 * r.settlePeakKineticJ);
  EXPECT_LT(r.rest.maxKineticJ, kineticAtSpeedJ(r.built, 2e-3));
  const double restS = double(restSteps) * r.built.model.stepS;
  EXPECT_LT(r.rest.maxDisplacementM, kCreepBoundMps * restS);
  EXPECT_LT(r.rest.maxOverlapRatio, 0.05);
  EXPECT_EQ(r.built.backend->sample().grainsPerRegion[kRegionFunnel], n);
}

}  // namespace sp::test
