// horizon/estimate/hough_accumulator.hpp — incremental (ρ, θ) Hough accumulator.
//
// Votes of the events in the EventWindow, in the normal form
// ρ = u·cos θ + v·sin θ with θ ∈ [0°, 180°) (paper Sec. III-A: 5 px × 5° bins,
// a line needs ≥ 40 votes). Events are added and removed one at a time: each
// window slot remembers its ρ-bin in every θ column, so removal is exact. The
// work is deferred to the next peak search, which applies it one vote at a
// time or rebuilds from the stored bins, whichever is cheaper; with AVX-512,
// ≤ 64 ρ bins and ≤ 1023 slots a rebuild counts in bit-sliced planes and yields
// the maximum without a count array or a scan (the array is unpacked only when
// needed). The maximum is tracked incrementally; a full rescan happens only
// when a removal may have lowered it. Every path gives the same counts and
// peak, ties included. The kernels (hough_kernels.hpp) are those of
// HoughConfig::isa. Single-threaded; no allocation after construction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "horizon/estimate/hough_kernels.hpp"

namespace horizon::estimate {

struct HoughConfig {
  double rho_bin_px = 5.0;          ///< ρ bin width [px], > 0
  double theta_bin_deg = 5.0;       ///< θ bin width [deg]; the column count is round(180/Δθ)
  double max_rho_px = 150.0;        ///< |ρ| bound [px] (half the sensor diagonal)
  int min_votes = 40;               ///< a peak is accepted with ≥ this many votes
  HoughIsa isa = hough_best_isa();  ///< kernels used (must be supported by this CPU)
};

/// The strongest bin of the accumulator (or of a θ range of it).
struct HoughPeak {
  int votes = 0;
  int theta_index = 0;
  int rho_index = 0;
  double theta_rad = 0.0;  ///< bin θ (column centre) [rad], in [0, π)
  double rho_px = 0.0;     ///< bin ρ (bin centre) [px]
  bool accepted = false;   ///< votes ≥ min_votes
};

class HoughAccumulator {
 public:
  /// Allocates counts for all bins and ρ-bin storage for `slots` window slots.
  /// Throws std::invalid_argument on non-positive bins, more than 65535 bins in
  /// all (θ columns × ρ bins), slots ≥ 65535, slots == 0 or an ISA this CPU lacks.
  HoughAccumulator(const HoughConfig& config, std::size_t slots);

  /// Votes the event at centred (u, v) [px] into every θ column and remembers
  /// the bins under `slot`. Precondition: slot < slots(), slot not currently voted,
  /// (u, v) within the max_rho_px disk (outside it, ρ is clamped to the edge bins).
  void add(std::size_t slot, float u_px, float v_px) noexcept;
  /// As add(), without maximum tracking: the next peak search rescans. Cheaper
  /// when many events are voted at once (one scan instead of per-vote tracking).
  /// The counting itself is deferred to the next peak search (see remove()).
  void add_untracked(std::size_t slot, float u_px, float v_px) noexcept;
  /// add_untracked() for slots first_slot .. first_slot + n − 1, event i's
  /// (u, v) [px] being the two floats at uv + i·uv_stride bytes (one kernel call).
  void add_untracked_run(std::size_t first_slot, std::size_t n, const float* uv, std::size_t uv_stride) noexcept;
  /// Removes exactly the votes add() made for `slot`. Precondition: slot voted.
  /// Deferred: removals and untracked adds are applied at the next peak search
  /// (or tracked add) either one by one or, when that is more work than
  /// re-voting the survivors, by zeroing and re-voting them from their stored
  /// bins. Both give the same counts and the same peak (ties included) as
  /// applying every call at once.
  void remove(std::size_t slot) noexcept;
  /// remove() for slots first_slot .. first_slot + n − 1, each voted (applied
  /// or pending); the same effect as n calls, with less work per slot.
  void remove_run(std::size_t first_slot, std::size_t n) noexcept;
  /// Zeroes all counts (every slot becomes un-voted). Cheaper than removing
  /// every event when the whole window is replaced at once.
  void clear() noexcept;

  /// Global maximum (ties broken deterministically: the bin that reached the count
  /// first, or the lowest flat index after a rescan). O(1) unless a removal touched the
  /// maximum since the last search, then one scan of all bins.
  [[nodiscard]] HoughPeak peak() noexcept;
  /// Maximum over the θ columns within ±half_width columns of `center_column`
  /// (wrapping modulo 180°).
  [[nodiscard]] HoughPeak peak_near(int center_column, int half_width) noexcept;

