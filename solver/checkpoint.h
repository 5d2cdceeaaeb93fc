#pragma once
// Everything a backend needs to go on from a step exactly as if it had never
// stopped: every grain's full state in the backend's current order, the
// per-contact history under its stable keys, the counters and the stage
// clocks (renumbering, insertion). Values are stored in double: a float
// backend's values round-trip exactly. io/checkpoint_file.h writes it.
#include <cstdint>
#include <string>
#include <vector>

#include "solver/vec.h"

namespace sp {

struct SolverCheckpoint {
  std::string backend;          // Backend::name() of the writer ("cpu-double", "cpu-float")
  std::int64_t step = 0;        // scene time steps done
  std::int64_t substepCount = 0;  // integration steps done
  // grains, in the backend's order
  std::vector<std::int32_t> grainId, layer, region, firstSphere, sphereCount;
  std::vector<Vec3d> position, velocity, angularMomentum, angularVelocity, force, torque, inverseInertia;
  std::vector<Vec4d> orientation;
  std::vector<double> mass, boundingRadius, stillTime;
  std::vector<std::uint8_t> asleep;
  // spheres, in the backend's order
  std::vector<Vec3d> bodyOffset;
  std::vector<double> radius;
  // contact history: grain-grain by pair key (uids a < b as (a << 32) | b,
  // uid = grain id * 4 + child), seen from the lower uid; walls per sphere
  // and part (floor, funnel, gate)
  std::vector<std::uint64_t> pairKey;
  std::vector<Vec3d> pairSpring, pairRollingSpring;
  std::vector<Vec3d> wallSpring, wallRollingSpring;
  // The neighbour lists as the backend holds them (all empty when it holds
  // none), so that the resumed run uses the same lists, and a checkpoint
  // changes nothing in the run that takes it: each sphere's position and the
  // gate at the last build (the lists are rebuilt from them exactly), and
  // what the steps since have learnt about them: per list entry, whether
  // its histories may be non-zero; per sphere, which wall parts' histories
  // may be (bits), and the funnel gap of wall culling with where it was
  // measured.
  std::vector<Vec3d> listPosition;
  std::uint8_t listGateOpen = 1;
  std::vector<std::uint8_t> pairHeld, wallHeld;
  std::vector<double> wallGap;
  std::vector<Vec3d> wallCheckPosition;
  // clocks and counters
  std::int32_t stepsSinceReorder = 0, nextGrainId = 0, removedGrains = 0;
  std::uint8_t gateOpen = 1;
  std::int64_t sphereSteps = 0, contactSum = 0, awakeSphereSteps = 0, funnelTestsSkipped = 0, listBuilds = 0, wakeUps = 0;
  double runMaxOverlap = 0, sampleMaxOverlap = 0;
  // continuous fill: queued grains inserted so far, the insertion stream's
  // state (std::mt19937_64 text form), waits and last insertion time
  std::int64_t insertedGrains = 0, insertionWaitSteps = 0;
  double lastInsertionTimeS = -1;
  std::string insertionRngState;
};

}  // namespace sp
