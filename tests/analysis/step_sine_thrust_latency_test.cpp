// tests/analysis/step_sine_thrust_latency_test.cpp — step metrics, sine fit,
// thrust-map fit and latency-budget models against closed-form answers.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "horizon/analysis/latency_budget.hpp"
#include "horizon/analysis/sine_fit.hpp"
#include "horizon/analysis/step_metrics.hpp"
#include "horizon/analysis/thrust_map_fit.hpp"

namespace horizon::analysis {
namespace {

// Underdamped unit step response of ωn²/(s² + 2ζωn s + ωn²).
double second_order_step(double t, double wn, double z) {
  const double wd = wn * std::sqrt(1 - z * z);
  return 1.0 - std::exp(-z * wn * t) * (std::cos(wd * t) + z / std::sqrt(1 - z * z) * std::sin(wd * t));
}

TEST(StepMetrics, analytic_second_order_response) {
  const double wn = 6.69, z = 0.5, step = 90.0;
  std::vector<double> t, y;
  for (int k = 0; k <= 6000; ++k) {
    t.push_back(k * 0.001 - 1.0);
    y.push_back(t.back() < 0 ? 0.0 : step * second_order_step(t.back(), wn, z));
  }
  StepOptions o;
  o.t_step_s = 0.0;
  o.y_ref = step;
  o.settle_band = 0.02;
  const StepMetrics m = step_metrics(t, y, o);
  ASSERT_TRUE(m.rose);
  // Overshoot exp(−ζπ/√(1−ζ²)) = 16.3 %; peak at π/ωd.
  EXPECT_NEAR(m.overshoot_pct, 100 * std::exp(-z * std::numbers::pi / std::sqrt(1 - z * z)), 0.05);
  EXPECT_NEAR(m.peak_time_s, std::numbers::pi / (wn * std::sqrt(1 - z * z)), 0.002);
  // 10–90 % rise time of ζ = 0.5: 1.6390/ωn (numerical value of the normalised response).
  EXPECT_NEAR(m.rise_time_s, 1.6390 / wn, 0.003);
  // 2 % settling: close to 4/(ζωn) from the envelope, exact value from the response.
  EXPECT_TRUE(m.settled);
  EXPECT_GT(m.settling_time_s, 2.5 / (z * wn));
  EXPECT_LT(m.settling_time_s, 4.2 / (z * wn));
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= m.settling_time_s) {
      EXPECT_LE(std::abs(y[i] - step), 0.02 * step + 1e-9) << t[i];
    }
  }
  EXPECT_NEAR(m.steady_error, 0.0, 0.01);
  EXPECT_LT(m.steady_fluct_rms, 0.01);
}

TEST(StepMetrics, negative_step_fluctuation_and_not_settled) {
  std::vector<double> t, y;
  for (int k = 0; k < 3000; ++k) {
    t.push_back(k * 0.001);
    // First-order approach to −90 with a ±2° square-wave ripple: settles only in a 5 % band.
    const double ripple = (k / 50) % 2 ? 2.0 : -2.0;
    y.push_back(-90.0 * (1 - std::exp(-t.back() / 0.1)) + ripple);
  }
  StepOptions o;
  o.y_ref = -90.0;
  o.steady_window_s = 1.0;
  const StepMetrics m5 = step_metrics(t, y, o);
  EXPECT_TRUE(m5.settled);
  EXPECT_NEAR(m5.rise_time_s, 0.1 * std::log(9.0), 0.02);
  EXPECT_NEAR(m5.steady_fluct_pp, 4.0, 1e-6);
  EXPECT_NEAR(m5.steady_fluct_rms, 2.0, 0.01);
  o.settle_band = 0.01;
  EXPECT_FALSE(step_metrics(t, y, o).settled);
  o.y_ref = 0.0;
  EXPECT_THROW((void)step_metrics(t, y, o), std::invalid_argument);
}

TEST(SineFit, recovers_amplitude_phase_offset_with_trend_and_noise) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0.0, 0.05);
  std::vector<double> t, y;
  const double w = 3.7;
  for (int k = 0; k < 5000; ++k) {
    t.push_back(k * 0.001 + 10.0);
    y.push_back(0.4 + 0.02 * t.back() + 1.3 * std::sin(w * t.back() - 0.8) + n(rng));
  }
  const SineFit f = fit_sine(t, y, w);
  EXPECT_NEAR(f.amplitude, 1.3, 0.005);
  EXPECT_NEAR(f.phase_rad, -0.8, 0.005);
  EXPECT_NEAR(f.trend, 0.02, 0.005);
  EXPECT_NEAR(f.residual_rms, 0.05, 0.003);
  EXPECT_THROW((void)fit_sine(t, y, 0.0), std::invalid_argument);
}

TEST(SineFit, frequency_point_gain_and_phase_of_lagged_scaled_copy) {
  std::vector<double> t, u, y;
  const double w = 12.0, lag = 0.02;
  for (int k = 0; k < 4000; ++k) {
    t.push_back(k * 0.001);
    u.push_back(std::sin(w * t.back()));
    y.push_back(0.5 * std::sin(w * (t.back() - lag)));
  }
  const FrequencyPoint p = frequency_point(t, u, y, w);
  EXPECT_NEAR(p.gain, 0.5, 1e-6);
  EXPECT_NEAR(p.gain_db, 20 * std::log10(0.5), 1e-5);
  EXPECT_NEAR(p.phase_deg, -w * lag * 180 / std::numbers::pi, 1e-4);
  EXPECT_GT(p.coherence, 0.999);
}

