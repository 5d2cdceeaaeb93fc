#pragma once
// The names of the scene file's enumerated keys (docs/scene-format.md), one
// table each, in the order they are offered: the parser, the writer and the
// GUI's choices all read these, so a choice is found by its value, never by
// its place in a list of its own.
#include <string_view>
#include <utility>
#include <vector>

#include "solver/scene.h"

namespace sp::io {

template <class E>
using EnumTable = std::vector<std::pair<std::string_view, E>>;

inline const EnumTable<NormalModel> kNormalModels = {{"hertz", NormalModel::Hertz}, {"linear", NormalModel::Linear}};
inline const EnumTable<DampingSource> kDampingSources = {{"paper", DampingSource::Paper},
                                                         {"restitution", DampingSource::Restitution}};
inline const EnumTable<TangentialModel> kTangentialModels = {{"regularised-coulomb", TangentialModel::RegularisedCoulomb},
                                                             {"mindlin", TangentialModel::Mindlin},
                                                             {"linear-spring", TangentialModel::LinearSpring},
                                                             {"none", TangentialModel::None}};
inline const EnumTable<RollingModel> kRollingModels = {
    {"none", RollingModel::None}, {"constant-torque", RollingModel::ConstantTorque}, {"epsd", RollingModel::Epsd}};
inline const EnumTable<Integrator> kIntegrators = {{"euler", Integrator::Euler},
                                                   {"symplectic-euler", Integrator::SymplecticEuler},
                                                   {"velocity-verlet", Integrator::VelocityVerlet}};
inline const EnumTable<TimeStepPolicy> kTimeStepPolicies = {
    {"refuse", TimeStepPolicy::Refuse}, {"warn", TimeStepPolicy::Warn}, {"substep", TimeStepPolicy::Substep}};
inline const EnumTable<GrainShapeKind> kGrainShapes = {{"tetrahedron", GrainShapeKind::Tetrahedron},
                                                       {"sphere", GrainShapeKind::Sphere}};
inline const EnumTable<FillMode> kFillModes = {{"gate", FillMode::Gate}, {"continuous", FillMode::Continuous}};
inline const EnumTable<FillSourceKind> kFillSources = {{"funnel-top", FillSourceKind::FunnelTop},
                                                       {"apex", FillSourceKind::Apex}};

/// The place of `value` in `table` (-1 if it is not there).
template <class E>
int enumIndex(const EnumTable<E>& table, E value) {
  for (size_t i = 0; i < table.size(); ++i)
    if (table[i].second == value) return int(i);
  return -1;
}

}  // namespace sp::io
