#pragma once
// The coefficients of a material pair (scene keys pairs.grain_grain.*,
// pairs.grain_funnel.*, pairs.grain_floor.*, docs/scene-format.md): one row
// each, with its unit and allowed range. The parser, the writer and the
// validator walk this table, the GUI's Materials dock makes its fields from
// it, and a test holds docs/scene-format.md to its ranges. A new coefficient
// is a row here and a member of PairProperties.
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>

#include "solver/scene.h"

namespace sp::io {

struct PairCoefficient {
  std::string_view key;              // the scene-file key
  double PairProperties::*member;
  std::string_view unit;             // SI; "" for a dimensionless number
  double min, max;                   // allowed range (max = inf: none)
  bool minIncluded;                  // [min or (min
  std::string_view why;              // what the range is for, in the validator's message
  // The GUI's field: its column label, the factor from SI to what it
  // shows, its decimals, its object name's prefix, and which group of
  // the Materials dock holds it (0 "Material pairs", 1 "Tangential and rolling").
  std::string_view label;
  double guiMax;                     // the field's largest value, in SI (where the range has none)
  double guiScale;
  int guiDecimals;
  std::string_view guiName;
  int guiGroup;
  std::string_view usedBy;           // which sub-models read it (the GUI's tooltip)
};

inline constexpr double kNoMax = std::numeric_limits<double>::infinity();

inline const std::array<PairCoefficient, 7> kPairCoefficients = {{
    {"friction", &PairProperties::frictionCoefficient, "", 0, kNoMax, true, "", "μ", 10, 1, 3, "mu", 0,
     "Coulomb friction coefficient (every tangential model)"},
    {"restitution", &PairProperties::restitutionCoefficient, "", 0, 1, false, "the damping uses ln e_n", "e_n", 1, 1, 3, "en", 0,
     "normal coefficient of restitution (damping restitution)"},
    {"tangential_viscosity_ns_per_m", &PairProperties::tangentialViscosityNsPerM, "N s/m", 0, kNoMax, true, "", "k_t (mN·s/m)", 1e3, 1e3, 4,
     "kt", 0, "k_t of the regularised Coulomb law min(mu f_n, k_t |V|)"},
    {"tangential_stiffness_ratio", &PairProperties::tangentialStiffnessRatio, "", 0, 10, false, "k_t / k_n", "k_t/k_n", 10, 1, 4,
     "ktRatio", 1, "k_t / k_n of the mindlin and linear-spring models"},
    {"tangential_damping_ratio", &PairProperties::tangentialDampingRatio, "", 0, 10, true, "", "η_t", 10, 1, 3, "etaT", 1,
     "the tangential dashpot against the normal one (mindlin, linear-spring)"},
    {"rolling_friction", &PairProperties::rollingFriction, "", 0, 1, true, "mu_r", "μ_r", 1, 1, 3, "muR", 1,
     "mu_r: the rolling couple is at most mu_r R* f_n (constant-torque, epsd)"},
    {"rolling_damping_ratio", &PairProperties::rollingDampingRatio, "", 0, 10, true, "", "η_r", 10, 1, 3, "etaR", 1,
     "the rolling dashpot of epsd"},
}};

/// Whether v is in the coefficient's range (and finite).
inline bool inRange(const PairCoefficient& c, double v) {
  if (!std::isfinite(v)) return false;
  if (c.minIncluded ? v < c.min : v <= c.min) return false;
  return v <= c.max;
}

/// The range as the validator says it: ">= 0 N s/m", "> 0 and <= 1 (the damping uses ln e_n)".
std::string rangeRule(const PairCoefficient& c);
/// The range as docs/scene-format.md writes it: "≥ 0", "(0, 1]", "[0, 10]".
std::string rangeDoc(const PairCoefficient& c);

}  // namespace sp::io
