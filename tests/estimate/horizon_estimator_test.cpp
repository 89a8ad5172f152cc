// HorizonEstimator on synthetic horizons: accuracy, continuity, 360° side, drops.
#include "horizon/estimate/horizon_estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "horizon/estimate/angles.hpp"
#include "horizon/estimate/hough_accumulator.hpp"
#include "horizon/estimate/hough_kernels.hpp"
#include "horizon/units.hpp"
#include "synthetic_horizon.hpp"

namespace horizon::estimate {
namespace {

using testing::generate_horizon;
using testing::run_ticks;
using testing::SyntheticHorizon;
using testing::TickRecord;
EstimatorConfig config_for(Mode mode) {
  EstimatorConfig c;
  c.mode = mode;
  return c;
}

SyntheticHorizon noisy_scene(std::uint64_t seed) {
  SyntheticHorizon s;
  s.jitter_us = 20.0;
  s.noise_rate_hz = 5000.0;  // ~0.1 Hz per pixel background activity
  s.seed = seed;
  return s;
}

struct ErrorStats {
  double rms_deg = 0.0;
  double max_abs_deg = 0.0;
  int ticks = 0;
  int valid = 0;
};

/// Error statistics after `settle_us`, with the error wrapped modulo `period`.
ErrorStats stats(const std::vector<TickRecord>& rec, std::int64_t settle_us, double period) {
  ErrorStats s;
  double sum2 = 0.0;
  const std::int64_t t0 = rec.front().t_us;
  for (const auto& r : rec) {
    if (r.t_us - t0 < settle_us) continue;
    const double e = wrap_centered(r.est.angle_rad - r.true_alpha_rad, period) / horizon::units::kRadPerDeg;
    sum2 += e * e;
    s.max_abs_deg = std::max(s.max_abs_deg, std::abs(e));
    ++s.ticks;
    s.valid += r.est.meas_valid ? 1 : 0;
  }
  s.rms_deg = std::sqrt(sum2 / std::max(1, s.ticks));
  return s;
}

// A horizon at a fixed angle with a small vibration (the paper's static case:
// without motion an event camera sees nothing).
std::function<double(double)> vibrating(double beta0_deg, double amp_deg = 1.0, double freq_hz = 25.0) {
  return [=](double t) {
    return (beta0_deg + amp_deg * std::sin(2 * horizon::units::kPi * freq_hz * t)) * horizon::units::kRadPerDeg;
  };
}

std::function<double(double)> spinning(double beta0_deg, double rate_dps) {
  return [=](double t) { return (beta0_deg + rate_dps * t) * horizon::units::kRadPerDeg; };
}

ErrorStats run_case(Mode mode, const std::function<double(double)>& beta, std::int64_t dur_us, std::uint64_t seed,
                    double period, std::int64_t settle_us = 100000) {
  const auto evs = generate_horizon(noisy_scene(seed), beta, 0, dur_us);
  HorizonEstimator est(config_for(mode));
  const auto rec = run_ticks(est, evs, beta, 0, dur_us);
  return stats(rec, settle_us, period);
}

class StaticAngle : public ::testing::TestWithParam<double> {};

// The paper's 5° bins quantise the angle: ±2.5° plus the ±1° vibration.
TEST_P(StaticAngle, GIVEN_a_vibrating_horizon_WHEN_paper_mode_THEN_within_the_bin_quantisation_modulo_180) {
  const ErrorStats s = run_case(Mode::kPaper, vibrating(GetParam()), 400000, 5, horizon::units::kPi);
  std::printf("paper   beta0=%6.1f rms=%.3f max=%.3f valid=%d/%d\n", GetParam(), s.rms_deg, s.max_abs_deg, s.valid,
              s.ticks);
  EXPECT_LE(s.rms_deg, 2.5);
  EXPECT_LE(s.max_abs_deg, 2.5 + 1.0);
  EXPECT_GT(s.valid, s.ticks / 10);
}

TEST_P(StaticAngle, GIVEN_a_vibrating_horizon_WHEN_refined_mode_THEN_within_0_5_deg_rms_over_360) {
  const ErrorStats s = run_case(Mode::kRefined, vibrating(GetParam()), 400000, 6, 2 * horizon::units::kPi, 200000);
  std::printf("refined beta0=%6.1f rms=%.3f max=%.3f valid=%d/%d\n", GetParam(), s.rms_deg, s.max_abs_deg, s.valid,
              s.ticks);
  EXPECT_LE(s.rms_deg, 0.5);
  EXPECT_LE(s.max_abs_deg, 1.5);
  EXPECT_GT(s.valid, s.ticks * 3 / 4);
}

INSTANTIATE_TEST_SUITE_P(Angles, StaticAngle, ::testing::Values(0.0, 32.0, -58.0, 88.0, 137.0, -171.0));

class Spin : public ::testing::TestWithParam<double> {};

TEST_P(Spin, GIVEN_a_spinning_horizon_WHEN_refined_THEN_tracks_the_absolute_angle_and_dark_side) {
  const double rate = GetParam();
  const ErrorStats s = run_case(Mode::kRefined, spinning(150.0, rate), 500000, 9, 2 * horizon::units::kPi, 200000);
  std::printf("refined rate=%7.1f rms=%.3f max=%.3f valid=%d/%d\n", rate, s.rms_deg, s.max_abs_deg, s.valid, s.ticks);
  EXPECT_LE(s.rms_deg, 0.5);  // wrapped modulo 360°: a wrong dark side would give ~180°
  EXPECT_LE(s.max_abs_deg, 1.0);
  EXPECT_GE(s.valid, s.ticks * 95 / 100);
}

TEST_P(Spin, GIVEN_a_spinning_horizon_WHEN_paper_THEN_tracks_modulo_180) {
  const double rate = GetParam();
  const ErrorStats s = run_case(Mode::kPaper, spinning(150.0, rate), 500000, 9, horizon::units::kPi, 200000);
  std::printf("paper   rate=%7.1f rms=%.3f max=%.3f valid=%d/%d\n", rate, s.rms_deg, s.max_abs_deg, s.valid, s.ticks);
  EXPECT_LE(s.rms_deg, 2.5);
  EXPECT_LE(s.max_abs_deg, 5.0);
}

INSTANTIATE_TEST_SUITE_P(Rates, Spin, ::testing::Values(-800.0, -360.0, 100.0, 360.0, 800.0, 1600.0, 3600.0));

class Turns : public ::testing::TestWithParam<Mode> {};

TEST_P(Turns, GIVEN_a_line_turning_three_times_WHEN_tracked_THEN_the_estimate_is_continuous_and_counts_turns) {
  const double rate = -1080.0;  // image β at −1080 °/s, so α = −β makes 3 turns in 1 s
  const auto beta = spinning(10.0, rate);
  const std::int64_t dur = 1000000;
  const auto evs = generate_horizon(noisy_scene(21), beta, 0, dur);
  HorizonEstimator est(config_for(GetParam()));
  const auto rec = run_ticks(est, evs, beta, 0, dur);
  double max_step = 0.0;
  for (std::size_t i = 1; i < rec.size(); ++i) {
    ASSERT_TRUE(rec[i].est.locked);
    max_step = std::max(max_step, std::abs(rec[i].est.angle_rad - rec[i - 1].est.angle_rad));
  }
  // 1080 °/s at 1 kHz is 1.08° per tick; a 180° jump would be a wrap.
  EXPECT_LT(max_step / horizon::units::kRadPerDeg, 3.0);
  const double turned = (rec.back().est.angle_rad - rec.front().est.angle_rad) / horizon::units::kRadPerDeg;
  const double truth = (rec.back().true_alpha_rad - rec.front().true_alpha_rad) / horizon::units::kRadPerDeg;
  EXPECT_NEAR(turned, truth, 5.0);
  EXPECT_GT(truth, 1000.0);
}

INSTANTIATE_TEST_SUITE_P(Modes, Turns, ::testing::Values(Mode::kPaper, Mode::kRefined));

TEST(HorizonEstimator, GIVEN_both_rotation_directions_and_all_start_angles_WHEN_refined_THEN_the_dark_side_is_right) {
  for (double rate : {-360.0, 360.0}) {
    for (double beta0 : {-135.0, -45.0, 45.0, 135.0}) {
      const ErrorStats s = run_case(Mode::kRefined, spinning(beta0, rate), 300000, 31, 2 * horizon::units::kPi, 150000);
      EXPECT_LE(s.max_abs_deg, 1.0) << "rate " << rate << " beta0 " << beta0;
    }
  }
}

// At rest the filter's one-tick predicted rate is noise (a starved daemon's filter: −50 … +30 °/s
// while the body hovers; docs/daemon.md, "The dark side on a starved host"). Here an input
// acceleration of 1,000 rad/s² makes it oppose the true wobble at every tick of the hover: taking
// its sign for the rotation's, the side evidence is contrary each tick and the confirmed side
// flipped before the 20 ms baseline (2 of 2 seeds, 180° off within the 6 s); with it the wobble's rate
// over 20 ms (≤ 9.4 °/s) gives no evidence and the side is kept.
TEST(HorizonEstimator,
     GIVEN_a_hovering_horizon_and_a_predicted_rate_of_the_wrong_sign_WHEN_refined_THEN_the_side_is_kept) {
  constexpr double kDeg = horizon::units::kRadPerDeg;
  constexpr double kWobbleDeg = 0.5, kWobbleHz = 3.0, kSpinDps = 360.0;
  const auto beta = [](double t) {  // 0.3 s of spin (lock, confirm the side), then a hover with a wobble
    if (t < 0.3) return (20.0 + kSpinDps * t) * kDeg;
    return (20.0 + kSpinDps * 0.3 + kWobbleDeg * std::sin(2 * horizon::units::kPi * kWobbleHz * (t - 0.3))) * kDeg;
  };
  for (std::uint64_t seed : {1U, 2U}) {
    const std::int64_t dur = 6'000'000;
    const auto evs = generate_horizon(noisy_scene(seed), beta, 0, dur);
    HorizonEstimator est(config_for(Mode::kRefined));
    std::size_t i = 0;
    std::uint64_t flips_at_hover = 0;
    double max_err_deg = 0.0;
    for (std::int64_t t = 1000; t <= dur; t += 1000) {
      std::size_t j = i;
      while (j < evs.size() && evs[j].t_us <= t) ++j;
      events::EventPacket p;
      p.events = std::span<const events::Event>(evs.data() + i, j - i);
      if (j > i) est.on_packet(p);
      i = j;
      const double ts = static_cast<double>(t) * 1e-6;
      double u = 0.0;
      if (ts > 0.5) {  // β̇ > 0 is α̇ < 0: push the predicted α̇ positive, and the other way round
        const double beta_rate = std::cos(2 * horizon::units::kPi * kWobbleHz * (ts - 0.3));
        u = beta_rate > 0 ? 1000.0 : -1000.0;
      }
      const Estimate e = est.on_tick(t, u);
      if (t == 500'000) {
        flips_at_hover = est.side_flips();
        ASSERT_TRUE(e.locked) << "seed " << seed;
        ASSERT_GT(e.side_evidence, 6.0) << "seed " << seed;  // the side is confirmed before the hover
      }
      if (ts > 0.5) {
        max_err_deg =
            std::max(max_err_deg, std::abs(wrap_centered(e.angle_rad + beta(ts), 2 * horizon::units::kPi)) / kDeg);
      }
    }
    EXPECT_EQ(est.side_flips(), flips_at_hover) << "seed " << seed;
    EXPECT_LT(max_err_deg, 10.0) << "seed " << seed;  // a flipped side would be ~180°
  }
}

TEST(HorizonEstimator, GIVEN_one_big_packet_WHEN_compared_with_event_by_event_feeding_THEN_the_window_and_votes_match) {
  const auto beta = spinning(20.0, 2000.0);
  const auto evs = generate_horizon(noisy_scene(4), beta, 0, 3000);
  ASSERT_GT(evs.size(), 500U);
  HorizonEstimator bulk(config_for(Mode::kPaper));
  HorizonEstimator single(config_for(Mode::kPaper));
  events::EventPacket p;
  p.events = std::span<const events::Event>(evs);
  bulk.on_packet(p);
  for (std::size_t i = 0; i < evs.size(); ++i) {
    p.events = std::span<const events::Event>(evs.data() + i, 1);
    single.on_packet(p);
  }
  const Estimate a = bulk.on_tick(3000);
  const Estimate b = single.on_tick(3000);
  EXPECT_EQ(a.window_size, 80U);
  EXPECT_EQ(a.window_size, b.window_size);
  EXPECT_EQ(a.votes, b.votes);
  EXPECT_EQ(a.meas_valid, b.meas_valid);
  EXPECT_NEAR(a.meas_angle_rad, b.meas_angle_rad, 5.01 * horizon::units::kRadPerDeg);
}

TEST(HorizonEstimator, GIVEN_events_outside_the_sensor_or_out_of_order_WHEN_fed_THEN_they_are_dropped_and_counted) {
  HorizonEstimator est(config_for(Mode::kPaper));
  std::vector<events::Event> evs;
  auto add = [&](std::int64_t t, int x, int y) {
    events::Event e;
    e.t_us = t;
    e.x = static_cast<std::int16_t>(x);
    e.y = static_cast<std::int16_t>(y);
    evs.push_back(e);
  };
  add(100, 10, 10);
  add(101, 240, 10);  // x out of range
  add(102, 10, 180);  // y out of range
  add(103, -1, 5);
  add(104, 20, 20);
  add(90, 30, 30);  // older than the newest seen
  add(105, 40, 40);
  events::EventPacket p;
  p.events = std::span<const events::Event>(evs);
  est.on_packet(p);
  EXPECT_EQ(est.dropped_out_of_sensor(), 3U);
  EXPECT_EQ(est.dropped_out_of_order(), 1U);
  EXPECT_EQ(est.dropped_events(), 4U);
  EXPECT_EQ(est.on_tick(200).window_size, 3U);
}

TEST(HorizonEstimator, GIVEN_no_events_for_longer_than_the_window_WHEN_ticking_THEN_it_predicts_only) {
  const auto beta = spinning(0.0, 360.0);
  const auto evs = generate_horizon(noisy_scene(8), beta, 0, 100000);
  HorizonEstimator est(config_for(Mode::kPaper));
  const auto rec = run_ticks(est, evs, beta, 0, 100000);
  ASSERT_TRUE(rec.back().est.locked);
  const Estimate e1 = est.on_tick(105000);
  EXPECT_FALSE(e1.meas_valid);
  EXPECT_EQ(e1.window_size, 0U);
  EXPECT_TRUE(e1.locked);
  // Predict-only keeps the rate: the angle moves on at ~ −360 °/s.
  EXPECT_NEAR((e1.angle_rad - rec.back().est.angle_rad) / horizon::units::kRadPerDeg, -360.0 * 0.005, 0.5);
}

TEST(HorizonEstimator, GIVEN_a_bad_config_WHEN_constructed_THEN_the_error_names_the_field) {
  EstimatorConfig c;
  c.window_events = 0;
  try {
    HorizonEstimator est(c);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("window_events"), std::string::npos) << e.what();
  }
  c = EstimatorConfig{};
  c.rho_bin_px = -5.0;
  EXPECT_THROW(HorizonEstimator{c}, std::invalid_argument);
  c = EstimatorConfig{};
  c.min_votes = 0;
  EXPECT_THROW(HorizonEstimator{c}, std::invalid_argument);
  EXPECT_THROW(validate(c), std::invalid_argument);
  EXPECT_NO_THROW(validate(EstimatorConfig{}));
  if (hough_best_isa() != HoughIsa::kAvx512) {
    c = EstimatorConfig{};
    c.hough_isa = HoughIsa::kAvx512;
    try {
      HorizonEstimator est(c);
      FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("hough_isa"), std::string::npos) << e.what();
    }
  }
}

