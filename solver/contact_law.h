#pragma once
// C++ view of solver/shared/contact_law.glsl: the same text, compiled as
// static members of Law<Real, Lanes> so the float build, the double build,
// the SIMD pair kernel and the GLSL kernels all run one set of formulas.
//
// Lanes says what a per-contact value is (the shared file's lane, lane3,
// lmask): ScalarLanes<Real> (the default) makes it one Real, so lane = real
// and every function takes and returns plain numbers; solver/simd/lanes.h
// makes it a batch of SIMD lanes, one contact each.
#include <algorithm>
#include <cmath>
#include <type_traits>

#include "solver/vec.h"

namespace sp {

template <class Real>
struct ScalarLanes {
  using lane = Real;
  using mask = bool;
};

template <class Real, class Lanes = ScalarLanes<Real>>
struct Law {
  using real = Real;
  using real3 = Vec3<Real>;
  using real4 = Vec4<Real>;
  using uint = unsigned int;
  using lane = typename Lanes::lane;
  using lane3 = Vec3<lane>;
  using lane4 = Vec4<lane>;
  using lmask = typename Lanes::mask;
  static constexpr bool kBatched = !std::is_same_v<lane, Real>;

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
  // The lane select (GLSL: c ? a : b, in gpu_solver.cpp's preamble).
  static real ifElse(bool c, real a, real b) { return c ? a : b; }
  static real3 ifElse(bool c, const real3& a, const real3& b) { return c ? a : b; }

  // The same built-ins on batches of lanes (SIMD kernel only); each is the
  // lane-wise IEEE operation, so a lane computes what the scalar code does.
  static lane sqrt(lane x) requires kBatched { return Lanes::sqrt(x); }
  static lane pow(lane x, lane e) requires kBatched { return Lanes::pow(x, e); }
  static lane min(lane a, lane b) requires kBatched { return Lanes::min(a, b); }
  static lane max(lane a, lane b) requires kBatched { return Lanes::max(a, b); }
  static lane dot(const lane3& a, const lane3& b) requires kBatched { return sp::dot(a, b); }
  static lane3 cross(const lane3& a, const lane3& b) requires kBatched { return sp::cross(a, b); }
  static lane length(const lane3& a) requires kBatched { return Lanes::sqrt(sp::dot(a, a)); }
  static lane dot(const lane4& a, const lane4& b) requires kBatched { return sp::dot(a, b); }
  static lane abs(lane x) requires kBatched { return Lanes::abs(x); }
  static lane ifElse(lmask c, lane a, lane b) requires kBatched { return Lanes::select(c, a, b); }
  static lane3 ifElse(lmask c, const lane3& a, const lane3& b) requires kBatched {
    return lane3(Lanes::select(c, a.x, b.x), Lanes::select(c, a.y, b.y), Lanes::select(c, a.z, b.z));
  }

// Inlined into the force loops: a call per contact, with the 19-scalar
// PairLaw passed by value, cost a fifth of the contact stage.
#define SP_FN static inline __attribute__((always_inline))
#define SP_CONST static constexpr
#include "solver/shared/contact_law.glsl"
#undef SP_FN
#undef SP_CONST
};

}  // namespace sp
