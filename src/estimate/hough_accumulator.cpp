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

void hough_rho_bins(const float* cos_scaled, const float* sin_scaled, std::size_t columns, float u_px, float v_px,
                    float bias, int max_bin, std::uint16_t* out) noexcept {
  // ρ/Δρ + offset + 0.5 is ≥ 0.5 inside the max_rho disk, so truncation = floor.
  // GNU vector extensions (GCC, clang) keep this SIMD at -O2 on the x86-64/ARM
  // baseline; GCC 12's -O2 vectoriser refuses the float→u16 narrowing loop.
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
    const U8 o = __builtin_convertvector(idx, U8);
    std::memcpy(out + k0, &o, sizeof o);
  }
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
  if (n_rho_ > 65535) {
    throw std::invalid_argument("HoughConfig.rho_bin_px too fine: more than 65535 rho bins");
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
  scan_size_ = (n_theta_ * n_rho_ + kScanBlock - 1) / kScanBlock * kScanBlock;
  counts_.assign(scan_size_, 0);  // real bins, then zero padding for the scan
  slot_bins_.assign(slots * n_theta_padded_, 0);
}

void HoughAccumulator::add(std::size_t slot, float u_px, float v_px) noexcept {
  std::uint16_t* bins = slot_bins_.data() + slot * n_theta_padded_;
  const float* c = cos_.data();
  const float* s = sin_.data();
  const float bias = rho_bias_;
  const std::size_t nt = n_theta_padded_;
  hough_rho_bins(c, s, nt, u_px, v_px, bias, static_cast<int>(n_rho_) - 1, bins);
  // Padding columns are computed (harmless) but never voted. The running
  // maximum and its column are kept with conditional moves (no second pass).
  std::uint16_t* counts = counts_.data();
  const std::size_t nr = n_rho_;
  const std::size_t nreal = n_theta_;
  int m = 0;
  std::size_t mk = 0;
  for (std::size_t k = 0; k < nreal; ++k) {
    const int cnt = ++counts[k * nr + bins[k]];
    const bool gt = cnt > m;
    m = gt ? cnt : m;
    mk = gt ? k : mk;
  }
  if (m > max_votes_) {
    // A new strict maximum is unique and exact even when the tracked one was stale.
    argmax_ = mk * nr + bins[mk];
    max_votes_ = m;
    dirty_ = false;
  }
}

void HoughAccumulator::add_untracked(std::size_t slot, float u_px, float v_px) noexcept {
  std::uint16_t* bins = slot_bins_.data() + slot * n_theta_padded_;
  hough_rho_bins(cos_.data(), sin_.data(), n_theta_padded_, u_px, v_px, rho_bias_, static_cast<int>(n_rho_) - 1, bins);
  std::uint16_t* counts = counts_.data();
  const std::size_t nr = n_rho_;
  for (std::size_t k = 0; k < n_theta_; ++k) ++counts[k * nr + bins[k]];
  dirty_ = true;
}

void HoughAccumulator::remove(std::size_t slot) noexcept {
  const std::uint16_t* bins = slot_bins_.data() + slot * n_theta_padded_;
  std::uint16_t* counts = counts_.data();
  const std::size_t nr = n_rho_;
  const std::size_t nreal = n_theta_;
  for (std::size_t k = 0; k < nreal; ++k) {
    --counts[k * nr + bins[k]];
  }
  if (counts[argmax_] < max_votes_) dirty_ = true;
}

void HoughAccumulator::clear() noexcept {
  std::memset(counts_.data(), 0, counts_.size() * sizeof(std::uint16_t));
  max_votes_ = 0;
  argmax_ = 0;
  dirty_ = false;
}

std::size_t hough_max_scan(const std::uint16_t* counts, std::size_t n, std::uint16_t& max_count) noexcept {
  // GNU vectors of 8 counts (one SSE2/NEON register): pass 1 finds the
  // maximum, pass 2 the first vector holding it (then the bin inside).
  // n is a multiple of kHoughScanBlock.
  using V = std::uint16_t __attribute__((vector_size(16)));
  using S = std::int16_t __attribute__((vector_size(16)));
  constexpr std::size_t kLanes = sizeof(V) / sizeof(std::uint16_t);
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
    std::uint64_t w[2];
    std::memcpy(w, &eq, sizeof w);
    if ((w[0] | w[1]) == 0) continue;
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
  if (dirty_) rescan();
  return make_peak(argmax_, max_votes_);
}

HoughPeak HoughAccumulator::peak_near(int center_column, int half_width) noexcept {
  const int nt = static_cast<int>(n_theta_);
  if (2 * half_width + 1 >= nt) return peak();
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
  return s;
}

}  // namespace horizon::estimate
