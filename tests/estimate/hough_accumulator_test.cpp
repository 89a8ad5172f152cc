// HoughAccumulator: exact incremental add/remove, peak tracking, acceptance.
#include "horizon/estimate/hough_accumulator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace horizon::estimate {
namespace {

HoughConfig davis_config() {
  HoughConfig c;
  c.max_rho_px = 150.0;
  return c;
}

struct Pt {
  float u, v;
};

std::vector<Pt> random_points(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> xs(0, 239), ys(0, 179);
  std::vector<Pt> p;
  for (std::size_t i = 0; i < n; ++i)
    p.push_back({static_cast<float>(xs(rng)) - 119.5F, 89.5F - static_cast<float>(ys(rng))});
  return p;
}

TEST(HoughAccumulator, GIVEN_random_events_WHEN_all_added_then_removed_THEN_every_bin_is_zero) {
  HoughAccumulator acc(davis_config(), 200);
  const auto pts = random_points(200, 7);
  for (std::size_t s = 0; s < pts.size(); ++s) acc.add(s, pts[s].u, pts[s].v);
  EXPECT_EQ(acc.total_votes(), 200U * static_cast<unsigned>(acc.theta_columns()));
  for (std::size_t s = 0; s < pts.size(); ++s) acc.remove(s);
  EXPECT_EQ(acc.total_votes(), 0U);
  for (int k = 0; k < acc.theta_columns(); ++k)
    for (int j = 0; j < acc.rho_bins(); ++j) ASSERT_EQ(acc.count(k, j), 0) << k << "," << j;
  EXPECT_EQ(acc.peak().votes, 0);
}

TEST(HoughAccumulator, GIVEN_interleaved_adds_and_removes_WHEN_compared_with_a_fresh_build_THEN_counts_and_peak_match) {
  const std::size_t slots = 80;
  HoughAccumulator inc(davis_config(), slots);
  const auto pts = random_points(2000, 11);
  std::vector<bool> used(slots, false);
  std::vector<std::size_t> slot_point(slots, 0);
  std::mt19937_64 rng(3);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const std::size_t s = rng() % slots;
    if (used[s]) inc.remove(s);
    inc.add(s, pts[i].u, pts[i].v);
    used[s] = true;
    slot_point[s] = i;
    if (i % 97 == 0) {
      HoughAccumulator fresh(davis_config(), slots);
      for (std::size_t q = 0; q < slots; ++q)
        if (used[q]) fresh.add(q, pts[slot_point[q]].u, pts[slot_point[q]].v);
      for (int k = 0; k < inc.theta_columns(); ++k)
        for (int j = 0; j < inc.rho_bins(); ++j) ASSERT_EQ(inc.count(k, j), fresh.count(k, j));
      const HoughPeak a = inc.peak();
      const HoughPeak b = fresh.peak();
      ASSERT_EQ(a.votes, b.votes) << "at step " << i;
      ASSERT_EQ(inc.count(a.theta_index, a.rho_index), a.votes);
    }
  }
}

std::size_t add_horizontal_line(HoughAccumulator& acc, int n) {
  // Points on v = 0.5 (inside the ρ = 0 bin at θ = 90°), spread along u inside the sensor.
  for (int i = 0; i < n; ++i) acc.add(static_cast<std::size_t>(i), -100.0F + 2.5F * static_cast<float>(i), 0.5F);
  return static_cast<std::size_t>(n);
}

// A vertical line u = 110.5 (θ = 0°) in slots first..first+n−1, clear of the horizontal one.
void add_vertical_line(HoughAccumulator& acc, int first, int n) {
  for (int i = 0; i < n; ++i) acc.add(static_cast<std::size_t>(first + i), 110.5F, 5.0F + 2.0F * static_cast<float>(i));
}

TEST(HoughAccumulator, GIVEN_39_collinear_events_WHEN_min_votes_is_40_THEN_the_peak_is_rejected) {
  HoughAccumulator acc(davis_config(), 80);
  add_horizontal_line(acc, 39);
  const HoughPeak p = acc.peak();
  EXPECT_EQ(p.votes, 39);
  EXPECT_FALSE(p.accepted);
}

