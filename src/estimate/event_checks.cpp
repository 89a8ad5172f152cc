// events_clean (see the header): scalar and AVX-512 versions.
#include "horizon/estimate/event_checks.hpp"

#include <cstddef>
#include <cstring>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define HORIZON_CHECKS_X86 1
#if defined(__clang__)
#include <immintrin.h>
#else  // GCC's -Wmaybe-uninitialized fires inside its own intrinsics headers (clang has no such group)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#endif
#else
#define HORIZON_CHECKS_X86 0
#endif

namespace horizon::estimate {
namespace {

bool clean_scalar(const events::Event* ev, std::size_t n, unsigned w, unsigned h, std::int64_t prev) noexcept {
  unsigned bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // Negative coordinates wrap to huge unsigned values.
    bad |= static_cast<unsigned>(static_cast<int>(ev[i].x)) >= w ? 1U : 0U;
    bad |= static_cast<unsigned>(static_cast<int>(ev[i].y)) >= h ? 1U : 0U;
    bad |= ev[i].t_us < prev ? 1U : 0U;
    prev = ev[i].t_us;
  }
  return bad == 0;
}

#if HORIZON_CHECKS_X86
static_assert(sizeof(events::Event) == 16 && offsetof(events::Event, x) == 8 && offsetof(events::Event, y) == 10);

__attribute__((target("avx2,avx512f,avx512bw,avx512vl"))) bool clean_avx512(const events::Event* ev, std::size_t n,
                                                                            unsigned w, unsigned h,
                                                                            std::int64_t t_min) noexcept {
  if (n < 5) return clean_scalar(ev, n, w, h, t_min);
  if (!clean_scalar(ev, 1, w, h, t_min)) return false;
  // 4 events per register: t in qwords 0, 2, 4, 6; x, y in 16-bit words 4, 5 of each event.
  const __m512i limits = _mm512_set1_epi64(static_cast<std::int64_t>(std::uint64_t{h} << 16 | w));
  const __mmask32 xy = 0x30303030U;  // words 4 and 5 of each 8-word event
  const __mmask8 times = 0x55U;
  // Word j of an event is compared with word j % 4 of its qword lane: lane 1
  // of each event holds x | y << 16 (and the polarity), matched by the
  // limits qword w | h << 16.
  __mmask32 bad_xy = 0;
  __mmask8 bad_t = 0;
  std::size_t i = 1;
  for (; i + 4 <= n; i += 4) {
    __m512i v;
    __m512i p;
    std::memcpy(&v, ev + i, sizeof v);
    std::memcpy(&p, ev + i - 1, sizeof p);  // the previous event of each lane
    bad_xy |= _mm512_mask_cmpge_epu16_mask(xy, v, limits);
    bad_t |= _mm512_mask_cmplt_epi64_mask(times, v, p);
  }
  if ((bad_xy | bad_t) != 0) return false;
  return clean_scalar(ev + i, n - i, w, h, ev[i - 1].t_us);
}
#endif

}  // namespace

bool events_clean(const events::Event* ev, std::size_t n, std::uint16_t width, std::uint16_t height,
                  std::int64_t t_min_us, HoughIsa isa) noexcept {
#if HORIZON_CHECKS_X86
  if (isa == HoughIsa::kAvx512) return clean_avx512(ev, n, width, height, t_min_us);
#else
  (void)isa;
#endif
  return clean_scalar(ev, n, width, height, t_min_us);
}

}  // namespace horizon::estimate
