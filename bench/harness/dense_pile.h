#pragma once
// The dense pile of the peer bench (bench_peers_dense.cpp): the material
// every code is given, and the settled state it starts from, poured and
// settled once by our solver and cached by its recipe (dense_pile.cpp).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/harness/bench_peers.h"
#include "solver/backend.h"

namespace sp::dense {

// The material and contact law every code is given (bench/peers/README.md
// "Dense pile" maps them onto each code's model).
inline constexpr double kDiameterM = 250e-6;
inline constexpr double kYoungsModulusPa = 5e6;
inline constexpr double kPoissonRatio = 0.3;
inline constexpr double kDensityKgPerM3 = 2650.0;
inline constexpr double kFriction = 0.5;
inline constexpr double kRestitution = 0.5;
inline constexpr double kTimeStepS = 10e-6;
// Pouring: friction 0.1 while the spheres rain and settle packs them denser
// (more contacts per sphere) than the bench's 0.5; the settled state is then
// at rest under the bench's friction too. Restitution 0.3 settles it faster.
inline constexpr double kSettleFriction = 0.1;
inline constexpr double kSettleRestitution = 0.3;
inline constexpr double kRainVolumeFraction = 0.25;   // random non-overlapping centres at this packing
inline constexpr double kSettledVolumeFraction = 0.6; // to size the cylinder: settled height = its radius
inline constexpr std::uint64_t kSeed = 13;
inline constexpr double kSettleMaxSpeedMps = 1e-2;    // settled: every sphere slower than this
inline constexpr double kSettleMeanSpeedMps = 5e-4;   // and the mean speed below this
inline constexpr double kSettleMaxTimeS = 0.3;        // give up waiting after this long (recorded)
inline constexpr int kStateFormatVersion = 1;
inline constexpr int kRecipeVersion = 2;              // bump when the pouring or settling changes

// The recipe a state is made by: a cached state is reused only if it matches.
nlohmann::json recipeFor(int spheres);

nlohmann::json stateJson(const DensePileState& st);

// Pours and settles the pile with our solver (2 threads: it is done once).
bool makeDenseState(const PeerBenchOptions& o, DensePileState& st, std::string& error);

// Grain positions (and velocities) of a snapshot in grain-id order (ids are the explicit grains' order).
bool positionsById(const Snapshot& snap, size_t n, std::vector<Vec3d>& pos, std::vector<Vec3d>* vel = nullptr);

}  // namespace sp::dense
