// Incremental Hough accumulator (see the header for the contract): per-slot
// rows of bins, the counts they make (an array, or bit-sliced planes), the
// deferred adds and removals, and the tracked maximum. The vote arithmetic
// and the scans are the kernels of hough_kernels.cpp / hough_planes.cpp.
#include "horizon/estimate/hough_accumulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <string>

#define HORIZON_ALWAYS_INLINE inline __attribute__((always_inline))
#if defined(__clang__)
#define HORIZON_UNROLL4 _Pragma("unroll 4")
#else
#define HORIZON_UNROLL4 _Pragma("GCC unroll 4")
#endif

namespace horizon::estimate {
namespace {
constexpr std::size_t kBlock = kHoughColumnBlock;
// The maximum scan runs over blocks of this many counts (tail zero-padded).
constexpr std::size_t kScanBlock = kHoughScanBlock;
}  // namespace

namespace {
void check_config(const HoughConfig& config, std::size_t slots) {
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
}
}  // namespace

HoughAccumulator::HoughAccumulator(const HoughConfig& config, std::size_t slots)
    : config_(config), kernels_(config.isa) {
  check_config(config, slots);
  n_theta_ = static_cast<std::size_t>(std::lround(180.0 / config.theta_bin_deg));
  n_theta_ = std::max<std::size_t>(n_theta_, 2);
  theta_step_rad_ = std::numbers::pi / static_cast<double>(n_theta_);
  rho_offset_ = static_cast<int>(std::ceil(config.max_rho_px / config.rho_bin_px + 1e-3));
  n_rho_ = static_cast<std::size_t>(2 * rho_offset_ + 1);
  if (n_theta_ * n_rho_ > 65535) {
    throw std::invalid_argument("HoughConfig: " + std::to_string(n_theta_) + " theta columns x " +
                                std::to_string(n_rho_) + " rho bins is more than 65535 bins (bins too fine)");
  }
  rho_bias_ = static_cast<float>(rho_offset_) + 0.5F;
  slots_ = slots;
  n_theta_padded_ = (n_theta_ + kBlock - 1) / kBlock * kBlock;
  scan_size_ = (n_theta_ * n_rho_ + kScanBlock - 1) / kScanBlock * kScanBlock;
  // Zeroing the counts costs about as much as this many votes (memset at ~16
  // counts per vote-equivalent per column).
  rebuild_overhead_ = scan_size_ / (16 * n_theta_) + 1;
  // Plane rebuilds: flat indices of padding columns stay far below 0xFFFF, so
  // the one-hot shift never wraps into a real bin.
  use_planes_ = kernels_.planes_supported(n_rho_, slots_);
  build_tables();
  allocate_state();
}

void HoughAccumulator::build_tables() {
  cos_.assign(n_theta_padded_, 0.0F);
  sin_.assign(n_theta_padded_, 0.0F);
  for (std::size_t k = 0; k < n_theta_; ++k) {
    const double th = static_cast<double>(k) * theta_step_rad_;
    // Pre-scale by 1/Δρ so a vote is two FMAs and a truncation.
    cos_[k] = static_cast<float>(std::cos(th) / config_.rho_bin_px);
    sin_[k] = static_cast<float>(std::sin(th) / config_.rho_bin_px);
  }
  column_base_.assign(n_theta_padded_, 0);  // padding columns are never voted
  for (std::size_t k = 0; k < n_theta_; ++k) column_base_[k] = static_cast<std::int32_t>(k * n_rho_);
}

void HoughAccumulator::allocate_state() {
  // Real bins, then zero padding for the scan, plus room for the plane
  // kernel's 64-entry column writes past the last column.
  counts_.assign(std::max(scan_size_, n_theta_ * n_rho_ + 64), 0);
  slot_state_.assign(slots_, kEmpty);
  in_add_list_.assign(slots_, 0);
  add_list_.assign(slots_, 0);
  // Rows: byte ρ bins with planes (all the plane kernels read), flat u16
  // indices otherwise (what the scalar count updates read).
  add_counts_.assign(n_theta_padded_, 0);
  if (use_planes_) {
    planes_.assign(hough_plane_words(n_theta_), 0);
    live_list_.assign(slots_, 0);
    slot_rho8_.assign(slots_ * n_theta_padded_, 0);
    removed_rho8_.assign(slots_ * n_theta_padded_, 0);
  } else {
    slot_bins_.assign(slots_ * n_theta_padded_, 0);
    removed_bins_.assign(slots_ * n_theta_padded_, 0);
  }
}

void HoughAccumulator::vote_bins(std::size_t first_slot, std::size_t n, const float* uv,
                                 std::size_t uv_stride) noexcept {
  const std::size_t pad = n_theta_padded_;
  kernels_.flat_bins_run(cos_.data(), sin_.data(), column_base_.data(), pad, rho_bias_, static_cast<int>(n_rho_) - 1,
                         uv, uv_stride, n, use_planes_ ? nullptr : slot_bins_.data() + first_slot * pad,
                         use_planes_ ? slot_rho8_.data() + first_slot * pad : nullptr, pad);
}

void HoughAccumulator::add(std::size_t slot, float u_px, float v_px) noexcept {
  flush();
  ensure_counts();
  const float uv[2] = {u_px, v_px};
  vote_bins(slot, 1, uv, sizeof uv);
  slot_state_[slot] = kApplied;
  ++live_;
  // Padding columns are computed (harmless) but never voted. The increments are
  // independent (one count per column); the new counts go to a scratch row, whose
  // maximum is a vectorisable reduction, and the first column holding it gives the
  // bin: flat indices grow with the column, so that is the lowest flat index among
  // the maxima, the bin the one-by-one order reaches first.
  std::uint16_t* counts = counts_.data();
  std::uint16_t* got = add_counts_.data();
  const std::size_t nreal = n_theta_;
  const std::int32_t* base = column_base_.data();
  if (use_planes_) {
    const std::uint8_t* r8 = slot_rho8_.data() + slot * n_theta_padded_;
    for (std::size_t k = 0; k < nreal; ++k) got[k] = ++counts[static_cast<std::size_t>(base[k]) + r8[k]];
  } else {
    const std::uint16_t* flat = slot_bins_.data() + slot * n_theta_padded_;
    for (std::size_t k = 0; k < nreal; ++k) got[k] = ++counts[flat[k]];
  }
  std::uint16_t top = 0;
  for (std::size_t k = 0; k < nreal; ++k) top = got[k] > top ? got[k] : top;
  std::size_t kmax = 0;
  while (got[kmax] != top) ++kmax;
  const int m = top;
  const std::size_t mf = use_planes_ ? static_cast<std::size_t>(base[kmax]) + slot_rho8_[slot * n_theta_padded_ + kmax]
                                     : static_cast<std::size_t>(slot_bins_[slot * n_theta_padded_ + kmax]);
  if (m > max_votes_) {
    // A new strict maximum is unique and exact even when the tracked one was stale.
    argmax_ = mf;
    argmax_col_ = mf / n_rho_;
    max_votes_ = m;
    dirty_ = false;
  }
}

void HoughAccumulator::add_untracked(std::size_t slot, float u_px, float v_px) noexcept {
  const float uv[2] = {u_px, v_px};
  add_untracked_run(slot, 1, uv, sizeof uv);
}

void HoughAccumulator::add_untracked_run(std::size_t first_slot, std::size_t n, const float* uv,
                                         std::size_t uv_stride) noexcept {
  if (n == 0) return;
  vote_bins(first_slot, n, uv, uv_stride);
  pending_adds_ += n;
  live_ += n;
  std::memset(slot_state_.data() + first_slot, kPending, n);
  for (std::size_t slot = first_slot; slot < first_slot + n; ++slot) {
    if (in_add_list_[slot] == 0) {
      in_add_list_[slot] = 1;
      add_list_[n_add_list_++] = static_cast<std::uint16_t>(slot);
    }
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
  const std::size_t pad = n_theta_padded_;
  if (use_planes_) {
    if ((n_removed_ + n_dropped_ + pending_adds_ + 1) * n_theta_ >= plane_cost()) {
      // The incremental path already costs more than a plane rebuild: keep no
      // copy of the row (a window reuses the slot at once) and force the
      // rebuild, which needs only the live rows. Whether the removal hits the
      // tracked maximum's bin is decided now, while the row is intact.
      dirty_ = dirty_ || slot_flat(slot, argmax_col_) == argmax_;
      ++n_dropped_;
      return;
    }
    std::memcpy(removed_rho8_.data() + n_removed_ * pad, slot_rho8_.data() + slot * pad, pad);
  } else {
    std::memcpy(removed_bins_.data() + n_removed_ * pad, slot_bins_.data() + slot * pad, pad * sizeof(std::uint16_t));
  }
  ++n_removed_;
}

void HoughAccumulator::remove_run(std::size_t first_slot, std::size_t n) noexcept {
  std::size_t s = first_slot;
  const std::size_t end = first_slot + n;
  // One by one while a removal may still need its row...
  for (; s < end; ++s) {
    if (use_planes_ && slot_state_[s] == kApplied &&
        (n_removed_ + n_dropped_ + pending_adds_ + 1) * n_theta_ >= plane_cost()) {
      break;
    }
    remove(s);
  }
  // ...then the rest without copies: the condition above only grows truer as
  // removals add churn and lower the live count (what remove() would do).
  const bool need_hit = !(dirty_ || n_add_list_ > 0);
  const std::uint8_t* r8 = slot_rho8_.data();
  const std::size_t pad = n_theta_padded_;
  const auto target = static_cast<std::size_t>(argmax_ - static_cast<std::size_t>(column_base_[argmax_col_]));
  bool hit = false;
  for (; s < end; ++s) {
    --live_;
    if (slot_state_[s] == kPending) {
      --pending_adds_;
    } else {
      hit = hit || (need_hit && r8[s * pad + argmax_col_] == target);
      ++n_dropped_;
    }
    slot_state_[s] = kEmpty;
  }
  dirty_ = dirty_ || hit;
}

namespace {
HORIZON_ALWAYS_INLINE void apply_votes(std::uint16_t* counts, const std::uint16_t* flat, std::size_t n,
                                       int delta) noexcept {
  const auto d = static_cast<std::uint16_t>(delta);
  HORIZON_UNROLL4
  for (std::size_t k = 0; k < n; ++k) counts[flat[k]] = static_cast<std::uint16_t>(counts[flat[k]] + d);
}
/// As apply_votes for a byte row: bin k is column_base[k] + rho8[k].
HORIZON_ALWAYS_INLINE void apply_votes(std::uint16_t* counts, const std::uint8_t* rho8, const std::int32_t* base,
                                       std::size_t n, int delta) noexcept {
  const auto d = static_cast<std::uint16_t>(delta);
  HORIZON_UNROLL4
  for (std::size_t k = 0; k < n; ++k) {
    std::uint16_t& c = counts[static_cast<std::size_t>(base[k]) + rho8[k]];
    c = static_cast<std::uint16_t>(c + d);
  }
}
}  // namespace

void HoughAccumulator::ensure_counts() noexcept {
  if (counts_in_ == CountsIn::kArray) return;
  if (counts_in_ == CountsIn::kZero) {
    std::memset(counts_.data(), 0, counts_.size() * sizeof(std::uint16_t));
  } else {
    kernels_.planes_to_counts(planes_.data(), n_theta_, n_rho_, counts_.data());
  }
  counts_in_ = CountsIn::kArray;
}

int HoughAccumulator::stored_count(std::size_t flat) const noexcept {
  if (counts_in_ == CountsIn::kArray) return counts_[flat];
  if (counts_in_ == CountsIn::kZero) return 0;
  const std::size_t k = flat / n_rho_;
  const std::size_t r = flat % n_rho_;
  const std::uint64_t* col = planes_.data() + (k / kBlock) * kHoughBlockWords + k % kBlock;
  int c = 0;
  for (std::size_t p = 0; p < kHoughPlanes; ++p) c |= static_cast<int>((col[p * kBlock] >> r) & 1U) << p;
  return c;
}

void HoughAccumulator::rebuild_planes() noexcept {
  std::size_t n = 0;
  if (live_ == slots_) {  // a full window: every slot, in slot order
    std::memset(slot_state_.data(), kApplied, slots_);
    n = slots_;
  } else {
    // Eight slot states at a time: a window short of N by age leaves long
    // runs of empty slots (kEmpty == 0), skipped a word at a time.
    static_assert(kEmpty == 0);
    std::uint8_t* st = slot_state_.data();
    std::size_t s = 0;
    for (; s + 8 <= slots_; s += 8) {
      std::uint64_t word;
      std::memcpy(&word, st + s, sizeof word);
      if (word == 0) continue;
      for (std::size_t j = s; j < s + 8; ++j) {
        if (st[j] == kEmpty) continue;
        live_list_[n++] = static_cast<std::uint16_t>(j);
        st[j] = kApplied;
      }
    }
    for (; s < slots_; ++s) {
      if (st[s] == kEmpty) continue;
      live_list_[n++] = static_cast<std::uint16_t>(s);
      st[s] = kApplied;
    }
  }
  // The maximum comes for free; it is what a rescan would find (the lowest
  // flat index of the maximum) as long as the counts stay in the planes.
  // All slots live (a full window): rows in slot order, no index list.
  const std::uint16_t* index = n == slots_ ? nullptr : live_list_.data();
  planes_argmax_ = kernels_.planes_build_peak(slot_rho8_.data(), n_theta_padded_, index, n, n_theta_, n_rho_,
                                              planes_.data(), planes_max_);
  counts_in_ = CountsIn::kPlanes;
}

void HoughAccumulator::apply_row(std::uint16_t* counts, std::size_t slot, int delta) const noexcept {
  const std::size_t pad = n_theta_padded_;
  if (use_planes_) {
    apply_votes(counts, slot_rho8_.data() + slot * pad, column_base_.data(), n_theta_, delta);
  } else {
    apply_votes(counts, slot_bins_.data() + slot * pad, n_theta_, delta);
  }
}

std::size_t HoughAccumulator::removed_flat(std::size_t r, std::size_t k) const noexcept {
  const std::size_t i = r * n_theta_padded_ + k;
  return use_planes_ ? static_cast<std::size_t>(column_base_[k]) + removed_rho8_[i] : removed_bins_[i];
}

std::size_t HoughAccumulator::slot_flat(std::size_t slot, std::size_t k) const noexcept {
  const std::size_t i = slot * n_theta_padded_ + k;
  return use_planes_ ? static_cast<std::size_t>(column_base_[k]) + slot_rho8_[i] : slot_bins_[i];
}

std::size_t HoughAccumulator::plane_cost() const noexcept {
  // Cycles, roughly (Zen 5): ~2 per live event per 8-column block.
  const std::size_t blocks = n_theta_padded_ / kBlock;
  return 2 * live_ * blocks + 8 * blocks;
}

bool HoughAccumulator::prefer_plane_rebuild(std::size_t churn, bool stale) const noexcept {
  if (n_dropped_ > 0) return true;  // rows of dropped removals are gone: rebuild
  if (!use_planes_) return false;
  // The incremental path costs ~1 cycle per vote, plus unpacking stale planes
  // and the rescan it leaves.
  const std::size_t inc_cost = churn * n_theta_ + (counts_in_ == CountsIn::kPlanes ? 16 * n_theta_ : 0) +
                               (counts_in_ == CountsIn::kZero ? scan_size_ / 32 : 0) + (stale ? scan_size_ / 8 : 0);
  return plane_cost() <= inc_cost;
}

void HoughAccumulator::revote_live() noexcept {
  // Cheaper to zero and re-vote the survivors (their bins are kept per slot).
  std::uint16_t* counts = counts_.data();
  std::memset(counts, 0, counts_.size() * sizeof(std::uint16_t));
  counts_in_ = CountsIn::kArray;
  for (std::size_t s = 0; s < slots_; ++s) {
    if (slot_state_[s] == kEmpty) continue;
    apply_row(counts, s, 1);
    slot_state_[s] = kApplied;
  }
}

void HoughAccumulator::apply_deferred() noexcept {
  ensure_counts();
  std::uint16_t* counts = counts_.data();
  const std::size_t pad = n_theta_padded_;
  for (std::size_t r = 0; r < n_removed_; ++r) {
    if (use_planes_) {
      apply_votes(counts, removed_rho8_.data() + r * pad, column_base_.data(), n_theta_, -1);
    } else {
      apply_votes(counts, removed_bins_.data() + r * pad, n_theta_, -1);
    }
  }
  for (std::size_t i = 0; i < n_add_list_; ++i) {
    const std::size_t s = add_list_[i];
    if (slot_state_[s] != kPending) continue;
    apply_row(counts, s, 1);
    slot_state_[s] = kApplied;
  }
}

void HoughAccumulator::flush() noexcept {
  if (n_removed_ == 0 && n_dropped_ == 0 && pending_adds_ == 0) {
    if (n_add_list_ > 0) dirty_ = true;  // as if the cancelled adds had been counted
    for (std::size_t i = 0; i < n_add_list_; ++i) in_add_list_[add_list_[i]] = 0;  // cancelled adds
    n_add_list_ = 0;
    return;
  }
  // The peak the one-by-one sequence would give: any untracked add, or a removal
  // of a vote in the tracked maximum's bin, leaves it for a rescan.
  bool stale = dirty_ || n_add_list_ > 0;
  if (!stale) {
    for (std::size_t r = 0; r < n_removed_ && !stale; ++r) stale = removed_flat(r, argmax_col_) == argmax_;
  }
  const std::size_t churn = n_removed_ + n_dropped_ + pending_adds_;
  if (prefer_plane_rebuild(churn, stale)) {
    rebuild_planes();
  } else if (churn > live_ + rebuild_overhead_) {
    revote_live();
  } else {
    apply_deferred();
  }
  if (4 * n_add_list_ > slots_) {
    std::memset(in_add_list_.data(), 0, slots_);
  } else {
    for (std::size_t i = 0; i < n_add_list_; ++i) in_add_list_[add_list_[i]] = 0;
  }
  forget_deferred();
  dirty_ = stale;
}

void HoughAccumulator::forget_deferred() noexcept {
  n_add_list_ = 0;
  n_removed_ = 0;
  n_dropped_ = 0;
  pending_adds_ = 0;
}

void HoughAccumulator::clear() noexcept {
  counts_in_ = CountsIn::kZero;  // zeroed lazily, if the array is ever needed
  std::memset(slot_state_.data(), kEmpty, slot_state_.size());
  std::memset(in_add_list_.data(), 0, in_add_list_.size());
  forget_deferred();
  live_ = 0;
  max_votes_ = 0;
  argmax_ = 0;
  argmax_col_ = 0;
  dirty_ = false;
}

void HoughAccumulator::rescan() noexcept {
  dirty_ = false;
  if (counts_in_ == CountsIn::kPlanes) {  // unchanged since the plane rebuild
    argmax_ = planes_argmax_;
    argmax_col_ = argmax_ / n_rho_;
    max_votes_ = planes_max_;
    return;
  }
  ensure_counts();
  std::uint16_t m = 0;
  argmax_ = kernels_.max_scan(counts_.data(), scan_size_, m);
  argmax_col_ = argmax_ / n_rho_;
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
  ensure_counts();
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
  for (std::size_t i = 0; i < n_theta_ * n_rho_; ++i) s += static_cast<std::uint64_t>(stored_count(i));
  // Deferred work not yet applied to the counts.
  s += static_cast<std::uint64_t>(pending_adds_) * n_theta_;
  s -= static_cast<std::uint64_t>(n_removed_ + n_dropped_) * n_theta_;
  return s;
}

void HoughAccumulator::copy_counts(std::uint16_t* out) const noexcept {
  const std::size_t bins = n_theta_ * n_rho_;
  if (n_dropped_ > 0) {  // some removed rows are gone: count the live rows (as count() does)
    std::memset(out, 0, bins * sizeof(std::uint16_t));
    for (std::size_t s = 0; s < slots_; ++s)
      if (slot_state_[s] != kEmpty)
        for (std::size_t k = 0; k < n_theta_; ++k) ++out[slot_flat(s, k)];
    return;
  }
  if (counts_in_ == CountsIn::kArray) {
    std::memcpy(out, counts_.data(), bins * sizeof(std::uint16_t));
  } else if (counts_in_ == CountsIn::kZero) {
    std::memset(out, 0, bins * sizeof(std::uint16_t));
  } else {
    kernels_.planes_to_counts(planes_.data(), n_theta_, n_rho_, out);
  }
  for (std::size_t r = 0; r < n_removed_; ++r)  // pending removals and untracked adds
    for (std::size_t k = 0; k < n_theta_; ++k) --out[removed_flat(r, k)];
  for (std::size_t i = 0; i < n_add_list_; ++i) {
    const std::size_t s = add_list_[i];
    if (slot_state_[s] == kPending)
      for (std::size_t k = 0; k < n_theta_; ++k) ++out[slot_flat(s, k)];
  }
}

int HoughAccumulator::count(int theta_index, int rho_index) const noexcept {
  const std::size_t k = static_cast<std::size_t>(theta_index);
  const std::size_t f = k * n_rho_ + static_cast<std::size_t>(rho_index);
  if (n_dropped_ > 0) {  // some removed rows are gone: count the live rows
    int live = 0;
    for (std::size_t s = 0; s < slots_; ++s) live += slot_state_[s] != kEmpty && slot_flat(s, k) == f ? 1 : 0;
    return live;
  }
  int c = stored_count(f);
  for (std::size_t r = 0; r < n_removed_; ++r) c -= removed_flat(r, k) == f ? 1 : 0;
  for (std::size_t i = 0; i < n_add_list_; ++i) {
    const std::size_t s = add_list_[i];
    if (slot_state_[s] == kPending && slot_flat(s, k) == f) ++c;
  }
  return c;
}

}  // namespace horizon::estimate
