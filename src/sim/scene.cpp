// src/sim/scene.cpp — the irradiance of the non-ideal scenes (see scene.hpp).
#include "horizon/sim/scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "horizon/sim/rng.hpp"
#include "horizon/units.hpp"

namespace horizon::sim {
namespace {

double normal_cdf(double z) noexcept { return 0.5 * std::erfc(-z * 0.7071067811865476); }

[[noreturn]] void bad(const std::string& field, const std::string& what) {
  throw std::invalid_argument("scene." + field + ": " + what);
}

/// Ideal (undistorted) pixel position of sensor pixel (x, y): the inverse of the
/// radial-tangential model by fixed-point iteration (as OpenCV's undistortPoints).
void undistort(const LensDistortion& l, double x, double y, double& xi, double& yi) noexcept {
  const double xd = (x - l.cx) / l.fx;
  const double yd = (y - l.cy) / l.fy;
  double xn = xd, yn = yd;
  for (int it = 0; it < 30; ++it) {
    const double r2 = xn * xn + yn * yn;
    const double radial = 1.0 + r2 * (l.k1 + r2 * (l.k2 + r2 * l.k3));
    const double dx = 2.0 * l.p1 * xn * yn + l.p2 * (r2 + 2.0 * xn * xn);
    const double dy = l.p1 * (r2 + 2.0 * yn * yn) + 2.0 * l.p2 * xn * yn;
    xn = (xd - dx) / radial;
    yn = (yd - dy) / radial;
  }
  xi = l.fx * xn + l.cx;
  yi = l.fy * yn + l.cy;
}

}  // namespace

LensDistortion parse_calibration(std::string_view text, std::string_view source) {
  std::string clean;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
    }
    if (i < text.size()) clean.push_back(text[i]);
  }
  std::istringstream in(clean);
  double v[9];
  for (int i = 0; i < 9; ++i) {
    if (!(in >> v[i]) || !std::isfinite(v[i])) {
      throw std::invalid_argument(std::string(source) + ": expected 9 numbers fx fy cx cy k1 k2 p1 p2 k3, got " +
                                  std::to_string(i));
    }
  }
  std::string extra;
  if (in >> extra) throw std::invalid_argument(std::string(source) + ": more than 9 numbers ('" + extra + "')");
  if (!(v[0] > 0.0) || !(v[1] > 0.0)) throw std::invalid_argument(std::string(source) + ": fx and fy must be > 0");
  LensDistortion l;
  l.enabled = true;
  l.fx = v[0], l.fy = v[1], l.cx = v[2], l.cy = v[3];
  l.k1 = v[4], l.k2 = v[5], l.p1 = v[6], l.p2 = v[7], l.k3 = v[8];
  return l;
}

namespace {
constexpr std::array<std::pair<std::string_view, DiskPattern>, 3> kPatterns{
    {{"half", DiskPattern::kHalf}, {"spokes", DiskPattern::kSpokes}, {"sectors", DiskPattern::kSectors}}};
}  // namespace

DiskPattern parse_disk_pattern(std::string_view name) {
  for (const auto& [n, p] : kPatterns) {
    if (n == name) return p;
  }
  throw std::invalid_argument("unknown disk pattern '" + std::string(name) + "' (expected half, spokes or sectors)");
}

std::string_view disk_pattern_name(DiskPattern p) noexcept {
  for (const auto& [n, q] : kPatterns) {
    if (q == p) return n;
  }
  return "?";
}

bool SceneConfig::ideal() const noexcept {
  return pattern == DiskPattern::kHalf && disk_dx_px == 0.0 && disk_dy_px == 0.0 && disk_radius_px == 0.0 &&
         distractors.empty() && flicker_hz == 0.0 && hot_pixels == 0 && !lens.enabled;
}

