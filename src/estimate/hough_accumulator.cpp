// Incremental Hough accumulator (see the header for the contract).
#include "horizon/estimate/hough_accumulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <string>

namespace horizon::estimate {
namespace {
constexpr std::size_t kBlock = kHoughColumnBlock;
// The maximum scan runs over blocks of this many counts (tail zero-padded).
constexpr std::size_t kScanBlock = kHoughScanBlock;
}  // namespace

// The two hot kernels are written once with GNU vector extensions (GCC,
// clang) and compiled twice on x86-64: for the baseline ISA and for AVX2,
// chosen at run time. AVX2 gives native 8-float arithmetic, the u16 narrowing
// in one pack and an unsigned 16-bit max (vpmaxuw); SSE2 has neither of the
// last two. FMA must stay disabled (an AVX-512 build, which implies FMA, let
// the compiler contract u·cos + v·sin and changed bins): both builds round
// every product and sum alike, so the bins are bit-identical whichever runs
// (tests/estimate/hough_accumulator_test.cpp checks against scalar floats).
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define HORIZON_HOUGH_AVX2 1
#define HORIZON_TARGET_AVX2 __attribute__((target("avx2")))
#else
#define HORIZON_HOUGH_AVX2 0
#endif
#define HORIZON_ALWAYS_INLINE inline __attribute__((always_inline))

namespace {

template <bool kWithBase>
HORIZON_ALWAYS_INLINE void rho_bins_kernel(const float* cos_scaled, const float* sin_scaled,
                                           const std::int32_t* column_base, std::size_t columns, float u_px,
                                           float v_px, float bias, int max_bin, std::uint16_t* out) noexcept {
  // ρ/Δρ + offset + 0.5 is ≥ 0.5 inside the max_rho disk, so truncation = floor.
  using F8 = float __attribute__((vector_size(32)));
  using I8 = std::int32_t __attribute__((vector_size(32)));
  using U8 = std::uint16_t __attribute__((vector_size(16)));
  const F8 uu = {u_px, u_px, u_px, u_px, u_px, u_px, u_px, u_px};
  const F8 vv = {v_px, v_px, v_px, v_px, v_px, v_px, v_px, v_px};
  const F8 bb = {bias, bias, bias, bias, bias, bias, bias, bias};
  const I8 lo = {0, 0, 0, 0, 0, 0, 0, 0};
  const I8 hi = {max_bin, max_bin, max_bin, max_bin, max_bin, max_bin, max_bin, max_bin};
  for (std::size_t k0 = 0; k0 < columns; k0 += kHoughColumnBlock) {
    F8 cc;
    F8 ss;
    std::memcpy(&cc, cos_scaled + k0, sizeof cc);
    std::memcpy(&ss, sin_scaled + k0, sizeof ss);
    I8 idx = __builtin_convertvector(uu * cc + vv * ss + bb, I8);
    // Clamp so a caller that breaks the |ρ| ≤ max_rho precondition cannot
    // write outside the counts (two vector ops per 8 columns).
    idx = idx < lo ? lo : idx;
    idx = idx > hi ? hi : idx;
    if constexpr (kWithBase) {
      I8 base;
      std::memcpy(&base, column_base + k0, sizeof base);
      idx += base;  // flat index k·n_rho + bin (< 65536 by construction)
    }
    const U8 o = __builtin_convertvector(idx, U8);
    std::memcpy(out + k0, &o, sizeof o);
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

template <bool kWithBase>
__attribute__((noinline)) void rho_bins_generic(const float* c, const float* s, const std::int32_t* base, std::size_t columns, float u, float v,
                      float bias, int max_bin, std::uint16_t* out) noexcept {
  rho_bins_kernel<kWithBase>(c, s, base, columns, u, v, bias, max_bin, out);
}
std::size_t max_scan_generic(const std::uint16_t* counts, std::size_t n, std::uint16_t& m) noexcept {
  return max_scan_kernel(counts, n, m);
}
#if HORIZON_HOUGH_AVX2
template <bool kWithBase>
HORIZON_TARGET_AVX2 void rho_bins_avx2(const float* c, const float* s, const std::int32_t* base, std::size_t columns,
                                       float u, float v, float bias, int max_bin, std::uint16_t* out) noexcept {
  rho_bins_kernel<kWithBase>(c, s, base, columns, u, v, bias, max_bin, out);
}
HORIZON_TARGET_AVX2 std::size_t max_scan_avx2(const std::uint16_t* counts, std::size_t n, std::uint16_t& m) noexcept {
  return max_scan_kernel(counts, n, m);
}
#endif

enum class Isa : std::uint8_t { kBaseline, kAvx2 };

Isa detect_isa() noexcept {
#if HORIZON_HOUGH_AVX2
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2")) return Isa::kAvx2;
#endif
  return Isa::kBaseline;
}

const Isa kIsa = detect_isa();

bool cpu_has_avx2() noexcept { return kIsa != Isa::kBaseline; }

template <bool kWithBase>
void rho_bins_dispatch(const float* c, const float* s, const std::int32_t* base, std::size_t columns, float u,
                       float v, float bias, int max_bin, std::uint16_t* out) noexcept {
#if HORIZON_HOUGH_AVX2
  if (kIsa == Isa::kAvx2) return rho_bins_avx2<kWithBase>(c, s, base, columns, u, v, bias, max_bin, out);
#endif
  rho_bins_generic<kWithBase>(c, s, base, columns, u, v, bias, max_bin, out);
}

}  // namespace

void hough_rho_bins(const float* cos_scaled, const float* sin_scaled, std::size_t columns, float u_px, float v_px,
                    float bias, int max_bin, std::uint16_t* out) noexcept {
  rho_bins_dispatch<false>(cos_scaled, sin_scaled, nullptr, columns, u_px, v_px, bias, max_bin, out);
}

void hough_flat_bins(const float* cos_scaled, const float* sin_scaled, const std::int32_t* column_base,
                     std::size_t columns, float u_px, float v_px, float bias, int max_bin,
                     std::uint16_t* out) noexcept {
  rho_bins_dispatch<true>(cos_scaled, sin_scaled, column_base, columns, u_px, v_px, bias, max_bin, out);
}

std::size_t hough_max_scan(const std::uint16_t* counts, std::size_t n, std::uint16_t& max_count) noexcept {
#if HORIZON_HOUGH_AVX2
  if (cpu_has_avx2()) return max_scan_avx2(counts, n, max_count);
#endif
  return max_scan_generic(counts, n, max_count);
}

HoughAccumulator::HoughAccumulator(const HoughConfig& config, std::size_t slots) : config_(config) {
  if (!(config.rho_bin_px > 0.0) || !std::isfinite(config.rho_bin_px)) {
    throw std::invalid_argument("HoughConfig.rho_bin_px must be > 0, got " + std::to_string(config.rho_bin_px));
  }
  if (!(config.theta_bin_deg > 0.0) || config.theta_bin_deg > 90.0) {
    throw std::invalid_argument("HoughConfig.theta_bin_deg must be in (0, 90], got " +
                                std::to_string(config.theta_bin_deg));
  }
  if (!(config.max_rho_px > 0.0) || !std::isfinite(config.max_rho_px)) {
    throw std::invalid_argument("HoughConfig.max_rho_px must be > 0");
  }
  if (slots == 0 || slots >= 65535) {
    throw std::invalid_argument("HoughAccumulator: slots must be in [1, 65534], got " + std::to_string(slots));
  }
  n_theta_ = static_cast<std::size_t>(std::lround(180.0 / config.theta_bin_deg));
  n_theta_ = std::max<std::size_t>(n_theta_, 2);
  theta_step_rad_ = std::numbers::pi / static_cast<double>(n_theta_);
  rho_offset_ = static_cast<int>(std::ceil(config.max_rho_px / config.rho_bin_px + 1e-3));
  n_rho_ = static_cast<std::size_t>(2 * rho_offset_ + 1);
  if (n_theta_ * n_rho_ > 65535) {
    throw std::invalid_argument("HoughConfig: " + std::to_string(n_theta_) + " theta columns x " +
                                std::to_string(n_rho_) + " rho bins is more than 65535 bins (bins too fine)");
  }
  inv_rho_bin_ = static_cast<float>(1.0 / config.rho_bin_px);
  rho_bias_ = static_cast<float>(rho_offset_) + 0.5F;
  slots_ = slots;
  n_theta_padded_ = (n_theta_ + kBlock - 1) / kBlock * kBlock;
  cos_.assign(n_theta_padded_, 0.0F);
  sin_.assign(n_theta_padded_, 0.0F);
  for (std::size_t k = 0; k < n_theta_; ++k) {
    const double th = static_cast<double>(k) * theta_step_rad_;
    // Pre-scale by 1/Δρ so a vote is two FMAs and a truncation.
    cos_[k] = static_cast<float>(std::cos(th) / config.rho_bin_px);
    sin_[k] = static_cast<float>(std::sin(th) / config.rho_bin_px);
  }
  column_base_.assign(n_theta_padded_, 0);  // padding columns are never voted
  for (std::size_t k = 0; k < n_theta_; ++k) column_base_[k] = static_cast<std::int32_t>(k * n_rho_);
  scan_size_ = (n_theta_ * n_rho_ + kScanBlock - 1) / kScanBlock * kScanBlock;
  counts_.assign(scan_size_, 0);  // real bins, then zero padding for the scan
  slot_bins_.assign(slots * n_theta_padded_, 0);
  slot_state_.assign(slots, kEmpty);
  in_add_list_.assign(slots, 0);
  add_list_.assign(slots, 0);
  removed_bins_.assign(slots * n_theta_padded_, 0);
  // Zeroing the counts costs about as much as this many votes (memset at ~16
  // counts per vote-equivalent per column).
  rebuild_overhead_ = scan_size_ / (16 * n_theta_) + 1;
}

#if defined(__clang__)
#define HORIZON_UNROLL4 _Pragma("unroll 4")
#else
#define HORIZON_UNROLL4 _Pragma("GCC unroll 4")
#endif

void HoughAccumulator::vote_bins(std::size_t slot, float u_px, float v_px) noexcept {
  rho_bins_dispatch<true>(cos_.data(), sin_.data(), column_base_.data(), n_theta_padded_, u_px, v_px, rho_bias_,
                  static_cast<int>(n_rho_) - 1, slot_bins_.data() + slot * n_theta_padded_);
}

void HoughAccumulator::add(std::size_t slot, float u_px, float v_px) noexcept {
  flush();
  vote_bins(slot, u_px, v_px);
  slot_state_[slot] = kApplied;
  ++live_;
  // Padding columns are computed (harmless) but never voted. The running
  // maximum and its bin are kept with conditional moves (no second pass).
  const std::uint16_t* flat = slot_bins_.data() + slot * n_theta_padded_;
  std::uint16_t* counts = counts_.data();
  const std::size_t nreal = n_theta_;
  int m = 0;
  std::size_t mf = 0;
  for (std::size_t k = 0; k < nreal; ++k) {
    const std::size_t f = flat[k];
    const int cnt = ++counts[f];
    const bool gt = cnt > m;
    m = gt ? cnt : m;
    mf = gt ? f : mf;
  }
  if (m > max_votes_) {
    // A new strict maximum is unique and exact even when the tracked one was stale.
    argmax_ = mf;
    max_votes_ = m;
    dirty_ = false;
  }
}

void HoughAccumulator::add_untracked(std::size_t slot, float u_px, float v_px) noexcept {
  vote_bins(slot, u_px, v_px);
  slot_state_[slot] = kPending;
  ++pending_adds_;
  untracked_ = true;
  ++live_;
  if (in_add_list_[slot] == 0) {
    in_add_list_[slot] = 1;
    add_list_[n_add_list_++] = static_cast<std::uint16_t>(slot);
  }
}

void HoughAccumulator::remove(std::size_t slot) noexcept {
  --live_;
  if (slot_state_[slot] == kPending) {  // never counted: just forget it
    slot_state_[slot] = kEmpty;
    --pending_adds_;
    return;
  }
  slot_state_[slot] = kEmpty;
  std::memcpy(removed_bins_.data() + n_removed_ * n_theta_padded_, slot_bins_.data() + slot * n_theta_padded_,
              n_theta_padded_ * sizeof(std::uint16_t));
  ++n_removed_;
}

namespace {
HORIZON_ALWAYS_INLINE void apply_votes(std::uint16_t* counts, const std::uint16_t* flat, std::size_t n,
                                       int delta) noexcept {
  const auto d = static_cast<std::uint16_t>(delta);
  HORIZON_UNROLL4
  for (std::size_t k = 0; k < n; ++k) counts[flat[k]] = static_cast<std::uint16_t>(counts[flat[k]] + d);
}
}  // namespace

void HoughAccumulator::flush() noexcept {
  if (n_removed_ == 0 && pending_adds_ == 0) {
    for (std::size_t i = 0; i < n_add_list_; ++i) in_add_list_[add_list_[i]] = 0;  // cancelled adds
    n_add_list_ = 0;
    if (untracked_) dirty_ = true;  // as if the cancelled adds had been counted
    untracked_ = false;
    return;
  }
  const std::size_t pad = n_theta_padded_;
  // The peak the one-by-one sequence would give: any untracked add, or a removal
  // of a vote in the tracked maximum's bin, leaves it for a rescan.
  bool stale = dirty_ || untracked_;
  if (!stale) {
    const std::size_t col = argmax_ / n_rho_;
    for (std::size_t r = 0; r < n_removed_ && !stale; ++r) stale = removed_bins_[r * pad + col] == argmax_;
  }
  std::uint16_t* counts = counts_.data();
  if (n_removed_ + pending_adds_ > live_ + rebuild_overhead_) {
    // Cheaper to zero and re-vote the survivors (their bins are kept per slot).
    std::memset(counts, 0, counts_.size() * sizeof(std::uint16_t));
    for (std::size_t s = 0; s < slots_; ++s) {
      if (slot_state_[s] == kEmpty) continue;
      apply_votes(counts, slot_bins_.data() + s * pad, n_theta_, 1);
      slot_state_[s] = kApplied;
    }
  } else {
    for (std::size_t r = 0; r < n_removed_; ++r) apply_votes(counts, removed_bins_.data() + r * pad, n_theta_, -1);
    for (std::size_t i = 0; i < n_add_list_; ++i) {
      const std::size_t s = add_list_[i];
      if (slot_state_[s] != kPending) continue;
      apply_votes(counts, slot_bins_.data() + s * pad, n_theta_, 1);
      slot_state_[s] = kApplied;
    }
  }
  for (std::size_t i = 0; i < n_add_list_; ++i) in_add_list_[add_list_[i]] = 0;
  n_add_list_ = 0;
  n_removed_ = 0;
  pending_adds_ = 0;
  untracked_ = false;
  dirty_ = stale;
}

void HoughAccumulator::clear() noexcept {
  std::memset(counts_.data(), 0, counts_.size() * sizeof(std::uint16_t));
  std::memset(slot_state_.data(), kEmpty, slot_state_.size());
  std::memset(in_add_list_.data(), 0, in_add_list_.size());
  n_add_list_ = 0;
  n_removed_ = 0;
  pending_adds_ = 0;
  untracked_ = false;
  live_ = 0;
  max_votes_ = 0;
  argmax_ = 0;
  dirty_ = false;
}

void HoughAccumulator::rescan() noexcept {
  std::uint16_t m = 0;
  argmax_ = hough_max_scan(counts_.data(), scan_size_, m);
  max_votes_ = m;
  dirty_ = false;
}

HoughPeak HoughAccumulator::make_peak(std::size_t flat, int votes) const noexcept {
  HoughPeak p;
  p.votes = votes;
  p.theta_index = static_cast<int>(flat / n_rho_);
  p.rho_index = static_cast<int>(flat % n_rho_);
  p.theta_rad = theta_rad(p.theta_index);
  p.rho_px = rho_px(p.rho_index);
  p.accepted = votes >= config_.min_votes;
  return p;
}

HoughPeak HoughAccumulator::peak() noexcept {
  flush();
  if (dirty_) rescan();
  return make_peak(argmax_, max_votes_);
}

HoughPeak HoughAccumulator::peak_near(int center_column, int half_width) noexcept {
  const int nt = static_cast<int>(n_theta_);
  if (2 * half_width + 1 >= nt) return peak();
  flush();
  auto column_distance = [nt](int a, int b) {
    int d = std::abs(a - b) % nt;
    return std::min(d, nt - d);
  };
  if (!dirty_ && column_distance(static_cast<int>(argmax_ / n_rho_), center_column) <= half_width) {
    return make_peak(argmax_, max_votes_);
  }
  int best = -1;
  std::size_t best_flat = 0;
  for (int dk = -half_width; dk <= half_width; ++dk) {
    int k = (center_column + dk) % nt;
    if (k < 0) k += nt;
    const std::uint16_t* col = counts_.data() + static_cast<std::size_t>(k) * n_rho_;
    std::uint16_t m = 0;
    for (std::size_t j = 0; j < n_rho_; ++j) m = std::max(m, col[j]);
    if (m > best) {
      best = m;
      for (std::size_t j = 0; j < n_rho_; ++j) {
        if (col[j] == m) {
          best_flat = static_cast<std::size_t>(k) * n_rho_ + j;
          break;
        }
      }
    }
  }
  return make_peak(best_flat, std::max(best, 0));
}

int HoughAccumulator::column_of(double theta_rad) const noexcept {
  const double period = std::numbers::pi;
  double t = theta_rad - period * std::floor(theta_rad / period);
  int k = static_cast<int>(std::lround(t / theta_step_rad_));
  const int nt = static_cast<int>(n_theta_);
  if (k >= nt) k -= nt;
  if (k < 0) k += nt;
  return k;
}

std::uint64_t HoughAccumulator::total_votes() const noexcept {
  std::uint64_t s = 0;
  for (std::size_t i = 0; i < n_theta_ * n_rho_; ++i) s += counts_[i];
  // Deferred work not yet applied to the counts.
  s += static_cast<std::uint64_t>(pending_adds_) * n_theta_;
  s -= static_cast<std::uint64_t>(n_removed_) * n_theta_;
  return s;
}

int HoughAccumulator::count(int theta_index, int rho_index) const noexcept {
  const std::size_t k = static_cast<std::size_t>(theta_index);
  const std::size_t f = k * n_rho_ + static_cast<std::size_t>(rho_index);
  int c = counts_[f];
  for (std::size_t r = 0; r < n_removed_; ++r) c -= removed_bins_[r * n_theta_padded_ + k] == f ? 1 : 0;
  for (std::size_t i = 0; i < n_add_list_; ++i) {
    const std::size_t s = add_list_[i];
    if (slot_state_[s] == kPending && slot_bins_[s * n_theta_padded_ + k] == f) ++c;
  }
  return c;
}

}  // namespace horizon::estimate
