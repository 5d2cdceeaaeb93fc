// The batched pair stage on AVX2 (4 doubles, 8 floats a batch). Built with
// -mavx2 and without FMA contraction (solver/CMakeLists.txt); chosen at run
// time only on CPUs that have AVX2 (pair_kernel.cpp).
#include "solver/simd/kick_kernel_impl.h"
#include "solver/simd/pair_kernel_impl.h"

namespace sp::simd {

void pairStageAvx2Double(const PairStageArgs<double>& a, PairChunk<double>& c) { pairStageBatched<double, xsimd::avx2>(a, c); }
void pairStageAvx2Float(const PairStageArgs<float>& a, PairChunk<float>& c) { pairStageBatched<float, xsimd::avx2>(a, c); }

int kickAvx2Double(const KickArgs<double>& a, int b, int e) { return kickBatched<double, xsimd::avx2>(a, b, e); }
int kickAvx2Float(const KickArgs<float>& a, int b, int e) { return kickBatched<float, xsimd::avx2>(a, b, e); }

int closingKickAvx2Double(const KickArgs<double>& a, int b, int e) { return closingKickBatched<double, xsimd::avx2>(a, b, e); }
int closingKickAvx2Float(const KickArgs<float>& a, int b, int e) { return closingKickBatched<float, xsimd::avx2>(a, b, e); }

}  // namespace sp::simd
