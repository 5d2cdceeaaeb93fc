#pragma once
// The batched pair stage (pair_kernel.h), written once for every
// instruction set: each pair_kernel_<isa>.cpp includes this and instantiates
// it for its xsimd architecture.
//
// The listed pairs of a range of owners are taken a block at a time: a
// first pass over the block's positions finds the pairs in contact (the
// others forget their history at once), then the touching pairs go W at a
// time in list order (a batch may span owners). Each lane gathers its two
// spheres' packed records and the pair's history, the shared law runs on
// the lanes, and the results go back as rows of four reals: the history
// beside the list entry (a vector store), and both sides' force, torque and
// flags summed lane by lane in list order, exactly as the scalar loop sums
// them: the owner's in registers, the partner's into its sums in memory (a
// window of a few thousand spheres ahead, in cache) or, past the chunk,
// into the chunk's spill rows (PairChunk).
#include <algorithm>
#include <bit>
#include <cstdint>
#include <type_traits>

#include "solver/simd/lanes.h"
#include "solver/simd/pair_kernel.h"

namespace sp::simd {

// Lanes from the packed records and the pairs' histories. xsimd 8's
// generic gather takes each index and each element through memory (a store
// and a reload per element: 4-5x the loads), so the lanes are filled from
// plain index arrays instead: scalar loads into an aligned buffer, one
// vector load of it (RecordLoader), or, on AVX2, whole Vec4 loads and a
// transpose (4 x 4 for doubles; for floats two records a register, 8 x 4;
// on AVX-512 two double records or four float ones a register).
template <class Real, class Arch>
struct RecordLoader {
  using lane = xsimd::batch<Real, Arch>;
  static constexpr int W = int(lane::size);
  // The 4 reals at records + at[l] + offset of each lane l, one component
  // per lane batch.
  template <class Index>
  static void load(const Real* records, const Index* at, int offset, lane& x, lane& y, lane& z, lane& w) {
    alignas(64) Real buffer[4][W];
    for (int l = 0; l < W; ++l) {
      const Real* r = records + at[l] + offset;
      buffer[0][l] = r[0];
      buffer[1][l] = r[1];
      buffer[2][l] = r[2];
      buffer[3][l] = r[3];
    }
    x = lane::load_aligned(buffer[0]);
    y = lane::load_aligned(buffer[1]);
    z = lane::load_aligned(buffer[2]);
    w = lane::load_aligned(buffer[3]);
  }
  // The inverse: row l of `rows` is (x[l], y[l], z[l], w[l]).
  [[gnu::always_inline]] static void rows(const lane& x, const lane& y, const lane& z, const lane& w, Real (*rows)[4]) {
    alignas(64) Real buffer[4][W];
    x.store_aligned(buffer[0]);
    y.store_aligned(buffer[1]);
    z.store_aligned(buffer[2]);
    w.store_aligned(buffer[3]);
    for (int l = 0; l < W; ++l)
      for (int c = 0; c < 4; ++c) rows[l][c] = buffer[c][l];
  }
  // The same rows stored straight to to[l] (aligned to four reals; `to` is
  // an array of pointers or a RowsAt).
  template <class To>
  [[gnu::always_inline]] static void storeRows(const lane& x, const lane& y, const lane& z, const lane& w, const To& to) {
    alignas(64) Real buffer[W][4];
    rows(x, y, z, w, buffer);
    for (int l = 0; l < W; ++l) __builtin_memcpy(to[l], buffer[l], 4 * sizeof(Real));
  }
};

#if XSIMD_WITH_AVX2
template <>
struct RecordLoader<double, xsimd::avx2> {
  using lane = xsimd::batch<double, xsimd::avx2>;
  // (a 4 x 4 transpose is its own inverse)
  [[gnu::always_inline]] static void transpose(__m256d r0, __m256d r1, __m256d r2, __m256d r3, __m256d& x, __m256d& y, __m256d& z, __m256d& w) {
    const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);  // x0 x1 z0 z1, y0 y1 w0 w1
    const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
    x = _mm256_permute2f128_pd(t0, t2, 0x20);
    y = _mm256_permute2f128_pd(t1, t3, 0x20);
    z = _mm256_permute2f128_pd(t0, t2, 0x31);
    w = _mm256_permute2f128_pd(t1, t3, 0x31);
  }
  template <class Index>
  [[gnu::always_inline]] static void load(const double* records, const Index* at, int offset, lane& x, lane& y, lane& z, lane& w) {
    __m256d a, b, c, d;
    transpose(_mm256_loadu_pd(records + at[0] + offset), _mm256_loadu_pd(records + at[1] + offset),
              _mm256_loadu_pd(records + at[2] + offset), _mm256_loadu_pd(records + at[3] + offset), a, b, c, d);
    x = a;
    y = b;
    z = c;
    w = d;
  }
  template <class To>
  [[gnu::always_inline]] static void storeRows(const lane& x, const lane& y, const lane& z, const lane& w, const To& to) {
    __m256d r0, r1, r2, r3;
    transpose(x, y, z, w, r0, r1, r2, r3);
    _mm256_store_pd(to[0], r0);
    _mm256_store_pd(to[1], r1);
    _mm256_store_pd(to[2], r2);
    _mm256_store_pd(to[3], r3);
  }
  [[gnu::always_inline]] static void rows(const lane& x, const lane& y, const lane& z, const lane& w, double (*rows)[4]) {
    double* const to[4] = {rows[0], rows[1], rows[2], rows[3]};
    storeRows(x, y, z, w, to);
  }
};

