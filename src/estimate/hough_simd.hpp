// src/estimate/hough_simd.hpp — private: what the Hough kernel files share
// (target attributes, the bins job, the AVX-512 plane kernels' entry points).
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define HORIZON_HOUGH_X86 1
#define HORIZON_TARGET_AVX2 __attribute__((target("avx2")))
#define HORIZON_TARGET_AVX512 __attribute__((target("avx2,avx512f,avx512bw,avx512vl")))
// GCC 12 reports its own _mm512_undefined_* placeholders inside the intrinsic
// headers as "maybe uninitialized" (a known false positive; clang has no such
// warning group).
#if defined(__clang__)
#include <immintrin.h>
#else
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#endif
#else
#define HORIZON_HOUGH_X86 0
#endif
#define HORIZON_ALWAYS_INLINE inline __attribute__((always_inline))

namespace horizon::estimate::detail {

/// One bins computation: the column tables and where the results go.
struct BinsJob {
  const float* cos_scaled;
  const float* sin_scaled;
  const std::int32_t* column_base;  ///< nullptr: ρ bins only (rho_bins)
  std::size_t columns;              ///< a multiple of kHoughColumnBlock
  float bias;
  int max_bin;
  std::uint16_t* out;  ///< row i at out + i·stride (nullptr: byte bins only)
  std::uint8_t* rho8;  ///< optional: the ρ bins as bytes, row i at rho8 + i·stride
  std::size_t stride;
};

#if HORIZON_HOUGH_X86
/// hough_planes.cpp: HoughKernels::planes_build_peak / planes_to_counts for AVX-512.
HORIZON_TARGET_AVX512 std::size_t planes_build_peak_avx512(const std::uint8_t* rho8, std::size_t stride,
                                                           const std::uint16_t* index, std::size_t rows,
                                                           std::size_t columns, std::size_t n_rho,
                                                           std::uint64_t* planes, int& max_count) noexcept;
HORIZON_TARGET_AVX512 void planes_to_counts_avx512(const std::uint64_t* planes, std::size_t columns, std::size_t n_rho,
                                                   std::uint16_t* counts) noexcept;
#endif

}  // namespace horizon::estimate::detail