void SceneConfig::validate() const {
  if (pattern == DiskPattern::kSpokes && (spokes < 1 || spokes > 64)) bad("spokes", "must be in [1, 64]");
  if (pattern == DiskPattern::kSectors && (spokes < 2 || spokes > 64 || spokes % 2 != 0)) {
    bad("spokes", "sectors need an even count in [2, 64]");
  }
  if (!(spoke_width_px > 0.0) || !std::isfinite(spoke_width_px)) bad("spoke_width_px", "must be > 0");
  if (!std::isfinite(disk_dx_px) || !std::isfinite(disk_dy_px)) bad("disk_dx_px/disk_dy_px", "must be finite");
  if (!(disk_radius_px >= 0.0) || !std::isfinite(disk_radius_px)) bad("disk_radius_px", "must be >= 0");
  if (!(background_level > 0.0 && background_level <= 1.0)) bad("background_level", "must be in (0, 1]");
  if (!(texture_scale_px >= 1.0) || !std::isfinite(texture_scale_px)) bad("texture_scale_px", "must be >= 1");
  if (!(texture_contrast >= 0.0 && texture_contrast <= 3.0)) bad("texture_contrast", "must be in [0, 3]");
  if (distractors.size() > 8) bad("distractors", "at most 8");
  for (const Distractor& d : distractors) {
    if (!std::isfinite(d.x_px) || !std::isfinite(d.y_px) || !std::isfinite(d.angle_deg)) {
      bad("distractor", "position and angle must be finite");
    }
    if (!(d.length_px > 0.0) || !(d.width_px > 0.0)) bad("distractor", "length and width must be > 0");
    if (!(d.jitter_px >= 0.0) || !(d.jitter_hz >= 0.0)) bad("distractor", "jitter must be >= 0");
    if (!(d.dark_ratio == 0.0 || d.dark_ratio > 1.0)) bad("distractor", "dark_ratio must be 0 or > 1");
  }
  if (!(flicker_hz >= 0.0 && flicker_hz <= 10000.0)) bad("flicker_hz", "must be in [0, 10000]");
  if (!(flicker_depth > 0.0 && flicker_depth < 1.0)) bad("flicker_depth", "must be in (0, 1)");
  if (hot_pixels < 0) bad("hot_pixels", "must be >= 0");
  if (!(hot_pixel_rate_hz > 0.0 && hot_pixel_rate_hz <= 1e5)) bad("hot_pixel_rate_hz", "must be in (0, 1e5]");
  if (lens.enabled && (!(lens.fx > 0.0) || !(lens.fy > 0.0))) bad("lens", "fx and fy must be > 0");
}