template <>
struct RecordLoader<float, xsimd::avx2> {
  using lane = xsimd::batch<float, xsimd::avx2>;
  // Rows l and l + 4 share a register (low and high half): within each half
  // it is the 4 x 4 transpose of SSE.
  template <class Index>
  [[gnu::always_inline]] static void load(const float* records, const Index* at, int offset, lane& x, lane& y, lane& z, lane& w) {
    const auto pair = [&](int l) {
      return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(records + at[l] + offset)), _mm_loadu_ps(records + at[l + 4] + offset), 1);
    };
    const __m256 r04 = pair(0), r15 = pair(1), r26 = pair(2), r37 = pair(3);
    const __m256 t0 = _mm256_unpacklo_ps(r04, r15), t1 = _mm256_unpackhi_ps(r04, r15);  // x0 x1 y0 y1, z0 z1 w0 w1 (| rows 4, 5)
    const __m256 t2 = _mm256_unpacklo_ps(r26, r37), t3 = _mm256_unpackhi_ps(r26, r37);
    x = _mm256_shuffle_ps(t0, t2, 0x44);
    y = _mm256_shuffle_ps(t0, t2, 0xEE);
    z = _mm256_shuffle_ps(t1, t3, 0x44);
    w = _mm256_shuffle_ps(t1, t3, 0xEE);
  }
  template <class To>
  [[gnu::always_inline]] static void storeRows(const lane& x, const lane& y, const lane& z, const lane& w, const To& to) {
    const __m256 t0 = _mm256_unpacklo_ps(x, y), t1 = _mm256_unpackhi_ps(x, y);  // x0 y0 x1 y1, x2 y2 x3 y3 (| 4-7)
    const __m256 t2 = _mm256_unpacklo_ps(z, w), t3 = _mm256_unpackhi_ps(z, w);
    const __m256 r[4] = {_mm256_shuffle_ps(t0, t2, 0x44), _mm256_shuffle_ps(t0, t2, 0xEE), _mm256_shuffle_ps(t1, t3, 0x44),
                         _mm256_shuffle_ps(t1, t3, 0xEE)};
    for (int l = 0; l < 4; ++l) {
      _mm_store_ps(to[l], _mm256_castps256_ps128(r[l]));
      _mm_store_ps(to[l + 4], _mm256_extractf128_ps(r[l], 1));
    }
  }
  [[gnu::always_inline]] static void rows(const lane& x, const lane& y, const lane& z, const lane& w, float (*rows)[4]) {
    float* to[8];
    for (int l = 0; l < 8; ++l) to[l] = rows[l];
    storeRows(x, y, z, w, to);
  }
};
#endif

