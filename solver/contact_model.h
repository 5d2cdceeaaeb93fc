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
  double tangentialStepS[kPairKinds] = {0, 0, 0};   // 2/7 m_eff / k_t (0: no viscous friction)
  double rayleighStepS = 0;                         // informational
  double stableStepS = 0;                           // min contact duration / minStepsPerContact
  int limitingPair = 0;
  std::string limitedBy = "contact duration";
};

StabilityEstimate estimateStability(const Scene& scene, const PairLawD laws[kPairKinds], const double reducedMass[kPairKinds],
                                    double sphereRadiusM, double maxImpactSpeedMps);

}  // namespace sp