TEST(HoughAccumulator, GIVEN_40_collinear_events_WHEN_min_votes_is_40_THEN_the_horizontal_line_is_accepted) {
  HoughAccumulator acc(davis_config(), 80);
  add_horizontal_line(acc, 40);
  const HoughPeak p = acc.peak();
  EXPECT_EQ(p.votes, 40);
  EXPECT_TRUE(p.accepted);
  EXPECT_NEAR(p.theta_rad, std::numbers::pi / 2, 1e-9);
  EXPECT_NEAR(p.rho_px, 0.0, 1e-9);
}

TEST(HoughAccumulator, GIVEN_the_peak_events_removed_WHEN_searching_THEN_the_maximum_is_rescanned) {
  HoughAccumulator acc(davis_config(), 80);
  add_horizontal_line(acc, 40);
  // A vertical line of 30 events in slots 40..69.
  add_vertical_line(acc, 40, 30);
  EXPECT_EQ(acc.peak().votes, 40);
  for (std::size_t s = 0; s < 20; ++s) acc.remove(s);
  const HoughPeak p = acc.peak();
  EXPECT_EQ(p.votes, 30);
  EXPECT_EQ(p.theta_index, 0);
  EXPECT_NEAR(p.rho_px, 110.0, 2.5);
}

TEST(HoughAccumulator,
     GIVEN_a_gate_around_one_line_WHEN_another_line_is_stronger_THEN_peak_near_returns_the_gated_one) {
  HoughAccumulator acc(davis_config(), 80);
  add_horizontal_line(acc, 40);  // θ = 90°
  add_vertical_line(acc, 40, 30);
  const HoughPeak gated = acc.peak_near(acc.column_of(0.0), 2);  // around θ = 0 (wraps to 175°)
  EXPECT_EQ(gated.votes, 30);
  EXPECT_EQ(gated.theta_index, 0);
  EXPECT_EQ(acc.peak().votes, 40);
}

TEST(HoughAccumulator, GIVEN_untracked_bulk_votes_WHEN_searching_THEN_the_peak_matches_tracked_votes) {
  HoughAccumulator tracked(davis_config(), 80);
  HoughAccumulator bulk(davis_config(), 80);
  const auto pts = random_points(40, 5);
  for (std::size_t s = 0; s < 40; ++s) {
    tracked.add(s, pts[s].u, pts[s].v);
    bulk.add_untracked(s, pts[s].u, pts[s].v);
  }
  for (int i = 0; i < 40; ++i) {
    tracked.add(static_cast<std::size_t>(40 + i), -100.0F + 2.5F * static_cast<float>(i), 0.5F);
    bulk.add_untracked(static_cast<std::size_t>(40 + i), -100.0F + 2.5F * static_cast<float>(i), 0.5F);
  }
  const HoughPeak a = tracked.peak();
  const HoughPeak b = bulk.peak();
  EXPECT_EQ(a.votes, b.votes);
  EXPECT_EQ(bulk.count(b.theta_index, b.rho_index), b.votes);
  EXPECT_GE(b.votes, 40);
  for (std::size_t s = 0; s < 80; ++s) bulk.remove(s);
  EXPECT_EQ(bulk.total_votes(), 0U);
}

TEST(HoughAccumulator, GIVEN_a_full_window_WHEN_cleared_THEN_all_counts_are_zero_and_slots_reusable) {
  HoughAccumulator acc(davis_config(), 80);
  add_horizontal_line(acc, 60);
  acc.clear();
  EXPECT_EQ(acc.total_votes(), 0U);
  add_horizontal_line(acc, 45);
  EXPECT_EQ(acc.peak().votes, 45);
}

TEST(HoughAccumulator, GIVEN_finer_bins_WHEN_constructed_THEN_column_count_follows_theta_bin) {
  HoughConfig c = davis_config();
  c.theta_bin_deg = 2.5;
  c.rho_bin_px = 2.0;
  c.max_rho_px = 149.3;
  HoughAccumulator acc(c, 10);
  EXPECT_EQ(acc.theta_columns(), 72);
  EXPECT_EQ(acc.rho_bins(), 2 * 75 + 1);
}

TEST(HoughAccumulator, GIVEN_bad_bins_WHEN_constructed_THEN_it_throws) {
  HoughConfig c = davis_config();
  c.rho_bin_px = 0.0;
  EXPECT_THROW(HoughAccumulator(c, 10), std::invalid_argument);
  c = davis_config();
  c.theta_bin_deg = -1.0;
  EXPECT_THROW(HoughAccumulator(c, 10), std::invalid_argument);
  EXPECT_THROW(HoughAccumulator(davis_config(), 0), std::invalid_argument);
}