#if XSIMD_WITH_AVX512BW
template <>
struct RecordLoader<double, xsimd::avx512bw> {
  using lane = xsimd::batch<double, xsimd::avx512bw>;
  // Records l and l + 2 (l = 0, 1, 4, 5) share a register, low and high
  // half; unpacking pairs them by 128-bit blocks and one block shuffle puts
  // each component's eight in lane order.
  [[gnu::always_inline]] static __m512d twoRecords(const double* low, const double* high) {
    return _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_loadu_pd(low)), _mm256_loadu_pd(high), 1);
  }
  template <class Index>
  [[gnu::always_inline]] static void load(const double* records, const Index* at, int offset, lane& x, lane& y, lane& z, lane& w) {
    const auto r = [&](int l) { return records + at[l] + offset; };
    const __m512d r02 = twoRecords(r(0), r(2)), r13 = twoRecords(r(1), r(3));
    const __m512d r46 = twoRecords(r(4), r(6)), r57 = twoRecords(r(5), r(7));
    const __m512d t0 = _mm512_unpacklo_pd(r02, r13), t1 = _mm512_unpackhi_pd(r02, r13);  // x0 x1 | z0 z1 | x2 x3 | z2 z3, y.. w..
    const __m512d t2 = _mm512_unpacklo_pd(r46, r57), t3 = _mm512_unpackhi_pd(r46, r57);  // (records 4-7)
    x = _mm512_shuffle_f64x2(t0, t2, 0x88);  // blocks 0, 2 of each
    y = _mm512_shuffle_f64x2(t1, t3, 0x88);
    z = _mm512_shuffle_f64x2(t0, t2, 0xDD);  // blocks 1, 3 of each
    w = _mm512_shuffle_f64x2(t1, t3, 0xDD);
  }
  template <class To>
  [[gnu::always_inline]] static void storeRows(const lane& x, const lane& y, const lane& z, const lane& w, const To& to) {
    const __m512d xyEven = _mm512_unpacklo_pd(x, y), xyOdd = _mm512_unpackhi_pd(x, y);  // x0 y0 | x2 y2 | x4 y4 | x6 y6, x1 y1 | ..
    const __m512d zwEven = _mm512_unpacklo_pd(z, w), zwOdd = _mm512_unpackhi_pd(z, w);
    const __m512i first = _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11), second = _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15);
    const __m512d r02 = _mm512_permutex2var_pd(xyEven, first, zwEven), r46 = _mm512_permutex2var_pd(xyEven, second, zwEven);
    const __m512d r13 = _mm512_permutex2var_pd(xyOdd, first, zwOdd), r57 = _mm512_permutex2var_pd(xyOdd, second, zwOdd);
    const auto put = [&](__m512d r, int low, int high) {
      _mm256_store_pd(to[low], _mm512_castpd512_pd256(r));
      _mm256_store_pd(to[high], _mm512_extractf64x4_pd(r, 1));
    };
    put(r02, 0, 2);
    put(r13, 1, 3);
    put(r46, 4, 6);
    put(r57, 5, 7);
  }
  [[gnu::always_inline]] static void rows(const lane& x, const lane& y, const lane& z, const lane& w, double (*rows)[4]) {
    double* to[8];
    for (int l = 0; l < 8; ++l) to[l] = rows[l];
    storeRows(x, y, z, w, to);
  }
};

template <>
struct RecordLoader<float, xsimd::avx512bw> {
  using lane = xsimd::batch<float, xsimd::avx512bw>;
  // Records l, l + 4, l + 8 and l + 12 share a register, one 128-bit block
  // each: within each block it is the 4 x 4 transpose of SSE (as the AVX2
  // unit's two blocks).
  template <class Index>
  [[gnu::always_inline]] static void load(const float* records, const Index* at, int offset, lane& x, lane& y, lane& z, lane& w) {
    const auto four = [&](int l) {
      __m512 v = _mm512_castps128_ps512(_mm_loadu_ps(records + at[l] + offset));
      v = _mm512_insertf32x4(v, _mm_loadu_ps(records + at[l + 4] + offset), 1);
      v = _mm512_insertf32x4(v, _mm_loadu_ps(records + at[l + 8] + offset), 2);
      return _mm512_insertf32x4(v, _mm_loadu_ps(records + at[l + 12] + offset), 3);
    };
    const __m512 r0 = four(0), r1 = four(1), r2 = four(2), r3 = four(3);
    const __m512 t0 = _mm512_unpacklo_ps(r0, r1), t1 = _mm512_unpackhi_ps(r0, r1);  // x0 x1 y0 y1, z0 z1 w0 w1 (a block)
    const __m512 t2 = _mm512_unpacklo_ps(r2, r3), t3 = _mm512_unpackhi_ps(r2, r3);
    x = _mm512_shuffle_ps(t0, t2, 0x44);
    y = _mm512_shuffle_ps(t0, t2, 0xEE);
    z = _mm512_shuffle_ps(t1, t3, 0x44);
    w = _mm512_shuffle_ps(t1, t3, 0xEE);
  }
  template <class To>
  [[gnu::always_inline]] static void storeRows(const lane& x, const lane& y, const lane& z, const lane& w, const To& to) {
    const __m512 t0 = _mm512_unpacklo_ps(x, y), t1 = _mm512_unpackhi_ps(x, y);  // x0 y0 x1 y1, x2 y2 x3 y3 (a block)
    const __m512 t2 = _mm512_unpacklo_ps(z, w), t3 = _mm512_unpackhi_ps(z, w);
    const __m512 r[4] = {_mm512_shuffle_ps(t0, t2, 0x44), _mm512_shuffle_ps(t0, t2, 0xEE), _mm512_shuffle_ps(t1, t3, 0x44),
                         _mm512_shuffle_ps(t1, t3, 0xEE)};
    for (int l = 0; l < 4; ++l) {
      _mm_store_ps(to[l], _mm512_castps512_ps128(r[l]));
      _mm_store_ps(to[l + 4], _mm512_extractf32x4_ps(r[l], 1));
      _mm_store_ps(to[l + 8], _mm512_extractf32x4_ps(r[l], 2));
      _mm_store_ps(to[l + 12], _mm512_extractf32x4_ps(r[l], 3));
    }
  }
  [[gnu::always_inline]] static void rows(const lane& x, const lane& y, const lane& z, const lane& w, float (*rows)[4]) {
    float* to[16];
    for (int l = 0; l < 16; ++l) to[l] = rows[l];
    storeRows(x, y, z, w, to);
  }
};
#endif

