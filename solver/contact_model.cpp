#include "solver/contact_model.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace sp {

const char* pairKindName(int kind) {
  switch (kind) {
    case kGrainGrain: return "grain-grain";
    case kGrainFunnel: return "grain-funnel";
    default: return "grain-floor";
  }
}

double effectiveModulusPa(const Material& a, const Material& b) {
  return 1.0 / ((1.0 - a.poissonRatio * a.poissonRatio) / a.youngsModulusPa +
                (1.0 - b.poissonRatio * b.poissonRatio) / b.youngsModulusPa);
}

double effectiveShearModulusPa(const Material& a, const Material& b) {
  return 1.0 / (2.0 * (2.0 - a.poissonRatio) * (1.0 + a.poissonRatio) / a.youngsModulusPa +
                2.0 * (2.0 - b.poissonRatio) * (1.0 + b.poissonRatio) / b.youngsModulusPa);
}

double restitutionForDampingRatio(double zeta, double beta, double alpha, bool clamp) {
  // x'' = -(x^beta + zeta x^alpha x'), x(0) = 0, x'(0) = 1, until x < 0.
  auto accel = [&](double x, double v) {
    const double xp = std::max(x, 0.0);
    double f = std::pow(xp, beta) + zeta * std::pow(xp, alpha) * v;
    if (clamp) f = std::max(f, 0.0);
    return -f;
  };
  const double h = 2e-4;
  double x = 0, v = 1;
  for (int i = 0; i < 2000000; ++i) {
    const double k1x = v, k1v = accel(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = accel(x + h * k3x, v + h * k3v);
    const double xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (xn <= 0 && i > 0) {
      // Interpolate the velocity at the crossing x = 0.
      const double s = x / (x - xn);
      return -(v + s * (vn - v));
    }
    if (vn <= 0 && clamp && accel(xn, vn) == 0.0) return -vn;  // force vanished: leaves at constant speed
    x = xn;
    v = vn;
  }
  return 0.0;  // never separated: fully damped
}

double dampingRatioForRestitution(double e, double beta, double alpha, bool clamp) {
  if (e >= 1.0) return 0.0;
  double lo = 0.0, hi = 1.0;
  while (restitutionForDampingRatio(hi, beta, alpha, clamp) > e && hi < 1e6) hi *= 2.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (restitutionForDampingRatio(mid, beta, alpha, clamp) > e) lo = mid; else hi = mid;
  }
  return 0.5 * (lo + hi);
}

PairLawD resolvePairLaw(const ContactModel& model, const PairInputs& in, double dtS, double referenceSpeedMps) {
  PairLawD law{};
  const double estar = effectiveModulusPa(in.a, in.b);
  const double invR = 1.0 / in.sphereRadiusA + (in.sphereRadiusB > 0 ? 1.0 / in.sphereRadiusB : 0.0);
  const double rstar = 1.0 / invR;
  if (model.normal == NormalModel::Hertz) {
    law.elasticStiffness = 4.0 / 3.0 * estar * std::sqrt(rstar);
    law.elasticExponent = model.elasticExponent;
  } else {
    law.elasticStiffness = model.linearStiffnessNPerM;
    law.elasticExponent = 1.0;
  }
  law.dampingExponent = model.dampingExponent;
  law.referenceReducedMass = in.reducedMassKg;
  const double e = in.props.restitutionCoefficient;
  if (model.damping == DampingSource::Paper) {
    // k_alpha = -2 m_eff ln(e_n) / (dt * 0.02), exactly as printed.
    law.dampingCoefficient = -2.0 * in.reducedMassKg * std::log(e) / (dtS * model.paperDampingFactor);
    law.dampingMassExponent = 1.0;
  } else {
    // Scale the impact to x'' = -x^beta - zeta x^alpha x' with length
    // L = (m v^2 / k)^(1/(beta+1)) and time L / v: zeta = c L^(alpha+1) / (m v).
    const double beta = law.elasticExponent, alpha = law.dampingExponent;
    const double zeta = dampingRatioForRestitution(e, beta, alpha, model.clampAttraction);
    const double m = in.reducedMassKg, v = referenceSpeedMps;
    const double lengthScale = std::pow(m * v * v / law.elasticStiffness, 1.0 / (beta + 1.0));
    law.dampingCoefficient = zeta * m * v / std::pow(lengthScale, alpha + 1.0);
    law.dampingMassExponent = 1.0 - (alpha + 1.0) / (beta + 1.0);
  }
  law.friction = in.props.frictionCoefficient;
  law.tangentialViscosity = in.props.tangentialViscosityNsPerM;
  law.clampAttraction = model.clampAttraction ? 1 : 0;
  switch (model.tangential) {
    case TangentialModel::None: law.tangentialModel = Law<double>::kTangentialNone; break;
    case TangentialModel::RegularisedCoulomb: law.tangentialModel = Law<double>::kTangentialRegularisedCoulomb; break;
    case TangentialModel::Mindlin: law.tangentialModel = Law<double>::kTangentialMindlin; break;
    case TangentialModel::LinearSpring: law.tangentialModel = Law<double>::kTangentialLinearSpring; break;
  }
  if (model.tangential == TangentialModel::Mindlin) {
    // k_t = 8 G* sqrt(R* overlap), 1/G* = 2(2-nu_i)(1+nu_i)/E_i + 2(2-nu_j)(1+nu_j)/E_j
    const double gstar = effectiveShearModulusPa(in.a, in.b);
    law.tangentialStiffness = 8.0 * gstar * std::sqrt(rstar);
  } else {
    law.tangentialStiffness = in.props.tangentialStiffnessRatio;
  }
  law.tangentialDampingRatio = in.props.tangentialDampingRatio;
  law.rollingModel = model.rolling == RollingModel::ConstantTorque ? Law<double>::kRollingConstantTorque
                     : model.rolling == RollingModel::Epsd        ? Law<double>::kRollingEpsd
                                                                  : Law<double>::kRollingNone;
  law.rollingFriction = in.props.rollingFriction;
  law.effectiveRadius = rstar;
  law.rollingStiffnessFactor = 2.25 * in.props.rollingFriction * in.props.rollingFriction * rstar * rstar;
  law.rollingDampingRatio = in.props.rollingDampingRatio;
  law.rollingInertia = in.reducedInertiaKgM2;
  // constant-torque: below omega_0 the couple is mu_r R* f_n omega_r / omega_0, a
  // viscous couple; omega_0 = mu_r R* (m |g|) dt / I_r keeps that couple from
  // reversing the spin of a grain resting under its own weight in one step.
  law.rollingRegularisation = in.reducedInertiaKgM2 > 0
                                  ? in.props.rollingFriction * rstar * in.reducedMassKg * in.gravityMps2 * dtS / in.reducedInertiaKgM2
                                  : 0.0;
  if (!(law.rollingRegularisation > 0)) law.rollingRegularisation = 1e-9;
  return law;
}

