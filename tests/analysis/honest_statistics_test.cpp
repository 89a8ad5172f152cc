// tests/analysis/honest_statistics_test.cpp — the rules that keep a statistic from being reported
// when it should not be (docs/figures.md): too few points, a slope of the wrong sign; and the
// cross-correlation lag the step table reports.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "horizon/analysis/delay_regression.hpp"
#include "horizon/analysis/step_metrics.hpp"

namespace horizon::analysis {
namespace {

std::vector<SpeedRmsePoint> line_points(std::initializer_list<double> speeds, double floor, double tau) {
  std::vector<SpeedRmsePoint> p;
  for (double v : speeds) p.push_back({v, floor + tau * v, 100});
  return p;
}

TEST(DelayFitRules, defaults_fit_any_two_points_as_before) {
  const auto pts = line_points({0.0, 5.0, 10.0}, 0.01, 0.012);
  const DelayFit f = fit_delay_from_rmse(pts);  // floor = 0.01; 5 and 10 rad/s are above 1.5 × floor
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.status, DelayFitStatus::kOk);
  EXPECT_EQ(f.n_used, 2u);
  EXPECT_NEAR(f.delay_s, 0.012, 1e-12);
  EXPECT_EQ(f.delay_stderr_s, 0.0);  // two points: no uncertainty at all
}

TEST(DelayFitRules, fewer_than_min_points_is_not_reported_but_keeps_the_numbers) {
  DelayFitOptions o;
  o.min_points = 4;
  const DelayFit three = fit_delay_from_rmse(line_points({0.0, 5.0, 10.0, 15.0}, 0.01, 0.012), o);
  EXPECT_FALSE(three.ok);
  EXPECT_EQ(three.status, DelayFitStatus::kTooFewPoints);
  EXPECT_EQ(three.n_used, 3u);
  EXPECT_NEAR(three.delay_s, 0.012, 1e-12);  // still computed, for the record
  const DelayFit four = fit_delay_from_rmse(line_points({0.0, 5.0, 10.0, 15.0, 20.0}, 0.01, 0.012), o);
  EXPECT_TRUE(four.ok);
  EXPECT_EQ(four.status, DelayFitStatus::kOk);
  EXPECT_EQ(four.n_used, 4u);
  EXPECT_STREQ(to_string(three.status), "too few points");
}

TEST(DelayFitRules, a_falling_rmse_is_no_delay_when_rising_is_required) {
  // Floor 0.01 at rest, then high RMSE that falls with speed (noise, not lag).
  std::vector<SpeedRmsePoint> pts{
      {0.0, 0.01, 100}, {5.0, 0.05, 100}, {10.0, 0.045, 100}, {15.0, 0.04, 100}, {20.0, 0.035, 100}};
  DelayFitOptions o;
  o.min_points = 4;
  const DelayFit plain = fit_delay_from_rmse(pts);
  EXPECT_TRUE(plain.ok);  // the default reports the negative slope, as before
  EXPECT_LT(plain.delay_s, 0.0);
  o.require_rising = true;
  const DelayFit ruled = fit_delay_from_rmse(pts, o);
  EXPECT_FALSE(ruled.ok);
  EXPECT_EQ(ruled.status, DelayFitStatus::kFallsWithSpeed);
  EXPECT_LT(ruled.delay_s, 0.0);
  EXPECT_STREQ(to_string(ruled.status), "RMSE falls with speed");
}

// A smooth step (a logistic rising around t0) sampled every millisecond.
std::vector<double> smooth_step(double t0, std::size_t n) {
  std::vector<double> y(n);
  for (std::size_t i = 0; i < n; ++i) y[i] = 90.0 / (1.0 + std::exp(-(static_cast<double>(i) * 1e-3 - t0) / 0.05));
  return y;
}

TEST(CrossCorrelationLag, recovers_the_shift_of_a_delayed_step_in_either_direction) {
  const auto x = smooth_step(0.8, 3000);
  const auto y = smooth_step(1.05, 3000);  // 250 ms behind
  const LagEstimate behind = cross_correlation_lag(x, y, 1e-3, 1.0);
  ASSERT_TRUE(behind.ok);
  EXPECT_NEAR(behind.lag_s, 0.250, 1e-3);
  EXPECT_GT(behind.correlation, 0.999);
  const LagEstimate ahead = cross_correlation_lag(y, x, 1e-3, 1.0);
  ASSERT_TRUE(ahead.ok);
  EXPECT_NEAR(ahead.lag_s, -0.250, 1e-3);
  EXPECT_NEAR(cross_correlation_lag(x, x, 1e-3, 1.0).lag_s, 0.0, 1e-12);
}

TEST(CrossCorrelationLag, searches_only_within_the_bound_and_rejects_bad_input) {
  const auto x = smooth_step(0.8, 3000);
  const auto y = smooth_step(1.05, 3000);
  const LagEstimate capped = cross_correlation_lag(x, y, 1e-3, 0.1);  // the true lag is outside ±100 ms
  ASSERT_TRUE(capped.ok);
  EXPECT_LE(capped.lag_s, 0.1 + 1e-12);
  const std::vector<double> flat(100, 1.0);
  EXPECT_FALSE(cross_correlation_lag(flat, flat, 1e-3, 0.05).ok);  // no variance: no lag
  EXPECT_THROW((void)cross_correlation_lag(x, flat, 1e-3, 0.1), std::invalid_argument);
  EXPECT_THROW((void)cross_correlation_lag(x, y, 0.0, 0.1), std::invalid_argument);
  EXPECT_THROW((void)cross_correlation_lag(x, y, 1e-3, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace horizon::analysis