  /// An inclusive range of ρ bins (lo > hi: empty).
  struct RhoRange {
    int lo = 1;
    int hi = 0;
  };
  /// As peak_near, leaving out in the i-th gated column (center − half_width + i)
  /// the bins exclude[i] (2·half_width + 1 entries): the strongest line in the
  /// gate other than the one the ranges cover. Ties: first column, lowest bin.
  [[nodiscard]] HoughPeak peak_near_excluding(int center_column, int half_width, const RhoRange* exclude) noexcept;

  /// Up to max_peaks local maxima (no neighbour in the 3 × 3 bins around is
  /// larger; the θ ends do not wrap) with ≥ min_votes votes, strongest first;
  /// returns how many. One scan of every bin.
  std::size_t local_peaks(HoughPeak* out, std::size_t max_peaks, int min_votes) noexcept;
  /// ρ bin of the point (u, v) [px] in θ column k (clamped to the bins).
  [[nodiscard]] int rho_index_of(int theta_index, double u_px, double v_px) const noexcept;

  /// Votes in one bin, including deferred work (O(deferred events); for tests).
  [[nodiscard]] int count(int theta_index, int rho_index) const noexcept;
  /// Votes in one bin after a peak search, with no add or removal since: O(1).
  [[nodiscard]] int searched_count(int theta_index, int rho_index) const noexcept {
    return stored_count(static_cast<std::size_t>(theta_index) * n_rho_ + static_cast<std::size_t>(rho_index));
  }
  /// ρ-bin of `slot` in θ column k (valid while the slot is voted).
  [[nodiscard]] int slot_rho_index(std::size_t slot, int theta_index) const noexcept {
    const std::size_t i = slot * n_theta_padded_ + static_cast<std::size_t>(theta_index);
    return use_planes_ ? slot_rho8_[i] : slot_bins_[i] - theta_index * static_cast<int>(n_rho_);
  }
  [[nodiscard]] int theta_columns() const noexcept { return static_cast<int>(n_theta_); }
  [[nodiscard]] int rho_bins() const noexcept { return static_cast<int>(n_rho_); }
  [[nodiscard]] std::size_t slots() const noexcept { return slots_; }
  [[nodiscard]] double theta_step_rad() const noexcept { return theta_step_rad_; }
  [[nodiscard]] double rho_step_px() const noexcept { return config_.rho_bin_px; }
  [[nodiscard]] double theta_rad(int theta_index) const noexcept { return theta_index * theta_step_rad_; }
  [[nodiscard]] double rho_px(int rho_index) const noexcept { return (rho_index - rho_offset_) * config_.rho_bin_px; }
  /// θ column closest to an angle [rad] (any value; reduced modulo π).
  [[nodiscard]] int column_of(double theta_rad) const noexcept;
  /// Entries copy_counts() needs in its output (the bins plus a kernel's slack).
  [[nodiscard]] std::size_t counts_buffer_size() const noexcept { return n_theta_ * n_rho_ + 64; }
  /// Copies every bin's count, deferred work included (the same values as count()), θ-major
  /// (bin k·rho_bins() + ρ bin) into out[0 .. theta_columns() × rho_bins()); out must hold
  /// counts_buffer_size() entries (the rest is scratch). Read-only: the state is not touched.
  /// O(bins) after a peak search, plus O(deferred events × θ columns) before one.
  void copy_counts(std::uint16_t* out) const noexcept;
  /// Sum of all counts (= voted events × θ columns), deferred work included; for tests.
  [[nodiscard]] std::uint64_t total_votes() const noexcept;
  [[nodiscard]] const HoughConfig& config() const noexcept { return config_; }
  [[nodiscard]] const HoughKernels& kernels() const noexcept { return kernels_; }