// What a lane that continues its owner's sums reads in place of them (pairStageBatched).
template <class Real>
inline constexpr ContactSums<Real> kNothingTaken{};

/// `take ? a : b` computed with masks, behind an empty asm statement that
/// the optimiser cannot see through, so that it stays a conditional move of
/// addresses and is never made a branch.
template <class T>
[[gnu::always_inline]] inline T* chooseWithoutBranch(bool take, T* a, T* b) {
  std::uintptr_t mask = std::uintptr_t(0) - std::uintptr_t(take);
  asm("" : "+r"(mask));
  return reinterpret_cast<T*>((reinterpret_cast<std::uintptr_t>(a) & mask) | (reinterpret_cast<std::uintptr_t>(b) & ~mask));
}

/// The sums' rows of the batched stage: SumRows, and on AVX-512 its add
/// under masks (x, y, z added, w taken from the row where the sum is less:
/// a compare, a masked add and a masked move, where SumRows needs an add,
/// a compare, a blend and two shuffles). The same IEEE operations lane by
/// lane, so the same bits.
template <class Real, class Arch, int Bytes>
struct StageRows : SumRows<Real, Bytes> {};

#if XSIMD_WITH_AVX512BW
template <>
struct StageRows<float, xsimd::avx512bw, 16> : SumRows<float, 16> {
  [[gnu::always_inline]] static void add(row& sum, const row& x) {
    const __m128 s = sum.p[0], v = x.p[0];
    const __mmask8 less = _mm_mask_cmp_ps_mask(0x8, s, v, _CMP_LT_OQ);
    sum.p[0] = _mm_mask_mov_ps(_mm_mask_add_ps(s, 0x7, s, v), less, v);
  }
};
template <>
struct StageRows<double, xsimd::avx512bw, 32> : SumRows<double, 32> {
  [[gnu::always_inline]] static void add(row& sum, const row& x) {
    const __m256d s = sum.p[0], v = x.p[0];
    const __mmask8 less = _mm256_mask_cmp_pd_mask(0x8, s, v, _CMP_LT_OQ);
    sum.p[0] = _mm256_mask_mov_pd(_mm256_mask_add_pd(s, 0x7, s, v), less, v);
  }
};
#endif

/// A destination of rows for RecordLoader::storeRows: row l goes to
/// base + at[l] (the springs, by the pairs' history offsets).
template <class Real>
struct RowsAt {
  Real* base;
  const int* at;
  [[gnu::always_inline]] Real* operator[](int l) const { return base + at[l]; }
};

/// The listed pairs' indices on W lanes: the record offsets the first pass
/// loads (a sphere's record is 16 reals), the touching pairs it keeps (list
/// entry, owner, partner), the pairs' held flags, and the second pass's
/// record and history offsets (a history is 4 reals). Offsets are ints:
/// 16 reals a sphere leave room for 134 million spheres. The generic form
/// goes lane by lane; AVX-512 loads, compresses and stores them as vectors.
template <class Arch, int W>
struct PairIndices {
  static void listed(const int* pairOwner, const int* listPartner, unsigned k0, int count, int* ownerAt, int* partnerAt) {
    if (count == W) {
      for (int l = 0; l < W; ++l) {
        ownerAt[l] = pairOwner[k0 + unsigned(l)] * 16;
        partnerAt[l] = listPartner[k0 + unsigned(l)] * 16;
      }
    } else {
      for (int l = 0; l < W; ++l) {
        const unsigned k = k0 + unsigned(std::min(l, count - 1));  // spare lanes repeat the last pair
        ownerAt[l] = pairOwner[k] * 16;
        partnerAt[l] = listPartner[k] * 16;
      }
    }
  }
  /// Appends the touching lanes' pairs at m, in lane order; the new m.
  static int keepTouching(unsigned touching, unsigned k0, int count, const int* pairOwner, const int* listPartner, unsigned* pairs,
                          int* owners, int* partners, int m) {
    // (each lane writes at the end of the list and advances it by its bit;
    // lanes past count have no bit)
    const auto keep = [&](int l) {
      pairs[m] = k0 + unsigned(l);
      owners[m] = pairOwner[k0 + unsigned(l)];
      partners[m] = listPartner[k0 + unsigned(l)];
      m += int((touching >> l) & 1u);
    };
    if (count == W) {
      for (int l = 0; l < W; ++l) keep(l);
    } else {
      for (int l = 0; l < count; ++l) keep(l);
    }
    return m;
  }
  /// Bit l set where pairHeld of pair k0 + l is not 0 (l < count).
  static unsigned held(const std::uint8_t* pairHeld, unsigned k0, int count) {
    unsigned bits = 0;
    if (count == W) {
      for (int l = 0; l < W; ++l) bits |= unsigned(pairHeld[k0 + unsigned(l)] != 0) << l;
    } else {
      for (int l = 0; l < count; ++l) bits |= unsigned(pairHeld[k0 + unsigned(l)] != 0) << l;
    }
    return bits;
  }
  /// pairHeld of pair k0 + l is 1 where `touching` has bit l, else 0.
  static void setHeld(std::uint8_t* pairHeld, unsigned k0, int count, unsigned touching) {
    for (int l = 0; l < count; ++l) pairHeld[k0 + unsigned(l)] = std::uint8_t((touching >> l) & 1u);
  }
  static void batch(const unsigned* pairs, const int* owners, const int* partners, int* ownerAt, int* partnerAt, int* historyAt) {
    for (int l = 0; l < W; ++l) {
      ownerAt[l] = owners[l] * 16;
      partnerAt[l] = partners[l] * 16;
      historyAt[l] = int(pairs[l]) * 4;
    }
  }
  /// f(partner) for the W list entries from `ahead` that are before end.
  template <class F>
  [[gnu::always_inline]] static void prefetchAhead(const int* listPartner, unsigned ahead, unsigned end, F&& f) {
    if (ahead + unsigned(W) <= end) {
      for (int l = 0; l < W; ++l) f(listPartner[ahead + unsigned(l)]);
    } else {
      for (unsigned k = ahead; k < end; ++k) f(listPartner[k]);
    }
  }
};

