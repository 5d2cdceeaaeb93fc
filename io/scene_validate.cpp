// Range and consistency checks of a scene; every problem is listed with the
// JSON key path that holds it and the allowed range (docs/scene-format.md).
#include <cmath>
#include <string>

#include "io/pair_coefficients.h"
#include "io/scene_json.h"
#include "io/scene_reader.h"

namespace sp::io {

namespace {

using detail::formatNumber;

class Checker {
 public:
  explicit Checker(std::vector<SceneIssue>& issues) : issues_(issues) {}
  /// Adds "<path>: must be <rule>, got <value>" unless ok.
  void require(bool ok, const std::string& path, const std::string& rule, double got) {
    if (!ok) issues_.push_back({path, "must be " + rule + ", got " + formatNumber(got)});
  }
  void fail(const std::string& path, const std::string& message) { issues_.push_back({path, message}); }

 private:
  std::vector<SceneIssue>& issues_;
};

bool finite(const Vec3d& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Whether the disc of radius r around (x, y) lies in the domain's x and y range.
bool discInDomain(const DomainBox& d, double x, double y, double r) {
  return x - r >= d.minM.x && x + r <= d.maxM.x && y - r >= d.minM.y && y + r <= d.maxM.y;
}

// Bounds far beyond any sand pile that keep every derived quantity (masses,
// energies, impact speeds, stable steps) finite in double: a grain faster than
// kMaxSpeed or a gravity beyond kMaxGravity overflowed the energies.
constexpr double kMaxDensity = 1e5;        // kg/m^3 (osmium: 2.3e4)
constexpr double kMaxSpeed = 1e3;          // m/s
constexpr double kMaxAngularSpeed = 1e6;   // rad/s (a 250 um sphere's rim at 125 m/s)
constexpr double kMaxGravity = 1e4;        // m/s^2 (about 1000 g)

void checkMaterial(Checker& c, const std::string& p, const Material& m) {
  c.require(m.youngsModulusPa > 1e3 && m.youngsModulusPa <= 1e12, p + ".youngs_modulus_pa", "> 1e3 and <= 1e12 Pa",
            m.youngsModulusPa);
  c.require(m.poissonRatio >= 0 && m.poissonRatio < 0.5, p + ".poisson_ratio", ">= 0 and < 0.5", m.poissonRatio);
  c.require(m.densityKgPerM3 > 0 && m.densityKgPerM3 <= kMaxDensity, p + ".density_kg_per_m3", "> 0 and <= 1e5 kg/m^3",
            m.densityKgPerM3);
}

// Every coefficient in its range (io/pair_coefficients.h).
void checkPair(Checker& c, const std::string& p, const PairProperties& q) {
  for (const PairCoefficient& k : kPairCoefficients)
    c.require(inRange(k, q.*k.member), p + "." + std::string(k.key), rangeRule(k), q.*k.member);
}

void checkFunnel(Checker& c, const Funnel& f) {
  c.require(std::isfinite(f.centreXM), "funnel.centre_x_m", "a finite number of m", f.centreXM);
  c.require(std::isfinite(f.centreYM), "funnel.centre_y_m", "a finite number of m", f.centreYM);
  c.require(f.outletRadiusM > 0 && f.outletRadiusM <= 10, "funnel.outlet_radius_m", "> 0 and <= 10 m", f.outletRadiusM);
  if (f.outletRadiusM > 0)
    c.require(f.topRadiusM > f.outletRadiusM && f.topRadiusM <= 10, "funnel.top_radius_m",
              "> funnel.outlet_radius_m (" + formatNumber(f.outletRadiusM) + " m) and <= 10 m", f.topRadiusM);
  c.require(f.coneHeightM > 0 && f.coneHeightM <= 10, "funnel.cone_height_m", "> 0 and <= 10 m", f.coneHeightM);
  c.require(f.cylinderHeightM >= 0 && f.cylinderHeightM <= 10, "funnel.cylinder_height_m", ">= 0 and <= 10 m",
            f.cylinderHeightM);
  c.require(f.outletHeightM > 0 && f.outletHeightM <= 10, "funnel.outlet_height_m", "> 0 and <= 10 m", f.outletHeightM);
  c.require(f.wallThicknessM > 0 && f.wallThicknessM <= 1, "funnel.wall_thickness_m", "> 0 and <= 1 m",
            f.wallThicknessM);
}

void checkDomain(Checker& c, const Scene& s) {
  const DomainBox& d = s.domain;
  const char* axis[3] = {"x", "y", "z"};
  bool ordered = true;
  for (int a = 0; a < 3; ++a) {
    if (!(d.minM[a] < d.maxM[a])) {
      ordered = false;
      c.fail("domain.max_m", std::string("must be > domain.min_m in ") + axis[a] + ", got min " +
                                 formatNumber(d.minM[a]) + " m, max " + formatNumber(d.maxM[a]) + " m");
    }
  }
  if (!ordered) return;
  if (!(d.minM.z <= 0 && d.maxM.z > 0))
    c.fail("domain.min_m", "the floor z = 0 must lie inside the domain (min z <= 0 < max z), got min z " +
                               formatNumber(d.minM.z) + " m, max z " + formatNumber(d.maxM.z) + " m");
  const Funnel& f = s.funnel;
  if (f.enabled && f.topRadiusM > f.outletRadiusM && f.wallThicknessM > 0) {
    const double r = std::max(f.topRadiusM, f.outletRadiusM) + f.wallThicknessM;
    const double top = f.outletHeightM + f.coneHeightM + f.cylinderHeightM + f.wallThicknessM;
    const bool inside = d.minM.x <= f.centreXM - r && d.maxM.x >= f.centreXM + r && d.minM.y <= f.centreYM - r &&
                        d.maxM.y >= f.centreYM + r && d.maxM.z >= top;
    if (!inside)
      c.fail("domain", "must contain the funnel: x in [" + formatNumber(f.centreXM - r) + ", " +
                           formatNumber(f.centreXM + r) + "] m, y in [" + formatNumber(f.centreYM - r) + ", " +
                           formatNumber(f.centreYM + r) + "] m, z up to " + formatNumber(top) + " m");
  }
}

void checkFill(Checker& c, const Scene& s) {
  const Fill& f = s.fill;
  c.require(f.gateOpenTimeS >= 0 && std::isfinite(f.gateOpenTimeS), "fill.gate_open_time_s", ">= 0 s", f.gateOpenTimeS);
  // Above 1e7 grains/s a 10 us step would have to place 100 grains in a
  // band a few grains high: a typo, not a pour.
  if (f.mode == FillMode::Continuous)
    c.require(f.insertionRateGrainsPerS > 0 && f.insertionRateGrainsPerS <= 1e7 && std::isfinite(f.insertionRateGrainsPerS),
              "fill.insertion_rate_grains_per_s", "> 0 and <= 1e7 grains/s in \"continuous\" mode", f.insertionRateGrainsPerS);
  else
    c.require(f.insertionRateGrainsPerS >= 0 && std::isfinite(f.insertionRateGrainsPerS),
              "fill.insertion_rate_grains_per_s", ">= 0 grains/s", f.insertionRateGrainsPerS);
  c.require(f.insertionIntervalS >= 0 && f.insertionIntervalS <= 1 && std::isfinite(f.insertionIntervalS),
            "fill.insertion_interval_s", ">= 0 and <= 1 s (0: insert at every step)", f.insertionIntervalS);
  c.require(f.latticeGapRatio >= 0 && f.latticeGapRatio <= 1, "fill.lattice_gap_ratio", ">= 0 and <= 1",
            f.latticeGapRatio);
  const FillSource& src = f.source;
  if (src.kind == FillSourceKind::Apex && f.mode != FillMode::Continuous)
    c.fail("fill.source.kind", "\"apex\" releases grains one by one: it needs fill.mode \"continuous\"");
  if (src.kind == FillSourceKind::Apex && s.funnel.enabled)
    c.fail("fill.source.kind", "\"apex\" drops grains onto the pile from above: it needs funnel.enabled false");
  c.require(src.dropHeightM >= 0 && src.dropHeightM <= 1, "fill.source.drop_height_m", ">= 0 and <= 1 m", src.dropHeightM);
  c.require(src.radiusM >= 0 && src.radiusM <= 1, "fill.source.radius_m", ">= 0 and <= 1 m", src.radiusM);
  if (src.kind == FillSourceKind::Apex && !discInDomain(s.domain, src.centreXM, src.centreYM, src.radiusM))
    c.fail("fill.source", "the source disc (centre_x_m, centre_y_m, radius_m) must lie inside the domain's x and y range");
  if (!s.hasExplicitGrains && f.layers.empty())
    c.fail("fill.layers", "must list at least one layer (with grain_count >= 1 or height_m > 0) unless the scene lists "
                          "explicit grains");
  for (size_t i = 0; i < f.layers.size(); ++i) {
    const Layer& l = f.layers[i];
    const std::string p = "fill.layers[" + std::to_string(i) + "]";
    for (int k = 0; k < 3; ++k) {
      if (!(l.colorRgb[k] >= 0 && l.colorRgb[k] <= 1)) {
        c.fail(p + ".color", "must be \"#rrggbb\" or [r, g, b] with components in 0..1, got component " +
                                 formatNumber(l.colorRgb[k]));
        break;
      }
    }
    c.require(l.grainCount >= 0, p + ".grain_count", ">= 0", l.grainCount);
    c.require(l.heightM >= 0 && std::isfinite(l.heightM), p + ".height_m", ">= 0 m", l.heightM);
    c.require(l.insertionRateGrainsPerS >= 0 && l.insertionRateGrainsPerS <= 1e7, p + ".insertion_rate_grains_per_s",
              ">= 0 and <= 1e7 grains/s (0: fill.insertion_rate_grains_per_s)", l.insertionRateGrainsPerS);
    if (s.hasExplicitGrains) continue;  // layers only name and colour explicit grains
    if (l.grainCount > 0 && l.heightM > 0)
      c.fail(p, "give either grain_count >= 1 or height_m > 0, not both");
    else if (l.grainCount <= 0 && !(l.heightM > 0))
      c.fail(p, "needs grain_count >= 1 or height_m > 0");
  }
}

void checkPlate(Checker& c, const Scene& s) {
  const Plate& p = s.plate;
  c.require(p.radiusM >= 0 && p.radiusM <= 10, "plate.radius_m", ">= 0 and <= 10 m (0: an unbounded floor)", p.radiusM);
  c.require(std::isfinite(p.centreXM), "plate.centre_x_m", "a finite number of m", p.centreXM);
  c.require(std::isfinite(p.centreYM), "plate.centre_y_m", "a finite number of m", p.centreYM);
  const DomainBox& d = s.domain;
  if (p.bounded() && !discInDomain(d, p.centreXM, p.centreYM, p.radiusM))
    c.fail("plate", "the plate (centre_x_m, centre_y_m, radius_m) must lie inside the domain's x and y range");
  if (p.bounded() && !(d.minM.z < 0))
    c.fail("domain.min_m", "with a bounded plate the domain must reach below z = 0 (min z < 0), so that grains falling "
                           "over the rim leave it, got min z " + formatNumber(d.minM.z) + " m");
}

void checkIntegration(Checker& c, const Integration& in) {
  c.require(in.timeStepS > 0 && in.timeStepS <= 1e-3, "integration.time_step_s", "> 0 and <= 1e-3 s", in.timeStepS);
  // A denormal step (5e-324) made the paper damping (~1/dt) infinite.
  if (in.timeStepS > 0 && in.timeStepS < 1e-10)
    c.fail("integration.time_step_s", "must be >= 1e-10 s (DEM steps of granular flows are 1e-8 s or more), got " +
                                          formatNumber(in.timeStepS));
  c.require(in.sampleIntervalS >= in.timeStepS && std::isfinite(in.sampleIntervalS), "integration.sample_interval_s",
            ">= integration.time_step_s (" + formatNumber(in.timeStepS) + " s)", in.sampleIntervalS);
  c.require(in.frameIntervalS >= in.sampleIntervalS && std::isfinite(in.frameIntervalS), "integration.frame_interval_s",
            ">= integration.sample_interval_s (" + formatNumber(in.sampleIntervalS) + " s)", in.frameIntervalS);
  c.require(in.durationS > 0 && std::isfinite(in.durationS), "integration.duration_s", "> 0 s", in.durationS);
  c.require(in.minStepsPerContact >= 1 && std::isfinite(in.minStepsPerContact), "integration.min_steps_per_contact",
            ">= 1", in.minStepsPerContact);
  c.require(in.maxOverlapRatio > 0 && in.maxOverlapRatio <= 1, "integration.max_overlap_ratio", "> 0 and <= 1",
            in.maxOverlapRatio);
}

void checkGrains(Checker& c, const Scene& s) {
  if (s.hasExplicitGrains && s.grains.empty()) c.fail("grains", "must list at least one grain when present");
  for (size_t i = 0; i < s.grains.size(); ++i) {
    const ExplicitGrain& g = s.grains[i];
    const std::string p = "grains[" + std::to_string(i) + "]";
    if (!finite(g.positionM)) c.fail(p + ".position_m", "must be 3 finite numbers");
    if (!finite(g.velocityMps) || !(length(g.velocityMps) <= kMaxSpeed))
      c.fail(p + ".velocity_mps", "must be 3 finite numbers with a magnitude <= 1e3 m/s, got magnitude " +
                                      formatNumber(length(g.velocityMps)));
    if (!finite(g.angularVelocityRadps) || !(length(g.angularVelocityRadps) <= kMaxAngularSpeed))
      c.fail(p + ".angular_velocity_radps", "must be 3 finite numbers with a magnitude <= 1e6 rad/s, got magnitude " +
                                                formatNumber(length(g.angularVelocityRadps)));
    const double q = length(g.orientation);
    if (!(std::isfinite(q) && q > 1e-12))
      c.fail(p + ".orientation", "must be a normalisable quaternion [x, y, z, w] (length > 0), got length " +
                                     formatNumber(q));
    c.require(g.layer >= 0, p + ".layer", ">= 0", g.layer);
    if (!s.fill.layers.empty())
      c.require(g.layer < int(s.fill.layers.size()), p + ".layer",
                "< the number of fill.layers (" + std::to_string(s.fill.layers.size()) + ")", g.layer);
    const DomainBox& d = s.domain;
    bool inside = true;
    for (int a = 0; a < 3; ++a) inside = inside && g.positionM[a] >= d.minM[a] && g.positionM[a] <= d.maxM[a];
    if (finite(g.positionM) && !inside) c.fail(p + ".position_m", "must lie inside the domain box");
  }
}

void checkSavings(Checker& c, const Savings& s) {
  c.require(s.sleepSpeedMps > 0 && s.sleepSpeedMps <= 1, "savings.sleep_speed_mps", "> 0 and <= 1 m/s", s.sleepSpeedMps);
  c.require(s.sleepTimeS > 0 && s.sleepTimeS <= 10, "savings.sleep_time_s", "> 0 and <= 10 s", s.sleepTimeS);
  c.require(s.wakeSpeedMps == 0 || (s.wakeSpeedMps >= s.sleepSpeedMps && s.wakeSpeedMps <= 1), "savings.wake_speed_mps",
            "0 (the sleep speed) or >= savings.sleep_speed_mps and <= 1 m/s", s.wakeSpeedMps);
  c.require(s.wakeMarginRatio >= 0 && s.wakeMarginRatio <= 2, "savings.wake_margin_ratio", ">= 0 and <= 2",
            s.wakeMarginRatio);
  c.require(s.neighbourSkinRatio >= 0 && s.neighbourSkinRatio <= 2, "savings.neighbour_skin_ratio",
            ">= 0 and <= 2 (0: no Verlet lists)", s.neighbourSkinRatio);
}
}  // namespace

std::vector<SceneIssue> validateScene(const Scene& s) {
  std::vector<SceneIssue> issues;
  Checker c(issues);
  if (s.name.empty()) c.fail("name", "must not be empty");
  if (!finite(s.gravityMps2) || !(length(s.gravityMps2) <= kMaxGravity))
    c.fail("gravity_mps2", "must be 3 finite numbers (m/s^2) with a magnitude <= 1e4 m/s^2, got magnitude " +
                               formatNumber(length(s.gravityMps2)));
  c.require(s.gravityTilt.rateDegPerS >= 0 && s.gravityTilt.rateDegPerS <= 10, "gravity_tilt.rate_deg_per_s",
            ">= 0 and <= 10 deg/s (0: no tilt)", s.gravityTilt.rateDegPerS);
  c.require(s.gravityTilt.startS >= 0 && std::isfinite(s.gravityTilt.startS), "gravity_tilt.start_s", ">= 0 s", s.gravityTilt.startS);
  c.require(s.gravityTilt.maxDeg > 0 && s.gravityTilt.maxDeg <= 90, "gravity_tilt.max_deg", "> 0 and <= 90 deg", s.gravityTilt.maxDeg);
  checkMaterial(c, "materials.grain", s.grainMaterial);
  checkMaterial(c, "materials.funnel", s.funnelMaterial);
  checkMaterial(c, "materials.floor", s.floorMaterial);
  checkPair(c, "pairs.grain_grain", s.grainGrain);
  checkPair(c, "pairs.grain_funnel", s.grainFunnel);
  checkPair(c, "pairs.grain_floor", s.grainFloor);

  const ContactModel& m = s.contact;
  c.require(m.elasticExponent >= 1 && m.elasticExponent <= 3, "contact.elastic_exponent", ">= 1 and <= 3",
            m.elasticExponent);
  if (m.normal == NormalModel::Linear)
    c.require(m.linearStiffnessNPerM > 0 && std::isfinite(m.linearStiffnessNPerM), "contact.linear_stiffness_n_per_m",
              "> 0 N/m with the \"linear\" normal model", m.linearStiffnessNPerM);
  else
    c.require(m.linearStiffnessNPerM >= 0 && std::isfinite(m.linearStiffnessNPerM), "contact.linear_stiffness_n_per_m",
              ">= 0 N/m", m.linearStiffnessNPerM);
  c.require(m.dampingExponent >= 0 && m.dampingExponent <= 2, "contact.damping_exponent", ">= 0 and <= 2",
            m.dampingExponent);
  c.require(m.paperDampingFactor > 0 && std::isfinite(m.paperDampingFactor), "contact.paper_damping_factor", "> 0",
            m.paperDampingFactor);
  c.require(m.restitutionReferenceSpeedMps >= 0 && m.restitutionReferenceSpeedMps <= kMaxSpeed,
            "contact.restitution_reference_speed_mps", ">= 0 and <= 1e3 m/s (0: the scene's largest impact speed)",
            m.restitutionReferenceSpeedMps);

  const GrainShape& g = s.shape;
  c.require(g.sphereDiameterM > 1e-6 && g.sphereDiameterM <= 0.1, "grain_shape.sphere_diameter_m",
            "> 1e-6 and <= 0.1 m", g.sphereDiameterM);
  c.require(g.childDistanceRatio >= 0 && g.childDistanceRatio <= 2, "grain_shape.child_distance_ratio",
            ">= 0 and <= 2", g.childDistanceRatio);
  c.require(g.childDistanceSpread >= 0 && g.childDistanceSpread < 0.3, "grain_shape.child_distance_spread",
            ">= 0 and < 0.3", g.childDistanceSpread);

  checkFunnel(c, s.funnel);
  checkDomain(c, s);
  checkFill(c, s);
  checkPlate(c, s);
  checkIntegration(c, s.integration);
  checkGrains(c, s);
  checkSavings(c, s.savings);
  return issues;
}

}  // namespace sp::io