 private:
  HoughPeak make_peak(std::size_t flat, int votes) const noexcept;
  void rescan() noexcept;
  /// Makes counts_ hold the counts (after a plane rebuild or a lazy clear).
  void ensure_counts() noexcept;
  /// Count of one flat bin from whatever representation is current.
  [[nodiscard]] int stored_count(std::size_t flat) const noexcept;
  /// Rebuilds every live slot's votes as planes (the count array goes stale)
  /// and records their maximum for the next rescan.
  void rebuild_planes() noexcept;
  /// Computes the flat bin indices (and, with planes, the byte ρ bins) of slots
  /// first_slot .. first_slot + n − 1 (all padded columns).
  void vote_bins(std::size_t first_slot, std::size_t n, const float* uv, std::size_t uv_stride) noexcept;
  /// Applies deferred removals and untracked adds (incrementally or by rebuild).
  void flush() noexcept;
  /// flush(): whether a plane rebuild beats applying `churn` deferred rows.
  [[nodiscard]] bool prefer_plane_rebuild(std::size_t churn, bool stale) const noexcept;
  /// flush(): zero the array and vote every live row again.
  void revote_live() noexcept;
  /// flush(): apply the pending removals and adds to the array one by one.
  void apply_deferred() noexcept;
  /// Empties the deferred-work lists (the add-list marks are the caller's).
  void forget_deferred() noexcept;
  /// Constructor parts: the cos/sin tables and column offsets; every buffer.
  void build_tables();
  void allocate_state();
  /// Adds delta to the counts of slot's stored bins.
  void apply_row(std::uint16_t* counts, std::size_t slot, int delta) const noexcept;
  /// Flat bin in column k of the r-th pending removal / of a slot's row.
  [[nodiscard]] std::size_t removed_flat(std::size_t r, std::size_t k) const noexcept;
  [[nodiscard]] std::size_t slot_flat(std::size_t slot, std::size_t k) const noexcept;
  /// Estimated cost of a plane rebuild of the live slots (cycles).
  [[nodiscard]] std::size_t plane_cost() const noexcept;

  enum SlotState : std::uint8_t { kEmpty = 0, kApplied = 1, kPending = 2 };
  /// What holds the counts: counts_ itself, planes_ (counts_ stale), or nothing (all zero, counts_ stale).
  enum class CountsIn : std::uint8_t { kArray, kPlanes, kZero };

  // --- layout, fixed at construction
  HoughConfig config_;
  HoughKernels kernels_;
  std::size_t n_theta_ = 0;
  std::size_t n_theta_padded_ = 0;  ///< n_theta_ rounded up to the vote block
  std::size_t scan_size_ = 0;       ///< real bins rounded up to the scan block
  std::size_t n_rho_ = 0;
  std::size_t slots_ = 0;
  int rho_offset_ = 0;
  float rho_bias_ = 0.0F;  ///< rho_offset_ + 0.5: ρ/Δρ + bias truncates to the bin
  double theta_step_rad_ = 0.0;
  std::size_t rebuild_overhead_ = 1;  ///< zeroing cost in vote equivalents
  bool use_planes_ = false;           ///< plane rebuilds available (AVX-512, ≤ 64 ρ bins, ≤ 1023 slots)
  std::vector<float> cos_;
  std::vector<float> sin_;
  std::vector<std::int32_t> column_base_;  ///< k·n_rho per θ column (0 for padding)

  // --- the votes: each slot's row of bins, and the counts they make
  std::vector<std::uint16_t> slot_bins_;  ///< without planes: [slot][θ column] → flat bin index k·n_rho + ρ bin
  std::vector<std::uint8_t> slot_rho8_;   ///< with planes: [slot][θ column] → ρ bin (replaces slot_bins_)
  std::vector<std::uint8_t> slot_state_;  ///< SlotState per slot
  std::size_t live_ = 0;                  ///< slots voted (kApplied or kPending)
  CountsIn counts_in_ = CountsIn::kArray;
  std::vector<std::uint16_t> counts_;  ///< [θ column][ρ bin]
  std::vector<std::uint64_t> planes_;  ///< [θ block][plane][column in block] (valid when kPlanes)
  std::size_t planes_argmax_ = 0;      ///< lowest flat index of the planes' maximum
  int planes_max_ = 0;

  // --- work deferred to the next flush (untracked adds and removals)
  std::vector<std::uint16_t> add_list_;  ///< slots added untracked since the last flush (none: no untracked add)
  std::size_t n_add_list_ = 0;
  std::vector<std::uint8_t> in_add_list_;    ///< slot already listed in add_list_
  std::size_t pending_adds_ = 0;             ///< slots in kPending
  std::vector<std::uint16_t> removed_bins_;  ///< flat bins of removed counted slots, pending
  std::vector<std::uint8_t> removed_rho8_;   ///< with planes: ρ bins of removed counted slots (replaces removed_bins_)
  std::size_t n_removed_ = 0;
  std::size_t n_dropped_ = 0;  ///< removals kept without their rows (planes; forces a rebuild)

  // --- the tracked maximum
  int max_votes_ = 0;
  std::size_t argmax_ = 0;
  std::size_t argmax_col_ = 0;  ///< argmax_ / n_rho_ (kept with argmax_: no division per removal)
  bool dirty_ = false;          ///< max_votes_/argmax_ may be stale (a removal hit the max, or untracked adds)

  // --- scratch
  std::vector<std::uint16_t> live_list_;   ///< live slots of a plane rebuild
  std::vector<std::uint16_t> add_counts_;  ///< a tracked add's new count per θ column
};

}  // namespace horizon::estimate
