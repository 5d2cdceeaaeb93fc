// The batched pair stage on SSE2 (2 doubles, 4 floats a batch): every
// x86-64 CPU has it, so it is the fallback where AVX2 is missing.
#include "solver/simd/kick_kernel_impl.h"
#include "solver/simd/pair_kernel_impl.h"

namespace sp::simd {

void pairStageSse2Double(const PairStageArgs<double>& a, PairChunk<double>& c) { pairStageBatched<double, xsimd::sse2>(a, c); }
void pairStageSse2Float(const PairStageArgs<float>& a, PairChunk<float>& c) { pairStageBatched<float, xsimd::sse2>(a, c); }

int kickSse2Double(const KickArgs<double>& a, int b, int e) { return kickBatched<double, xsimd::sse2>(a, b, e); }
int kickSse2Float(const KickArgs<float>& a, int b, int e) { return kickBatched<float, xsimd::sse2>(a, b, e); }

int closingKickSse2Double(const KickArgs<double>& a, int b, int e) { return closingKickBatched<double, xsimd::sse2>(a, b, e); }
int closingKickSse2Float(const KickArgs<float>& a, int b, int e) { return closingKickBatched<float, xsimd::sse2>(a, b, e); }

}  // namespace sp::simd
