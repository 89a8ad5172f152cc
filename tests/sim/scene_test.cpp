// tests/sim/scene_test.cpp — the camera model's non-ideal scenes (scene.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "horizon/sim/event_camera.hpp"
#include "horizon/sim/scene.hpp"
#include "horizon/units.hpp"

using namespace horizon;
using namespace horizon::sim;

namespace {

/// The default camera without background noise, timestamp jitter or pixel latency.
CameraConfig quiet_camera() { return CameraConfig{.noise_rate_hz = 0.0, .latency_us = 0.0, .jitter_mean_us = 0.0}; }

/// Events of a camera turning the disk at rate_dps for duration_s, ticks of 1 ms.
std::vector<events::Event> run(const CameraConfig& c, double rate_dps, double duration_s, double start_deg = 0.0) {
  const double a0 = start_deg * units::kRadPerDeg, w = rate_dps * units::kRadPerDeg;
  EventCamera cam(c, a0);
  std::vector<events::Event> out;
  for (double t_ms = 1.0; t_ms < duration_s * 1000.0 + 0.5; t_ms += 1.0)
    cam.advance(t_ms * 1e-3, a0 + w * t_ms * 1e-3, w, out);
  return out;
}

/// Distance of image pixel (x, y) from the nearest spoke of k spokes at roll α (disk centred).
double spoke_distance(int x, int y, int k, double alpha_rad, const events::SensorGeometry& g) {
  const double u = x - g.cx(), v = g.cy() - y;
  const double qu = std::cos(alpha_rad) * u - std::sin(alpha_rad) * v;
  const double qv = std::sin(alpha_rad) * u + std::cos(alpha_rad) * v;
  double d = 1e9;
  for (int j = 0; j < k; ++j) {
    const double a = 2.0 * units::kPi * j / k;
    const double along = std::cos(a) * qu + std::sin(a) * qv;
    const double perp = std::abs(-std::sin(a) * qu + std::cos(a) * qv);
    d = std::min(d, along >= 0 ? perp : std::hypot(qu, qv));
  }
  return d;
}

TEST(Scene, GIVEN_the_default_scene_WHEN_checked_THEN_it_is_the_ideal_disk) {
  EXPECT_TRUE(SceneConfig{}.ideal());
  SceneConfig s;
  s.pattern = DiskPattern::kSpokes;
  EXPECT_FALSE(s.ideal());
  s = SceneConfig{};
  s.flicker_hz = 100.0;
  EXPECT_FALSE(s.ideal());
}

TEST(Scene, GIVEN_bad_fields_WHEN_validated_THEN_the_error_names_the_field) {
  SceneConfig s;
  s.pattern = DiskPattern::kSectors;
  s.spokes = 3;
  try {
    s.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("scene.spokes"), std::string::npos) << e.what();
  }
  s = SceneConfig{};
  s.flicker_depth = 1.0;
  EXPECT_THROW(s.validate(), std::invalid_argument);
  EXPECT_THROW((void)parse_disk_pattern("wheel"), std::invalid_argument);
  EXPECT_EQ(parse_disk_pattern("spokes"), DiskPattern::kSpokes);
}

TEST(Scene, GIVEN_eight_spokes_turning_WHEN_simulated_THEN_the_events_lie_on_the_spokes) {
  CameraConfig c = quiet_camera();
  c.scene.pattern = DiskPattern::kSpokes;
  c.scene.spokes = 8;
  c.scene.spoke_width_px = 4.0;
  const double rate = 90.0;
  const auto evs = run(c, rate, 0.2, 10.0);
  ASSERT_GT(evs.size(), 5000U);
  int near = 0, on = 0;
  for (const auto& e : evs) {
    const double alpha = (10.0 + rate * static_cast<double>(e.t_us) * 1e-6) * units::kRadPerDeg;
    near += spoke_distance(e.x, e.y, 8, alpha, c.geometry) <= 2.0 + 4.0 ? 1 : 0;
    on += e.polarity;
  }
  EXPECT_GT(near, static_cast<int>(evs.size() * 99 / 100));
  // A dark bar has a leading (darkening, OFF) and a trailing (brightening, ON) edge.
  EXPECT_NEAR(static_cast<double>(on) / static_cast<double>(evs.size()), 0.5, 0.05);
  EXPECT_TRUE(std::is_sorted(evs.begin(), evs.end(), [](const auto& a, const auto& b) { return a.t_us < b.t_us; }));
}

TEST(Scene, GIVEN_a_half_disk_off_centre_with_a_rim_WHEN_turning_THEN_events_stay_inside_the_rim) {
  CameraConfig c = quiet_camera();
  c.scene.disk_dx_px = 30.0;
  c.scene.disk_dy_px = -20.0;
  c.scene.disk_radius_px = 70.0;
  const auto evs = run(c, 180.0, 0.2);
  ASSERT_GT(evs.size(), 1000U);
  const double cx = c.geometry.cx() + 30.0, cy = c.geometry.cy() - 20.0;
  for (const auto& e : evs) EXPECT_LE(std::hypot(e.x - cx, e.y - cy), 70.0 + 5.0);
}

TEST(Scene, GIVEN_a_shaking_bar_that_does_not_turn_WHEN_the_disk_is_still_THEN_it_fires_on_its_edges) {
  CameraConfig c = quiet_camera();
  c.scene.disk_radius_px = 40.0;  // the disk's own edge is far from the bar
  c.scene.distractors.push_back(
      Distractor{.x_px = 120.0, .y_px = 20.0, .angle_deg = 0.0, .width_px = 8.0, .jitter_px = 1.5, .jitter_hz = 20.0});
  const auto evs = run(c, 0.0, 0.2);
  ASSERT_GT(evs.size(), 2000U);
  for (const auto& e : evs) EXPECT_NEAR(std::abs(e.y - 20.0), 4.0, 1.5 + 3.5 + 1.0) << e.x << "," << e.y;
}

