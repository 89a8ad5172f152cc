// tests/sim/sim_test.cpp — profiles, plant, camera, transport, encoder, FC model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "horizon/sim/dualcopter_plant.hpp"
#include "horizon/sim/encoder_model.hpp"
#include "horizon/sim/event_camera.hpp"
#include "horizon/sim/flight_controller_model.hpp"
#include "horizon/sim/motion_profile.hpp"
#include "horizon/sim/transport_model.hpp"
#include "horizon/units.hpp"

using namespace horizon;
using namespace horizon::sim;

namespace {
CameraConfig ideal_camera() {
  CameraConfig c;
  c.contrast_sigma = 0.0;
  c.refractory_us = 0.0;
  c.noise_rate_hz = 0.0;
  c.jitter_mean_us = 0.0;
  c.latency_us = 0.0;
  c.random_initial_reference = false;
  return c;
}

// Drives the camera along roll(t) = rate * t for duration_s in 100 µs steps.
std::vector<events::Event> sweep(EventCamera& cam, double rate_rad_s, double duration_s, double start_rad = 0.0) {
  std::vector<events::Event> out;
  const int n = static_cast<int>(std::lround(duration_s / 1e-4));
  const double t0 = cam.time_s();
  for (int i = 1; i <= n; ++i) {
    const double t = i * 1e-4;
    cam.advance(t0 + t, start_rad + rate_rad_s * t, rate_rad_s, out);
  }
  return out;
}
}  // namespace