// --- the optimised accumulator against a plain reference ---------------------

/// The accumulator as specified, one call at a time: immediate counts in plain
/// ints, ρ-bins from scalar float arithmetic (no FMA), and the documented peak
/// rule (a tracked add that makes a new strict maximum keeps it; any untracked
/// add, or a removal from the tracked maximum's bin, leaves a rescan that takes
/// the lowest flat index of the maximum).
class ReferenceHough {
 public:
  ReferenceHough(const HoughConfig& c, std::size_t slots) : cfg_(c) {
    nt_ = static_cast<int>(std::lround(180.0 / c.theta_bin_deg));
    off_ = static_cast<int>(std::ceil(c.max_rho_px / c.rho_bin_px + 1e-3));
    nr_ = 2 * off_ + 1;
    for (int k = 0; k < nt_; ++k) {
      const double th = static_cast<double>(k) * (std::numbers::pi / static_cast<double>(nt_));
      cos_.push_back(static_cast<float>(std::cos(th) / c.rho_bin_px));
      sin_.push_back(static_cast<float>(std::sin(th) / c.rho_bin_px));
    }
    counts_.assign(static_cast<std::size_t>(nt_ * nr_), 0);
    bins_.assign(slots * static_cast<std::size_t>(nt_), 0);
  }
  [[nodiscard]] int bin(int k, float u, float v) const {
    volatile float pu = u * cos_[static_cast<std::size_t>(k)];  // volatile: rounded to float, never fused
    volatile float pv = v * sin_[static_cast<std::size_t>(k)];
    volatile float sum = pu + pv;
    volatile float r = sum + (static_cast<float>(off_) + 0.5F);
    return std::clamp(static_cast<int>(r), 0, nr_ - 1);
  }
  void add(std::size_t s, float u, float v, bool tracked) {
    int m = 0;
    int mf = 0;
    for (int k = 0; k < nt_; ++k) {
      const int f = k * nr_ + bin(k, u, v);
      bins_[s * static_cast<std::size_t>(nt_) + static_cast<std::size_t>(k)] = f;
      const int c = ++counts_[static_cast<std::size_t>(f)];
      if (c > m) {
        m = c;
        mf = f;
      }
    }
    if (!tracked) {
      dirty_ = true;
    } else if (m > max_) {
      max_ = m;
      argmax_ = mf;
      dirty_ = false;
    }
  }
  void remove(std::size_t s) {
    for (int k = 0; k < nt_; ++k)
      --counts_[static_cast<std::size_t>(bins_[s * static_cast<std::size_t>(nt_) + static_cast<std::size_t>(k)])];
    if (counts_[static_cast<std::size_t>(argmax_)] < max_) dirty_ = true;
  }
  void clear() {
    std::fill(counts_.begin(), counts_.end(), 0);
    max_ = argmax_ = 0;
    dirty_ = false;
  }
  /// (votes, flat index) of the peak.
  std::pair<int, int> peak() {
    if (dirty_) {
      const auto it = std::max_element(counts_.begin(), counts_.end());  // first maximum
      max_ = *it;
      argmax_ = static_cast<int>(it - counts_.begin());
      dirty_ = false;
    }
    return {max_, argmax_};
  }
  [[nodiscard]] int brute_max() const { return *std::max_element(counts_.begin(), counts_.end()); }
  [[nodiscard]] int count(int f) const { return counts_[static_cast<std::size_t>(f)]; }
  [[nodiscard]] int rho_bins() const { return nr_; }

 private:
  HoughConfig cfg_;
  int nt_ = 0, nr_ = 0, off_ = 0;
  std::vector<float> cos_, sin_;
  std::vector<int> counts_, bins_;
  int max_ = 0, argmax_ = 0;
  bool dirty_ = false;
};

/// Runs body(isa) once per instruction set this CPU supports (the kernels are
/// those of HoughConfig::isa; nothing global is changed).
template <class Body>
void for_each_isa(Body&& body) {
  for (HoughIsa isa : {HoughIsa::kBaseline, HoughIsa::kAvx2, HoughIsa::kAvx512}) {
    if (!hough_isa_supported(isa)) continue;
    SCOPED_TRACE(std::string("isa ") + hough_isa_name(isa));
    body(isa);
  }
}