TEST(Scene, GIVEN_flicker_WHEN_nothing_moves_THEN_the_whole_sensor_fires_ON_while_the_light_rises) {
  CameraConfig c = quiet_camera();
  c.scene.flicker_hz = 100.0;
  c.scene.flicker_depth = 0.5;  // −0.69 … +0.41 log units: beyond the 0.25 threshold
  const auto evs = run(c, 0.0, 0.1);
  // Every pixel fires several times per period: ≥ 2 events × 10 periods × 43200 pixels.
  EXPECT_GT(evs.size(), 2U * 10U * 43200U);
  std::size_t on = 0, on_rising = 0, off = 0, off_falling = 0;
  for (const auto& e : evs) {
    const double rising = std::cos(2.0 * units::kPi * 100.0 * static_cast<double>(e.t_us) * 1e-6);
    if (e.polarity == 1) {
      ++on;
      on_rising += rising > -0.05 ? 1 : 0;
    } else {
      ++off;
      off_falling += rising < 0.05 ? 1 : 0;
    }
  }
  ASSERT_GT(on, 0U);
  ASSERT_GT(off, 0U);
  EXPECT_GT(on_rising, on * 99 / 100);
  EXPECT_GT(off_falling, off * 99 / 100);
}

TEST(Scene, GIVEN_hot_pixels_WHEN_simulated_THEN_they_fire_at_their_rate_where_they_are) {
  CameraConfig c = quiet_camera();
  c.scene.hot_pixels = 5;
  c.scene.hot_pixel_rate_hz = 1000.0;
  const auto evs = run(c, 0.0, 1.0);
  EXPECT_NEAR(static_cast<double>(evs.size()), 5000.0, 5000.0 * 0.1);
  std::vector<int> pixels;
  for (const auto& e : evs) pixels.push_back(e.y * 240 + e.x);
  std::sort(pixels.begin(), pixels.end());
  pixels.erase(std::unique(pixels.begin(), pixels.end()), pixels.end());
  EXPECT_EQ(pixels.size(), 5U);
}

TEST(Scene, GIVEN_a_calibration_text_WHEN_parsed_THEN_the_nine_numbers_are_read_or_the_error_says_why) {
  const LensDistortion l = parse_calibration(
      "199.092366542 198.82882047 132.192071378 110.712660011 -0.368436311798 0.150947243557 -0.000296130534385 "
      "-0.000759431726241 0.0\r\n");
  EXPECT_TRUE(l.enabled);
  EXPECT_DOUBLE_EQ(l.fx, 199.092366542);
  EXPECT_DOUBLE_EQ(l.k1, -0.368436311798);
  EXPECT_THROW((void)parse_calibration("1 2 3", "calib.txt"), std::invalid_argument);
  EXPECT_THROW((void)parse_calibration("1 2 3 4 5 6 7 8 9 10"), std::invalid_argument);
  EXPECT_THROW((void)parse_calibration("0 2 3 4 5 6 7 8 9"), std::invalid_argument);
}

TEST(Scene, GIVEN_barrel_distortion_WHEN_a_line_far_from_the_principal_point_turns_THEN_its_events_bend) {
  // A vertical edge 73 px left of the principal point: with k1 = −0.37 its image
  // bows by a few px over the sensor height (x = a + b·y + c·y²), without the
  // lens it is straight.
  auto sagitta = [](bool lens) {
    CameraConfig c = quiet_camera();
    c.scene.disk_dx_px = -60.0;
    if (lens) c.scene.lens = parse_calibration("199.09 198.83 132.19 110.71 -0.3684 0.1509 -0.0003 -0.0008 0.0");
    EventCamera cam(c, 90.0 * units::kRadPerDeg);  // vertical edge (β = −90°)
    std::vector<events::Event> evs;
    for (int i = 1; i <= 10; ++i) cam.advance(i * 1e-3, (90.0 + 100.0 * i * 1e-3) * units::kRadPerDeg, 1.745, evs);
    EXPECT_GT(evs.size(), 500U);
    // Least squares x = a + b·y + c·y² (y from the image centre), by normal equations.
    double m[3][4] = {};
    for (const auto& e : evs) {
      const double y = e.y - c.geometry.cy();
      const double phi[3] = {1.0, y, y * y};
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) m[r][k] += phi[r] * phi[k];
        m[r][3] += phi[r] * e.x;
      }
    }
    for (int p = 0; p < 3; ++p) {
      for (int r = p + 1; r < 3; ++r) {
        const double f = m[r][p] / m[p][p];
        for (int k = p; k < 4; ++k) m[r][k] -= f * m[p][k];
      }
    }
    const double quad = m[2][3] / m[2][2];
    return std::abs(quad) * 90.0 * 90.0;  // bow over ±90 px
  };
  EXPECT_LT(sagitta(false), 0.5);
  EXPECT_GT(sagitta(true), 2.0);
}

TEST(Scene, GIVEN_a_camera_of_the_other_convention_WHEN_simulated_THEN_every_polarity_is_inverted) {
  CameraConfig c = quiet_camera();
  c.scene.pattern = DiskPattern::kSpokes;
  c.scene.spokes = 4;
  const auto a = run(c, 90.0, 0.05);
  c.on_is_darker = true;
  const auto b = run(c, 90.0, 0.05);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 100U);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t_us, b[i].t_us);
    EXPECT_EQ(a[i].polarity, 1 - b[i].polarity);
  }
}

}  // namespace
