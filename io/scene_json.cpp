#include "io/scene_json.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "io/json_text.h"
#include "io/pair_coefficients.h"
#include "io/scene_reader.h"

namespace sp::io {

namespace detail {
std::string_view defaultSceneJsonText();  // generated from resources/scenes/default.json
}

using nlohmann::json;
using detail::Issues;
using detail::ObjectReader;

namespace {

// The enumerations' names: io/scene_enums.h.
const EnumTable<NormalModel>& kNormal = kNormalModels;
const EnumTable<DampingSource>& kDamping = kDampingSources;
const EnumTable<TangentialModel>& kTangential = kTangentialModels;
const EnumTable<RollingModel>& kRolling = kRollingModels;
const EnumTable<Integrator>& kIntegrator = kIntegrators;
const EnumTable<TimeStepPolicy>& kPolicy = kTimeStepPolicies;
const EnumTable<GrainShapeKind>& kShape = kGrainShapes;
const EnumTable<FillMode>& kFillMode = kFillModes;
const EnumTable<FillSourceKind>& kFillSource = kFillSources;

template <class E>
std::string_view nameOf(const EnumTable<E>& table, E v) {
  for (const auto& [name, value] : table)
    if (value == v) return name;
  return "?";
}

// ---- reading ---------------------------------------------------------------

void readMaterial(ObjectReader&& r, Material& m) {
  r.string("name", m.name);
  r.number("youngs_modulus_pa", m.youngsModulusPa);
  r.number("poisson_ratio", m.poissonRatio);
  r.number("density_kg_per_m3", m.densityKgPerM3);
  r.finish();
}

void readPair(ObjectReader&& r, PairProperties& p) {
  for (const PairCoefficient& c : kPairCoefficients) r.number(c.key, p.*c.member);  // io/pair_coefficients.h
  r.finish();
}

void readContact(ObjectReader&& r, ContactModel& c) {
  r.enumeration("normal", c.normal, kNormal);
  r.number("elastic_exponent", c.elasticExponent);
  r.number("linear_stiffness_n_per_m", c.linearStiffnessNPerM);
  r.enumeration("damping", c.damping, kDamping);
  r.number("damping_exponent", c.dampingExponent);
  r.number("paper_damping_factor", c.paperDampingFactor);
  r.number("restitution_reference_speed_mps", c.restitutionReferenceSpeedMps);
  r.boolean("clamp_attraction", c.clampAttraction);
  r.enumeration("tangential", c.tangential, kTangential);
  r.enumeration("rolling", c.rolling, kRolling);
  r.finish();
}

void readSavings(ObjectReader&& r, Savings& s) {
  r.boolean("sleep", s.sleep);
  r.number("sleep_speed_mps", s.sleepSpeedMps);
  r.number("wake_speed_mps", s.wakeSpeedMps);
  r.number("sleep_time_s", s.sleepTimeS);
  r.number("wake_margin_ratio", s.wakeMarginRatio);
  r.boolean("wall_culling", s.wallCulling);
  r.number("neighbour_skin_ratio", s.neighbourSkinRatio);
  r.finish();
}

void readShape(ObjectReader&& r, GrainShape& s) {
  r.enumeration("kind", s.kind, kShape);
  r.number("sphere_diameter_m", s.sphereDiameterM);
  r.number("child_distance_ratio", s.childDistanceRatio);
  r.number("child_distance_spread", s.childDistanceSpread);
  r.finish();
}

void readFunnel(ObjectReader&& r, Funnel& f) {
  r.boolean("enabled", f.enabled);
  r.number("centre_x_m", f.centreXM);
  r.number("centre_y_m", f.centreYM);
  r.number("outlet_radius_m", f.outletRadiusM);
  r.number("cone_height_m", f.coneHeightM);
  r.number("cylinder_height_m", f.cylinderHeightM);
  r.number("outlet_height_m", f.outletHeightM);
  r.number("wall_thickness_m", f.wallThicknessM);
  r.number("top_radius_m", f.topRadiusM);
  double halfAngle = 0;
  const bool hasAngle = r.has("half_angle_deg");
  r.number("half_angle_deg", halfAngle);
  if (hasAngle && r.has("top_radius_m")) {
    r.issue("half_angle_deg", "give either top_radius_m or half_angle_deg, not both");
  } else if (hasAngle && r.get("half_angle_deg")->is_number()) {
    if (!(halfAngle > 0 && halfAngle < 89))
      r.issue("half_angle_deg", "must be > 0 and < 89 deg, got " + detail::formatNumber(halfAngle));
    else
      f.topRadiusM = f.outletRadiusM + f.coneHeightM * std::tan(halfAngle * std::numbers::pi / 180.0);
  }
  r.finish();
}

void readColor(ObjectReader& r, std::array<double, 3>& out) {
  const json* v = r.get("color");
  if (!v) return;
  const std::string rule = "must be \"#rrggbb\" or [r, g, b] with components in 0..1, got ";
  if (v->is_string()) {
    const std::string& s = v->get_ref<const std::string&>();
    bool ok = s.size() == 7 && s[0] == '#';
    for (size_t i = 1; ok && i < 7; ++i) ok = std::isxdigit(static_cast<unsigned char>(s[i])) != 0;
    if (!ok) { r.issue("color", rule + detail::describe(*v)); return; }
    for (int c = 0; c < 3; ++c) out[c] = std::stoi(s.substr(1 + 2 * c, 2), nullptr, 16) / 255.0;
    return;
  }
  if (v->is_array() && v->size() == 3) {
    std::array<double, 3> c{};
    bool ok = true;
    for (int i = 0; i < 3 && ok; ++i) {
      ok = (*v)[i].is_number();
      if (ok) c[i] = (*v)[i].get<double>();
      ok = ok && c[i] >= 0 && c[i] <= 1;
    }
    if (ok) { out = c; return; }
  }
  r.issue("color", rule + detail::describe(*v));
}

void readFill(ObjectReader&& r, Fill& f) {
  r.enumeration("mode", f.mode, kFillMode);
  r.number("gate_open_time_s", f.gateOpenTimeS);
  r.number("insertion_rate_grains_per_s", f.insertionRateGrainsPerS);
  r.number("insertion_interval_s", f.insertionIntervalS);
  r.number("lattice_gap_ratio", f.latticeGapRatio);
  {
    ObjectReader src = r.child("source");
    src.enumeration("kind", f.source.kind, kFillSource);
    src.number("centre_x_m", f.source.centreXM);
    src.number("centre_y_m", f.source.centreYM);
    src.number("drop_height_m", f.source.dropHeightM);
    src.number("radius_m", f.source.radiusM);
    src.finish();
  }
  if (const json* layers = r.get("layers")) {
    if (!layers->is_array()) {
      r.issue("layers", "must be an array of layer objects, got " + detail::describe(*layers));
    } else {
      f.layers.clear();
      for (size_t i = 0; i < layers->size(); ++i) {
        const std::string path = r.sub("layers") + "[" + std::to_string(i) + "]";
        const json& lj = (*layers)[i];
        if (!lj.is_object()) { r.issues().push_back({path, "must be a layer object {...}, got " + detail::describe(lj)}); continue; }
        Layer layer;
        layer.name = "layer " + std::to_string(i);
        ObjectReader lr(&lj, path, r.issues());
        lr.string("name", layer.name);
        readColor(lr, layer.colorRgb);
        lr.integer("grain_count", layer.grainCount);
        lr.number("height_m", layer.heightM);
        lr.number("insertion_rate_grains_per_s", layer.insertionRateGrainsPerS);
        lr.finish();
        f.layers.push_back(layer);
      }
    }
  }
  r.finish();
}

void readPlate(ObjectReader&& r, Plate& p) {
  r.number("radius_m", p.radiusM);
  r.number("centre_x_m", p.centreXM);
  r.number("centre_y_m", p.centreYM);
  r.finish();
}

void readDomain(ObjectReader&& r, DomainBox& d) {
  r.vec3("min_m", d.minM);
  r.vec3("max_m", d.maxM);
  r.finish();
}

void readIntegration(ObjectReader&& r, Integration& in) {
  r.enumeration("integrator", in.scheme, kIntegrator);
  r.number("time_step_s", in.timeStepS);
  r.number("sample_interval_s", in.sampleIntervalS);
  const bool frameIntervalGiven = r.has("frame_interval_s");
  r.number("frame_interval_s", in.frameIntervalS);
  r.number("duration_s", in.durationS);
  // Without a frame interval of its own, a long run writes at most
  // kDefaultFramesPerRun frames (a 100 s pour at the 10 ms default would
  // write 10,000 frames: hundreds of GB of a few thousand grains).
  if (!frameIntervalGiven && std::isfinite(in.durationS) && in.durationS > 0)
    in.frameIntervalS = std::max(in.frameIntervalS, in.durationS / kDefaultFramesPerRun);
  r.enumeration("time_step_policy", in.policy, kPolicy);
  r.number("min_steps_per_contact", in.minStepsPerContact);
  r.number("max_overlap_ratio", in.maxOverlapRatio);
  r.finish();
}

void readGrains(ObjectReader& r, Scene& s) {
  const json* grains = r.get("grains");
  if (!grains) return;
  s.hasExplicitGrains = true;
  if (!grains->is_array()) { r.issue("grains", "must be an array of grain objects, got " + detail::describe(*grains)); return; }
  for (size_t i = 0; i < grains->size(); ++i) {
    const std::string path = "grains[" + std::to_string(i) + "]";
    const json& gj = (*grains)[i];
    if (!gj.is_object()) { r.issues().push_back({path, "must be a grain object {...}, got " + detail::describe(gj)}); continue; }
    ExplicitGrain g;
    ObjectReader gr(&gj, path, r.issues());
    if (!gr.has("position_m")) gr.issue("position_m", "is required for an explicit grain ([x, y, z] in m)");
    gr.vec3("position_m", g.positionM);
    gr.vec3("velocity_mps", g.velocityMps);
    gr.vec3("angular_velocity_radps", g.angularVelocityRadps);
    gr.vec4("orientation", g.orientation);
    gr.enumeration("shape", g.shape, kShape);
    gr.integer("layer", g.layer);
    gr.finish();
    s.grains.push_back(g);
  }
}

// ---- writing ---------------------------------------------------------------

json vec(const Vec3d& v) { return json::array({v.x, v.y, v.z}); }
json vec(const Vec4d& v) { return json::array({v.x, v.y, v.z, v.w}); }

json materialJson(const Material& m) {
  return {{"name", m.name}, {"youngs_modulus_pa", m.youngsModulusPa}, {"poisson_ratio", m.poissonRatio},
          {"density_kg_per_m3", m.densityKgPerM3}};
}

json pairJson(const PairProperties& p) {
  json j = json::object();
  for (const PairCoefficient& c : kPairCoefficients) j[std::string(c.key)] = p.*c.member;
  return j;
}

}  // namespace

SceneParse parseScene(const json& j) {
  SceneParse out;
  Issues& is = out.issues;
  Scene& s = out.scene;
  if (!j.is_object()) {
    is.push_back({"(root)", "a scene must be a JSON object {...}, got " + detail::describe(j)});
    return out;
  }
  ObjectReader r(&j, "", is);
  r.string("name", s.name);
  r.vec3("gravity_mps2", s.gravityMps2);
  {
    ObjectReader t = r.child("gravity_tilt");
    t.number("rate_deg_per_s", s.gravityTilt.rateDegPerS);
    t.number("start_s", s.gravityTilt.startS);
    t.number("max_deg", s.gravityTilt.maxDeg);
    t.finish();
  }
  r.unsignedInteger("seed", s.seed);
  {
    ObjectReader m = r.child("materials");
    readMaterial(m.child("grain"), s.grainMaterial);
    readMaterial(m.child("funnel"), s.funnelMaterial);
    readMaterial(m.child("floor"), s.floorMaterial);
    m.finish();
  }
  {
    ObjectReader p = r.child("pairs");
    readPair(p.child("grain_grain"), s.grainGrain);
    readPair(p.child("grain_funnel"), s.grainFunnel);
    readPair(p.child("grain_floor"), s.grainFloor);
    p.finish();
  }
  readContact(r.child("contact"), s.contact);
  readShape(r.child("grain_shape"), s.shape);
  readFunnel(r.child("funnel"), s.funnel);
  readFill(r.child("fill"), s.fill);
  readPlate(r.child("plate"), s.plate);
  readDomain(r.child("domain"), s.domain);
  readIntegration(r.child("integration"), s.integration);
  readSavings(r.child("savings"), s.savings);
  readGrains(r, s);
  r.finish();
  for (SceneIssue& issue : validateScene(s)) {
    // A value that already failed to parse keeps its default; do not report it twice.
    bool seen = false;
    for (const SceneIssue& old : is) seen = seen || old.path == issue.path;
    if (!seen) is.push_back(std::move(issue));
  }
  return out;
}

SceneParse parseSceneText(const std::string& text, const std::string& sourceName) {
  // Syntax errors, overflowing numbers and deep nesting are one issue each (io/json_text.h).
  json j;
  if (std::optional<SceneIssue> bad = parseJsonText(text, sourceName, j)) {
    SceneParse out;
    out.issues.push_back(std::move(*bad));
    return out;
  }
  try {
    return parseScene(j);
  } catch (const std::exception& e) {  // a bug, not the user's: still an issue, never an abort
    SceneParse out;
    out.issues.push_back({sourceName, std::string("cannot read the scene: ") + e.what()});
    return out;
  }
}

SceneParse parseSceneFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    SceneParse out;
    out.issues.push_back({path, "cannot open the scene file (missing or unreadable)"});
    return out;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return parseSceneText(ss.str(), path);
}