TEST(HoughAccumulator, GIVEN_an_unsupported_isa_WHEN_constructed_THEN_it_is_refused) {
  EXPECT_TRUE(hough_isa_supported(HoughIsa::kBaseline));
  EXPECT_TRUE(hough_isa_supported(hough_best_isa()));
  if (hough_best_isa() == HoughIsa::kAvx512) GTEST_SKIP() << "this CPU supports every ISA";
  HoughConfig c = davis_config();
  c.isa = HoughIsa::kAvx512;
  EXPECT_THROW(HoughAccumulator(c, 80), std::invalid_argument);
  EXPECT_THROW(HoughKernels{HoughIsa::kAvx512}, std::invalid_argument);
}

TEST(HoughAccumulator, GIVEN_two_accumulators_on_different_isas_WHEN_used_side_by_side_THEN_each_keeps_its_own) {
  HoughConfig a = davis_config();
  a.isa = HoughIsa::kBaseline;
  HoughConfig b = davis_config();
  b.isa = hough_best_isa();
  HoughAccumulator base(a, 80);
  HoughAccumulator best(b, 80);
  EXPECT_EQ(base.kernels().isa(), HoughIsa::kBaseline);
  EXPECT_EQ(best.kernels().isa(), hough_best_isa());
  for (std::size_t s = 0; s < 80; ++s) {
    const float u = -100.0F + 2.5F * static_cast<float>(s);
    base.add_untracked(s, u, 10.5F);
    best.add_untracked(s, u, 10.5F);
  }
  const HoughPeak p = base.peak();
  const HoughPeak q = best.peak();
  EXPECT_EQ(p.votes, q.votes);
  EXPECT_EQ(p.theta_index, q.theta_index);
  EXPECT_EQ(p.rho_index, q.rho_index);
}

TEST(HoughAccumulator, GIVEN_random_points_WHEN_voted_THEN_every_bin_equals_scalar_float_arithmetic) {
  for_each_isa([](HoughIsa isa) {
    for (double theta_bin : {5.0, 2.5, 1.0}) {
      HoughConfig c = davis_config();
      c.isa = isa;
      c.theta_bin_deg = theta_bin;
      HoughAccumulator acc(c, 1);
      ReferenceHough ref(c, 1);
      std::mt19937_64 rng(17);
      std::uniform_real_distribution<float> uu(-119.5F, 119.5F), vv(-89.5F, 89.5F);
      for (int i = 0; i < 3000; ++i) {
        // Half on the pixel grid (what the estimator feeds), half anywhere.
        float u = uu(rng), v = vv(rng);
        if (i % 2 == 0) {
          u = std::floor(u) + 0.5F;
          v = std::floor(v) + 0.5F;
        }
        acc.add(0, u, v);
        for (int k = 0; k < acc.theta_columns(); ++k)
          ASSERT_EQ(acc.slot_rho_index(0, k), ref.bin(k, u, v)) << u << "," << v << " k " << k;
        acc.remove(0);
      }
    }
  });
}

