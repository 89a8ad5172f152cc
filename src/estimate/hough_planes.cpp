// Bit-sliced ("plane") Hough counting, AVX-512 (see hough_kernels.hpp).
//
// Hot kernels, written out on purpose: the carry-save adder network and the
// per-block maximum are unrolled by hand (one register per plane), because
// their speed is the point of the plane rebuild.
#include <algorithm>
#include <cstring>

#include "horizon/estimate/hough_kernels.hpp"
#include "hough_simd.hpp"

#if HORIZON_HOUGH_X86
namespace horizon::estimate::detail {
namespace {

// --- bit-sliced counting (AVX-512) ------------------------------------------
// Lane j of a register is θ column 8·block + j; a one-hot word 1 << r marks
// an event's ρ bin r (< 64). Harley–Seal carry-save adders sum 16 events into
// the planes ones/twos/fours/eights plus one "sixteens" word that ripples into
// planes 4..7, so plane p always holds bit p of every bin's count exactly.

#define HORIZON_CSA(h, l, b, c)                              \
  do {                                                       \
    const __m512i csa_l_ = (l);                              \
    (h) = _mm512_ternarylogic_epi64(csa_l_, (b), (c), 0xE8); \
    (l) = _mm512_ternarylogic_epi64(csa_l_, (b), (c), 0x96); \
  } while (0)

/// One-hot words (1 << ρ bin) of event i in the 8 columns from k0; zero past the rows.
template <bool kChecked, bool kIndexed>
HORIZON_TARGET_AVX512 HORIZON_ALWAYS_INLINE __m512i one_hot_avx512(const std::uint8_t* rho8, std::size_t stride,
                                                                   const std::uint16_t* index, std::size_t rows,
                                                                   __m512i one, std::size_t i) noexcept {
  if (kChecked && i >= rows) return _mm512_setzero_si512();
  const std::uint8_t* row = rho8 + (kIndexed ? index[i] : i) * stride;
  std::int64_t r8;
  std::memcpy(&r8, row, sizeof r8);
  return _mm512_sllv_epi64(one, _mm512_cvtepu8_epi64(_mm_cvtsi64_si128(r8)));
}

/// Half a Harley–Seal step: 8 events (i .. i + 7) into ones, twos, fours; eights out.
template <bool kChecked, bool kIndexed>
HORIZON_TARGET_AVX512 HORIZON_ALWAYS_INLINE void csa8_avx512(const std::uint8_t* rho8, std::size_t stride,
                                                             const std::uint16_t* index, std::size_t rows, __m512i one,
                                                             std::size_t i, __m512i& ones, __m512i& twos,
                                                             __m512i& fours, __m512i& eights) noexcept {
#define hot(q) one_hot_avx512<kChecked, kIndexed>(rho8, stride, index, rows, one, i + (q))
  __m512i twos_a, twos_b, fours_a, fours_b;
  HORIZON_CSA(twos_a, ones, hot(0), hot(1));
  HORIZON_CSA(twos_b, ones, hot(2), hot(3));
  HORIZON_CSA(fours_a, twos, twos_a, twos_b);
  HORIZON_CSA(twos_a, ones, hot(4), hot(5));
  HORIZON_CSA(twos_b, ones, hot(6), hot(7));
  HORIZON_CSA(fours_b, twos, twos_a, twos_b);
  HORIZON_CSA(eights, fours, fours_a, fours_b);
#undef hot
}

/// Harley–Seal step: 16 events (i .. i + 15) into ones..eights, sixteens out.
template <bool kChecked, bool kIndexed>
HORIZON_TARGET_AVX512 HORIZON_ALWAYS_INLINE void csa16_avx512(const std::uint8_t* rho8, std::size_t stride,
                                                              const std::uint16_t* index, std::size_t rows, __m512i one,
                                                              std::size_t i, __m512i& ones, __m512i& twos,
                                                              __m512i& fours, __m512i& eights,
                                                              __m512i& sixteens) noexcept {
  __m512i eights_a, eights_b;
  csa8_avx512<kChecked, kIndexed>(rho8, stride, index, rows, one, i, ones, twos, fours, eights_a);
  csa8_avx512<kChecked, kIndexed>(rho8, stride, index, rows, one, i + 8, ones, twos, fours, eights_b);
  HORIZON_CSA(sixteens, eights, eights_a, eights_b);
}

/// plane += carry (bitwise, 64 bins per lane), the carry out replaces carry.
HORIZON_TARGET_AVX512 HORIZON_ALWAYS_INLINE void half_add_avx512(__m512i& plane, __m512i& carry) noexcept {
  const __m512i out = _mm512_and_si512(plane, carry);
  plane = _mm512_xor_si512(plane, carry);
  carry = out;
}

/// Planes of one 8-column block (rho8 already offset to the block's columns).
template <bool kIndexed>
HORIZON_TARGET_AVX512 HORIZON_ALWAYS_INLINE void planes_block_avx512(const std::uint8_t* rho8, std::size_t stride,
                                                                     const std::uint16_t* index, std::size_t rows,
                                                                     std::uint64_t* out) noexcept {
  const __m512i one = _mm512_set1_epi64(1);
  const __m512i zero = _mm512_setzero_si512();
  __m512i ones = zero, twos = zero, fours = zero, eights = zero;
  __m512i p4 = zero, p5 = zero, p6 = zero, p7 = zero, p8 = zero, p9 = zero;
  for (std::size_t i = 0; i < rows; i += 16) {
    __m512i sixteens;
    if (i + 16 <= rows) {
      csa16_avx512<false, kIndexed>(rho8, stride, index, rows, one, i, ones, twos, fours, eights, sixteens);
    } else {
      csa16_avx512<true, kIndexed>(rho8, stride, index, rows, one, i, ones, twos, fours, eights, sixteens);
    }
    // Ripple the sixteens into planes 4..9 (counts ≤ 1023: no carry out of 9).
    __m512i c = sixteens;
    half_add_avx512(p4, c);
    half_add_avx512(p5, c);
    half_add_avx512(p6, c);
    half_add_avx512(p7, c);
    half_add_avx512(p8, c);
    p9 = _mm512_xor_si512(p9, c);
  }
  static_assert(kHoughPlanes == 10);
  const __m512i pl[kHoughPlanes] = {ones, twos, fours, eights, p4, p5, p6, p7, p8, p9};
  for (std::size_t p = 0; p < kHoughPlanes; ++p) std::memcpy(out + p * kHoughColumnBlock, &pl[p], sizeof(__m512i));
}

}  // namespace

HORIZON_TARGET_AVX512 std::size_t planes_build_peak_avx512(const std::uint8_t* rho8, std::size_t stride,
                                                           const std::uint16_t* index, std::size_t rows,
                                                           std::size_t columns, std::size_t n_rho,
                                                           std::uint64_t* planes, int& max_count) noexcept {
  constexpr std::size_t kW = kHoughColumnBlock;
  const std::size_t blocks = (columns + kW - 1) / kW;
  for (std::size_t b = 0; b < blocks; ++b) {
    std::uint64_t* out = planes + b * kHoughBlockWords;
    if (index != nullptr) {
      planes_block_avx512<true>(rho8 + b * kW, stride, index, rows, out);
    } else {
      planes_block_avx512<false>(rho8 + b * kW, stride, index, rows, out);
    }
  }
  // Bit-sliced maximum per column: from the top plane down, keep the bins that
  // have the bit whenever any candidate has it; the survivors hold the column
  // maximum. Blocks are independent chains (interleaved by the core); each
  // block's column maxima and survivors are kept after its planes.
  __m512i vmax = _mm512_setzero_si512();
  for (std::size_t b = 0; b < blocks; ++b) {
    std::uint64_t* blk = planes + b * kHoughBlockWords;
    __m512i cand = _mm512_set1_epi64(-1);
    __m512i value = _mm512_setzero_si512();
    for (std::size_t q = kHoughPlanes; q-- > 0;) {
      __m512i pq;
      std::memcpy(&pq, blk + q * kW, sizeof pq);
      const __m512i t = _mm512_and_si512(pq, cand);
      const __mmask8 nz = _mm512_test_epi64_mask(t, t);
      cand = _mm512_mask_mov_epi64(cand, nz, t);
      value = _mm512_mask_or_epi64(value, nz, value, _mm512_set1_epi64(std::int64_t{1} << q));
    }
    // Padding columns (every event in one bin) must never win.
    const std::size_t valid = std::min(kW, columns - b * kW);
    value = _mm512_maskz_mov_epi64(static_cast<__mmask8>((1U << valid) - 1U), value);
    vmax = _mm512_max_epu64(vmax, value);
    std::memcpy(blk + kHoughPlanes * kW, &value, sizeof value);
    std::memcpy(blk + (kHoughPlanes + 1) * kW, &cand, sizeof cand);
  }
  const std::uint64_t m = _mm512_reduce_max_epu64(vmax);
  const __m512i target = _mm512_set1_epi64(static_cast<std::int64_t>(m));
  max_count = static_cast<int>(m);
  // The first column holding it (ties: lowest column, then lowest bin).
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::uint64_t* blk = planes + b * kHoughBlockWords;
    __m512i value;
    std::memcpy(&value, blk + kHoughPlanes * kW, sizeof value);
    const __mmask8 eq = _mm512_cmpeq_epi64_mask(value, target);
    if (eq == 0) continue;
    const auto j = static_cast<std::size_t>(__builtin_ctz(eq));
    return (b * kW + j) * n_rho + static_cast<std::size_t>(__builtin_ctzll(blk[(kHoughPlanes + 1) * kW + j]));
  }
  return 0;  // unreachable: some column holds the maximum
}
#undef HORIZON_CSA