json sceneToJson(const Scene& s) {
  json j;
  j["name"] = s.name;
  j["gravity_mps2"] = vec(s.gravityMps2);
  j["gravity_tilt"] = {{"rate_deg_per_s", s.gravityTilt.rateDegPerS},
                       {"start_s", s.gravityTilt.startS},
                       {"max_deg", s.gravityTilt.maxDeg}};
  j["seed"] = s.seed;
  j["materials"] = {{"grain", materialJson(s.grainMaterial)},
                    {"funnel", materialJson(s.funnelMaterial)},
                    {"floor", materialJson(s.floorMaterial)}};
  j["pairs"] = {{"grain_grain", pairJson(s.grainGrain)},
                {"grain_funnel", pairJson(s.grainFunnel)},
                {"grain_floor", pairJson(s.grainFloor)}};
  const ContactModel& c = s.contact;
  j["contact"] = {{"normal", toString(c.normal)},
                  {"elastic_exponent", c.elasticExponent},
                  {"linear_stiffness_n_per_m", c.linearStiffnessNPerM},
                  {"damping", toString(c.damping)},
                  {"damping_exponent", c.dampingExponent},
                  {"paper_damping_factor", c.paperDampingFactor},
                  {"restitution_reference_speed_mps", c.restitutionReferenceSpeedMps},
                  {"clamp_attraction", c.clampAttraction},
                  {"tangential", toString(c.tangential)},
                  {"rolling", toString(c.rolling)}};
  j["grain_shape"] = {{"kind", toString(s.shape.kind)},
                      {"sphere_diameter_m", s.shape.sphereDiameterM},
                      {"child_distance_ratio", s.shape.childDistanceRatio},
                      {"child_distance_spread", s.shape.childDistanceSpread}};
  const Funnel& f = s.funnel;
  j["funnel"] = {{"enabled", f.enabled},
                 {"centre_x_m", f.centreXM},
                 {"centre_y_m", f.centreYM},
                 {"outlet_radius_m", f.outletRadiusM},
                 {"top_radius_m", f.topRadiusM},
                 {"cone_height_m", f.coneHeightM},
                 {"cylinder_height_m", f.cylinderHeightM},
                 {"outlet_height_m", f.outletHeightM},
                 {"wall_thickness_m", f.wallThicknessM}};
  json layers = json::array();
  for (const Layer& l : s.fill.layers)
    layers.push_back({{"name", l.name},
                      {"color", json::array({l.colorRgb[0], l.colorRgb[1], l.colorRgb[2]})},
                      {"grain_count", l.grainCount},
                      {"height_m", l.heightM},
                      {"insertion_rate_grains_per_s", l.insertionRateGrainsPerS}});
  j["fill"] = {{"mode", toString(s.fill.mode)},
               {"gate_open_time_s", s.fill.gateOpenTimeS},
               {"insertion_rate_grains_per_s", s.fill.insertionRateGrainsPerS},
               {"insertion_interval_s", s.fill.insertionIntervalS},
               {"lattice_gap_ratio", s.fill.latticeGapRatio},
               {"source",
                {{"kind", toString(s.fill.source.kind)},
                 {"centre_x_m", s.fill.source.centreXM},
                 {"centre_y_m", s.fill.source.centreYM},
                 {"drop_height_m", s.fill.source.dropHeightM},
                 {"radius_m", s.fill.source.radiusM}}},
               {"layers", layers}};
  j["plate"] = {{"radius_m", s.plate.radiusM}, {"centre_x_m", s.plate.centreXM}, {"centre_y_m", s.plate.centreYM}};
  j["domain"] = {{"min_m", vec(s.domain.minM)}, {"max_m", vec(s.domain.maxM)}};
  const Integration& in = s.integration;
  j["integration"] = {{"integrator", toString(in.scheme)},
                      {"time_step_s", in.timeStepS},
                      {"sample_interval_s", in.sampleIntervalS},
                      {"frame_interval_s", in.frameIntervalS},
                      {"duration_s", in.durationS},
                      {"time_step_policy", toString(in.policy)},
                      {"min_steps_per_contact", in.minStepsPerContact},
                      {"max_overlap_ratio", in.maxOverlapRatio}};
  const Savings& sv = s.savings;
  j["savings"] = {{"sleep", sv.sleep},
                  {"sleep_speed_mps", sv.sleepSpeedMps},
                  {"wake_speed_mps", sv.wakeSpeedMps},
                  {"sleep_time_s", sv.sleepTimeS},
                  {"wake_margin_ratio", sv.wakeMarginRatio},
                  {"wall_culling", sv.wallCulling},
                  {"neighbour_skin_ratio", sv.neighbourSkinRatio}};
  if (s.hasExplicitGrains) {
    json grains = json::array();
    for (const ExplicitGrain& g : s.grains)
      grains.push_back({{"position_m", vec(g.positionM)},
                        {"velocity_mps", vec(g.velocityMps)},
                        {"angular_velocity_radps", vec(g.angularVelocityRadps)},
                        {"orientation", vec(g.orientation)},
                        {"shape", toString(g.shape)},
                        {"layer", g.layer}});
    j["grains"] = grains;
  }
  return j;
}