SceneModel::SceneModel(const SceneConfig& scene, const events::SensorGeometry& g, double blur_sigma_px,
                       double white_dark_ratio)
    : config_(scene), sigma_(blur_sigma_px) {
  scene.validate();
  dark_ = 1.0 / white_dark_ratio;
  band_px_ = 3.5 * sigma_;
  const double half = 5.0 * sigma_;
  cdf_s0_ = -half;
  cdf_inv_step_ = 64.0;
  cdf_lut_.resize(static_cast<std::size_t>(std::ceil(2.0 * half * cdf_inv_step_)) + 2);
  for (std::size_t i = 0; i < cdf_lut_.size(); ++i) {
    cdf_lut_[i] = normal_cdf((cdf_s0_ + static_cast<double>(i) / cdf_inv_step_) / sigma_);
  }
  const double cx = g.cx() + scene.disk_dx_px;
  const double cy = g.cy() + scene.disk_dy_px;
  px_.resize(g.pixel_count());
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      double xi = x, yi = y;
      if (scene.lens.enabled) undistort(scene.lens, x, y, xi, yi);
      PixelGeometry& p = px_[static_cast<std::size_t>(y) * g.width + x];
      p.x = static_cast<float>(xi);
      p.y = static_cast<float>(yi);
      p.u = static_cast<float>(xi - cx);
      p.v = static_cast<float>(cy - yi);
      p.r = std::hypot(p.u, p.v);
      max_radius_px_ = std::max(max_radius_px_, static_cast<double>(p.r));
    }
  }
  // Spokes: half-lines at j·360°/k; sectors: the k/2 lines through the centre at j·360°/k.
  const int lines = scene.pattern == DiskPattern::kSpokes ? scene.spokes : scene.spokes / 2;
  for (int j = 0; j < lines; ++j) {
    const double a = 2.0 * units::kPi * j / scene.spokes;
    spoke_cos_.push_back(std::cos(a));
    spoke_sin_.push_back(std::sin(a));
  }
  if (scene.textured_background) {
    texture_n_ = static_cast<std::size_t>(
                     std::ceil(2.0 * (max_radius_px_ + 3.0 * scene.texture_scale_px) / scene.texture_scale_px)) +
                 2;
    Rng rng(scene.seed * 0x9E3779B97F4A7C15ULL + 11);
    texture_grid_.resize(texture_n_ * texture_n_);
    for (float& v : texture_grid_) v = static_cast<float>(2.0 * rng.uniform() - 1.0);
  }
  for (const Distractor& d : scene.distractors) {
    bar_cos_.push_back(std::cos(d.angle_deg * units::kRadPerDeg));
    bar_sin_.push_back(std::sin(d.angle_deg * units::kRadPerDeg));
    max_jitter_speed_ = std::max(max_jitter_speed_, 2.0 * units::kPi * d.jitter_hz * d.jitter_px);
  }
  if (scene.hot_pixels > 0) {
    Rng rng(scene.seed * 0x9E3779B97F4A7C15ULL + 23);
    const auto n = std::min<std::uint32_t>(static_cast<std::uint32_t>(scene.hot_pixels), g.pixel_count());
    while (hot_.size() < n) {
      const std::uint32_t i = rng.below(g.pixel_count());
      if (std::find(hot_.begin(), hot_.end(), i) == hot_.end()) hot_.push_back(i);
    }
  }
}

double SceneModel::pattern_distance(double qu, double qv, double r) const noexcept {
  switch (config_.pattern) {
    case DiskPattern::kHalf: return qv;
    case DiskPattern::kSectors: {
      double d = std::numeric_limits<double>::infinity();
      bool white = true;
      for (std::size_t j = 0; j < spoke_cos_.size(); ++j) {
        const double s = -spoke_sin_[j] * qu + spoke_cos_[j] * qv;
        d = std::min(d, std::abs(s));
        white = white == (s >= 0.0);
      }
      return white ? d : -d;
    }
    case DiskPattern::kSpokes: {
      double d = std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < spoke_cos_.size(); ++j) {
        const double along = spoke_cos_[j] * qu + spoke_sin_[j] * qv;
        const double perp = std::abs(-spoke_sin_[j] * qu + spoke_cos_[j] * qv);
        d = std::min(d, along >= 0.0 ? perp : r);  // behind the centre: the distance to it
      }
      return d - 0.5 * config_.spoke_width_px;
    }
  }
  return qv;
}

double SceneModel::texture(double x, double y) const noexcept {
  // Value noise: random values on a grid of texture_scale_px, smoothstep-blended.
  const double s = config_.texture_scale_px;
  const double half = 0.5 * static_cast<double>(texture_n_ - 2) * s;
  const double gx = std::clamp((x + half) / s, 0.0, static_cast<double>(texture_n_) - 2.001);
  const double gy = std::clamp((y + half) / s, 0.0, static_cast<double>(texture_n_) - 2.001);
  const auto ix = static_cast<std::size_t>(gx);
  const auto iy = static_cast<std::size_t>(gy);
  auto smooth = [](double f) { return f * f * (3.0 - 2.0 * f); };
  const double fx = smooth(gx - static_cast<double>(ix));
  const double fy = smooth(gy - static_cast<double>(iy));
  const float* row0 = texture_grid_.data() + iy * texture_n_ + ix;
  const float* row1 = row0 + texture_n_;
  const double a = row0[0] + fx * (row0[1] - row0[0]);
  const double b = row1[0] + fx * (row1[1] - row1[0]);
  return a + fy * (b - a);
}