/// Writes the counts held in planes into the θ-major array (64 entries per
/// column from k·n_rho on: needs 64 − n_rho entries of slack after the last
/// column; columns are written in order, so each overwrites the previous
/// column's zero tail).
HORIZON_TARGET_AVX512 void planes_to_counts_avx512(const std::uint64_t* planes, std::size_t columns, std::size_t n_rho,
                                                   std::uint16_t* counts) noexcept {
  for (std::size_t k = 0; k < columns; ++k) {
    const std::uint64_t* col = planes + (k / kHoughColumnBlock) * kHoughBlockWords + k % kHoughColumnBlock;
    // Counts up to 1023: 16-bit lanes, bins 0..31 and 32..63.
    __m512i lo = _mm512_setzero_si512();
    __m512i hi = _mm512_setzero_si512();
    for (std::size_t p = 0; p < kHoughPlanes; ++p) {
      const std::uint64_t word = col[p * kHoughColumnBlock];
      const __m512i bit = _mm512_set1_epi16(static_cast<short>(1U << p));
      lo = _mm512_mask_add_epi16(lo, static_cast<__mmask32>(word), lo, bit);
      hi = _mm512_mask_add_epi16(hi, static_cast<__mmask32>(word >> 32), hi, bit);
    }
    std::memcpy(counts + k * n_rho, &lo, sizeof lo);
    std::memcpy(counts + k * n_rho + 32, &hi, sizeof hi);
  }
}

}  // namespace horizon::estimate::detail
#endif