double contactDurationS(const PairLawD& law, double m, double v) {
  if (law.elasticExponent == 1.0) return std::numbers::pi * std::sqrt(m / law.elasticStiffness);
  // Hertz: t_c = 3.218 (m^2 / (k_beta^2 v))^(1/5)
  return 3.2181 * std::pow(m * m / (law.elasticStiffness * law.elasticStiffness * v), 0.2);
}

double peakOverlapM(const PairLawD& law, double m, double v) {
  const double beta = law.elasticExponent;
  return std::pow((beta + 1.0) * m * v * v / (2.0 * law.elasticStiffness), 1.0 / (beta + 1.0));
}

StabilityEstimate estimateStability(const Scene& scene, const PairLawD laws[kPairKinds], const double reducedMass[kPairKinds],
                                    double radius, double vmax) {
  StabilityEstimate s;
  s.maxImpactSpeedMps = vmax;
  s.stableStepS = 1e30;
  for (int k = 0; k < kPairKinds; ++k) {
    s.contactDurationS[k] = contactDurationS(laws[k], reducedMass[k], vmax);
    s.peakOverlapRatio[k] = peakOverlapM(laws[k], reducedMass[k], vmax) / radius;
    const double step = s.contactDurationS[k] / scene.integration.minStepsPerContact;
    if (step < s.stableStepS) { s.stableStepS = step; s.limitingPair = k; s.limitedBy = "contact duration"; }
    // The viscous friction k_t |V| is explicit: it must not reverse the slip
    // within one step, k_t dt / m_t <= 1 with m_t = 2/7 m_eff (a sphere
    // rolling about its contact point).
    const PairLawD& law = laws[k];
    const double mt = (2.0 / 7.0) * reducedMass[k];
    if (law.tangentialModel == Law<double>::kTangentialRegularisedCoulomb && law.tangentialViscosity > 0) {
      s.tangentialStepS[k] = mt / law.tangentialViscosity;
      if (s.tangentialStepS[k] < s.stableStepS) { s.stableStepS = s.tangentialStepS[k]; s.limitingPair = k; s.limitedBy = "tangential viscosity"; }
    }
    // The springs with history are explicit too: their stiffness is largest
    // at the peak overlap of the fastest impact. Symplectic Euler keeps a
    // spring stable up to half-period / dt = pi/2; we ask for
    // min_steps_per_contact / 2 steps per half-period (5 by default, a
    // margin of 3 over that limit): the normal impact is what must be
    // resolved to give its restitution, the springs must stay stable and
    // smooth.
    const double springSteps = 0.5 * scene.integration.minStepsPerContact;
    const double peak = peakOverlapM(law, reducedMass[k], vmax);
    const double kn = Law<double>::normalStiffness(law, peak);
    if (law.tangentialModel == Law<double>::kTangentialMindlin || law.tangentialModel == Law<double>::kTangentialLinearSpring) {
      const double kt = Law<double>::tangentialStiffnessAt(law, peak);
      const double dashpot = Law<double>::dampingFor(law, reducedMass[k]) * Law<double>::powerOf(peak, law.dampingExponent);
      const double gammaT = kn > 0 ? law.tangentialDampingRatio * dashpot * std::sqrt(kt / kn) : 0.0;
      double springStep = kt > 0 ? std::numbers::pi * std::sqrt(mt / kt) / springSteps : 1e30;
      const char* by = "tangential spring";
      if (gammaT > 0 && mt / gammaT < springStep) { springStep = mt / gammaT; by = "tangential dashpot"; }
      s.tangentialStepS[k] = springStep;
      if (springStep < s.stableStepS) { s.stableStepS = springStep; s.limitingPair = k; s.limitedBy = by; }
    }
    if (law.rollingModel == Law<double>::kRollingEpsd && law.rollingInertia > 0) {
      const double kr = law.rollingStiffnessFactor * kn;
      if (kr > 0) {
        s.rollingStepS[k] = std::numbers::pi * std::sqrt(law.rollingInertia / kr) / springSteps;
        if (s.rollingStepS[k] < s.stableStepS) { s.stableStepS = s.rollingStepS[k]; s.limitingPair = k; s.limitedBy = "rolling spring"; }
      }
    }
  }
  const Material& g = scene.grainMaterial;
  const double shear = g.youngsModulusPa / (2.0 * (1.0 + g.poissonRatio));
  s.rayleighStepS = std::numbers::pi * radius * std::sqrt(g.densityKgPerM3 / shear) / (0.1631 * g.poissonRatio + 0.8766);
  return s;
}

}  // namespace sp
