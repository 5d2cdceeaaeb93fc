#pragma once
// The batched pair stage's lane loads (pair_kernel_impl.h): each lane's
// sphere records and pair history gathered from plain index arrays, and
// rows of four reals stored back, for every instruction set.
#include <cstdint>

#include "solver/simd/lanes.h"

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

}  // namespace sp::simd
