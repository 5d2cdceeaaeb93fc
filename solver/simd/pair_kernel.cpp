// Run-time choice of the batched pair stage (pair_kernel.h).
#include "solver/simd/pair_kernel.h"

#include "solver/simd/kick_kernel.h"

#include <array>
#include <cstdlib>
#include <cstring>

#if defined(SANDPILE_SIMD_X86)
#include <xsimd/config/xsimd_cpuid.hpp>
#endif

namespace sp::simd {

#if defined(SANDPILE_SIMD_X86)
void pairStageAvx512Double(const PairStageArgs<double>&, PairChunk<double>&);
void pairStageAvx512Float(const PairStageArgs<float>&, PairChunk<float>&);
void pairStageAvx2Double(const PairStageArgs<double>&, PairChunk<double>&);
void pairStageAvx2Float(const PairStageArgs<float>&, PairChunk<float>&);
void pairStageSse2Double(const PairStageArgs<double>&, PairChunk<double>&);
void pairStageSse2Float(const PairStageArgs<float>&, PairChunk<float>&);
int kickAvx512Double(const KickArgs<double>&, int, int);
int kickAvx512Float(const KickArgs<float>&, int, int);
int kickAvx2Double(const KickArgs<double>&, int, int);
int kickAvx2Float(const KickArgs<float>&, int, int);
int kickSse2Double(const KickArgs<double>&, int, int);
int kickSse2Float(const KickArgs<float>&, int, int);
int closingKickAvx512Double(const KickArgs<double>&, int, int);
int closingKickAvx512Float(const KickArgs<float>&, int, int);
int closingKickAvx2Double(const KickArgs<double>&, int, int);
int closingKickAvx2Float(const KickArgs<float>&, int, int);
int closingKickSse2Double(const KickArgs<double>&, int, int);
int closingKickSse2Float(const KickArgs<float>&, int, int);
#endif

namespace {

// SANDPILE_SIMD: unset or "auto" the best this CPU has, "off" the scalar
// loop, or one instruction set by name (for tests and benchmarks).
const char* requested() {
  const char* v = std::getenv("SANDPILE_SIMD");
  return v && *v ? v : "auto";
}

#if defined(SANDPILE_SIMD_X86)
// AVX-512 F, CD, DQ, BW and VL, with the operating system saving the
// registers (GCC's check reads XCR0 too; xsimd 8's reads only CPUID).
bool hasAvx512() {
  static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd") &&
                          __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw") &&
                          __builtin_cpu_supports("avx512vl");
  return has;
}
#endif

// The unit of instruction set `isa` of a stage (avx512 and avx2 only where
// this CPU has them), or nullptr.
template <class Stage>
Stage unitFor(const char* isa, Stage avx512, Stage avx2, Stage sse2) {
#if defined(SANDPILE_SIMD_X86)
  if (std::strcmp(isa, "avx512") == 0 && hasAvx512()) return avx512;
  if (std::strcmp(isa, "avx2") == 0 && xsimd::available_architectures().avx2) return avx2;
  if (std::strcmp(isa, "sse2") == 0) return sse2;
#else
  (void)isa;
  (void)avx512;
  (void)avx2;
  (void)sse2;
#endif
  return nullptr;
}

}  // namespace

template <class Real>
PairStage<Real> pairStageFor(const char* isa) {
#if defined(SANDPILE_SIMD_X86)
  if constexpr (sizeof(Real) == 8) return unitFor<PairStage<Real>>(isa, &pairStageAvx512Double, &pairStageAvx2Double, &pairStageSse2Double);
  else return unitFor<PairStage<Real>>(isa, &pairStageAvx512Float, &pairStageAvx2Float, &pairStageSse2Float);
#else
  return unitFor<PairStage<Real>>(isa, nullptr, nullptr, nullptr);
#endif
}

template <class Real>
PairStage<Real> bestPairStage(const char** isa) {
  if (isa) *isa = "scalar";
  const char* want = requested();
  if (std::strcmp(want, "off") == 0) return nullptr;
  // The widest unit first. (Floats took AVX2 before AVX-512 until the
  // first pass listed the touching pairs without a branch: 16 float lanes
  // ran at 0.92x of AVX2's 8 then, 1.15x since; AMD Zen 5, dense pile,
  // docs/performance.md.)
  const auto order = std::array<const char*, 3>{"avx512", "avx2", "sse2"};
  for (const char* candidate : order) {
    if (std::strcmp(want, "auto") != 0 && std::strcmp(want, candidate) != 0) continue;
    if (PairStage<Real> stage = pairStageFor<Real>(candidate)) {
      if (isa) *isa = candidate;
      return stage;
    }
  }
  return nullptr;
}

template <class Real>
KickStage<Real> kickStageFor(const char* isa) {
#if defined(SANDPILE_SIMD_X86)
  if constexpr (sizeof(Real) == 8) return unitFor<KickStage<Real>>(isa, &kickAvx512Double, &kickAvx2Double, &kickSse2Double);
  else return unitFor<KickStage<Real>>(isa, &kickAvx512Float, &kickAvx2Float, &kickSse2Float);
#else
  return unitFor<KickStage<Real>>(isa, nullptr, nullptr, nullptr);
#endif
}

// The pair stage's instruction set (and SANDPILE_SIMD's choice), which the
// kicks take too; nullptr where the pair stage is the scalar loop.
template <class Real>
static const char* pairStageIsa() {
  const char* isa = "scalar";
  return bestPairStage<Real>(&isa) ? isa : nullptr;
}

template <class Real>
KickStage<Real> bestKickStage() {
  const char* isa = pairStageIsa<Real>();
  return isa ? kickStageFor<Real>(isa) : nullptr;
}

template <class Real>
KickStage<Real> closingKickStageFor(const char* isa) {
#if defined(SANDPILE_SIMD_X86)
  if constexpr (sizeof(Real) == 8) return unitFor<KickStage<Real>>(isa, &closingKickAvx512Double, &closingKickAvx2Double, &closingKickSse2Double);
  else return unitFor<KickStage<Real>>(isa, &closingKickAvx512Float, &closingKickAvx2Float, &closingKickSse2Float);
#else
  return unitFor<KickStage<Real>>(isa, nullptr, nullptr, nullptr);
#endif
}

template <class Real>
KickStage<Real> bestClosingKickStage() {
  const char* isa = pairStageIsa<Real>();
  return isa ? closingKickStageFor<Real>(isa) : nullptr;
}

template KickStage<double> closingKickStageFor<double>(const char*);
template KickStage<float> closingKickStageFor<float>(const char*);
template KickStage<double> bestClosingKickStage<double>();
template KickStage<float> bestClosingKickStage<float>();
template KickStage<double> kickStageFor<double>(const char*);
template KickStage<float> kickStageFor<float>(const char*);
template KickStage<double> bestKickStage<double>();
template KickStage<float> bestKickStage<float>();
template PairStage<double> pairStageFor<double>(const char*);
template PairStage<float> pairStageFor<float>(const char*);
template PairStage<double> bestPairStage<double>(const char**);
template PairStage<float> bestPairStage<float>(const char**);

}  // namespace sp::simd
