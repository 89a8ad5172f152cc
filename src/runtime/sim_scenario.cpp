// src/runtime/sim_scenario.cpp — scenario vocabulary → SimLoopConfig.
#include "horizon/runtime/sim_scenario.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include "horizon/units.hpp"

namespace horizon::runtime {
namespace {}

Scenario parse_scenario(std::string_view name) {
  if (name == "hold") return Scenario::kHold;
  if (name == "step") return Scenario::kStep;
  if (name == "spin") return Scenario::kSpin;
  if (name == "ramp") return Scenario::kRamp;
  if (name == "sine") return Scenario::kSine;
  throw std::invalid_argument("unknown scenario '" + std::string(name) + "' (expected hold, step, spin, ramp or sine)");
}

std::string_view scenario_name(Scenario s) noexcept {
  switch (s) {
    case Scenario::kHold: return "hold";
    case Scenario::kStep: return "step";
    case Scenario::kSpin: return "spin";
    case Scenario::kRamp: return "ramp";
    case Scenario::kSine: return "sine";
  }
  return "?";
}

void apply_scenario(const ScenarioOptions& o, SimLoopConfig& c) {
  if (std::isnan(o.max_rate_dps) || (o.max_rate_dps < 0.0 && o.max_rate_dps != -1.0)) {
    throw std::invalid_argument("--max-rate-dps must be >= 0, got " + std::to_string(o.max_rate_dps));
  }
  if (std::isnan(o.amplitude_deg) || (o.amplitude_deg < 0.0 && o.amplitude_deg != -1.0)) {
    throw std::invalid_argument("--amplitude-deg must be >= 0, got " + std::to_string(o.amplitude_deg));
  }
  if (!(o.freq_hz >= 0.0)) throw std::invalid_argument("--freq-hz must be >= 0, got " + std::to_string(o.freq_hz));
  if (std::isnan(o.duration_s) || (o.duration_s <= 0.0 && o.duration_s != -1.0)) {
    throw std::invalid_argument("--duration-s must be > 0, got " + std::to_string(o.duration_s));
  }
  if (!(o.step_time_s >= 0.0)) throw std::invalid_argument("step_time_s must be >= 0");

  const bool est_default = o.scenario == Scenario::kSpin || o.scenario == Scenario::kRamp;
  c.loop = o.loop.value_or(est_default ? SimLoopKind::kEstimate : SimLoopKind::kClosed);
  const bool closed = c.loop == SimLoopKind::kClosed;
  c.profile = sim::ProfileSpec{};
  c.reference = sim::ProfileSpec{};
  double duration = 2.0;
  switch (o.scenario) {
    case Scenario::kHold: c.profile.kind = sim::ProfileKind::kStatic; break;
    case Scenario::kStep: {
      const double a = (o.amplitude_deg < 0.0 ? 90.0 : o.amplitude_deg) * units::kRadPerDeg;
      duration = o.step_time_s + 1.5;
      sim::ProfileSpec step;
      step.kind = sim::ProfileKind::kStep;
      step.step_rad = a;
      step.step_time_s = o.step_time_s;
      if (closed) {
        c.reference = step;  // ideal reference step, disk still
        c.profile.kind = sim::ProfileKind::kStatic;
      } else {
        step.step_blend_s = 0.1;  // the body cannot jump: a 100 ms cosine blend
        c.profile = step;
      }
      break;
    }
    case Scenario::kSpin:
      c.profile.kind = sim::ProfileKind::kSpin;
      c.profile.rate_rad_s = (o.max_rate_dps < 0.0 ? 360.0 : o.max_rate_dps) * units::kRadPerDeg;
      duration = 3.0;
      break;
    case Scenario::kRamp:
      c.profile.kind = sim::ProfileKind::kRamp;
      c.profile.rate_rad_s = (o.max_rate_dps < 0.0 ? 1600.0 : o.max_rate_dps) * units::kRadPerDeg;
      duration = 5.0;
      break;
    case Scenario::kSine:
      c.profile.kind = sim::ProfileKind::kSine;
      c.profile.amplitude_rad = (o.amplitude_deg < 0.0 ? 30.0 : o.amplitude_deg) * units::kRadPerDeg;
      c.profile.freq_hz = o.freq_hz;
      duration = 5.0;
      break;
  }
  c.duration_s = o.duration_s > 0.0 ? o.duration_s : duration;
  if (o.scenario == Scenario::kRamp) c.profile.ramp_s = c.duration_s;
}

const std::vector<std::string>& scene_names() {
  static const std::vector<std::string> names = {
      "disk",    "spokes2",    "spokes4", "spokes8",   "sectors4",   "sectors8", "offcentre", "partial",
      "texture", "distractor", "lens",    "flicker50", "flicker100", "hot",      "noisy",     "lowcontrast"};
  return names;
}

namespace {

/// The scenes' static bar: 30° across the upper right of the view, 10 px wide, shaken 1 px at 15 Hz.
sim::Distractor default_distractor() {
  return sim::Distractor{
      .x_px = 160.0, .y_px = 45.0, .angle_deg = 30.0, .width_px = 10.0, .jitter_px = 1.0, .jitter_hz = 15.0};
}

/// Barrel distortion of a wide DAVIS240C lens (fx = fy = 200 px, principal
/// point 12 px right and 20 px below the centre, k1 = −0.35, k2 = 0.15).
sim::LensDistortion default_lens(const events::SensorGeometry& g) {
  sim::LensDistortion l;
  l.enabled = true;
  l.fx = l.fy = 200.0;
  l.cx = g.cx() + 12.0;
  l.cy = g.cy() + 20.0;
  l.k1 = -0.35;
  l.k2 = 0.15;
  return l;
}

}  // namespace

void apply_scene(const SceneOptions& o, SimLoopConfig& c) {
  sim::SceneConfig& s = c.camera.scene;
  s = sim::SceneConfig{};
  const std::string& n = o.scene;
  if (n == "spokes2" || n == "spokes4" || n == "spokes8") {
    s.pattern = sim::DiskPattern::kSpokes;
    s.spokes = std::stoi(n.substr(6));
  } else if (n == "sectors4" || n == "sectors8") {
    s.pattern = sim::DiskPattern::kSectors;
    s.spokes = std::stoi(n.substr(7));
  } else if (n == "offcentre") {
    s.disk_dx_px = 40.0;
    s.disk_dy_px = -15.0;
    s.disk_radius_px = 75.0;
  } else if (n == "partial") {
    s.disk_dx_px = 85.0;
    s.disk_dy_px = 30.0;
    s.disk_radius_px = 120.0;
  } else if (n == "texture") {
    s.disk_radius_px = 70.0;
    s.textured_background = true;
  } else if (n == "distractor") {
    s.distractors.push_back(default_distractor());
  } else if (n == "lens") {
    s.lens = o.lens ? *o.lens : default_lens(c.camera.geometry);
  } else if (n == "flicker50" || n == "flicker100") {
    s.flicker_hz = n == "flicker50" ? 50.0 : 100.0;
    s.flicker_depth = 0.3;
  } else if (n == "hot") {
    s.hot_pixels = 40;
    s.hot_pixel_rate_hz = 1000.0;
  } else if (n == "noisy") {
    c.camera.noise_rate_hz = 5.0;
  } else if (n == "lowcontrast") {
    c.camera.white_dark_ratio = 1.6;
  } else if (n != "disk") {
    throw std::invalid_argument("unknown scene '" + n + "' (expected one of: disk, spokes2, spokes4, spokes8, " +
                                "sectors4, sectors8, offcentre, partial, texture, distractor, lens, flicker50, " +
                                "flicker100, hot, noisy, lowcontrast)");
  }
  if (o.lens && n != "lens") s.lens = *o.lens;
  if (o.distractor && n != "distractor") s.distractors.push_back(default_distractor());
  c.camera.on_is_darker = o.camera_on_darker;
  s.validate();
}

double nominal_pipeline_delay_us(const SimLoopConfig& c) noexcept {
  return c.camera.latency_us + c.camera.jitter_mean_us + 0.5 * c.transport.early_packet_slices * 125.0 +
         c.transport.usb_latency_us + c.transport.extra_delay_us + c.extra_delay_us;
}

}  // namespace horizon::runtime
