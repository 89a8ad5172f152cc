// tests/analysis/bode_fit_test.cpp — the Bode fit recovers known plant parameters.
#include "horizon/analysis/bode_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "horizon/analysis/inertia.hpp"
#include "horizon/analysis/sine_fit.hpp"

namespace horizon::analysis {
namespace {

std::vector<double> log_grid(double lo, double hi, int n) {
  std::vector<double> w;
  for (int i = 0; i < n; ++i) w.push_back(lo * std::pow(hi / lo, static_cast<double>(i) / (n - 1)));
  return w;
}

void expect_within_pct(double got, double want, double pct, const char* what) {
  EXPECT_LE(std::abs(got - want), pct / 100.0 * std::abs(want)) << what << ": got " << got << " want " << want;
}

TEST(TransferModel, phase_is_continuous_and_matches_complex_response) {
  const ThirdOrderDelay g{1.0, 6.69, 0.7, 0.02, 0.0138};
  for (double w : log_grid(0.1, 30.0, 40)) {
    const auto h = frequency_response(g, w);
    EXPECT_NEAR(gain_db(g, w), 20 * std::log10(std::abs(h)), 1e-9);
    const double wrapped = std::remainder(phase_deg(g, w) - std::arg(h) * 180 / std::numbers::pi, 360.0);
    EXPECT_NEAR(wrapped, 0.0, 1e-7);
  }
  EXPECT_LT(phase_deg(g, 30.0), -180.0);  // continuous past −180°
}

TEST(UnwrapPhase, removes_360_jumps_and_starts_in_principal_range) {
  const std::vector<double> wrapped{-10, -100, -170, 170, 100, 20, -60};
  const auto u = unwrap_phase_deg(wrapped);
  const std::vector<double> want{-10, -100, -170, -190, -260, -340, -420};
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(u[i], want[i], 1e-12);
  const auto shifted = unwrap_phase_deg(std::vector<double>{350, 300});
  EXPECT_NEAR(shifted[0], -10, 1e-12);
  EXPECT_NEAR(shifted[1], -60, 1e-12);
}

TEST(BodeFit, recovers_known_parameters_from_noisy_frequency_points) {
  const ThirdOrderDelay truth{1.0, 6.69, 0.7, 0.02, 0.0138};
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g_noise(0.0, 0.05), p_noise(0.0, 0.3);
  std::vector<BodePoint> pts;
  for (double w : log_grid(0.5, 60.0, 30)) {
    pts.push_back({w, gain_db(truth, w) + g_noise(rng), phase_deg(truth, w) + p_noise(rng)});
  }
  const BodeFit fit = fit_bode(pts);
  expect_within_pct(fit.model.wn_rad_s, truth.wn_rad_s, 5, "wn");
  expect_within_pct(fit.model.zeta, truth.zeta, 5, "zeta");
  expect_within_pct(fit.model.t_pole_s, truth.t_pole_s, 5, "T");
  expect_within_pct(fit.model.delay_s, truth.delay_s, 5, "Td");
  expect_within_pct(fit.model.gain, truth.gain, 2, "K");
  EXPECT_LT(fit.mean_abs_phase_deg, 0.5);
  EXPECT_LT(fit.mean_abs_gain_db, 0.1);
  // And the inertia of a PD loop with kp = 0.353 follows from ωn within 5 %.
  const PdInertia j = inertia_from_pd(0.353, 0.071, fit.model.wn_rad_s);
  expect_within_pct(j.inertia_kg_m2, 0.353 / (6.69 * 6.69), 5, "J");
}

TEST(BodeFit, recovers_parameters_from_time_domain_sine_sweeps) {
  // Full pipeline: simulate the model, sine-fit input and output, unwrap, fit.
  const ThirdOrderDelay truth{1.0, 8.0, 0.5, 0.015, 0.006};
  const double dt = 0.001;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.002);
  std::vector<double> w_grid = log_grid(0.5, 40.0, 22), phases;
  std::vector<BodePoint> pts;
  for (double w : w_grid) {
    const double periods = std::max(4.0, std::min(20.0, w * 2.0));
    const auto n = static_cast<std::size_t>(periods * 2 * std::numbers::pi / w / dt);
    std::vector<double> t(n), u(n);
    for (std::size_t k = 0; k < n; ++k) {
      t[k] = static_cast<double>(k) * dt;
      u[k] = 0.2 * std::sin(w * t[k]);
    }
    std::vector<double> y = simulate(truth, dt, u);
    for (double& v : y) v += noise(rng);
    // Discard the first period (start-up transient).
    const auto skip = static_cast<std::size_t>(2 * std::numbers::pi / w / dt);
    std::span<const double> ts(t), us(u), ys(y);
    const FrequencyPoint fp = frequency_point(ts.subspan(skip), us.subspan(skip), ys.subspan(skip), w);
    pts.push_back({w, fp.gain_db, fp.phase_deg});
  }
  std::vector<double> raw;
  for (const auto& p : pts) raw.push_back(p.phase_deg);
  const auto un = unwrap_phase_deg(raw);
  for (std::size_t i = 0; i < pts.size(); ++i) pts[i].phase_deg = un[i];
  const BodeFit fit = fit_bode(pts);
  expect_within_pct(fit.model.wn_rad_s, truth.wn_rad_s, 5, "wn");
  expect_within_pct(fit.model.zeta, truth.zeta, 5, "zeta");
  expect_within_pct(fit.model.t_pole_s, truth.t_pole_s, 5, "T");
  expect_within_pct(fit.model.delay_s, truth.delay_s, 5, "Td");
}

TEST(BodeFit, rejects_too_few_or_bad_points) {
  std::vector<BodePoint> pts{{1, 0, 0}, {2, 0, -1}, {3, 0, -2}};
  EXPECT_THROW((void)fit_bode(pts), std::invalid_argument);
  pts.push_back({0.0, 0, 0});
  EXPECT_THROW((void)fit_bode(pts), std::invalid_argument);
}

TEST(Inertia, paper_numbers_6_69_rad_s_give_0_00788) {
  const PdInertia j = inertia_from_pd(0.353, 0.071, 6.69);
  EXPECT_NEAR(j.inertia_kg_m2, 0.00788, 0.00001);
  EXPECT_NEAR(j.tau_s, 0.149, 0.0005);
  EXPECT_NEAR(j.zeta_implied, 0.673, 0.001);
  EXPECT_THROW((void)inertia_from_pd(0.0, 0.1, 6.0), std::invalid_argument);
  EXPECT_THROW((void)inertia_from_pd(0.3, 0.1, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace horizon::analysis

namespace horizon::analysis {
namespace {

TEST(BodeFit, recovers_pd_loop_with_known_zero) {
  // Closed PD loop with rate feed-forward: (kd·s + kp)/(J·s² + kd·s + kp) → zero tz = kd/kp.
  const double kp = 0.353, kd = 0.071, j = 0.00788;
  ThirdOrderDelay truth{1.0, std::sqrt(kp / j), kd / (2.0 * std::sqrt(kp * j)), 0.03, 0.004, kd / kp};
  std::vector<BodePoint> pts;
  for (int i = 0; i < 20; ++i) {
    const double w = 0.5 * std::pow(120.0, i / 19.0);
    pts.push_back({w, gain_db(truth, w), phase_deg(truth, w)});
  }
  BodeFitOptions o;
  o.zero_s = kd / kp;
  const BodeFit fit = fit_bode(pts, o);
  EXPECT_NEAR(fit.model.wn_rad_s, truth.wn_rad_s, 0.01 * truth.wn_rad_s);
  EXPECT_NEAR(fit.model.delay_s, truth.delay_s, 0.05 * truth.delay_s);
  EXPECT_NEAR(inertia_from_pd(kp, kd, fit.model.wn_rad_s).inertia_kg_m2, j, 0.02 * j);
  // Simulating the zero in the time domain matches its frequency response.
  std::vector<double> t, u;
  const double w = 8.0, dt = 0.001;
  for (int k = 0; k < 6000; ++k) {
    t.push_back(k * dt);
    u.push_back(std::sin(w * t.back()));
  }
  const auto y = simulate(truth, dt, u);
  const std::span<const double> ts(t), us(u), ys(y);
  const FrequencyPoint fp = frequency_point(ts.subspan(2000), us.subspan(2000), ys.subspan(2000), w);
  EXPECT_NEAR(fp.gain_db, gain_db(truth, w), 0.02);
  EXPECT_NEAR(fp.phase_deg, std::remainder(phase_deg(truth, w), 360.0), 0.2);
}

}  // namespace
}  // namespace horizon::analysis

namespace horizon::analysis {
namespace {

TEST(PdLoopFit, recovers_inertia_motor_lag_and_delay_of_a_pd_loop) {
  PdLoopModel truth;
  truth.inertia_kg_m2 = 0.0105;
  truth.motor_tau_s = 0.03;
  truth.delay_s = 0.004;
  std::mt19937_64 rng(21);
  std::normal_distribution<double> gn(0.0, 0.03), pn(0.0, 0.2);
  std::vector<BodePoint> pts;
  std::vector<double> raw;
  for (int i = 0; i < 14; ++i) {
    const double w = 0.5 * std::pow(60.0, i / 13.0);
    const auto h = pd_loop_response(truth, w);
    pts.push_back({w, 20 * std::log10(std::abs(h)) + gn(rng), 0.0});
    raw.push_back(std::arg(h) * 180 / std::numbers::pi + pn(rng));
  }
  const auto un = unwrap_phase_deg(raw);
  for (std::size_t i = 0; i < pts.size(); ++i) pts[i].phase_deg = un[i];
  const PdLoopFit fit = fit_pd_loop(pts, truth.kp, truth.kd);
  EXPECT_NEAR(fit.model.inertia_kg_m2, truth.inertia_kg_m2, 0.02 * truth.inertia_kg_m2);
  EXPECT_NEAR(fit.model.motor_tau_s, truth.motor_tau_s, 0.05 * truth.motor_tau_s);
  EXPECT_NEAR(fit.model.delay_s, truth.delay_s, 0.1 * truth.delay_s);
  EXPECT_THROW((void)fit_pd_loop(std::span<const BodePoint>(pts).first(3), 1.0, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace horizon::analysis
