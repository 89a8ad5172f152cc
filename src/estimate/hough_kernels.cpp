// The Hough vote and scan kernels and their ISA dispatch (see hough_kernels.hpp).
//
// Hot kernels, written out on purpose: each is one short loop over 8- or
// 16-column blocks whose shape (register-resident tables, no FMA contraction,
// narrowing in registers) is what makes it fast and bit-exact.
#include "horizon/estimate/hough_kernels.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include "hough_simd.hpp"

// The hot kernels are written once with GNU vector extensions (GCC, clang)
// and compiled three times on x86-64: for the baseline ISA, for AVX2 and for
// AVX-512 (F/BW/VL), chosen per HoughKernels object. AVX2 gives native
// 8-float arithmetic, the u16 narrowing in one pack and an unsigned 16-bit max
// (vpmaxuw); AVX-512 gives 16-float arithmetic and the bit-sliced "plane"
// counting (carry-save adders with vpternlogq, one-hot words with vpsllvq).
// FMA must never contract u·cos + v·sin (an earlier AVX-512 build did and
// changed bins): AVX-512 implies FMA, so its kernel launders each product
// through an empty asm, which forces it to be rounded to float first. Every
// build rounds every product and sum alike, so the bins are bit-identical
// whichever runs (tests/estimate/hough_accumulator_test.cpp checks against
// scalar floats under every ISA the CPU has).

