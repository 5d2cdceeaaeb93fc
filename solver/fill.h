#pragma once
// Initial grains of a scene: the funnel filled layer by layer on a lattice of
// non-overlapping sites, or the scene's explicit grain list.
#include <string>
#include <vector>

#include "solver/clump.h"
#include "solver/scene.h"

namespace sp {

enum Region : int { kRegionFunnel = 0, kRegionStream = 1, kRegionPile = 2 };

struct GrainInit {
  ClumpGeometry clump;
  Vec3d positionM, velocityMps, angularVelocityRadps;
  Vec4d orientation{0, 0, 0, 1};  // principal body frame -> world
  int layer = 0;
  int region = kRegionStream;
  /// fill.mode "continuous": the grain is not there at t = 0 but waits in the
  /// insertion queue, due at dueTimeS = k / insertion_rate_grains_per_s (k:
  /// its place in the pour). positionM is then only the top of the insertion
  /// region (what the stable-step estimate needs: the highest a grain starts);
  /// the backend draws the real position when it inserts the grain.
  bool queued = false;
  double dueTimeS = 0;
};

/// Where fill.mode "continuous" inserts grains: centres drawn uniformly in a
/// disc of radius radiusM around the funnel axis, at heights zLowM..zHighM
/// just below the funnel top. Every centre there keeps the grain's bounding
/// sphere (radius grainBoundM) clear of the funnel's inner surface, so only
/// other grains can be in the way.
struct InsertionRegion {
  double centreXM = 0, centreYM = 0;
  double zLowM = 0, zHighM = 0;
  double radiusM = 0;
  double grainBoundM = 0;  // largest bounding radius a fill grain can have
  std::string error;       // non-empty: the funnel top cannot hold a grain (names the key)
  /// fill.source "apex": the band moves with the pile's top (setApexBand).
  bool followsApex = false;
  double dropHeightM = 0;  // gap between a released grain's bound and the apex [m]
  /// The apex is the highest point of the pile grains whose centre is within
  /// this distance of the axis (the source radius plus one grain size) [m].
  double apexSearchRadiusM = 0;
};
InsertionRegion insertionRegion(const Scene& scene);

/// fill.source "apex": the band one bounding radius high whose lowest
/// centre leaves drop_height_m between a grain's bounding sphere and the
/// pile's top at height apexTopM (0: the bare floor).
void setApexBand(InsertionRegion& region, double apexTopM);

/// fill.source "apex": the highest a released grain's centre can start,
/// for the stable-step and damping estimates (solver/backend.h
/// maxImpactSpeed): above a pile as high as a bounded plate's radius (a 45
/// degree cone), or the domain's top on an unbounded floor [m].
double apexReleaseCeilingM(const Scene& scene);

/// Grains enter moving straight down at this speed [m/s]: about the speed of
/// a free fall over 0.5 mm, small against the stream below the outlet
/// (~0.6 m/s) so the inflow does not hammer the fill, but enough that a new
/// grain leaves the insertion band within a few ms.
constexpr double kInsertionSpeedMps = 0.1;  // fill.source "apex": at rest instead
/// Candidate positions tried for a due grain in one step before it waits for
/// the next step (and the wait is counted).
constexpr int kInsertionTries = 32;
/// Height of the insertion band, in grain bounding diameters.
constexpr double kInsertionBandDiameters = 2.0;

struct FillResult {
  std::vector<GrainInit> grains;
  std::string error;        // non-empty: the scene cannot be filled (names the key)
  int siteCapacity = 0;     // lattice sites available in the funnel
};

/// Builds the initial grains, reproducibly from scene.seed. fill.mode
/// "continuous": every grain of the pour, in insertion order (layer after
/// layer), each `queued` with its due time, clump and random orientation.
FillResult buildInitialGrains(const Scene& scene);

/// Inner radius of the funnel at height z (cone, then cylinder) [m].
double funnelInnerRadiusAt(const Funnel& f, double z);

/// Region of a grain from its position (pile is sticky and set by contacts).
int regionFromPosition(const Scene& scene, const Vec3d& p);

/// Where the stream lands on the pile: a vertical cylinder around the funnel
/// axis. The pile's kinetic energy inside it is dominated by grains still
/// arriving from the stream (50-70 % of the pile's E_k in the paper pour,
/// docs/calibration.md), which hides the flank's avalanches; energy.csv's
/// kinetic_flank sums only the pile grains outside it. Its radius is
/// kImpactZoneOutletRadii outlet radii: the stream leaves the outlet at most
/// one outlet radius from the axis and spreads little over the drop, and a
/// landing grain comes to rest within about as far again. Without a funnel
/// (explicit grains) the radius is 0: the flank is the whole pile.
constexpr double kImpactZoneOutletRadii = 2.0;
/// fill.source "apex": the impact zone is the source disc widened by this
/// many grain bounding radii (two grain sizes: where a dropped grain stops).
constexpr double kImpactZoneApexBounds = 4.0;
struct ImpactZone {
  double centreXM = 0, centreYM = 0;
  double radiusM = 0;
};
ImpactZone impactZone(const Scene& scene);

/// One grain's landing energy m g h [J], h the funnel outlet's height above
/// the floor: about the kinetic energy one grain brings to the pile from the
/// stream, the energy scale of a single grain's event (analysis/avalanches.h
/// sets the avalanche size floor at AvalancheDefinition::minGrainLandings of them). 0
/// without a funnel (explicit grains).
double grainLandingEnergyJ(const Scene& scene);

}  // namespace sp
