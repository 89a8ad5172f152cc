// src/sim/event_camera_scene.cpp — EventCamera's general path for non-ideal
// scenes (see event_camera.hpp and scene.hpp).
#include <algorithm>
#include <cmath>

#include "horizon/sim/event_camera.hpp"

#include "event_camera_crossing.hpp"

namespace horizon::sim {

void EventCamera::advance_scene(double t1_s, double roll_rad, double roll_rate_rad_s) {
  const double t0 = t_s_;
  const double dt = t1_s - t0;
  const double a0 = roll_rad_, r0 = rate_rad_s_;
  const double a1 = roll_rad, r1 = roll_rate_rad_s;
  const double rate_bound = std::max({std::abs(r0), std::abs(r1), std::abs(a1 - a0) / dt}) * 1.5;
  // Sub-steps: ≤ max_step_px of roll motion at the farthest pixel, of a shaking
  // bar, and ≤ 0.05 log units of flicker (a fifth of the default threshold).
  const double steps = std::max({rate_bound * dt * scene_->max_radius_px() / config_.max_step_px,
                                 scene_->max_jitter_speed_px_s() * dt / config_.max_step_px,
                                 scene_->max_flicker_slope() * dt / 0.05, 1.0});
  const int n = static_cast<int>(std::ceil(steps));
  auto hermite = [&](double tau) {
    const double t2 = tau * tau, t3 = t2 * tau;
    return (2 * t3 - 3 * t2 + 1) * a0 + (t3 - 2 * t2 + tau) * dt * r0 + (-2 * t3 + 3 * t2) * a1 + (t3 - t2) * dt * r1;
  };
  double prev = a0;
  for (int i = 1; i <= n; ++i) {
    const double tau = static_cast<double>(i) / n;
    const double alpha = i == n ? a1 : hermite(tau);
    substep_scene(t0 + dt * (i - 1) / n, t0 + dt * tau, prev, alpha);
    prev = alpha;
  }
}

void EventCamera::substep_scene(double ta, double tb, double /*alpha_a*/, double alpha_b) {
  ++stats_.substeps;
  const events::SensorGeometry& g = config_.geometry;
  const SceneModel::Pose pose = scene_->pose(alpha_b, tb);
  const double g_a = scene_->flicker_log(ta);
  const double g_b = scene_->flicker_log(tb);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * g.width + x;
      SceneCache& s = scene_px_[i];
      const double l_a = s.level + g_a;
      if (s.every_step || std::abs(alpha_b - s.alpha_eval) > static_cast<double>(s.slack_rad)) {
        const SceneModel::Sample smp = scene_->sample(i, pose);
        ++stats_.pixel_evaluations;
        s.level = smp.log_irradiance;
        s.alpha_eval = alpha_b;
        s.slack_rad = static_cast<float>(smp.slack_rad);
        s.every_step = smp.every_step;
      }
      const double l_b = s.level + g_b;
      Pixel& p = pixels_[i];
      const double diff = l_b - p.l_ref;
      if (!p.pending && diff < p.c_on && diff > -p.c_off) continue;
      cross_linear(p, x, y, ta, tb, l_a, l_b);
    }
  }
}

void EventCamera::cross_linear(Pixel& p, int x, int y, double ta, double tb, double l_a, double l_b) {
  // The log level moves linearly within the sub-step.
  struct LinearLevel {
    double ta, dt, l_a, dl;
    double wake(double t, bool) const noexcept { return l_a + dl * (t - ta) / dt; }
    double crossing(double level) const noexcept { return std::abs(dl) > 1e-12 ? (level - l_a) / dl : 1.0; }
    void crossed(double) const noexcept {}
  };
  LinearLevel linear{ta, tb - ta, l_a, l_b - l_a};
  cross(p, x, y, ta, tb, l_b, linear);
}

void EventCamera::emit_hot_pixels(double t1_s) {
  const double rate = config_.scene.hot_pixel_rate_hz;
  const std::vector<std::uint32_t>& hot = scene_->hot_pixels();
  for (std::size_t k = 0; k < hot.size(); ++k) {
    while (hot_next_s_[k] < t1_s) {
      events::Event e;
      e.t_us = static_cast<events::CameraTimeUs>(std::floor(hot_next_s_[k] * 1e6));
      e.x = static_cast<std::int16_t>(hot[k] % config_.geometry.width);
      e.y = static_cast<std::int16_t>(hot[k] / config_.geometry.width);
      e.polarity = hot_on_[k];
      held_.push_back(e);
      ++stats_.noise_events;
      hot_next_s_[k] += rng_.exponential(1.0 / rate);
    }
  }
}

}  // namespace horizon::sim
