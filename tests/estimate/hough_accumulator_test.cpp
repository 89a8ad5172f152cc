// HoughAccumulator: exact incremental add/remove, peak tracking, acceptance.
#include "horizon/estimate/hough_accumulator.hpp"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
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
  for (std::size_t i = 0; i < n; ++i) p.push_back({static_cast<float>(xs(rng)) - 119.5F, 89.5F - static_cast<float>(ys(rng))});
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

TEST(HoughAccumulator, GIVEN_a_gate_around_one_line_WHEN_another_line_is_stronger_THEN_peak_near_returns_the_gated_one) {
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

}  // namespace
}  // namespace horizon::estimate
