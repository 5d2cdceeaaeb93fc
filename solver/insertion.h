#pragma once
// fill.mode "continuous": the insertion rule both backends apply (the CPU's
// insertDue stage, the GPU host's insertion batch), so that they draw from
// the same generator in the same way:
//
//   - batches: only in integration steps that are multiples of
//     fill.insertion_interval_s (in steps; 1 = every step), every grain due
//     by the middle of the step goes in: never early, at most one interval late;
//   - pour order: grain k waits for grain k - 1;
//   - room: a centre drawn uniformly in the insertion region (fill.h) is taken
//     when the grain's bounding sphere overlaps no sphere in `obstacles`;
//     kInsertionTries draws, then the grain and those behind it wait to the
//     next batch, and the wait is counted.
//
// The backend supplies the spheres that can be in the way (at their current
// poses; obstacleFloorM says which ones can) and appends each placed grain.
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "solver/fill.h"

namespace sp {

/// The seed of the insertion stream: a fixed stream of its own, so the draws
/// depend on nothing but the scene's seed and the obstacles.
constexpr std::uint64_t kInsertionSeedSalt = 0x9e3779b97f4a7c15ull;
inline std::uint64_t insertionSeed(const Scene& scene) { return scene.seed ^ kInsertionSeedSalt; }

/// fill.insertion_interval_s in integration steps of stepS (at least 1).
std::int64_t insertionIntervalSteps(const Scene& scene, double stepS);

/// Whether integration step number `substep` (0-based, counted before the
/// step runs) is a batch step.
inline bool insertionBatchStep(std::int64_t substep, std::int64_t everySteps) {
  return everySteps <= 1 || substep % everySteps == 0;
}

/// The time of step `substep` (step length dt as the backend holds it).
inline double insertionStepTime(std::int64_t substep, double dt) { return double(substep) * dt; }
/// Grains due at or before this time go in at step `substep`.
inline double insertionDueBy(std::int64_t substep, double dt) { return insertionStepTime(substep, dt) + 0.5 * dt; }

/// A sphere that can be in a new grain's way: centre (x, y, z), radius w.
using InsertionObstacle = Vec4d;

/// A sphere whose top (z + radius) is below this height cannot touch a grain
/// whose centre is in the region (with margin: twice the largest grain bound
/// below the region's bottom).
inline double obstacleFloorM(const InsertionRegion& region) { return region.zLowM - 2 * region.grainBoundM; }

/// Draws up to kInsertionTries centres for a grain of bounding radius
/// `bound`; true with `centre` set at the first whose bounding sphere (with
/// a relative hair of 1e-6 clearance, so rounding to float never makes
/// contact) overlaps none of `obstacles`. The outcome does not depend on the
/// obstacles' order.
bool findInsertionRoom(const InsertionRegion& region, double bound, const std::vector<InsertionObstacle>& obstacles,
                       std::mt19937_64& rng, Vec3d& centre);

/// Inserts, in pour order from queue[next], every grain due by `dueBy`:
/// each one that finds room is passed (positionM set) to `append`, which
/// adds it to the backend and its spheres to `obstacles`; the first that
/// finds none stops the batch and adds one to `waits`. Returns the number
/// inserted (`next` moves past them).
size_t insertDueGrains(const std::vector<GrainInit>& queue, size_t& next, double dueBy, const InsertionRegion& region,
                       std::vector<InsertionObstacle>& obstacles, std::mt19937_64& rng, std::int64_t& waits,
                       const std::function<void(const GrainInit&)>& append);

}  // namespace sp