double SceneModel::edge_cdf(double s_px) const noexcept {
  const double f = (s_px - cdf_s0_) * cdf_inv_step_;
  if (f <= 0.0) return 0.0;
  const auto i = static_cast<std::size_t>(f);
  if (i + 1 >= cdf_lut_.size()) return 1.0;
  const double w = f - static_cast<double>(i);
  return cdf_lut_[i] + w * (cdf_lut_[i + 1] - cdf_lut_[i]);
}

SceneModel::Pose SceneModel::pose(double alpha_rad, double t_s) const noexcept {
  Pose p;
  p.ca = std::cos(alpha_rad);
  p.sa = std::sin(alpha_rad);
  p.t_s = t_s;
  for (std::size_t i = 0; i < config_.distractors.size(); ++i) {
    const Distractor& d = config_.distractors[i];
    p.shake_px[i] = d.jitter_px * std::sin(2.0 * units::kPi * d.jitter_hz * t_s);
  }
  return p;
}

double SceneModel::distractors_factor(double x, double y, const Pose& pose, bool& near) const noexcept {
  double factor = 1.0;
  for (std::size_t i = 0; i < config_.distractors.size(); ++i) {
    const Distractor& d = config_.distractors[i];
    const double du = x - d.x_px;
    const double dv = d.y_px - y;
    const double perp = std::abs(-bar_sin_[i] * du + bar_cos_[i] * dv - pose.shake_px[i]);
    const double along = std::abs(bar_cos_[i] * du + bar_sin_[i] * dv) - 0.5 * d.length_px;
    const double outside = std::max(perp - 0.5 * d.width_px, along);  // > 0 outside the bar
    const double ratio = d.dark_ratio > 0.0 ? d.dark_ratio : 1.0 / dark_;
    factor *= 1.0 - (1.0 - 1.0 / ratio) * edge_cdf(-outside);
    if (d.jitter_px > 0.0 && std::abs(outside) < band_px_ + 2.0 * d.jitter_px) near = true;
  }
  return factor;
}

SceneModel::Sample SceneModel::sample(std::size_t pixel, const Pose& pose) const noexcept {
  const PixelGeometry& p = px_[pixel];
  // Disk frame: q = R(α)·p (the image turns the disk by β = −α).
  const double qu = pose.ca * p.u - pose.sa * p.v;
  const double qv = pose.sa * p.u + pose.ca * p.v;
  const double s_pat = pattern_distance(qu, qv, p.r);
  const double disk = dark_ + (white_ - dark_) * edge_cdf(s_pat);
  Sample out;
  double slack = p.r > 1e-3 ? std::max(0.0, (std::abs(s_pat) - band_px_) / p.r) : 0.0;
  double irradiance = disk;
  if (config_.disk_radius_px > 0.0) {
    const double s_rim = config_.disk_radius_px - p.r;  // > 0 inside the disk
    double bg = config_.background_level;
    if (config_.textured_background) {
      const double n = config_.texture_turns ? texture(qu, qv) : texture(p.u, p.v);
      bg *= std::exp(config_.texture_contrast * n);
      if (config_.texture_turns && s_rim < band_px_) slack = 0.0;  // texture moves here
    }
    irradiance = bg + (disk - bg) * edge_cdf(s_rim);
    if (s_rim < -band_px_ && !(config_.textured_background && config_.texture_turns)) {
      slack = std::numeric_limits<double>::infinity();  // only the background: nothing turns here
    }
  }
  if (!config_.distractors.empty()) irradiance *= distractors_factor(p.x, p.y, pose, out.every_step);
  out.log_irradiance = std::log(irradiance);
  out.slack_rad = slack;
  return out;
}

double SceneModel::flicker_log(double t_s) const noexcept {
  if (config_.flicker_hz <= 0.0) return 0.0;
  return std::log1p(config_.flicker_depth * std::sin(2.0 * units::kPi * config_.flicker_hz * t_s));
}

double SceneModel::max_flicker_slope() const noexcept {
  if (config_.flicker_hz <= 0.0) return 0.0;
  return 2.0 * units::kPi * config_.flicker_hz * config_.flicker_depth / (1.0 - config_.flicker_depth);
}

}  // namespace horizon::sim