// ---------------------------------------------------------------- profiles
TEST(MotionProfile, analytic_profiles_match_their_formulas) {
  ProfileSpec spin{ProfileKind::kSpin};
  spin.rate_rad_s = 2.0;
  spin.offset_rad = 0.5;
  EXPECT_NEAR(MotionProfile(spin).at(1.5).angle_rad, 3.5, 1e-12);
  EXPECT_NEAR(MotionProfile(spin).at(1.5).rate_rad_s, 2.0, 1e-12);

  ProfileSpec ramp{ProfileKind::kRamp};
  ramp.rate_rad_s = 10.0;
  ramp.ramp_s = 2.0;
  const MotionProfile r(ramp);
  EXPECT_NEAR(r.at(1.0).rate_rad_s, 5.0, 1e-12);
  EXPECT_NEAR(r.at(1.0).angle_rad, 2.5, 1e-12);
  EXPECT_NEAR(r.at(3.0).angle_rad, 10.0 + 10.0, 1e-12);
  EXPECT_NEAR(r.at(3.0).rate_rad_s, 10.0, 1e-12);

  ProfileSpec sine{ProfileKind::kSine};
  sine.amplitude_rad = 0.3;
  sine.freq_hz = 2.0;
  const MotionProfile s(sine);
  EXPECT_NEAR(s.at(0.125).angle_rad, 0.3, 1e-12);
  EXPECT_NEAR(s.at(0.0).rate_rad_s, 0.3 * 4.0 * horizon::units::kPi, 1e-12);

  ProfileSpec step{ProfileKind::kStep};
  step.step_rad = 1.0;
  step.step_time_s = 0.5;
  step.step_blend_s = 0.1;
  const MotionProfile st(step);
  EXPECT_DOUBLE_EQ(st.at(0.4).angle_rad, 0.0);
  EXPECT_NEAR(st.at(0.55).angle_rad, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(st.at(0.7).angle_rad, 1.0);
  EXPECT_GT(st.at(0.55).rate_rad_s, 0.0);

  ProfileSpec bad{ProfileKind::kRamp};
  bad.ramp_s = 0.0;
  EXPECT_THROW(MotionProfile{bad}, std::invalid_argument);
}

TEST(MotionProfile, recorded_csv_interpolates_and_reports_bad_lines) {
  const MotionProfile p = MotionProfile::from_csv("t_s,angle_deg\n0,0\n1,90\n# c\n\n2,0\n", "rec.csv");
  EXPECT_NEAR(p.at(0.5).angle_rad, 45.0 * horizon::units::kRadPerDeg, 1e-12);
  EXPECT_NEAR(p.at(0.5).rate_rad_s, 90.0 * horizon::units::kRadPerDeg, 1e-12);
  EXPECT_NEAR(p.at(1.5).rate_rad_s, -90.0 * horizon::units::kRadPerDeg, 1e-12);
  EXPECT_NEAR(p.at(5.0).angle_rad, 0.0, 1e-12);
  try {
    (void)MotionProfile::from_csv("t_s,angle_deg\n0,0\n1,abc\n", "rec.csv");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rec.csv:3"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)MotionProfile::from_csv("0,0\n0,1\n"), std::invalid_argument);
  EXPECT_THROW((void)MotionProfile::from_csv("0,0\n"), std::invalid_argument);
}

// ---------------------------------------------------------------- plant
TEST(DualcopterPlant, constant_torque_with_friction_matches_analytic_response) {
  // GIVEN no motor lag, linear thrust maps and friction b
  PlantConfig cfg;
  cfg.motor_tau_s = 0.0;
  cfg.torque_noise_nm = 0.0;
  cfg.imbalance_torque_nm = 0.0;
  cfg.viscous_friction_nm_s = 0.01;
  cfg.rotor[0] = cfg.rotor[1] = control::QuadraticThrust{0.0, 5.0, 0.0};
  DualcopterPlant plant(cfg);
  // WHEN the right rotor gives 0.5 N more than the left (T = 0.2 * 0.5 = 0.1 N·m)
  for (int i = 0; i < 500; ++i) plant.step(1e-3, 0.4, 0.5);
  // THEN ω(t) = T/b (1 − e^{−bt/J}), α(t) = T/b (t − J/b (1 − e^{−bt/J}))
  const double T = 0.1, b = 0.01, J = cfg.inertia_kg_m2, t = 0.5;
  const double k = std::exp(-b * t / J);
  EXPECT_NEAR(plant.state().rate_rad_s, T / b * (1 - k), 1e-6);
  EXPECT_NEAR(plant.state().angle_rad, T / b * (t - J / b * (1 - k)), 1e-6);
}

TEST(DualcopterPlant, motor_lag_is_first_order) {
  PlantConfig cfg;
  cfg.motor_tau_s = 0.03;
  cfg.torque_noise_nm = 0.0;
  cfg.imbalance_torque_nm = 0.0;
  cfg.rotor[0] = cfg.rotor[1] = control::QuadraticThrust{0.0, 5.0, 0.0};
  DualcopterPlant plant(cfg);
  plant.step(0.03, 0.5, 0.5);
  EXPECT_NEAR(plant.state().thrust_n[0], 2.5 * (1 - std::exp(-1.0)), 1e-6);
  EXPECT_NEAR(plant.state().angle_rad, 0.0, 1e-12);
}

// ---------------------------------------------------------------- camera
TEST(EventCamera, edge_sweeping_a_pixel_gives_delta_log_over_c_events_of_right_polarity) {
  // GIVEN an ideal camera (no mismatch, noise, refractory, jitter), C = 0.25, ratio 6
  const CameraConfig cfg = ideal_camera();
  EventCamera cam(cfg, 0.0);
  // WHEN the edge rotates +20° of roll (β = −20°) within 20 ms
  const auto evs = sweep(cam, 20.0 * horizon::units::kRadPerDeg / 0.02, 0.02);
  // THEN a pixel well inside the swept wedge fires round(ln 6 / 0.25) = 7 events of one polarity.
  // Pixel at u = 60, v = 10 (x = 60 + cx, y = cy − 10): s = sin α·u + cos α·v goes 10 → ~30 (white → white)?
  // Pick u = 60, v = −10: s goes from −10 (dark) to 60 sin20° − 10 cos20° = 11.1 (white): ON events.
  const int x = static_cast<int>(std::lround(60 + cfg.geometry.cx()));
  const int y = static_cast<int>(std::lround(cfg.geometry.cy() + 10));
  const double u = x - cfg.geometry.cx(), v = cfg.geometry.cy() - y;
  int on = 0, off = 0;
  std::int64_t first = -1, last = -1;
  for (const auto& e : evs) {
    if (e.x == x && e.y == y) {
      (e.polarity ? on : off)++;
      if (first < 0) first = e.t_us;
      last = e.t_us;
    }
  }
  const int expected = static_cast<int>(std::lround(std::log(6.0) / 0.25));
  EXPECT_EQ(on, expected) << "off " << off << " x " << x << " y " << y << " n " << evs.size();
  EXPECT_EQ(off, 0);
  // Events happen while the edge is within the blurred band around the pixel:
  // s(t) = sin(ωt)·u + cos(ωt)·v = 0 at ωt = atan(−v/u).
  const double t_cross = std::atan2(-v, u) / (20.0 * horizon::units::kRadPerDeg / 0.02);
  const double band_s = 3.0 * cfg.blur_sigma_px / std::hypot(u, v) / (20.0 * horizon::units::kRadPerDeg / 0.02);
  EXPECT_GT(static_cast<double>(first) * 1e-6, t_cross - band_s);
  EXPECT_LT(static_cast<double>(last) * 1e-6, t_cross + band_s);
  // Sweeping back returns exactly to the dark level, i.e. to n·C below the memorised
  // level: n OFF events, or n − 1 when rounding puts the last crossing a hair short.
  const auto back = sweep(cam, -20.0 * horizon::units::kRadPerDeg / 0.02, 0.02, 20.0 * horizon::units::kRadPerDeg);
  int off_back = 0;
  for (const auto& e : back) off_back += (e.x == x && e.y == y && e.polarity == 0) ? 1 : 0;
  EXPECT_LE(off_back, expected);
  EXPECT_GE(off_back, expected - 1);
}

TEST(EventCamera, events_are_time_ordered_and_lie_near_the_edge) {
  CameraConfig cfg;
  cfg.noise_rate_hz = 0.0;
  cfg.seed = 3;
  EventCamera cam(cfg, 0.0);
  const double rate = 800.0 * horizon::units::kRadPerDeg;
  const auto evs = sweep(cam, rate, 0.05);
  ASSERT_GT(evs.size(), 10000U);
  EXPECT_TRUE(std::is_sorted(evs.begin(), evs.end(), [](auto& a, auto& b) { return a.t_us < b.t_us; }));
  // Every event lies within a few σ (+ motion during latency/jitter) of the edge at its timestamp.
  int far = 0;
  for (const auto& e : evs) {
    const double t = static_cast<double>(e.t_us) * 1e-6 - cfg.latency_us * 1e-6;
    const double a = rate * t;
    const double u = e.x - cfg.geometry.cx(), v = cfg.geometry.cy() - e.y;
    const double s = std::sin(a) * u + std::cos(a) * v;
    if (std::abs(s) > 4.0 * cfg.blur_sigma_px + 0.5) ++far;
  }
  EXPECT_LT(far, static_cast<int>(evs.size() / 1000));
}

TEST(EventCamera, rotation_sign_gives_polarity_per_conventions) {
  // Positive roll → β decreases → the edge rotates clockwise in the image; the
  // region right of centre above the line becomes dark? s = sin α·u + cos α·v;
  // for u > 0 s grows → those pixels get brighter → ON on the right half.
  CameraConfig cfg = ideal_camera();
  EventCamera cam(cfg, 0.0);
  const auto evs = sweep(cam, 100.0 * horizon::units::kRadPerDeg, 0.05);
  int on_right = 0, off_right = 0;
  for (const auto& e : evs) {
    if (e.x > cfg.geometry.cx() + 5) (e.polarity ? on_right : off_right)++;
  }
  EXPECT_GT(on_right, 100);
  EXPECT_EQ(off_right, 0);
}

TEST(EventCamera, background_noise_has_the_configured_rate) {
  CameraConfig cfg;
  cfg.noise_rate_hz = 1.0;
  cfg.seed = 11;
  EventCamera cam(cfg, 0.0);
  std::vector<events::Event> out;
  for (int i = 1; i <= 100; ++i) cam.advance(i * 0.01, 0.0, 0.0, out);
  // Static scene: only noise. Expect 43200 ± 4σ (σ = sqrt(43200) ≈ 208).
  EXPECT_NEAR(static_cast<double>(out.size()), 43200.0, 4 * 208.0);
  int on = 0;
  for (const auto& e : out) on += e.polarity;
  EXPECT_NEAR(static_cast<double>(on) / static_cast<double>(out.size()), 0.5, 0.02);
}

TEST(EventCamera, same_seed_same_events_different_seed_different) {
  CameraConfig cfg;
  cfg.seed = 5;
  EventCamera a(cfg, 0.1), b(cfg, 0.1);
  cfg.seed = 6;
  EventCamera c(cfg, 0.1);
  const auto ea = sweep(a, 300 * horizon::units::kRadPerDeg, 0.02, 0.1);
  const auto eb = sweep(b, 300 * horizon::units::kRadPerDeg, 0.02, 0.1);
  const auto ec = sweep(c, 300 * horizon::units::kRadPerDeg, 0.02, 0.1);
  ASSERT_FALSE(ea.empty());
  EXPECT_EQ(ea, eb);
  EXPECT_NE(ea, ec);
}

TEST(EventCamera, refractory_period_limits_a_pixels_rate) {
  CameraConfig cfg = ideal_camera();
  cfg.refractory_us = 500.0;
  EventCamera cam(cfg, 0.0);
  const auto evs = sweep(cam, 1600.0 * horizon::units::kRadPerDeg, 0.01);
  std::vector<std::int64_t> last(cfg.geometry.pixel_count(), -1000000);
  for (const auto& e : evs) {
    auto& l = last[static_cast<std::size_t>(e.y) * cfg.geometry.width + e.x];
    EXPECT_GE(e.t_us - l, 499);
    l = e.t_us;
  }
  EXPECT_GT(cam.stats().edge_events, 1000U);
}

// ---------------------------------------------------------------- transport
namespace {
std::vector<events::Event> evenly(std::int64_t t0, std::int64_t t1, std::int64_t step_us) {
  std::vector<events::Event> v;
  for (std::int64_t t = t0; t < t1; t += step_us) v.push_back(events::Event{t, 1, 1, 1});
  return v;
}
}  // namespace

TEST(TransportModel, early_packet_timer_flushes_sparse_events) {
  TransportConfig cfg;
  cfg.early_packet_slices = 2;  // 250 µs
  cfg.usb_latency_us = 30.0;
  cfg.usb_bandwidth_mb_s = 1e9;
  TransportModel tm(cfg);
  const std::vector<events::Event> one{events::Event{1000, 3, 4, 1}};
  tm.push(one);
  tm.advance(1200);
  events::EventPacket p;
  EXPECT_FALSE(tm.pop_ready(2'000'000, p));
  tm.advance(1250);
  EXPECT_FALSE(tm.pop_ready(1'279'000, p));
  ASSERT_TRUE(tm.pop_ready(1'280'000, p));
  EXPECT_EQ(p.arrival_ns, 1'280'000);
  ASSERT_EQ(p.size(), 1U);
  EXPECT_EQ(tm.stats().transfers_timer, 1U);
}

TEST(TransportModel, full_transfer_commits_at_the_filling_event) {
  TransportConfig cfg;
  cfg.transfer_bytes = 600;  // 100 events at 6 bytes (4 + timestamp word)
  cfg.early_packet_slices = 80;
  cfg.usb_latency_us = 0.0;
  cfg.usb_bandwidth_mb_s = 60.0;  // 600 bytes → 10 µs
  TransportModel tm(cfg);
  const auto evs = evenly(0, 250, 1);  // 250 events, 1 µs apart
  tm.push(evs);
  events::EventPacket p;
  ASSERT_TRUE(tm.pop_ready(1'000'000, p));
  EXPECT_EQ(p.size(), 100U);
  EXPECT_EQ(p.arrival_ns, (99 + 10) * 1000);
  ASSERT_TRUE(tm.pop_ready(1'000'000, p));
  EXPECT_EQ(p.size(), 100U);
  EXPECT_FALSE(tm.pop_ready(1'000'000, p));  // 50 still in the device buffer
  EXPECT_EQ(tm.stats().transfers_full, 2U);
}

TEST(TransportModel, paper_era_containers_batch_10_ms) {
  TransportConfig cfg = TransportConfig::paper_era();
  cfg.usb_latency_us = 0.0;
  TransportModel tm(cfg);
  // 100 events/ms for 30 ms: 600 B/ms < 8 KiB, so the 1 ms timer commits transfers.
  for (int ms = 0; ms < 30; ++ms) {
    const auto evs = evenly(ms * 1000, (ms + 1) * 1000, 10);
    tm.push(evs);
    tm.advance((ms + 1) * 1000);
  }
  events::EventPacket p;
  std::vector<std::pair<std::int64_t, std::size_t>> got;
  while (tm.pop_ready(1'000'000'000, p)) got.emplace_back(p.arrival_ns, p.size());
  ASSERT_GE(got.size(), 2U);
  // The first container holds 10 ms of events and arrives with the transfer that
  // carries the first event past 10 ms (committed at ~11 ms by the 1 ms timer).
  EXPECT_EQ(got[0].second, 1000U);
  EXPECT_GT(got[0].first, 10'900'000);
  EXPECT_LT(got[0].first, 11'300'000);
  EXPECT_EQ(tm.stats().transfers_timer, tm.stats().transfers);
}

// ---------------------------------------------------------------- encoder
TEST(EncoderModel, quantises_to_14_bits_within_accuracy) {
  EncoderConfig cfg;
  EncoderModel enc(cfg);
  EXPECT_NEAR(enc.resolution_rad(), 2 * horizon::units::kPi / 16384, 1e-15);
  double max_err = 0.0;
  for (int i = 0; i < 5000; ++i) {
    const double t = i * 1e-3;
    const double a = 7.0 * std::sin(0.3 * t);  // several turns back and forth
    ASSERT_TRUE(enc.update(t, a));
    max_err = std::max(max_err, std::abs(enc.angle_rad() - a));
    EXPECT_LT(enc.count(), 16384);
  }
  EXPECT_LT(max_err, 0.25 * horizon::units::kRadPerDeg);
  EXPECT_GT(max_err, 0.05 * horizon::units::kRadPerDeg);  // the error model is there
  // Held between 1 kHz samples.
  EXPECT_FALSE(enc.update(5.0 - 1e-3 + 2e-4, 0.0));
}

TEST(EncoderModel, ideal_encoder_is_pure_quantisation) {
  EncoderConfig cfg;
  cfg.harmonic1_deg = cfg.harmonic2_deg = cfg.noise_deg = 0.0;
  EncoderModel enc(cfg);
  const double q = enc.resolution_rad();
  enc.update(0.0, 10.3 * q);
  EXPECT_NEAR(enc.angle_rad(), 10.5 * q, 1e-12);
  EXPECT_EQ(enc.count(), 10);
  enc.update(1e-3, -0.2 * q);
  EXPECT_EQ(enc.count(), 16383);
  EXPECT_NEAR(enc.angle_rad(), -0.5 * q, 1e-12);
}

// ---------------------------------------------------------------- flight controller
TEST(DelayedFlightController, applies_commands_after_the_delay) {
  DelayedFlightController fc(FlightControllerConfig{100.0, 150.0});
  protocol::MotorCommand c;
  c.duty[0] = 0.3F;
  c.armed = true;
  fc.command(1000, c);
  EXPECT_FALSE(fc.output(1249).armed);
  EXPECT_TRUE(fc.output(1250).armed);
  EXPECT_FLOAT_EQ(fc.output(1300).duty[0], 0.3F);
}

// The queue of commands in flight: in order, the newest one due wins, and 200 commands in flight
// (more than the ring's first 64 slots) all come out, in order.
TEST(DelayedFlightController, keeps_every_command_in_flight_in_order) {
  DelayedFlightController fc(FlightControllerConfig{100.0, 150.0});
  for (int round = 0; round < 3; ++round) {
    const std::int64_t t0 = round * 100'000;
    for (int i = 0; i < 200; ++i) {
      protocol::MotorCommand c;
      c.duty[0] = static_cast<float>(i);
      c.armed = true;
      fc.command(t0 + i, c);
    }
    for (int i = 0; i < 200; ++i) EXPECT_FLOAT_EQ(fc.output(t0 + 250 + i).duty[0], static_cast<float>(i)) << i;
    EXPECT_FLOAT_EQ(fc.output(t0 + 10'000).duty[0], 199.0F);
  }
}
