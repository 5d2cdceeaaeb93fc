#pragma once
// SIMD lanes for the shared contact law (solver/contact_law.h): a lane is an
// xsimd batch of Real on one instruction set, its mask the batch's
// comparison result. Every operation is the lane-wise IEEE one (add, mul,
// div, sqrt, min/max, select), so lane l of a batched contact computes
// exactly what the scalar law computes for that contact; the translation
// units that use it are built without FMA contraction for that reason
// (solver/CMakeLists.txt).
#include <cmath>
#include <xsimd/xsimd.hpp>

namespace sp::simd {

template <class Real, class Arch>
struct BatchLanes {
  using lane = xsimd::batch<Real, Arch>;
  using mask = xsimd::batch_bool<Real, Arch>;
  static constexpr int kWidth = int(lane::size);

  static lane sqrt(const lane& x) { return xsimd::sqrt(x); }
  static lane abs(const lane& x) { return xsimd::abs(x); }
  // std::pow per lane: xsimd's pow rounds differently, and this one is only
  // reached for exponents other than 0, 1/4, 1/2, 1 and 3/2.
  static lane pow(const lane& x, const lane& e) {
    alignas(64) Real a[kWidth], b[kWidth];
    x.store_aligned(a);
    e.store_aligned(b);
    for (int l = 0; l < kWidth; ++l) a[l] = std::pow(a[l], b[l]);
    return lane::load_aligned(a);
  }
  // (a < b ? a : b) and (a > b ? a : b), like the scalar built-ins: for a NaN
  // the second operand, as MINPD/MAXPD give it.
  static lane min(const lane& a, const lane& b) { return xsimd::select(a < b, a, b); }
  static lane max(const lane& a, const lane& b) { return xsimd::select(a > b, a, b); }
  static lane select(const mask& c, const lane& a, const lane& b) { return xsimd::select(c, a, b); }
  // Bit l set where lane l of c is true (xsimd 8 has no such call): a mask
  // register on AVX-512, a sign-bit gather (MOVMSK) on AVX2 and SSE2.
  static unsigned bits(const mask& c) {
    using Register = typename mask::register_type;
    const Register r = c;
    if constexpr (sizeof(Register) <= 8) return unsigned(r);  // __mmask8, __mmask16
    else if constexpr (sizeof(Register) == 32 && sizeof(Real) == 8) return unsigned(_mm256_movemask_pd(r));
    else if constexpr (sizeof(Register) == 32) return unsigned(_mm256_movemask_ps(r));
    else if constexpr (sizeof(Real) == 8) return unsigned(_mm_movemask_pd(r));
    else return unsigned(_mm_movemask_ps(r));
  }
};

}  // namespace sp::simd