TEST(HorizonEstimator, GIVEN_a_locked_estimator_WHEN_reset_THEN_it_is_unlocked_and_empty) {
  const auto beta = spinning(0.0, 360.0);
  const auto evs = generate_horizon(noisy_scene(8), beta, 0, 20000);
  HorizonEstimator est(config_for(Mode::kRefined));
  run_ticks(est, evs, beta, 0, 20000);
  est.reset();
  const Estimate e = est.on_tick(21000);
  EXPECT_FALSE(e.locked);
  EXPECT_EQ(e.window_size, 0U);
}

}  // namespace
}  // namespace horizon::estimate

namespace horizon::estimate {
namespace {

/// Every field of an estimate, bit for bit.
bool same_estimate(const Estimate& a, const Estimate& b) {
  return a.t_us == b.t_us && a.angle_rad == b.angle_rad && a.rate_rad_s == b.rate_rad_s &&
         a.meas_angle_rad == b.meas_angle_rad && a.meas_valid == b.meas_valid && a.locked == b.locked &&
         a.votes == b.votes && a.window_size == b.window_size && a.inliers == b.inliers &&
         a.fit_residual_px == b.fit_residual_px && a.side_evidence == b.side_evidence &&
         a.polarity_offset_px == b.polarity_offset_px && a.gated == b.gated &&
         a.from_line_memory == b.from_line_memory && a.rate_bounded == b.rate_bounded &&
         a.meas_rate_rad_s == b.meas_rate_rad_s && a.line_memory_size == b.line_memory_size;
}

TEST(HorizonEstimator, GIVEN_every_supported_isa_WHEN_estimating_THEN_the_outputs_are_bit_identical) {
  // The estimator picks its Hough kernels at construction (AVX-512 planes for
  // N ≤ 1023, the count array above); all of them must give the same estimates.
  SyntheticHorizon scene;
  scene.jitter_us = 20.0;
  scene.noise_rate_hz = 5000.0;
  scene.seed = 11;
  auto beta = [](double t) { return (10.0 + 300.0 * t + 40.0 * std::sin(9.0 * t)) * kRadPerDeg; };
  const auto evs = generate_horizon(scene, beta, 0, 250000);
  for (Mode mode : {Mode::kPaper, Mode::kRefined}) {
    for (std::size_t n : {80U, 300U, 1100U}) {
      EstimatorConfig c;
      c.mode = mode;
      c.window_events = n;
      std::vector<TickRecord> ref;
      for (HoughIsa isa : {HoughIsa::kBaseline, HoughIsa::kAvx2, HoughIsa::kAvx512}) {
        if (!hough_isa_supported(isa)) continue;
        c.hough_isa = isa;
        HorizonEstimator est(c);
        const auto rec = run_ticks(est, evs, beta, 0, 250000);
        if (ref.empty()) {
          ref = rec;
          continue;
        }
        ASSERT_EQ(rec.size(), ref.size());
        for (std::size_t i = 0; i < rec.size(); ++i) {
          ASSERT_TRUE(same_estimate(rec[i].est, ref[i].est))
              << "isa " << static_cast<int>(isa) << " N " << n << " tick " << i;
        }
      }
    }
  }
}

}  // namespace
}  // namespace horizon::estimate