TEST(HoughAccumulator, GIVEN_random_streams_WHEN_compared_with_the_reference_THEN_counts_and_peaks_are_identical) {
  // Window-like streams (FIFO slots, bursts of untracked votes, age evictions,
  // clears) mixing random points and a line, so ties, deferred removals, the
  // rebuild path and tracked maxima are all exercised.
  // Under every ISA: with AVX-512 and ≤ 1023 slots the counts live in
  // bit-sliced planes (rebuilds, dropped removal rows), otherwise in the array;
  // counts above 255 (slots 256..300, half the events on one line), over 1023
  // slots and 2 px ρ bins (151 > 64 bins) cover the wide and the array paths.
  for_each_isa([](HoughIsa isa) {
    std::mt19937_64 rng(2024);
    for (int trial = 0; trial < 60; ++trial) {
      HoughConfig c = davis_config();
      c.isa = isa;
      c.theta_bin_deg = trial % 3 == 0 ? 2.5 : 5.0;
      if (trial % 7 == 3) c.rho_bin_px = 2.0;
      std::size_t slots = 8 + rng() % 120;
      if (trial % 10 == 4) slots = 256 + rng() % 45;
      if (trial % 20 == 9) slots = 600 + rng() % 50;    // planes with counts above 255
      if (trial % 20 == 19) slots = 1024 + rng() % 20;  // too many for planes: the array
      const int steps = slots > 500 ? 60 : 400;
      HoughAccumulator acc(c, slots);
      ReferenceHough ref(c, slots);
      std::vector<bool> used(slots, false);
      std::size_t head = 0, size = 0;  // FIFO of slots, like EventWindow
      const float line_v = static_cast<float>(static_cast<int>(rng() % 60)) - 29.5F;
      for (int step = 0; step < steps; ++step) {
        const int burst = static_cast<int>(rng() % (rng() % 4 == 0 ? 2 * slots : 10));
        const bool tracked = burst < 8;
        for (int e = 0; e < burst; ++e) {
          float u = static_cast<float>(static_cast<int>(rng() % 240)) - 119.5F;
          float v = 89.5F - static_cast<float>(static_cast<int>(rng() % 180));
          if (rng() % 2 == 0) v = line_v;
          if (size == slots) {  // evict the oldest
            acc.remove(head);
            ref.remove(head);
            head = (head + 1) % slots;
            --size;
          }
          const std::size_t s = (head + size) % slots;
          acc.add_untracked(s, u, v);
          if (tracked) {
            acc.remove(s);  // re-add tracked: exercises cancelling a deferred add
            acc.add(s, u, v);
          }
          ref.add(s, u, v, false);
          if (tracked) {
            ref.remove(s);
            ref.add(s, u, v, true);
          }
          ++size;
        }
        const int evict = size > 0 ? static_cast<int>(rng() % (size + 1)) / (rng() % 3 == 0 ? 1 : 4) : 0;
        if (step % 2 == 0) {  // bulk: remove_run over the (at most two) runs of slots
          const auto ev = static_cast<std::size_t>(evict);
          const std::size_t run = std::min(ev, slots - head);
          acc.remove_run(head, run);
          acc.remove_run(0, ev - run);
        }
        for (int e = 0; e < evict; ++e) {
          if (step % 2 != 0) acc.remove(head);
          ref.remove(head);
          head = (head + 1) % slots;
          --size;
        }
        if (rng() % 50 == 0) {
          acc.clear();
          ref.clear();
          head = size = 0;
        }
        if (step % 5 == 4) {
          const int center = static_cast<int>(rng() % static_cast<unsigned>(acc.theta_columns()));
          const HoughPeak g = acc.peak_near(center, 3);
          ASSERT_EQ(acc.count(g.theta_index, g.rho_index), g.votes);
        }
        const HoughPeak p = acc.peak();
        const auto [votes, flat] = ref.peak();
        ASSERT_EQ(p.votes, votes) << "trial " << trial << " step " << step;
        ASSERT_EQ(p.votes, ref.brute_max());
        ASSERT_EQ(p.theta_index * acc.rho_bins() + p.rho_index, flat) << "trial " << trial << " step " << step;
        if (step % 50 == 0) {
          for (int f = 0; f < acc.theta_columns() * acc.rho_bins(); ++f)
            ASSERT_EQ(acc.count(f / acc.rho_bins(), f % acc.rho_bins()), ref.count(f));
          EXPECT_EQ(acc.total_votes(), size * static_cast<std::uint64_t>(acc.theta_columns()));
        }
      }
    }
  });
}

/// Every bin of copy_counts() against count(); the counts are copied into a buffer
/// pre-filled with garbage so a bin the copy skips cannot pass by accident.
void expect_copy_equals_count(const HoughAccumulator& acc, std::vector<std::uint16_t>& buf, const char* when) {
  buf.assign(acc.counts_buffer_size(), 0xBEEF);
  acc.copy_counts(buf.data());
  const int nr = acc.rho_bins();
  for (int k = 0; k < acc.theta_columns(); ++k)
    for (int r = 0; r < nr; ++r)
      ASSERT_EQ(buf[static_cast<std::size_t>(k * nr + r)], acc.count(k, r)) << when << ": bin " << k << "," << r;
}

