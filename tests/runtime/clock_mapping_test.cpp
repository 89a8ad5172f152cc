// tests/runtime/clock_mapping_test.cpp — min-envelope camera→host mapping.
#include <gtest/gtest.h>

#include <random>

#include "horizon/runtime/clock_mapping.hpp"

namespace horizon::runtime {
namespace {

TEST(ClockMapping, recovers_offset_and_drift_under_positive_jitter) {
  // host = 1e12 + t·(1000 + 0.05) ns (50 ppm fast) + delay, delay ≥ 150 µs.
  ClockMapping m(10'000, 32);
  std::mt19937 rng(7);
  std::exponential_distribution<double> extra(1.0 / 200'000.0);
  for (std::int64_t t = 0; t < 2'000'000; t += 500) {
    const double host = 1e12 + static_cast<double>(t) * 1000.05 + 150'000.0 + extra(rng);
    m.add(t, static_cast<std::int64_t>(host));
  }
  ASSERT_TRUE(m.valid());
  EXPECT_NEAR(m.drift_ppm(), 50.0, 5.0);
  const double expected = 1e12 + 1'999'000.0 * 1000.05 + 150'000.0;
  EXPECT_NEAR(static_cast<double>(m.to_host_ns(1'999'000)), expected, 5'000.0);
  // Inverse.
  EXPECT_NEAR(static_cast<double>(m.to_camera_us(m.to_host_ns(1'234'567))), 1'234'567.0, 1.0);
}

TEST(ClockMapping, mapped_time_never_after_observed_minimum) {
  ClockMapping m(1000, 16);
  for (std::int64_t t = 0; t < 100'000; t += 100) m.add(t, 5'000'000 + t * 1000 + (t % 700) * 10);
  for (std::int64_t t = 85'000; t < 100'000; t += 100)
    EXPECT_LE(m.to_host_ns(t), 5'000'000 + t * 1000 + (t % 700) * 10 + 1);
}

TEST(ClockMapping, timestamp_reset_restarts) {
  ClockMapping m;
  m.add(10'000'000, 1'000'000'000);
  m.add(10'100'000, 1'100'000'000);
  m.add(500, 2'000'000'000);  // device timestamp reset
  EXPECT_EQ(m.resets(), 1U);
  EXPECT_EQ(m.to_host_ns(500), 2'000'000'000);
}

TEST(ClockMapping, unknown_arrival_is_ignored) {
  ClockMapping m;
  m.add(5, events::kUnknownHostTime);
  EXPECT_FALSE(m.valid());
}

}  // namespace
}  // namespace horizon::runtime
