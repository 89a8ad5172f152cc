// tests/control/control_test.cpp — PD law, gain design, thrust map, allocation.
#include <gtest/gtest.h>

#include <cmath>

#include "horizon/control/attitude_pd.hpp"
#include "horizon/control/thrust_allocation.hpp"
#include "horizon/control/thrust_map.hpp"

using namespace horizon::control;

TEST(GainsFromInertia, reproduces_paper_gains_from_tau_and_zeta) {
  // GIVEN the paper's J = 0.00788, tau = 0.149 s, zeta = 0.7
  const PdGains g = gains_from_inertia(0.00788, 0.149, 0.7);
  // THEN kp = J/tau^2, kd = 2 zeta J / tau (paper rounds to 0.353 / 0.071... close)
  EXPECT_NEAR(g.kp, 0.00788 / (0.149 * 0.149), 1e-12);
  EXPECT_NEAR(g.kd, 2.0 * 0.7 * 0.00788 / 0.149, 1e-12);
  EXPECT_NEAR(g.kp, 0.353, 0.005);
  EXPECT_NEAR(g.kd, 0.071, 0.005);
}

TEST(GainsFromInertia, rejects_bad_parameters) {
  EXPECT_THROW((void)gains_from_inertia(0.0, 0.1, 0.7), std::invalid_argument);
  EXPECT_THROW((void)gains_from_inertia(0.01, -0.1, 0.7), std::invalid_argument);
  EXPECT_THROW((void)gains_from_inertia(0.01, 0.1, -1.0), std::invalid_argument);
}

TEST(AttitudePd, computes_pd_torque_and_clamps) {
  AttitudePd pd{AttitudePdConfig{PdGains{0.353, 0.071}, 0.5}};
  EXPECT_NEAR(pd.torque_nm(0.1, 0.0, 0.0, 0.0), 0.0353, 1e-12);
  EXPECT_NEAR(pd.torque_nm(0.0, 0.0, 0.0, 1.0), -0.071, 1e-12);
  EXPECT_NEAR(pd.torque_nm(0.2, 0.1, 1.0, 0.5), 0.0353 + 0.0355, 1e-12);
  EXPECT_DOUBLE_EQ(pd.torque_nm(10.0, 0.0, 0.0, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(pd.torque_nm(-10.0, 0.0, 0.0, 0.0), -0.5);
  EXPECT_TRUE(pd.saturates(0.6));
  EXPECT_FALSE(pd.saturates(0.4));
}

TEST(ThrustMap, inversion_round_trips_over_the_range) {
  const ThrustMap map{QuadraticThrust{3.5, 1.2, 0.05}};
  for (int i = 0; i <= 100; ++i) {
    const double d = i / 100.0;
    EXPECT_NEAR(map.duty(map.thrust_n(d)), d, 1e-9) << "duty " << d;
  }
}

TEST(ThrustMap, linear_map_and_clamping) {
  const ThrustMap lin{QuadraticThrust{0.0, 5.0, 0.0}};
  EXPECT_NEAR(lin.duty(2.5), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(lin.duty(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(lin.duty(100.0), 1.0);
  EXPECT_DOUBLE_EQ(lin.thrust_n(2.0), 5.0);
}

TEST(ThrustMap, rejects_non_monotonic_map) {
  EXPECT_THROW(ThrustMap(QuadraticThrust{-4.0, 1.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(ThrustMap(QuadraticThrust{0.0, 0.0, 1.0}), std::invalid_argument);
}

TEST(Allocation, positive_torque_raises_right_rotor) {
  const AllocationConfig cfg{0.2, 2.0, 0.1, 4.5};
  const RotorThrusts t = allocate_thrust(cfg, 0.2);
  EXPECT_NEAR(t.thrust_n[1], 2.5, 1e-12);
  EXPECT_NEAR(t.thrust_n[0], 1.5, 1e-12);
  EXPECT_NEAR(t.torque_nm, 0.2, 1e-12);
  EXPECT_NEAR(cfg.arm_m * (t.thrust_n[1] - t.thrust_n[0]), 0.2, 1e-12);
  EXPECT_FALSE(t.saturated);
}

TEST(Allocation, saturation_clips_differential_symmetrically) {
  const AllocationConfig cfg{0.2, 2.0, 0.1, 4.5};  // half_max = min(2.5, 1.9) = 1.9
  const RotorThrusts t = allocate_thrust(cfg, -5.0);
  EXPECT_TRUE(t.saturated);
  EXPECT_NEAR(t.thrust_n[0], 3.9, 1e-12);
  EXPECT_NEAR(t.thrust_n[1], 0.1, 1e-12);
  EXPECT_NEAR(t.torque_nm, -0.76, 1e-12);
  EXPECT_THROW(validate_allocation(AllocationConfig{0.2, 5.0, 0.1, 4.5}), std::invalid_argument);
  EXPECT_THROW(validate_allocation(AllocationConfig{0.0, 2.0, 0.1, 4.5}), std::invalid_argument);
}

TEST(Allocation, duties_through_map) {
  const AllocationConfig cfg{0.2, 2.0, 0.1, 4.5};
  const ThrustMap map{};
  const RotorDuties d = to_duties(allocate_thrust(cfg, 0.0), map, map);
  EXPECT_NEAR(map.thrust_n(d.duty[0]), 2.0, 1e-9);
  EXPECT_DOUBLE_EQ(d.duty[0], d.duty[1]);
}