#if XSIMD_WITH_AVX512BW
template <int W>
struct PairIndices<xsimd::avx512bw, W> {
  static_assert(W == 8 || W == 16, "8 doubles or 16 floats a batch");
  using Generic = PairIndices<void, W>;
  static __mmask16 valid(int count) { return __mmask16(count >= W ? (1u << W) - 1u : (1u << count) - 1u); }
  // W ints: a zmm of 16 or a ymm of 8 (AVX-512VL), loaded under a mask
  // (lanes past count read 0, sphere 0's record: loaded, never used).
  [[gnu::always_inline]] static auto load(__mmask16 m, const void* from) {
    if constexpr (W == 16) return _mm512_maskz_loadu_epi32(m, from);
    else return _mm256_maskz_loadu_epi32(__mmask8(m), from);
  }
  template <class V>
  [[gnu::always_inline]] static void store(void* to, V v) {
    if constexpr (W == 16) _mm512_storeu_si512(to, v);
    else _mm256_storeu_si256(static_cast<__m256i*>(to), v);
  }
  template <int Shift, class V>
  [[gnu::always_inline]] static V shifted(V v) {
    if constexpr (W == 16) return _mm512_slli_epi32(v, Shift);
    else return _mm256_slli_epi32(v, Shift);
  }
  template <class V>
  [[gnu::always_inline]] static V compressed(unsigned bits, V v) {
    if constexpr (W == 16) return _mm512_maskz_compress_epi32(__mmask16(bits), v);
    else return _mm256_maskz_compress_epi32(__mmask8(bits), v);
  }
  static void listed(const int* pairOwner, const int* listPartner, unsigned k0, int count, int* ownerAt, int* partnerAt) {
    const __mmask16 m = valid(count);
    store(ownerAt, shifted<4>(load(m, pairOwner + k0)));
    store(partnerAt, shifted<4>(load(m, listPartner + k0)));
  }
  static int keepTouching(unsigned touching, unsigned k0, int, const int* pairOwner, const int* listPartner, unsigned* pairs,
                          int* owners, int* partners, int m) {
    // (only touching lanes are kept, and they are before count)
    const __mmask16 all = valid(W);
    if constexpr (W == 16) {
      const __m512i k = _mm512_add_epi32(_mm512_set1_epi32(int(k0)), _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
      store(pairs + m, compressed(touching, k));
    } else {
      const __m256i k = _mm256_add_epi32(_mm256_set1_epi32(int(k0)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
      store(pairs + m, compressed(touching, k));
    }
    store(owners + m, compressed(touching, load(__mmask16(touching) & all, pairOwner + k0)));
    store(partners + m, compressed(touching, load(__mmask16(touching) & all, listPartner + k0)));
    return m + std::popcount(touching);
  }
  static unsigned held(const std::uint8_t* pairHeld, unsigned k0, int count) {
    const __m128i h = _mm_maskz_loadu_epi8(valid(count), pairHeld + k0);
    return unsigned(_mm_test_epi8_mask(h, h));
  }
  static void setHeld(std::uint8_t* pairHeld, unsigned k0, int count, unsigned touching) {
    _mm_mask_storeu_epi8(pairHeld + k0, valid(count), _mm_maskz_set1_epi8(__mmask16(touching), 1));
  }
  static void batch(const unsigned* pairs, const int* owners, const int* partners, int* ownerAt, int* partnerAt, int* historyAt) {
    const __mmask16 all = valid(W);
    store(ownerAt, shifted<4>(load(all, owners)));
    store(partnerAt, shifted<4>(load(all, partners)));
    store(historyAt, shifted<2>(load(all, pairs)));
  }
  template <class F>
  [[gnu::always_inline]] static void prefetchAhead(const int* listPartner, unsigned ahead, unsigned end, F&& f) {
    Generic::prefetchAhead(listPartner, ahead, end, static_cast<F&&>(f));
  }
};
#endif

template <class Real, class Arch>
void pairStageBatched(const PairStageArgs<Real>& a, PairChunk<Real>& chunk) {
  using Lanes = BatchLanes<Real, Arch>;
  using L = Law<Real, Lanes>;
  using lane = typename L::lane;
  using lane3 = typename L::lane3;
  constexpr int W = Lanes::kWidth;
  constexpr int kPrefetchBatches = 3;
  using Index = std::ptrdiff_t;  // a record's first real
  constexpr Index kStride = Index(sizeof(SphereState<Real>) / sizeof(Real));
  constexpr Index kHistoryStride = Index(sizeof(HistoryVector<Real>) / sizeof(Real));
  static_assert(kStride == 16 && kHistoryStride == 4, "records of 16 reals, histories of 4");
  static_assert(sizeof(typename L::PairLaw) == sizeof(a.law), "the same PairLaw layout on lanes");
  const typename L::PairLaw law = std::bit_cast<typename L::PairLaw>(a.law);
  // The arrays in locals: the stage stores through pointers, and the
  // compiler cannot know that they leave `a` alone (it reloaded a.sums
  // after every lane's store).
  const SphereState<Real>* const state = a.state;
  const int* const pairOwner = a.pairOwner;
  const int* const listPartner = a.listPartner;
  HistoryVector<Real>* const pairSpring = a.pairSpring;
  HistoryVector<Real>* const pairRolling = a.pairRolling;
  std::uint8_t* const pairHeld = a.pairHeld;
  ContactSums<Real>* const sums = a.sums;
  const Real* records = reinterpret_cast<const Real*>(state);
  Real* const springs = reinterpret_cast<Real*>(pairSpring);
  Real* const rollingSprings = reinterpret_cast<Real*>(pairRolling);
  const Real damping = a.damping, dt = a.dt;
  const bool history = a.history, rolling = a.rolling, rollingHistory = a.history && a.rollingHistory;

  const int ownerBegin = chunk.ownerBegin, ownerEnd = chunk.ownerEnd;
  ContactSums<Real>* const spillRows = chunk.spillRows;
  int* const spillTarget = chunk.spillTarget;
  unsigned spills = 0;
  const unsigned kBegin = a.listStart[ownerBegin], kEnd = a.listStart[ownerEnd];
  // The chunk's sums start from zero; the owners' are written after every
  // pair, and a pair of another owner than the one before takes up that
  // owner's sums as its partners left them (a select, not a branch: the
  // owner changes after a random count of pairs, and the branch
  // mispredicted on it). A partner is always past its owner, so no
  // partner side lands in the sums the registers hold.
  for (int o = ownerBegin; o < ownerEnd; ++o) sums[o] = ContactSums<Real>{};
  // The owner whose sums are open (none yet), and its sums as two rows
  // (the scalar loop's force and ratio, torque and pile flag).
  using Rows = StageRows<Real, Arch, std::is_same_v<Arch, xsimd::sse2> ? 16 : int(4 * sizeof(Real))>;
  int current = -1;
  typename Rows::row sumForce{}, sumTorque{};
  long contacts = 0;
  using Loader = RecordLoader<Real, Arch>;
  // The pairs are taken a block at a time in two passes: the first finds
  // which listed pairs touch (positions only; a third of a dense pile's
  // listed pairs are within the skin but apart) and lets the others forget,
  // the second runs the law on the touching ones only, W at a time, in list
  // order.
  constexpr int kBlock = 256;
  using Indices = PairIndices<Arch, W>;
  // The touching pairs of a block (their list entries, owners and
  // partners), and room for a batch's spare lanes past the last.
  alignas(64) unsigned touchingPairs[kBlock + W];
  alignas(64) int touchingOwners[kBlock + W], touchingPartners[kBlock + W];
  for (unsigned b0 = kBegin; b0 < kEnd; b0 += unsigned(kBlock)) {
    const unsigned b1 = std::min(kEnd, b0 + unsigned(kBlock));
    int m = 0;
    for (unsigned k0 = b0; k0 < b1; k0 += unsigned(W)) {
      const int count = int(std::min<unsigned>(unsigned(W), b1 - k0));
      alignas(64) int ownerAt[W], partnerAt[W];
      Indices::listed(pairOwner, listPartner, k0, count, ownerAt, partnerAt);
      // Partner records a few batches ahead (the second pass reads them too).
      Indices::prefetchAhead(listPartner, k0 + unsigned(kPrefetchBatches * W), kEnd, [&](int partner) {
        __builtin_prefetch(state + partner);
        if constexpr (sizeof(SphereState<Real>) > 64) __builtin_prefetch(reinterpret_cast<const char*>(state + partner) + 64);
      });
      lane3 xi, xj;
      lane ri, rj;
      Loader::load(records, ownerAt, 0, xi.x, xi.y, xi.z, ri);
      Loader::load(records, partnerAt, 0, xj.x, xj.y, xj.z, rj);
      const lane3 d(xj.x - xi.x, xj.y - xi.y, xj.z - xi.z);
      const lane reach = ri + rj;
      const unsigned lanes = count == W ? ~0u >> (32 - W) : (1u << count) - 1u;
      const unsigned touching = Lanes::bits(!(L::dot(d, d) >= reach * reach)) & lanes;
      // The touching pairs join the list without a branch: about a third of
      // a dense pile's listed pairs are apart, at random, and a branch on
      // it mispredicted (it was a fifth of the stage).
      m = Indices::keepTouching(touching, k0, count, pairOwner, listPartner, touchingPairs, touchingOwners, touchingPartners, m);
      // Not in contact: an open contact forgets its history. A pair apart
      // since it last did so has zero histories already, and they are
      // neither read nor written again (pairHeld is 0: only the pairs that
      // have just come apart are visited). Then pairHeld is 1 for exactly
      // the touching pairs, whose springs the second pass writes.
      if (history) {
        unsigned forget = Indices::held(pairHeld, k0, count) & ~touching;
        while (forget != 0) {
          const unsigned k = k0 + unsigned(std::countr_zero(forget));
          forget &= forget - 1u;
          forgetHistory(pairSpring[k]);
          if (rollingHistory) forgetHistory(pairRolling[k]);
        }
        Indices::setHeld(pairHeld, k0, count, touching);
      }
    }
    // A last batch's spare lanes repeat its last pair: they gather and
    // store the same springs to the same places again; their sums are not
    // added.
    if (m % W != 0)
      for (int q = m; q < (m / W + 1) * W; ++q) {
        touchingPairs[q] = touchingPairs[m - 1];
        touchingOwners[q] = touchingOwners[m - 1];
        touchingPartners[q] = touchingPartners[m - 1];
      }
    for (int q0 = 0; q0 < m; q0 += W) {
      const int count = std::min(W, m - q0);
      const int* const ownerOf = touchingOwners + q0;
      const int* const partnerOf = touchingPartners + q0;
      alignas(64) int ownerAt[W], partnerAt[W], historyAt[W];
      Indices::batch(touchingPairs + q0, ownerOf, partnerOf, ownerAt, partnerAt, historyAt);
      const RowsAt<Real> springAt{history ? springs : nullptr, historyAt};
      const RowsAt<Real> rollingSpringAt{rollingHistory ? rollingSprings : nullptr, historyAt};
      lane3 xi, xj, Xi, Xj, Vi, Vj, Wi, Wj;
      lane ri, rj, pileI, pileJ, unused;
      Loader::load(records, ownerAt, 0, xi.x, xi.y, xi.z, ri);
      Loader::load(records, partnerAt, 0, xj.x, xj.y, xj.z, rj);
      const lane3 d(xj.x - xi.x, xj.y - xi.y, xj.z - xi.z);
      const lane reach = ri + rj;
      const lane dist = Lanes::sqrt(L::dot(d, d));
      const lane3 normal = L::ifElse(dist > lane(Real(0)), d / dist, lane3(lane(Real(0)), lane(Real(0)), lane(Real(1))));  // owner < partner
      const lane overlap = reach - dist;
      const lane3 c = L::contactPoint(xi, ri, normal, overlap);
      Loader::load(records, ownerAt, 4, Vi.x, Vi.y, Vi.z, unused);
      Loader::load(records, ownerAt, 8, Wi.x, Wi.y, Wi.z, unused);
      Loader::load(records, ownerAt, 12, Xi.x, Xi.y, Xi.z, pileI);
      Loader::load(records, partnerAt, 4, Vj.x, Vj.y, Vj.z, unused);
      Loader::load(records, partnerAt, 8, Wj.x, Wj.y, Wj.z, unused);
      Loader::load(records, partnerAt, 12, Xj.x, Xj.y, Xj.z, pileJ);
      const lane3 vci = L::pointVelocity(Vi, Wi, Xi, c);
      const lane3 vcj = L::pointVelocity(Vj, Wj, Xj, c);
      // Each pair's results as rows of four reals: the owner's force with
      // the overlap ratio, its torque (and couple) with the partner's pile
      // flag, the partner's two rows and the springs to keep.
      alignas(64) Real ownForce[W][4], ownTorque[W][4], partnerForce[W][4], partnerTorque[W][4];
      lane3 F, couple(lane(Real(0)));
      if (history) {
        typename L::ContactHistory h;
        Loader::load(springs, historyAt, 0, h.spring.x, h.spring.y, h.spring.z, unused);
        if (rollingHistory)
          Loader::load(rollingSprings, historyAt, 0, h.rollingSpring.x, h.rollingSpring.y, h.rollingSpring.z, unused);
        else
          h.rollingSpring = lane3(lane(Real(0)));
        const typename L::ContactResult r = L::contactWithHistory(law, damping, normal, overlap, vcj - vci, Wi - Wj, h, dt);
        F = r.force;
        couple = r.couple;
        Loader::storeRows(r.history.spring.x, r.history.spring.y, r.history.spring.z, lane(Real(0)), springAt);
        if (rollingHistory)
          Loader::storeRows(r.history.rollingSpring.x, r.history.rollingSpring.y, r.history.rollingSpring.z, lane(Real(0)), rollingSpringAt);
      } else {
        F = L::contactForce(law, damping, normal, overlap, vcj - vci);
      }
      const lane pairRatio = overlap / Lanes::min(ri, rj);
      lane3 torque = L::cross(c - Xi, F);
      const lane3 Fj = F * lane(Real(-1));
      lane3 torqueJ = L::cross(c - Xj, Fj);
      if (rolling) {
        torque = torque + couple;
        torqueJ = torqueJ + couple * lane(Real(-1));
      }
      Loader::rows(F.x, F.y, F.z, pairRatio, ownForce);
      Loader::rows(torque.x, torque.y, torque.z, pileJ, ownTorque);
      Loader::rows(Fj.x, Fj.y, Fj.z, pairRatio, partnerForce);
      Loader::rows(torqueJ.x, torqueJ.y, torqueJ.z, pileI, partnerTorque);
      const auto sumLane = [&](int l) {
        const int owner = ownerOf[l];
        const bool fresh = owner != current;
        current = owner;
        // (the pile flags are 0 or 1, so the larger of two is their or)
        typename Rows::row forceRow, torqueRow, takenForce, takenTorque;
        // A lane of the same owner takes nothing up, and reads a row of
        // zeros instead of the sums the lane before it has just stored: a
        // load from there waited for that store, every lane (the select
        // needs both operands), which chained the lanes.
        // (The address is chosen by arithmetic, hidden from the optimiser:
        // GCC had turned the choice back into a branch, zeroing the rows
        // when the owner continues, and that branch is as random as the
        // owner's run of pairs.)
        const ContactSums<Real>* const taken = chooseWithoutBranch<const ContactSums<Real>>(fresh, &sums[owner], &kNothingTaken<Real>);
        Rows::load(takenForce, &taken->force.x);
        Rows::load(takenTorque, &taken->torque.x);
        Rows::select(sumForce, fresh, takenForce);
        Rows::select(sumTorque, fresh, takenTorque);
        Rows::load(forceRow, ownForce[l]);
        Rows::load(torqueRow, ownTorque[l]);
        Rows::add(sumForce, forceRow);
        Rows::add(sumTorque, torqueRow);
        Rows::store(&sums[owner].force.x, sumForce);
        Rows::store(&sums[owner].torque.x, sumTorque);
        const int partner = partnerOf[l];
        Rows::load(forceRow, partnerForce[l]);
        Rows::load(torqueRow, partnerTorque[l]);
        if (partner < ownerEnd) {
          typename Rows::row partnerSumForce, partnerSumTorque;
          Rows::load(partnerSumForce, &sums[partner].force.x);
          Rows::load(partnerSumTorque, &sums[partner].torque.x);
          Rows::add(partnerSumForce, forceRow);
          Rows::add(partnerSumTorque, torqueRow);
          Rows::store(&sums[partner].force.x, partnerSumForce);
          Rows::store(&sums[partner].torque.x, partnerSumTorque);
        } else {
          Rows::store(&spillRows[spills].force.x, forceRow);
          Rows::store(&spillRows[spills].torque.x, torqueRow);
          spillTarget[spills++] = partner;
        }
      };
      if (count == W) {
#pragma GCC unroll 8
        for (int l = 0; l < W; ++l) sumLane(l);
      } else {
        for (int l = 0; l < count; ++l) sumLane(l);
      }
      contacts += 2 * count;
    }
  }
  chunk.spills = spills;
  chunk.contacts = contacts;
}

}  // namespace sp::simd