std::string formatIssue(const SceneIssue& issue) { return issue.path + ": " + issue.message; }

std::string formatIssues(const std::vector<SceneIssue>& issues) {
  std::string s;
  for (const SceneIssue& i : issues) s += formatIssue(i) + "\n";
  return s;
}

std::string defaultSceneText() { return std::string(detail::defaultSceneJsonText()); }

Scene defaultScene() {
  SceneParse p = parseSceneText(defaultSceneText(), "resources/scenes/default.json");
  if (!p.ok()) throw std::logic_error("the built-in default scene does not validate:\n" + formatIssues(p.issues));
  return p.scene;
}

std::string_view toString(NormalModel v) { return nameOf(kNormal, v); }
std::string_view toString(DampingSource v) { return nameOf(kDamping, v); }
std::string_view toString(TangentialModel v) { return nameOf(kTangential, v); }
std::string_view toString(RollingModel v) { return nameOf(kRolling, v); }
std::string_view toString(Integrator v) { return nameOf(kIntegrator, v); }
std::string_view toString(TimeStepPolicy v) { return nameOf(kPolicy, v); }
std::string_view toString(GrainShapeKind v) { return nameOf(kShape, v); }
std::string_view toString(FillMode v) { return nameOf(kFillMode, v); }
std::string_view toString(FillSourceKind v) { return nameOf(kFillSource, v); }

}  // namespace sp::io
