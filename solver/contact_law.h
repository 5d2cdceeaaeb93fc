#pragma once
// C++ view of solver/shared/contact_law.glsl: the same text, compiled as
// static members of Law<Real> so the float build, the double build and the
// GLSL kernels all run one set of formulas.
#include <algorithm>
#include <cmath>

#include "solver/vec.h"

namespace sp {

template <class Real>
struct Law {
  using real = Real;
  using real3 = Vec3<Real>;
  using real4 = Vec4<Real>;
  using uint = unsigned int;

  // GLSL built-ins the shared file uses.
  static real sqrt(real x) { return std::sqrt(x); }
  static real pow(real x, real e) { return std::pow(x, e); }
  static real sin(real x) { return std::sin(x); }
  static real cos(real x) { return std::cos(x); }
  static real abs(real x) { return std::abs(x); }  // without it abs() would be C's int abs(int)
  static real min(real a, real b) { return a < b ? a : b; }
  static real max(real a, real b) { return a > b ? a : b; }
  static real clamp(real x, real lo, real hi) { return std::clamp(x, lo, hi); }
  static real dot(const real3& a, const real3& b) { return sp::dot(a, b); }
  static real3 cross(const real3& a, const real3& b) { return sp::cross(a, b); }
  static real length(const real3& a) { return sp::length(a); }
  static real dot(const real4& a, const real4& b) { return sp::dot(a, b); }
  static real4 normalize(const real4& a) { return sp::normalize(a); }

// Inlined into the force loops: a call per contact, with the 19-scalar
// PairLaw passed by value, cost a fifth of the contact stage.
#define SP_FN static inline __attribute__((always_inline))
#define SP_CONST static constexpr
#include "solver/shared/contact_law.glsl"
#undef SP_FN
#undef SP_CONST
};

}  // namespace sp
