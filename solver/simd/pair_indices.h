#pragma once
// The batched pair stage's bookkeeping on W lanes (pair_kernel_impl.h):
// the sums' rows (StageRows), where stored rows go (RowsAt), and the
// listed pairs' indices and offsets (PairIndices), for every instruction set.
#include <bit>
#include <cstdint>

#include "solver/simd/lanes.h"
#include "solver/simd/pair_kernel.h"

namespace sp::simd {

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

}  // namespace sp::simd
