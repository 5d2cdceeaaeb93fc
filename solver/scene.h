#pragma once
// The scene: everything a run needs, as plain data in SI units. Parsing,
// defaults and validation live in io/scene_json.*; the solver only reads this.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "solver/vec.h"

namespace sp {

enum class NormalModel { Hertz, Linear };
enum class DampingSource { Paper, Restitution };
enum class TangentialModel { RegularisedCoulomb, Mindlin, LinearSpring, None };
enum class RollingModel { None, ConstantTorque, Epsd };
enum class Integrator { Euler, SymplecticEuler, VelocityVerlet };
enum class TimeStepPolicy { Refuse, Warn, Substep };
enum class GrainShapeKind { Tetrahedron, Sphere };
enum class FillMode { Gate, Continuous };
/// Where fill.mode "continuous" releases its grains.
enum class FillSourceKind { FunnelTop, Apex };
enum class Precision { Double, Float };

struct Material {
  std::string name = "sand";
  double youngsModulusPa = 1.0e6;
  double poissonRatio = 0.3;
  double densityKgPerM3 = 2650.0;
};

/// Friction, restitution and tangential viscosity of one material pair.
struct PairProperties {
  double frictionCoefficient = 0.5;        // mu [-]
  double restitutionCoefficient = 0.5;     // e_n in (0, 1]
  double tangentialViscosityNsPerM = 1e-3; // k_t [N s / m] of regularised-coulomb; explicit limit: k_t dt < 2/7 m_eff
  /// linear-spring: k_t / k_n [-]; 2/7 makes the tangential and normal
  /// periods of a sphere contact equal (the usual Cundall-Strack choice).
  double tangentialStiffnessRatio = 2.0 / 7.0;
  /// mindlin, linear-spring: gamma_t = this * gamma_n * sqrt(k_t / k_n) [-]
  /// (1: the tangential dashpot has the normal one's damping ratio).
  double tangentialDampingRatio = 1.0;
  double rollingFriction = 0.1;        // mu_r [-]: rolling torque cap mu_r R* f_n (contact.rolling)
  double rollingDampingRatio = 0.3;    // epsd: C_r = this * 2 sqrt(I_r k_r) [-] (Ai et al. 2011 use 0.3)
};

/// Which sub-models make the contact law (LAMMPS GranularModel style).
struct ContactModel {
  NormalModel normal = NormalModel::Hertz;
  double elasticExponent = 1.5;           // beta; 1.5 for hertz, 1 for linear
  double linearStiffnessNPerM = 0.0;      // used by "linear" (0: derived from Hertz at the reference overlap)
  DampingSource damping = DampingSource::Paper;
  double dampingExponent = 0.5;           // alpha; 0.5 Kuwabara-Kono
  double paperDampingFactor = 0.02;       // the paper's dimensionless 0.02
  double restitutionReferenceSpeedMps = 0.0;  // impact speed the restitution damping is calibrated at (0: scene's max impact speed)
  bool clampAttraction = true;
  TangentialModel tangential = TangentialModel::RegularisedCoulomb;
  RollingModel rolling = RollingModel::None;
};

struct GrainShape {
  GrainShapeKind kind = GrainShapeKind::Tetrahedron;
  double sphereDiameterM = 250e-6;      // P_d
  double childDistanceRatio = 0.6124;   // a / P_d; sqrt(3/8) makes neighbouring children touch
  double childDistanceSpread = 0.05;    // s ~ U(-spread, +spread), child distance a (1 + s)
};

struct Funnel {
  bool enabled = true;
  double centreXM = 0.0, centreYM = 0.0;
  double outletRadiusM = 2.5e-3;       // inner radius at the outlet
  double topRadiusM = 12e-3;           // inner radius at the top of the cone
  double coneHeightM = 16e-3;          // outlet to top of the cone
  double cylinderHeightM = 0.0;        // optional straight section above the cone
  double outletHeightM = 20e-3;        // outlet plane above the floor
  double wallThicknessM = 0.5e-3;
  double halfAngleDeg() const;
};

struct Layer {
  std::string name;
  std::array<double, 3> colorRgb{0.8, 0.7, 0.4};  // 0..1
  int grainCount = 0;     // grains in this layer (or from heightM)
  double heightM = 0.0;   // alternative to grainCount: layer thickness in the funnel
  /// fill.mode "continuous": this layer's own feed rate [grains/s] (0: the
  /// fill's insertion_rate_grains_per_s). A fast first layer builds the pile,
  /// a slow one behind it feeds it.
  double insertionRateGrainsPerS = 0.0;
};

/// fill.mode "continuous" with source "apex": grains released at rest, one
/// by one, drop_height_m above the top of the pile (the highest pile grain
/// within radius_m plus one grain size of the source axis), so a slow feed
/// lands gently wherever the apex has grown to. Held et al. (PRL 65, 1990)
/// dropped their grains this way onto a pile on a plate.
struct FillSource {
  FillSourceKind kind = FillSourceKind::FunnelTop;
  double centreXM = 0.0, centreYM = 0.0;  // the source axis [m]
  double dropHeightM = 1e-3;              // gap between a released grain's bound and the apex [m]
  double radiusM = 0.0;                   // release points drawn in a disc of this radius [m]
};

struct Fill {
  FillMode mode = FillMode::Gate;
  double gateOpenTimeS = 0.02;         // settle under the closed gate, then pour
  double insertionRateGrainsPerS = 0;  // continuous mode
  /// continuous mode: the due grains go in together every this long [s]
  /// (0: at every step). Each insertion rebuilds the Verlet lists, so at a
  /// high rate batching saves most of them; a grain waits at most this long.
  double insertionIntervalS = 0;
  double latticeGapRatio = 0.05;       // extra spacing between lattice sites, fraction of grain size
  FillSource source;
  std::vector<Layer> layers;
  /// Whether any layer has its own insertion rate.
  bool layerRates() const;
  /// A continuous fill released from above the pile (source "apex").
  bool apexFeed() const { return mode == FillMode::Continuous && source.kind == FillSourceKind::Apex; }
};

/// The floor, bounded or not: radius_m 0 is the infinite floor z = 0; a
/// positive radius makes it a disc (a plate) of that radius at z = 0 around
/// (centre_x_m, centre_y_m), whose rim is a sharp edge: grains that pass it
/// fall, and leave the run when they leave the domain (counted in
/// energy.csv's removed_grains). The mass left on the plate is energy.csv's
/// pile_mass.
struct Plate {
  double radiusM = 0.0;  // [m]; 0: unbounded
  double centreXM = 0.0, centreYM = 0.0;
  bool bounded() const { return radiusM > 0; }
};

struct DomainBox {
  Vec3d minM{-0.05, -0.05, -0.005};
  Vec3d maxM{0.05, 0.05, 0.08};
};

struct ExplicitGrain {
  Vec3d positionM;
  Vec3d velocityMps;
  Vec3d angularVelocityRadps;
  Vec4d orientation{0, 0, 0, 1};  // (x, y, z, w)
  GrainShapeKind shape = GrainShapeKind::Sphere;
  int layer = 0;
};

/// The most frames a run writes when its scene gives no frame_interval_s.
inline constexpr double kDefaultFramesPerRun = 1000;

struct Integration {
  Integrator scheme = Integrator::SymplecticEuler;
  double timeStepS = 10e-6;
  double sampleIntervalS = 100e-6;
  double frameIntervalS = 10e-3;  // without one in the scene file: at least duration_s / kDefaultFramesPerRun
  double durationS = 0.3;
  TimeStepPolicy policy = TimeStepPolicy::Refuse;
  double minStepsPerContact = 10.0;   // stable step = contact duration / this
  double maxOverlapRatio = 0.5;       // watchdog: overlap / radius that stops the run
};

/// Work the solver may skip because the scene does not need it
/// (docs/speed-vs-error.md measures what each one saves and what it costs).
struct Savings {
  /// Sleeping sets: pile grains slower than sleepSpeedMps (centre speed and
  /// |omega| times the grain's bounding radius) for sleepTimeS leave the force
  /// loop and the integrator; they stay in the grid as fixed obstacles and wake
  /// when a neighbour within wakeMarginRatio sphere radii moves faster than
  /// the sleep speed relative to them. CPU backend only.
  bool sleep = false;
  double sleepSpeedMps = 1e-3;   // [m/s]
  double sleepTimeS = 2e-3;      // [s]
  double wakeMarginRatio = 0.5;  // [-] gap, in sphere radii, within which a moving neighbour wakes a sleeper
  /// A sleeper wakes when a neighbour moves faster than this relative to it
  /// [m/s]; 0: sleepSpeedMps. Above the sleep speed it is a hysteresis: the
  /// creep of the grains around a landing zone (a few mm/s) no longer keeps
  /// waking the pile under it, while a flow (cm/s and more) still does.
  double wakeSpeedMps = 0;
  double wakeSpeed() const { return wakeSpeedMps > 0 ? wakeSpeedMps : sleepSpeedMps; }
  /// Wall tests only for spheres that could have reached a wall: a sphere
  /// that has moved less than its last measured gap to the funnel skips the
  /// funnel's test; with Verlet lists (and without sleep), only the spheres
  /// within half the skin of the floor, the funnel or the closed gate at the
  /// last list build are visited by the wall pass at all. Exact (bounds, not
  /// approximations). CPU backend only.
  bool wallCulling = true;
  /// Verlet neighbour lists: each sphere's partners within reach + skin
  /// (skin = this times the largest sphere radius) are kept until some
  /// sphere has moved half the skin; 0 rebuilds the grid every step. Exact
  /// (a bound), only the summation order differs. CPU backend only.
  double neighbourSkinRatio = 1.0;  // [-]
};

/// A slow tilt of gravity about the y axis, for measuring the angles at
/// which a slope starts and stops flowing (docs/calibration.md,
/// "Hysteresis"): from start_s on, gravity_mps2 turns towards +x at
/// rate_deg_per_s, up to max_deg, so a slope facing +x steepens by the
/// tilt angle. Off while the rate is 0.
struct GravityTilt {
  double rateDegPerS = 0;  // [deg/s]
  double startS = 0;       // [s]
  double maxDeg = 30;      // [deg]
  bool enabled() const { return rateDegPerS > 0; }
  /// The tilt angle at time t [deg].
  double angleDegAt(double timeS) const;
};

struct Scene {
  std::string name = "default-funnel";
  Vec3d gravityMps2{0, 0, -9.81};
  GravityTilt gravityTilt;
  Material grainMaterial{"sand", 1.0e6, 0.3, 2650.0};
  Material funnelMaterial{"steel", 1.0e6, 0.3, 7800.0};
  Material floorMaterial{"floor", 1.0e6, 0.3, 2500.0};
  PairProperties grainGrain{0.5, 0.5, 1e-3};
  PairProperties grainFunnel{0.3, 0.5, 1e-3};
  PairProperties grainFloor{0.8, 0.3, 1e-3};
  ContactModel contact;
  GrainShape shape;
  Funnel funnel;
  Fill fill;
  Plate plate;
  DomainBox domain;
  Integration integration;
  Savings savings;
  std::uint64_t seed = 1;
  bool hasExplicitGrains = false;
  std::vector<ExplicitGrain> grains;
};

/// The scene's gravity at time t [m/s^2]: gravity_mps2 turned about the y
/// axis by the tilt angle (towards +x).
Vec3d gravityAt(const Scene& scene, double timeS);

}  // namespace sp