TEST(ThrustMapFit, recovers_quadratic_and_inverts_it) {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> n(0.0, 0.005);
  std::vector<ThrustSample> s;
  for (int k = 0; k <= 20; ++k) {
    const double d = k / 20.0;
    s.push_back({d, 3.1 * d * d + 0.9 * d + 0.02 + n(rng)});
  }
  const QuadraticThrustFit f = fit_thrust_quadratic(s);
  EXPECT_NEAR(f.a2, 3.1, 0.05);
  EXPECT_NEAR(f.a1, 0.9, 0.05);
  EXPECT_NEAR(f.a0, 0.02, 0.01);
  EXPECT_NEAR(f.rms_residual_n, 0.005, 0.002);
  EXPECT_NEAR(duty_for_thrust(f, thrust_at(f, 0.37)), 0.37, 1e-9);
  EXPECT_EQ(duty_for_thrust(f, -5.0), 0.0);
  EXPECT_EQ(duty_for_thrust(f, 100.0), 1.0);
  s[3].duty = 1.5;
  EXPECT_THROW((void)fit_thrust_quadratic(s), std::invalid_argument);
  const std::vector<ThrustSample> same{{0.5, 1}, {0.5, 1.1}, {0.5, 0.9}};
  EXPECT_THROW((void)fit_thrust_quadratic(same), std::invalid_argument);
}

TEST(LatencyBudget, sums_per_path_and_checks_tolerance) {
  LatencyBudget b;
  b.add({"device flush", 0.5, 0.29, StageSource::kSimulator, StagePath::kEstimation, ""});
  b.add({"host batching", 5.0, 2.9, StageSource::kSimulator, StagePath::kEstimation, ""});
  b.add({"UART", 0.1, 0.0, StageSource::kModel, StagePath::kActuation, ""});
  EXPECT_NEAR(b.total_ms(StagePath::kEstimation), 5.5, 1e-12);
  EXPECT_NEAR(b.total_ms(StagePath::kActuation), 0.1, 1e-12);
  EXPECT_NEAR(b.total_ms(), 5.6, 1e-12);
  EXPECT_EQ(b.find("UART"), 2u);
  EXPECT_EQ(b.find("nope"), 3u);
  EXPECT_TRUE(check_budget(5.5, 5.9).within);
  EXPECT_FALSE(check_budget(5.5, 6.1).within);
  EXPECT_STREQ(to_string(StageSource::kTrace), "trace");
}

TEST(LatencyBudget, closed_form_stage_models) {
  EXPECT_NEAR(periodic_release_mean_wait_s(0.010), 0.005, 1e-15);
  EXPECT_NEAR(window_mean_age_s(80000.0, 80, 0.003), 0.0005, 1e-12);  // 80 events in 1 ms
  EXPECT_NEAR(window_mean_age_s(10000.0, 80, 0.003), 0.0015, 1e-12);  // capped at 3 ms
  EXPECT_NEAR(uart_frame_s(10, 1'000'000), 1e-4, 1e-15);
  EXPECT_NEAR(dshot_frame_s(150'000), 16.0 / 150'000, 1e-15);
  EXPECT_THROW((void)window_mean_age_s(0.0, 80, 0.003), std::invalid_argument);
}

TEST(LatencyBudget, kalman_delay_matches_direct_filter_simulation) {
  // Run the steady-state filter on a lagless sinusoid and read its phase lag by sine fit.
  const double q0 = 1.0, q1 = 10000.0, r = 10.0, dt = 0.001, w = 10.0;
  const double d_model = kalman_group_delay_s(q0, q1, r, dt, w);
  double x0 = 0, x1 = 0, p00 = 1e3, p01 = 0, p11 = 1e3;
  std::vector<double> t, z, est;
  for (int k = 0; k < 20000; ++k) {
    const double tk = k * dt, zk = std::sin(w * tk);
    x0 += dt * x1;
    const double a00 = p00 + 2 * dt * p01 + dt * dt * p11 + q0, a01 = p01 + dt * p11, a11 = p11 + q1;
    const double s = a00 + r, k0 = a00 / s, k1 = a01 / s, inn = zk - x0;
    x0 += k0 * inn;
    x1 += k1 * inn;
    p00 = (1 - k0) * a00;
    p01 = (1 - k0) * a01;
    p11 = a11 - k1 * a01;
    if (k > 5000) {
      t.push_back(tk);
      z.push_back(zk);
      est.push_back(x0);
    }
  }
  const FrequencyPoint fp = frequency_point(t, z, est, w);
  const double d_sim = -fp.phase_deg * std::numbers::pi / 180.0 / w;
  EXPECT_NEAR(d_model, d_sim, 2e-6);
  EXPECT_GT(d_model, 0.0);
  EXPECT_LT(d_model, 0.005);
}

}  // namespace
}  // namespace horizon::analysis
