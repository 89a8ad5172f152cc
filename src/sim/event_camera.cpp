// src/sim/event_camera.cpp — swept-band event generation for a rotating edge.
#include "horizon/sim/event_camera.hpp"

#include "event_camera_crossing.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace horizon::sim {
namespace {

constexpr double kLutStepPx = 1.0 / 256.0;

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// Inverse standard-normal CDF (P. J. Acklam's rational approximation, |rel err|
// < 1.2e-9 — far below the px-scale effects that matter here).
double normal_quantile(double p) {
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                                 1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01, -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  p = std::clamp(p, 1e-300, 1.0 - 1e-16);
  double x = 0.0;
  if (p < 0.02425) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p > 1.0 - 0.02425) {
    const double q = std::sqrt(-2.0 * std::log(1.0 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  }
  return x;
}

}  // namespace

EventCamera::EventCamera(const CameraConfig& config, double initial_roll_rad)
    : config_(config), rng_(config.seed), roll_rad_(initial_roll_rad) {
  const CameraConfig& c = config;
  if (c.geometry.width == 0 || c.geometry.height == 0) throw std::invalid_argument("camera: empty geometry");
  if (!(c.contrast_on > 0.0) || !(c.contrast_off > 0.0))
    throw std::invalid_argument("camera: contrast_on/off must be > 0");
  if (!(c.contrast_sigma >= 0.0)) throw std::invalid_argument("camera: contrast_sigma must be >= 0");
  if (!(c.min_contrast > 0.0)) throw std::invalid_argument("camera: min_contrast must be > 0");
  if (!(c.blur_sigma_px > 0.0)) throw std::invalid_argument("camera: blur_sigma_px must be > 0");
  if (!(c.white_dark_ratio > 1.0)) throw std::invalid_argument("camera: white_dark_ratio must be > 1");
  if (!(c.refractory_us >= 0.0)) throw std::invalid_argument("camera: refractory_us must be >= 0");
  if (!(c.noise_rate_hz >= 0.0)) throw std::invalid_argument("camera: noise_rate_hz must be >= 0");
  if (!(c.noise_on_fraction >= 0.0 && c.noise_on_fraction <= 1.0)) {
    throw std::invalid_argument("camera: noise_on_fraction must be in [0, 1]");
  }
  if (!(c.latency_us >= 0.0)) throw std::invalid_argument("camera: latency_us must be >= 0");
  if (!(c.jitter_mean_us >= 0.0)) throw std::invalid_argument("camera: jitter_mean_us must be >= 0");
  if (!(c.max_step_px > 0.0)) throw std::invalid_argument("camera: max_step_px must be > 0");
  if (!(c.band_sigmas > 0.0)) throw std::invalid_argument("camera: band_sigmas must be > 0");

  white_ = 1.0;
  dark_ = 1.0 / c.white_dark_ratio;
  log_dark_ = std::log(dark_);
  band_px_ = c.band_sigmas * c.blur_sigma_px;
  r_corner_px_ = std::hypot(c.geometry.cx(), c.geometry.cy());

  // Log-irradiance table over the band (+1 px margin); constant outside.
  const double half = band_px_ + 1.0;
  const auto n = static_cast<std::size_t>(std::ceil(2.0 * half / kLutStepPx)) + 2;
  lut_.resize(n);
  lut_s0_ = -half;
  lut_inv_step_ = 1.0 / kLutStepPx;
  for (std::size_t i = 0; i < n; ++i) lut_[i] = log_irradiance(lut_s0_ + static_cast<double>(i) * kLutStepPx);

  if (!c.scene.ideal()) scene_.emplace(c.scene, c.geometry, c.blur_sigma_px, c.white_dark_ratio);
  init_pixels(initial_roll_rad);
  const double total_noise_hz = c.noise_rate_hz * c.geometry.pixel_count();
  next_noise_s_ = total_noise_hz > 0.0 ? rng_.exponential(1.0 / total_noise_hz) : INFINITY;
  if (scene_) {
    for (std::size_t i = 0; i < scene_->hot_pixels().size(); ++i) {
      hot_next_s_.push_back(rng_.exponential(1.0 / c.scene.hot_pixel_rate_hz));
      hot_on_.push_back(rng_.uniform() < 0.5 ? 1 : 0);
    }
  }
  held_.reserve(1 << 14);
}

void EventCamera::init_pixels(double initial_roll_rad) {
  const CameraConfig& c = config_;
  pixels_.resize(c.geometry.pixel_count());
  if (scene_) scene_px_.resize(c.geometry.pixel_count());
  const double sb = std::sin(-initial_roll_rad);
  const double cb = std::cos(-initial_roll_rad);
  const SceneModel::Pose pose0 = scene_ ? scene_->pose(initial_roll_rad, 0.0) : SceneModel::Pose{};
  for (int y = 0; y < c.geometry.height; ++y) {
    for (int x = 0; x < c.geometry.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * c.geometry.width + x;
      Pixel& p = pixels_[i];
      p.c_on = static_cast<float>(std::max(c.min_contrast, c.contrast_on + c.contrast_sigma * rng_.normal()));
      p.c_off = static_cast<float>(std::max(c.min_contrast, c.contrast_off + c.contrast_sigma * rng_.normal()));
      double l = 0.0;
      if (scene_) {
        const SceneModel::Sample smp = scene_->sample(i, pose0);
        scene_px_[i] = {smp.log_irradiance, initial_roll_rad, static_cast<float>(smp.slack_rad), smp.every_step};
        l = smp.log_irradiance;
      } else {
        const double u = x - c.geometry.cx();
        const double v = c.geometry.cy() - y;
        l = lut(-sb * u + cb * v);
      }
      if (c.random_initial_reference)
        l += (rng_.uniform() - 0.5) * 0.999 * (p.c_on + p.c_off) + 0.5 * (p.c_off - p.c_on);
      p.l_ref = l;
      p.t_ready = 0.0;
      p.pending = false;
    }
  }
}

double EventCamera::log_irradiance(double s_px) const noexcept {
  return std::log(dark_ + (white_ - dark_) * normal_cdf(s_px / config_.blur_sigma_px));
}

inline double EventCamera::lut(double s) const noexcept {
  const double f = (s - lut_s0_) * lut_inv_step_;
  if (f <= 0.0) return lut_.front();
  const auto i = static_cast<std::size_t>(f);
  if (i + 1 >= lut_.size()) return lut_.back();
  const double w = f - static_cast<double>(i);
  return lut_[i] + w * (lut_[i + 1] - lut_[i]);
}

double EventCamera::s_of_level(double level) const noexcept {
  const double q = (std::exp(level) - dark_) / (white_ - dark_);
  return config_.blur_sigma_px * normal_quantile(std::clamp(q, 1e-15, 1.0 - 1e-15));
}

void EventCamera::emit(double t_s, int x, int y, bool on) {
  double t = t_s + config_.latency_us * 1e-6;
  if (config_.jitter_mean_us > 0.0) t += rng_.exponential(config_.jitter_mean_us * 1e-6);
  events::Event e;
  e.t_us = static_cast<events::CameraTimeUs>(std::floor(t * 1e6));
  e.x = static_cast<std::int16_t>(x);
  e.y = static_cast<std::int16_t>(y);
  e.polarity = on != config_.on_is_darker ? 1 : 0;
  held_.push_back(e);
}

void EventCamera::substep(double ta, double tb, double beta_a, double beta_b) {
  ++stats_.substeps;
  const events::SensorGeometry& g = config_.geometry;
  const double cx = g.cx();
  const double cy = g.cy();
  const double sa = std::sin(beta_a), ca = std::cos(beta_a);
  const double sb = std::sin(beta_b), cb = std::cos(beta_b);
  const double bm = 0.5 * (beta_a + beta_b);
  const double sm = std::sin(bm), cm = std::cos(bm);
  const double w_eval = band_px_;
  const double w_band = band_px_ + 0.5 * r_corner_px_ * std::abs(beta_b - beta_a) + 1e-6;
  const double dt = tb - ta;

  auto visit = [&](int x, int y) {
    const double u = x - cx;
    const double v = cy - y;
    const double s_a = -sa * u + ca * v;
    const double s_b = -sb * u + cb * v;
    if ((s_a > w_eval && s_b > w_eval) || (s_a < -w_eval && s_b < -w_eval)) return;
    ++stats_.pixel_evaluations;
    Pixel& p = pixels_[static_cast<std::size_t>(y) * g.width + x];
    // The level follows the edge profile as s moves linearly from s_a to s_b.
    struct EdgeLevel {
      const EventCamera& cam;
      double ta, dt, s_a, s_b;
      double l_t;  // the level of the last crossing, or at the wake-up
      double wake(double t, bool later) noexcept {
        if (later) l_t = cam.lut(s_a + (t - ta) / dt * (s_b - s_a));
        return l_t;
      }
      double crossing(double level) const noexcept {
        const double ds = s_b - s_a;
        return std::abs(ds) > 1e-12 ? (cam.s_of_level(level) - s_a) / ds : 0.0;
      }
      void crossed(double level) noexcept { l_t = level; }
    };
    const double l_b = lut(s_b);
    EdgeLevel edge{*this, ta, dt, s_a, s_b, lut(s_a)};
    cross(p, x, y, ta, tb, l_b, edge);
  };

  if (std::abs(cm) >= std::abs(sm)) {
    // Line closer to horizontal: scan columns, bounded rows.
    for (int x = 0; x < g.width; ++x) {
      const double u = x - cx;
      const double v1 = (sm * u - w_band) / cm;
      const double v2 = (sm * u + w_band) / cm;
      const double vlo = std::min(v1, v2), vhi = std::max(v1, v2);
      const int y0 = std::max(0, static_cast<int>(std::ceil(cy - vhi)));
      const int y1 = std::min(g.height - 1, static_cast<int>(std::floor(cy - vlo)));
      for (int y = y0; y <= y1; ++y) visit(x, y);
    }
  } else {
    for (int y = 0; y < g.height; ++y) {
      const double v = cy - y;
      const double u1 = (cm * v - w_band) / sm;
      const double u2 = (cm * v + w_band) / sm;
      const double ulo = std::min(u1, u2), uhi = std::max(u1, u2);
      const int x0 = std::max(0, static_cast<int>(std::ceil(cx + ulo)));
      const int x1 = std::min(g.width - 1, static_cast<int>(std::floor(cx + uhi)));
      for (int x = x0; x <= x1; ++x) visit(x, y);
    }
  }
}

void EventCamera::advance(double t1_s, double roll_rad, double roll_rate_rad_s, std::vector<events::Event>& out) {
  const double t0 = t_s_;
  const double dt = t1_s - t0;
  if (!(dt > 0.0)) return;
  if (scene_) {
    advance_scene(t1_s, roll_rad, roll_rate_rad_s);
  } else {
    advance_ideal(t1_s, roll_rad, roll_rate_rad_s);
  }
  emit_noise(t1_s);
  if (scene_) emit_hot_pixels(t1_s);
  t_s_ = t1_s;
  roll_rad_ = roll_rad;
  rate_rad_s_ = roll_rate_rad_s;
  release(t1_s, out);
}

void EventCamera::advance_ideal(double t1_s, double roll_rad, double roll_rate_rad_s) {
  const double t0 = t_s_;
  const double dt = t1_s - t0;
  const double a0 = roll_rad_, r0 = rate_rad_s_;
  const double a1 = roll_rad, r1 = roll_rate_rad_s;
  const double mean_rate = std::abs(a1 - a0) / dt;
  const double rate_bound = std::max({std::abs(r0), std::abs(r1), mean_rate}) * 1.5;
  const double max_dbeta = config_.max_step_px / r_corner_px_;
  if (rate_bound * dt > 0.0) {
    const int n = std::max(1, static_cast<int>(std::ceil(rate_bound * dt / max_dbeta)));
    auto hermite = [&](double tau) {  // tau in [0, 1]
      const double t2 = tau * tau, t3 = t2 * tau;
      return (2 * t3 - 3 * t2 + 1) * a0 + (t3 - 2 * t2 + tau) * dt * r0 + (-2 * t3 + 3 * t2) * a1 + (t3 - t2) * dt * r1;
    };
    double prev_beta = -a0;
    for (int i = 1; i <= n; ++i) {
      const double tau = static_cast<double>(i) / n;
      const double beta = -hermite(tau);
      if (beta != prev_beta) substep(t0 + dt * (i - 1) / n, t0 + dt * tau, prev_beta, beta);
      prev_beta = beta;
    }
  }
}

void EventCamera::emit_noise(double t1_s) {
  // Background activity: one Poisson process over all pixels.
  const double total_noise_hz = config_.noise_rate_hz * config_.geometry.pixel_count();
  while (next_noise_s_ < t1_s) {
    const std::uint32_t idx = rng_.below(config_.geometry.pixel_count());
    const bool on = rng_.uniform() < config_.noise_on_fraction;
    double t = next_noise_s_;
    if (config_.jitter_mean_us > 0.0) t += rng_.exponential(config_.jitter_mean_us * 1e-6);
    events::Event e;
    e.t_us = static_cast<events::CameraTimeUs>(std::floor(t * 1e6));
    e.x = static_cast<std::int16_t>(idx % config_.geometry.width);
    e.y = static_cast<std::int16_t>(idx / config_.geometry.width);
    e.polarity = on != config_.on_is_darker ? 1 : 0;
    held_.push_back(e);
    ++stats_.noise_events;
    next_noise_s_ += rng_.exponential(1.0 / total_noise_hz);
  }
}

void EventCamera::release(double t1_s, std::vector<events::Event>& out) {
  const auto limit = static_cast<events::CameraTimeUs>(std::floor(t1_s * 1e6 + 1e-6));
  std::sort(held_.begin(), held_.end(), [](const events::Event& a, const events::Event& b) {
    if (a.t_us != b.t_us) return a.t_us < b.t_us;
    if (a.y != b.y) return a.y < b.y;
    return a.x < b.x;
  });
  const auto split = std::lower_bound(held_.begin(), held_.end(), limit,
                                      [](const events::Event& e, events::CameraTimeUs t) { return e.t_us < t; });
  out.insert(out.end(), held_.begin(), split);
  held_.erase(held_.begin(), split);
}

}  // namespace horizon::sim
