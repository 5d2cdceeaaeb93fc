#include <algorithm>
#include <cmath>
#include <sstream>

#include "solver/backend.h"

namespace sp {

std::string Diagnostic::message() const {
  std::ostringstream os;
  os << "numerical failure at step " << step << ": grain " << grainId << " has " << quantity << " = " << value;
  return os.str();
}

double maxImpactSpeed(const Scene& scene, const std::vector<GrainInit>& grains, int pair) {
  const double g = length(scene.gravityMps2);
  double top = 0, fastest = 0;
  for (const GrainInit& gi : grains) {
    top = std::max(top, gi.positionM.z);
    fastest = std::max(fastest, length(gi.velocityMps) + length(gi.angularVelocityRadps) * boundingRadius(gi.clump));
  }
  return std::sqrt(2.0 * g * std::max(top, 0.0)) + (pair == kGrainGrain ? 2.0 * fastest : fastest);
}

ResolvedModel resolveModel(const Scene& scene, const std::vector<GrainInit>& grains) {
  ResolvedModel m;
  const double radius = 0.5 * scene.shape.sphereDiameterM;
  double grainMass = 0, grainInertia = 0;
  for (const GrainInit& g : grains) {
    grainMass = std::max(grainMass, g.clump.massKg);
    // The smallest principal moment: the stiffest rolling the scene can meet.
    const Vec3d& I = g.clump.principalInertiaKgM2;
    const double smallest = std::min({I.x, I.y, I.z});
    if (smallest > 0 && (grainInertia == 0 || smallest < grainInertia)) grainInertia = smallest;
  }
  if (grainMass == 0) grainMass = scene.grainMaterial.densityKgPerM3 * 4.0 / 3.0 * 3.141592653589793 * radius * radius * radius * 4;
  if (grainInertia == 0) grainInertia = 0.4 * grainMass * radius * radius;
  const double gravity = length(scene.gravityMps2);
  m.reducedMassKg[kGrainGrain] = 0.5 * grainMass;
  m.reducedMassKg[kGrainFunnel] = grainMass;
  m.reducedMassKg[kGrainFloor] = grainMass;

  double vmax = 1e-3, vref[kPairKinds];
  for (int k = 0; k < kPairKinds; ++k) {
    const double v = std::max(maxImpactSpeed(scene, grains, k), 1e-3);
    vmax = std::max(vmax, v);
    vref[k] = scene.contact.restitutionReferenceSpeedMps > 0 ? scene.contact.restitutionReferenceSpeedMps : v;
  }

  const auto resolveAll = [&](double dt) {
    const PairInputs inputs[kPairKinds] = {
        {scene.grainMaterial, scene.grainMaterial, scene.grainGrain, radius, radius, m.reducedMassKg[kGrainGrain], 0.5 * grainInertia, gravity},
        {scene.grainMaterial, scene.funnelMaterial, scene.grainFunnel, radius, 0.0, m.reducedMassKg[kGrainFunnel], grainInertia, gravity},
        {scene.grainMaterial, scene.floorMaterial, scene.grainFloor, radius, 0.0, m.reducedMassKg[kGrainFloor], grainInertia, gravity},
    };
    for (int k = 0; k < kPairKinds; ++k) m.laws[k] = resolvePairLaw(scene.contact, inputs[k], dt, vref[k]);
  };
  const double dt = scene.integration.timeStepS;
  resolveAll(dt);
  m.stability = estimateStability(scene, m.laws, m.reducedMassKg, radius, vmax);
  m.stepS = dt;
  if (dt > m.stability.stableStepS) {
    std::ostringstream os;
    os << "integration.time_step_s = " << dt << " s exceeds the stable step " << m.stability.stableStepS
       << " s, limited by the " << pairKindName(m.stability.limitingPair) << " " << m.stability.limitedBy << " (contact lasts "
       << m.stability.contactDurationS[m.stability.limitingPair] << " s at the largest impact speed " << vmax
       << " m/s, integration.min_steps_per_contact = " << scene.integration.minStepsPerContact << "; tangential limit "
       << m.stability.tangentialStepS[m.stability.limitingPair] << " s, rolling limit "
       << m.stability.rollingStepS[m.stability.limitingPair] << " s)";
    switch (scene.integration.policy) {
      case TimeStepPolicy::Refuse:
        m.refusal = os.str() + "; lower the time step, soften the material, or set integration.time_step_policy to \"warn\" or \"substep\"";
        break;
      case TimeStepPolicy::Warn: m.warnings.push_back(os.str()); break;
      case TimeStepPolicy::Substep: {
        // Sub-stepping to an estimate of ~0 s (extreme stiffness or
        // viscosity) would never finish: refused here, for every front end.
        const double needed = dt / m.stability.stableStepS;
        if (!(m.stability.stableStepS > 0) || !std::isfinite(needed) || needed > kMaxSubsteps) {
          m.refusal = os.str() + "; integration.time_step_policy: \"substep\" would need " +
                      (std::isfinite(needed) ? std::to_string(std::llround(std::ceil(needed))) : std::string("infinitely many")) +
                      " sub-steps per time step, at most " + std::to_string(kMaxSubsteps) +
                      ": lower integration.time_step_s or soften the contacts";
          break;
        }
        m.substeps = static_cast<int>(std::ceil(needed));
        m.stepS = dt / m.substeps;
        resolveAll(m.stepS);  // the paper's damping depends on the step actually taken
        os << "; sub-stepping " << m.substeps << " x " << m.stepS << " s";
        m.warnings.push_back(os.str());
        break;
      }
    }
  }
  return m;
}

}  // namespace sp