TEST(HoughAccumulator, GIVEN_any_state_WHEN_counts_are_copied_THEN_they_equal_count_bin_by_bin_and_nothing_changes) {
  // Window-like streams under every ISA: copies right after a peak search (array,
  // planes, lazily zeroed) and with deferred work pending (untracked adds,
  // removals, dropped removal rows, cancelled adds). A twin fed the same calls
  // but never copied must find the same peaks: the copy changes no state.
  for_each_isa([](HoughIsa isa) {
    std::mt19937_64 rng(99);
    std::vector<std::uint16_t> buf;
    for (int trial = 0; trial < 6; ++trial) {
      HoughConfig c = davis_config();
      c.isa = isa;
      if (trial % 4 == 3) c.rho_bin_px = 2.0;                              // > 64 ρ bins: never planes
      const std::size_t slots = trial % 3 == 2 ? 1100 : 60 + rng() % 200;  // 1100: too many for planes
      HoughAccumulator acc(c, slots), twin(c, slots);
      std::size_t head = 0, size = 0;
      std::uniform_real_distribution<float> uu(-119.5F, 119.5F), vv(-89.5F, 89.5F);
      for (int step = 0; step < 40; ++step) {
        const std::size_t burst = rng() % (slots / 3 + 1);
        for (std::size_t i = 0; i < burst && size < slots; ++i) {
          const float u = uu(rng), v = i % 2 == 0 ? 0.3F * u + 4.0F : vv(rng);  // half on one line
          const std::size_t s = (head + size) % slots;
          if (rng() % 4 == 0) {
            acc.add(s, u, v);
            twin.add(s, u, v);
          } else {
            acc.add_untracked(s, u, v);
            twin.add_untracked(s, u, v);
          }
          ++size;
        }
        const std::size_t evict = size > 0 ? rng() % (size + 1) : 0;
        for (std::size_t e = 0; e < evict; ++e) {
          acc.remove(head);
          twin.remove(head);
          head = (head + 1) % slots;
          --size;
        }
        if (rng() % 40 == 0) {
          acc.clear();
          twin.clear();
          head = size = 0;
        }
        expect_copy_equals_count(acc, buf, "deferred");
        const HoughPeak p = acc.peak();
        const HoughPeak q = twin.peak();
        ASSERT_EQ(p.votes, q.votes) << "trial " << trial << " step " << step;
        ASSERT_EQ(p.theta_index, q.theta_index);
        ASSERT_EQ(p.rho_index, q.rho_index);
        expect_copy_equals_count(acc, buf, "after peak");
        std::uint64_t sum = 0;
        for (int f = 0; f < acc.theta_columns() * acc.rho_bins(); ++f) sum += buf[static_cast<std::size_t>(f)];
        ASSERT_EQ(sum, acc.total_votes());
      }
    }
  });
}

TEST(HoughAccumulator, GIVEN_rows_WHEN_counted_in_planes_THEN_the_peak_equals_a_count_array_scan) {
  if (hough_best_isa() != HoughIsa::kAvx512) GTEST_SKIP() << "planes need AVX-512";
  const HoughKernels kernels(HoughIsa::kAvx512);
  // The free plane kernel (used by the rebuild baseline) against plain counting,
  // for row counts around the 16-event carry-save groups and up to 1023 events
  // (a third on one line, so counts pass 255 and 511).
  const HoughConfig c = davis_config();
  ReferenceHough ref(c, 1);
  const int nt = 36;
  const int nr = ref.rho_bins();
  std::mt19937_64 rng(5);
  for (std::size_t rows : {1U, 15U, 16U, 17U, 80U, 200U, 255U, 256U, 800U, 1023U}) {
    std::vector<std::uint8_t> rho8(rows * 40, 0);
    std::vector<int> counts(static_cast<std::size_t>(nt * nr), 0);
    const float line_v = 10.5F;
    for (std::size_t i = 0; i < rows; ++i) {
      const float u = static_cast<float>(static_cast<int>(rng() % 240)) - 119.5F;
      const float v = rng() % 3 == 0 ? line_v : 89.5F - static_cast<float>(static_cast<int>(rng() % 180));
      for (int k = 0; k < nt; ++k) {
        const int r = ref.bin(k, u, v);
        rho8[i * 40 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(r);
        ++counts[static_cast<std::size_t>(k * nr + r)];
      }
    }
    ASSERT_TRUE(kernels.planes_supported(static_cast<std::size_t>(nr), rows));
    std::vector<std::uint64_t> planes(hough_plane_words(nt));
    int m = -1;
    const std::size_t at =
        kernels.planes_build_peak(rho8.data(), 40, nullptr, rows, nt, static_cast<std::size_t>(nr), planes.data(), m);
    const auto it = std::max_element(counts.begin(), counts.end());
    EXPECT_EQ(m, *it) << rows;
    EXPECT_EQ(at, static_cast<std::size_t>(it - counts.begin())) << rows;
  }
}

}  // namespace
}  // namespace horizon::estimate