namespace horizon::estimate {
namespace {

using detail::BinsJob;

/// W lanes of float, int32, uint16, uint8 (GNU vector extensions; a dependent
/// vector_size needs the typedef form).
template <int W>
struct Vec {
  typedef float F __attribute__((vector_size(4 * W)));
  typedef std::int32_t I __attribute__((vector_size(4 * W)));
  typedef std::uint16_t U __attribute__((vector_size(2 * W)));
  typedef std::uint8_t B __attribute__((vector_size(W)));
};

/// One block of W columns at k0 (W = 8 or 16) of one event.
template <bool kBarrier, int W>
HORIZON_ALWAYS_INLINE void rho_bins_block(const BinsJob job, std::size_t k0, float u_px, float v_px, std::uint16_t* out,
                                          std::uint8_t* rho8) noexcept {
  // ρ/Δρ + offset + 0.5 is ≥ 0.5 inside the max_rho disk, so truncation = floor.
  using F = typename Vec<W>::F;
  using I = typename Vec<W>::I;
  using U = typename Vec<W>::U;
  using B = typename Vec<W>::B;
  // Scalar-vector arithmetic broadcasts (one vbroadcast each).
  const F uu = F{} + u_px;
  const F vv = F{} + v_px;
  const F bb = F{} + job.bias;
  const I lo = I{};
  const I hi = I{} + job.max_bin;
  F cc;
  F ss;
  std::memcpy(&cc, job.cos_scaled + k0, sizeof cc);
  std::memcpy(&ss, job.sin_scaled + k0, sizeof ss);
  F pu = uu * cc;
  F pv = vv * ss;
  if constexpr (kBarrier) {
    // Rounded products, never fused into an FMA with the sum. clang checks an
    // asm operand against this (untargeted) function, where a 512-bit "v"
    // register does not exist; it never fuses across statements (its
    // -ffp-contract=on), so it needs no barrier.
#if !defined(__clang__)
    asm("" : "+v"(pu));
    asm("" : "+v"(pv));
#endif
  }
  I idx = __builtin_convertvector(pu + pv + bb, I);
  // Clamp so a caller that breaks the |ρ| ≤ max_rho precondition cannot
  // write outside the counts (two vector ops per block).
  idx = idx < lo ? lo : idx;
  idx = idx > hi ? hi : idx;
  if (rho8 != nullptr) {
    B r8 = __builtin_convertvector(idx, B);
    if constexpr (kBarrier) {
      // Narrow in a register, then a plain store (the narrowing store
      // vpmovdb m, zmm is slow on Zen). A speed hint only; clang cannot put
      // an 8-byte vector in a "v" operand.
#if !defined(__clang__)
      asm("" : "+v"(r8));
#endif
    }
    std::memcpy(rho8 + k0, &r8, sizeof r8);
  }
  if (out == nullptr) return;
  if (job.column_base != nullptr) {
    I base;
    std::memcpy(&base, job.column_base + k0, sizeof base);
    idx += base;  // flat index k·n_rho + bin (< 65536 by construction)
  }
  const U o = __builtin_convertvector(idx, U);
  std::memcpy(out + k0, &o, sizeof o);
}

/// Bins of n events whose (u, v) floats are at uv + i·uv_stride bytes.
template <bool kWide>
HORIZON_ALWAYS_INLINE void rho_bins_kernel(const BinsJob job, const float* uv, std::size_t uv_stride,
                                           std::size_t n) noexcept {
  // job is a by-value copy: its fields stay in registers across the stores.
  const char* at = reinterpret_cast<const char*>(uv);
  for (std::size_t i = 0; i < n; ++i, at += uv_stride) {
    float pt[2];
    std::memcpy(pt, at, sizeof pt);
    std::uint16_t* out = job.out != nullptr ? job.out + i * job.stride : nullptr;
    std::uint8_t* rho8 = job.rho8 != nullptr ? job.rho8 + i * job.stride : nullptr;
    std::size_t k0 = 0;
    if constexpr (kWide) {
      for (; k0 + 16 <= job.columns; k0 += 16) rho_bins_block<true, 16>(job, k0, pt[0], pt[1], out, rho8);
    }
    for (; k0 < job.columns; k0 += kHoughColumnBlock) rho_bins_block<kWide, 8>(job, k0, pt[0], pt[1], out, rho8);
  }
}

HORIZON_ALWAYS_INLINE std::size_t max_scan_kernel(const std::uint16_t* counts, std::size_t n,
                                                  std::uint16_t& max_count) noexcept {
  // Vectors of 16 counts: pass 1 finds the maximum, pass 2 the first vector
  // holding it (then the bin inside). n is a multiple of kHoughScanBlock (32).
  using V = std::uint16_t __attribute__((vector_size(32)));
  using S = std::int16_t __attribute__((vector_size(32)));
  constexpr std::size_t kLanes = sizeof(V) / sizeof(std::uint16_t);
  static_assert(kHoughScanBlock % (2 * kLanes) == 0);
  V m0 = {};
  V m1 = {};
  for (std::size_t b = 0; b < n; b += 2 * kLanes) {
    V x;
    V y;
    std::memcpy(&x, counts + b, sizeof x);
    std::memcpy(&y, counts + b + kLanes, sizeof y);
    m0 = m0 > x ? m0 : x;
    m1 = m1 > y ? m1 : y;
  }
  m0 = m0 > m1 ? m0 : m1;
  std::uint16_t m = 0;
  for (std::size_t j = 0; j < kLanes; ++j) m = std::max(m, static_cast<std::uint16_t>(m0[j]));
  V target;
  for (std::size_t j = 0; j < kLanes; ++j) target[j] = m;
  std::size_t at = 0;
  for (std::size_t b = 0; b < n; b += kLanes) {
    V x;
    std::memcpy(&x, counts + b, sizeof x);
    const S eq = x == target;
    std::uint64_t w[4];
    std::memcpy(w, &eq, sizeof w);
    if ((w[0] | w[1] | w[2] | w[3]) == 0) continue;
    for (std::size_t j = 0; j < kLanes; ++j) {
      if (counts[b + j] == m) {
        at = b + j;
        break;
      }
    }
    break;
  }
  max_count = m;
  return at;
}

__attribute__((noinline)) void rho_bins_generic(const BinsJob& job, const float* uv, std::size_t uv_stride,
                                                std::size_t n) noexcept {
  rho_bins_kernel<false>(job, uv, uv_stride, n);
}
std::size_t max_scan_generic(const std::uint16_t* counts, std::size_t n, std::uint16_t& m) noexcept {
  return max_scan_kernel(counts, n, m);
}
#if HORIZON_HOUGH_X86
HORIZON_TARGET_AVX2 void rho_bins_avx2(const BinsJob& job, const float* uv, std::size_t uv_stride,
                                       std::size_t n) noexcept {
  rho_bins_kernel<false>(job, uv, uv_stride, n);
}
HORIZON_TARGET_AVX2 std::size_t max_scan_avx2(const std::uint16_t* counts, std::size_t n, std::uint16_t& m) noexcept {
  return max_scan_kernel(counts, n, m);
}
HORIZON_TARGET_AVX512 void rho_bins_avx512(const BinsJob& job, const float* uv, std::size_t uv_stride,
                                           std::size_t n) noexcept {
  rho_bins_kernel<true>(job, uv, uv_stride, n);
}

/// Byte ρ bins only (the plane accumulator's rows), AVX-512: the column
/// tables stay in registers for up to kZ 16-column blocks plus an 8-column
/// tail; per event and block 2 mul, 2 add, convert, clamp, narrow, store.
template <std::size_t kZ, bool kTail>
HORIZON_TARGET_AVX512 void rho8_bins_fixed_avx512(const BinsJob& job, const float* uv, std::size_t uv_stride,
                                                  std::size_t n) noexcept {
  __m512 cz[kZ > 0 ? kZ : 1];
  __m512 sz[kZ > 0 ? kZ : 1];
  for (std::size_t z = 0; z < kZ; ++z) {
    cz[z] = _mm512_loadu_ps(job.cos_scaled + 16 * z);
    sz[z] = _mm512_loadu_ps(job.sin_scaled + 16 * z);
  }
  const __m256 ct = kTail ? _mm256_loadu_ps(job.cos_scaled + 16 * kZ) : _mm256_setzero_ps();
  const __m256 st = kTail ? _mm256_loadu_ps(job.sin_scaled + 16 * kZ) : _mm256_setzero_ps();
  const __m512 bz = _mm512_set1_ps(job.bias);
  const __m512i hz = _mm512_set1_epi32(job.max_bin);
  const __m512i zz = _mm512_setzero_si512();
  const char* at = reinterpret_cast<const char*>(uv);
  std::uint8_t* row = job.rho8;
  for (std::size_t i = 0; i < n; ++i, at += uv_stride, row += job.stride) {
    float pt[2];
    std::memcpy(pt, at, sizeof pt);
    const __m512 u = _mm512_set1_ps(pt[0]);
    const __m512 v = _mm512_set1_ps(pt[1]);
    for (std::size_t z = 0; z < kZ; ++z) {
      __m512 a = _mm512_mul_ps(u, cz[z]);
      __m512 b = _mm512_mul_ps(v, sz[z]);
      asm("" : "+v"(a));  // rounded products, never fused into an FMA
      asm("" : "+v"(b));
      __m512i r = _mm512_cvttps_epi32(_mm512_add_ps(_mm512_add_ps(a, b), bz));
      r = _mm512_min_epi32(_mm512_max_epi32(r, zz), hz);
      __m128i r8 = _mm512_cvtepi32_epi8(r);
      asm("" : "+v"(r8));  // narrow in a register; vpmovdb to memory is slow on Zen
      _mm_storeu_si128(reinterpret_cast<__m128i*>(row + 16 * z), r8);
    }
    if constexpr (kTail) {
      __m256 a = _mm256_mul_ps(_mm512_castps512_ps256(u), ct);
      __m256 b = _mm256_mul_ps(_mm512_castps512_ps256(v), st);
      asm("" : "+v"(a));
      asm("" : "+v"(b));
      __m256i r = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_add_ps(a, b), _mm512_castps512_ps256(bz)));
      r = _mm256_min_epi32(_mm256_max_epi32(r, _mm512_castsi512_si256(zz)), _mm512_castsi512_si256(hz));
      __m128i r8 = _mm256_cvtepi32_epi8(r);
      asm("" : "+v"(r8));
      _mm_storel_epi64(reinterpret_cast<__m128i*>(row + 16 * kZ), r8);
    }
  }
}

