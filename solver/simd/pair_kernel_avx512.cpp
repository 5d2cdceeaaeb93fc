// The batched pair stage and kick on AVX-512 (8 doubles, 16 floats a
// batch; F, CD, DQ, BW and VL). Built with those flags and without FMA
// contraction (solver/CMakeLists.txt); chosen at run time only on CPUs (and
// operating systems) that have all five (pair_kernel.cpp).
#include "solver/simd/kick_kernel_impl.h"
#include "solver/simd/pair_kernel_impl.h"

namespace sp::simd {

void pairStageAvx512Double(const PairStageArgs<double>& a, PairChunk<double>& c) { pairStageBatched<double, xsimd::avx512bw>(a, c); }
void pairStageAvx512Float(const PairStageArgs<float>& a, PairChunk<float>& c) { pairStageBatched<float, xsimd::avx512bw>(a, c); }

int kickAvx512Double(const KickArgs<double>& a, int b, int e) { return kickBatched<double, xsimd::avx512bw>(a, b, e); }
int kickAvx512Float(const KickArgs<float>& a, int b, int e) { return kickBatched<float, xsimd::avx512bw>(a, b, e); }

int closingKickAvx512Double(const KickArgs<double>& a, int b, int e) { return closingKickBatched<double, xsimd::avx512bw>(a, b, e); }
int closingKickAvx512Float(const KickArgs<float>& a, int b, int e) { return closingKickBatched<float, xsimd::avx512bw>(a, b, e); }

}  // namespace sp::simd
