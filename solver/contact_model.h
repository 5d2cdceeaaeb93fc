#pragma once
// Resolves the scene's contact sub-models (normal, damping, tangential) and
// materials into the per-pair coefficients the kernels use, and estimates the
// stable time step from the stiffest contact the scene can meet.
#include <string>
#include <vector>

#include "solver/contact_law.h"
#include "solver/scene.h"

namespace sp {

using PairLawD = Law<double>::PairLaw;

enum PairKind { kGrainGrain = 0, kGrainFunnel = 1, kGrainFloor = 2, kPairKinds = 3 };
const char* pairKindName(int kind);

/// 1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j  [Pa]
double effectiveModulusPa(const Material& a, const Material& b);
/// 1/G* = 2(2 - nu_i)(1 + nu_i)/E_i + 2(2 - nu_j)(1 + nu_j)/E_j  [Pa] (Mindlin)
double effectiveShearModulusPa(const Material& a, const Material& b);

/// Dimensionless damping zeta of x'' = -x^beta - zeta x^alpha x' (impact at
/// x' = 1) that rebounds with restitution e; clamped force (no attraction)
/// when clamp is true. Solved by bisection on an RK4 integration.
double dampingRatioForRestitution(double restitution, double elasticExponent, double dampingExponent, bool clamp);
/// Restitution of that dimensionless collision for a given zeta.
double restitutionForDampingRatio(double zeta, double elasticExponent, double dampingExponent, bool clamp);

struct PairInputs {
  Material a, b;
  PairProperties props;
  double sphereRadiusA = 0, sphereRadiusB = 0;  // B = 0 means a wall (infinite radius)
  double reducedMassKg = 0;
  double reducedInertiaKgM2 = 0;  // rolling: reduced moment of inertia of the pair (1/I = 1/I_a + 1/I_b; a wall is infinite)
  double gravityMps2 = 9.81;      // |g|, for the constant-torque regularisation
};

/// The coefficients of one pair. dt is the integration step (the paper's
/// damping depends on it); referenceSpeed calibrates restitution damping.
PairLawD resolvePairLaw(const ContactModel& model, const PairInputs& in, double dtS, double referenceSpeedMps);

/// Hertz (or linear) contact duration and peak overlap of a binary impact.
double contactDurationS(const PairLawD& law, double reducedMassKg, double impactSpeedMps);
double peakOverlapM(const PairLawD& law, double reducedMassKg, double impactSpeedMps);

struct StabilityEstimate {
  double maxImpactSpeedMps = 0;
  double contactDurationS[kPairKinds] = {0, 0, 0};
  double peakOverlapRatio[kPairKinds] = {0, 0, 0};  // peak overlap / sphere radius at the max impact speed
  // regularised-coulomb: 2/7 m_eff / k_t (the viscous slip must not reverse in a step);
  // mindlin / linear-spring: the tangential spring's half period at the peak
  // overlap / (minStepsPerContact / 2), or m_t / gamma_t if smaller (0: no limit).
  double tangentialStepS[kPairKinds] = {0, 0, 0};
  double rollingStepS[kPairKinds] = {0, 0, 0};      // epsd: pi sqrt(I_r / k_r) / (minStepsPerContact / 2) (0: no limit)
  double rayleighStepS = 0;                         // informational
  double stableStepS = 0;                           // min contact duration / minStepsPerContact
  int limitingPair = 0;
  std::string limitedBy = "contact duration";
};

StabilityEstimate estimateStability(const Scene& scene, const PairLawD laws[kPairKinds], const double reducedMass[kPairKinds],
                                    double sphereRadiusM, double maxImpactSpeedMps);

}  // namespace sp