/// Byte-only bins: register-resident tables for up to 48 columns, else the
/// general kernel.
HORIZON_TARGET_AVX512 void rho8_bins_avx512(const BinsJob& job, const float* uv, std::size_t uv_stride,
                                            std::size_t n) noexcept {
  switch (job.columns) {
    case 8: return rho8_bins_fixed_avx512<0, true>(job, uv, uv_stride, n);
    case 16: return rho8_bins_fixed_avx512<1, false>(job, uv, uv_stride, n);
    case 24: return rho8_bins_fixed_avx512<1, true>(job, uv, uv_stride, n);
    case 32: return rho8_bins_fixed_avx512<2, false>(job, uv, uv_stride, n);
    case 40: return rho8_bins_fixed_avx512<2, true>(job, uv, uv_stride, n);
    case 48: return rho8_bins_fixed_avx512<3, false>(job, uv, uv_stride, n);
    default: return rho_bins_kernel<true>(job, uv, uv_stride, n);
  }
}

#endif  // HORIZON_HOUGH_X86

HoughIsa detect_isa() noexcept {
#if HORIZON_HOUGH_X86
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
      __builtin_cpu_supports("avx2")) {
    return HoughIsa::kAvx512;
  }
  if (__builtin_cpu_supports("avx2")) return HoughIsa::kAvx2;
#endif
  return HoughIsa::kBaseline;
}

const HoughIsa kBestIsa = detect_isa();