namespace horizon::estimate {
namespace {

TEST(HorizonEstimatorView,
     GIVEN_a_tracked_horizon_WHEN_read_through_the_accessors_THEN_accumulator_and_gate_match_the_tick) {
  for (const Mode mode : {Mode::kPaper, Mode::kRefined}) {
    const auto beta = vibrating(30.0);
    const auto evs = generate_horizon(noisy_scene(5), beta, 0, 300000);
    HorizonEstimator est(config_for(mode));
    const auto rec = testing::run_ticks(est, evs, beta, 0, 300000);
    const HoughAccumulator& acc = est.accumulator();
    EXPECT_EQ(acc.theta_columns(), 36);
    std::vector<std::uint16_t> counts(acc.counts_buffer_size());
    acc.copy_counts(counts.data());
    int best = 0;
    for (int f = 0; f < acc.theta_columns() * acc.rho_bins(); ++f) best = std::max<int>(best, counts[f]);
    EXPECT_GT(acc.total_votes(), 0U);
    const HoughGate g = est.last_gate();
    EXPECT_EQ(g.active, rec.back().est.gated);
    if (mode == Mode::kPaper) {
      EXPECT_FALSE(g.active);
      EXPECT_EQ(best, rec.back().est.votes);  // the last tick's peak is the global maximum
    } else {
      ASSERT_TRUE(g.active);  // locked: the search is gated around the prediction
      const int predicted = acc.column_of(-rec.back().est.angle_rad + 0.5 * horizon::units::kPi);
      EXPECT_LE(std::abs(g.center_column - predicted), 1);
      EXPECT_GE(g.half_width, 1);
    }
  }
}

}  // namespace
}  // namespace horizon::estimate
