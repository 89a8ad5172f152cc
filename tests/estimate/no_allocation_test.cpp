// HorizonEstimator must not allocate after construction (pure hot path).
//
// test_estimate's operator new counts (tests/support/allocation_counter.hpp); the count is
// only armed around the code under test.
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "horizon/estimate/angles.hpp"
#include "horizon/estimate/horizon_estimator.hpp"
#include "synthetic_horizon.hpp"

namespace horizon::estimate {
namespace {

namespace allocations = horizon::test::allocations;

class NoAllocation : public ::testing::TestWithParam<Mode> {};

TEST_P(NoAllocation, GIVEN_a_constructed_estimator_WHEN_packets_and_ticks_run_THEN_nothing_is_allocated) {
  auto beta = [](double t) { return (30.0 + 900.0 * t) * kRadPerDeg; };
  testing::SyntheticHorizon scene;
  scene.noise_rate_hz = 5000.0;
  const auto evs = testing::generate_horizon(scene, beta, 0, 200000);
  EstimatorConfig cfg;
  cfg.mode = GetParam();
  cfg.latency_compensation_us = 500.0;
  HorizonEstimator est(cfg);
  std::vector<Estimate> out(200);
  allocations::reset();
  allocations::count_this_thread(true);
  std::size_t i = 0;
  for (int k = 1; k <= 200; ++k) {
    const std::int64_t t = k * 1000;
    std::size_t j = i;
    while (j < evs.size() && evs[j].t_us <= t) ++j;
    events::EventPacket p;
    p.events = std::span<const events::Event>(evs.data() + i, j - i);
    est.on_packet(p);
    i = j;
    out[static_cast<std::size_t>(k - 1)] = est.on_tick(t);
  }
  est.reset();
  allocations::count_this_thread(false);
  EXPECT_EQ(allocations::counted(), 0U);
  EXPECT_TRUE(out.back().locked);
}

INSTANTIATE_TEST_SUITE_P(Modes, NoAllocation, ::testing::Values(Mode::kPaper, Mode::kRefined));

}  // namespace
}  // namespace horizon::estimate