HORIZON_ALWAYS_INLINE void rho_bins_for(HoughIsa isa, const BinsJob& job, const float* uv, std::size_t uv_stride,
                                        std::size_t n) noexcept {
#if HORIZON_HOUGH_X86
  if (isa == HoughIsa::kAvx512) {
    if (job.out == nullptr && job.rho8 != nullptr) return rho8_bins_avx512(job, uv, uv_stride, n);
    return rho_bins_avx512(job, uv, uv_stride, n);
  }
  if (isa == HoughIsa::kAvx2) return rho_bins_avx2(job, uv, uv_stride, n);
#else
  (void)isa;
#endif
  rho_bins_generic(job, uv, uv_stride, n);
}

}  // namespace

HoughIsa hough_best_isa() noexcept { return kBestIsa; }

bool hough_isa_supported(HoughIsa isa) noexcept { return static_cast<int>(isa) <= static_cast<int>(kBestIsa); }

const char* hough_isa_name(HoughIsa isa) noexcept {
  switch (isa) {
    case HoughIsa::kAvx2: return "avx2";
    case HoughIsa::kAvx512: return "avx512";
    default: return "baseline";
  }
}

HoughKernels::HoughKernels(HoughIsa isa) : isa_(isa) {
  if (!hough_isa_supported(isa)) {
    throw std::invalid_argument(std::string("HoughKernels: this CPU does not support the ") + hough_isa_name(isa) +
                                " kernels (best: " + hough_isa_name(kBestIsa) + ")");
  }
}

void HoughKernels::rho_bins(const float* cos_scaled, const float* sin_scaled, std::size_t columns, float u_px,
                            float v_px, float bias, int max_bin, std::uint16_t* out) const noexcept {
  const BinsJob job{cos_scaled, sin_scaled, nullptr, columns, bias, max_bin, out, nullptr, 0};
  const float uv[2] = {u_px, v_px};
  rho_bins_for(isa_, job, uv, sizeof uv, 1);
}

void HoughKernels::flat_bins(const float* cos_scaled, const float* sin_scaled, const std::int32_t* column_base,
                             std::size_t columns, float u_px, float v_px, float bias, int max_bin,
                             std::uint16_t* out) const noexcept {
  const BinsJob job{cos_scaled, sin_scaled, column_base, columns, bias, max_bin, out, nullptr, 0};
  const float uv[2] = {u_px, v_px};
  rho_bins_for(isa_, job, uv, sizeof uv, 1);
}

void HoughKernels::flat_bins_run(const float* cos_scaled, const float* sin_scaled, const std::int32_t* column_base,
                                 std::size_t columns, float bias, int max_bin, const float* uv, std::size_t uv_stride,
                                 std::size_t n, std::uint16_t* out, std::uint8_t* rho8,
                                 std::size_t stride) const noexcept {
  const BinsJob job{cos_scaled, sin_scaled, column_base, columns, bias, max_bin, out, rho8, stride};
  rho_bins_for(isa_, job, uv, uv_stride, n);
}

std::size_t HoughKernels::max_scan(const std::uint16_t* counts, std::size_t n,
                                   std::uint16_t& max_count) const noexcept {
#if HORIZON_HOUGH_X86
  if (isa_ != HoughIsa::kBaseline) return max_scan_avx2(counts, n, max_count);
#endif
  return max_scan_generic(counts, n, max_count);
}

bool HoughKernels::planes_supported(std::size_t n_rho, std::size_t events) const noexcept {
  return HORIZON_HOUGH_X86 && isa_ == HoughIsa::kAvx512 && n_rho <= 64 && events <= kHoughMaxPlaneEvents;
}

std::size_t HoughKernels::planes_build_peak(const std::uint8_t* rho8, std::size_t stride, const std::uint16_t* index,
                                            std::size_t rows, std::size_t columns, std::size_t n_rho,
                                            std::uint64_t* planes, int& max_count) const noexcept {
#if HORIZON_HOUGH_X86
  return detail::planes_build_peak_avx512(rho8, stride, index, rows, columns, n_rho, planes, max_count);
#else
  (void)rho8, (void)stride, (void)index, (void)rows, (void)columns, (void)n_rho, (void)planes;
  max_count = 0;
  return 0;
#endif
}

void HoughKernels::planes_to_counts(const std::uint64_t* planes, std::size_t columns, std::size_t n_rho,
                                    std::uint16_t* counts) const noexcept {
#if HORIZON_HOUGH_X86
  detail::planes_to_counts_avx512(planes, columns, n_rho, counts);
#else
  (void)planes, (void)columns, (void)n_rho, (void)counts;
#endif
}

}  // namespace horizon::estimate
