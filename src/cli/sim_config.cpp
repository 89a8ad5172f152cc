// src/cli/sim_config.cpp — TOML → SimSettings with strict key checking.
#include "sim_config.hpp"

#include <toml++/toml.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include "experiment_common.hpp"
#include "horizon/error.hpp"
#include "horizon/units.hpp"

namespace horizon::cli {
namespace {
using Setter = std::function<void(const toml::node&, const std::string& key)>;

[[noreturn]] void fail(const std::string& key, const std::string& what) {
  throw std::invalid_argument(key + ": " + what);
}

/// The problem with `node` as ":LINE: key: what" (the caller puts the file name before it).
[[noreturn]] void fail_at(const toml::node& node, const std::string& key, const std::string& what) {
  const std::string where = std::to_string(node.source().begin.line) + ": ";
  throw std::invalid_argument(where + (key.empty() ? what : key + ": " + what));
}

double as_number(const toml::node& n, const std::string& key) {
  if (auto v = n.value<double>()) {
    if (!std::isfinite(*v)) fail(key, "expected a finite number");
    return *v;
  }
  fail(key, "expected a number");
}

Setter num(double& target, double lo = -INFINITY, bool lo_open = false) {
  return [&target, lo, lo_open](const toml::node& n, const std::string& key) {
    const double v = as_number(n, key);
    if (lo_open ? !(v > lo) : !(v >= lo)) {
      std::ostringstream os;
      os << "must be " << (lo_open ? "> " : ">= ") << lo << ", got " << v;
      fail(key, os.str());
    }
    target = v;
  };
}
Setter deg(double& target_rad) {
  return [&target_rad](const toml::node& n, const std::string& key) {
    target_rad = as_number(n, key) * units::kRadPerDeg;
  };
}
template <class Int>
Setter integer(Int& target, long long lo, long long hi) {
  return [&target, lo, hi](const toml::node& n, const std::string& key) {
    auto v = n.value<long long>();
    if (!n.is_integer() || !v) fail(key, "expected an integer");
    if (*v < lo || *v > hi)
      fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(*v));
    target = static_cast<Int>(*v);
  };
}
Setter boolean(bool& target) {
  return [&target](const toml::node& n, const std::string& key) {
    if (!n.is_boolean()) fail(key, "expected true or false");
    target = *n.value<bool>();
  };
}
Setter text(std::function<void(const std::string&, const std::string&)> f) {
  return [f = std::move(f)](const toml::node& n, const std::string& key) {
    if (!n.is_string()) fail(key, "expected a string");
    f(*n.value<std::string>(), key);
  };
}
Setter quadratic(control::QuadraticThrust& q) {
  return [&q](const toml::node& n, const std::string& key) {
    const toml::array* a = n.as_array();
    if (!a || a->size() != 3) fail(key, "expected [a, b, c] (thrust = a*d^2 + b*d + c, newtons)");
    q.a = as_number(*a->get(0), key);
    q.b = as_number(*a->get(1), key);
    q.c = as_number(*a->get(2), key);
  };
}

/// A string key naming one of two values: "expected 'A' or 'B', got 'v'" otherwise.
template <class E>
Setter choice(E& target, std::pair<const char*, E> a, std::pair<const char*, E> b) {
  return text([&target, a, b](const std::string& v, const std::string& k) {
    if (v == a.first)
      target = a.second;
    else if (v == b.first)
      target = b.second;
    else
      fail(k, std::string("expected '") + a.first + "' or '" + b.first + "', got '" + v + "'");
  });
}

using Setters = std::map<std::string, Setter>;

/// [sim] keys.
void add_sim_keys(Setters& m, SimSettings& s) {
  runtime::SimLoopConfig& c = s.loop;
  runtime::ScenarioOptions& o = s.scenario;
  m["sim.scenario"] = text([&o](const std::string& v, const std::string& k) {
    try {
      o.scenario = runtime::parse_scenario(v);
    } catch (const std::invalid_argument& ex) {
      fail(k, ex.what());
    }
  });
  m["sim.loop"] =
      choice(o.loop, {"estimate", runtime::SimLoopKind::kEstimate}, {"closed", runtime::SimLoopKind::kClosed});
  m["sim.feedback"] =
      choice(c.feedback, {"vision", runtime::SimFeedback::kVision}, {"encoder", runtime::SimFeedback::kEncoder});
  m["sim.max_rate_dps"] = num(o.max_rate_dps, 0.0);
  m["sim.amplitude_deg"] = num(o.amplitude_deg, 0.0);
  m["sim.freq_hz"] = num(o.freq_hz, 0.0);
  m["sim.duration_s"] = num(o.duration_s, 0.0, true);
  m["sim.step_time_s"] = num(o.step_time_s, 0.0);
  m["sim.seed"] = integer(c.seed, 0, std::numeric_limits<long long>::max());
  m["sim.tick_hz"] = num(c.tick_hz, 0.0, true);
  m["sim.world_step_s"] = num(c.world_step_s, 0.0, true);
  m["sim.warmup_s"] = num(c.warmup_s, 0.0);
  m["sim.speed_bin_dps"] = num(c.speed_bin_dps, 0.0, true);
  m["sim.extra_delay_us"] = num(c.extra_delay_us, 0.0);
  m["sim.kalman_input"] = boolean(c.kalman_input);
  m["sim.control_per_packet"] = boolean(c.control_per_packet);
  m["sim.encoder_rate_cutoff_hz"] = num(c.encoder_rate_cutoff_hz, 0.0, true);
  m["sim.settle_band_deg"] = num(c.settle_band_deg, 0.0, true);
  m["sim.initial_body_deg"] = deg(c.initial_body_rad);
  m["sim.profile_csv"] = text([&s](const std::string& v, const std::string&) { s.profile_csv = v; });
}

/// [estimator] keys.
void add_estimator_keys(Setters& m, SimSettings& s) {
  estimate::EstimatorConfig& e = s.loop.estimator;
  m["estimator.mode"] = choice(e.mode, {"paper", estimate::Mode::kPaper}, {"refined", estimate::Mode::kRefined});
  m["estimator.window_events"] = integer(e.window_events, 1, 65534);
  m["estimator.window_us"] = integer(e.window_us, 1, 10'000'000);
  m["estimator.rho_bin_px"] = num(e.rho_bin_px, 0.0, true);
  m["estimator.theta_bin_deg"] = num(e.theta_bin_deg, 0.0, true);
  m["estimator.min_votes"] = integer(e.min_votes, 1, 65534);
  m["estimator.q_angle"] = num(e.q_angle, 0.0);
  m["estimator.q_rate"] = num(e.q_rate, 0.0);
  m["estimator.r_meas"] = num(e.r_meas, 0.0, true);
  m["estimator.gate_deg"] = num(e.gate_deg, 0.0, true);
  m["estimator.latency_compensation_us"] = [&s](const toml::node& n, const std::string& k) {
    s.latency_compensation_us = as_number(n, k);
  };
  m["estimator.polarity_disambiguation"] = boolean(e.polarity_disambiguation);
  m["estimator.polarity_convention"] =
      choice(e.polarity_convention, {"on_brighter", estimate::PolarityConvention::kOnBrighter},
             {"on_darker", estimate::PolarityConvention::kOnDarker});
  m["estimator.hold_line"] = boolean(e.hold_line);
  m["estimator.track_band_px"] = num(e.track_band_px, 0.0, true);
  m["estimator.track_inlier_px"] = num(e.track_inlier_px, 0.0, true);
  m["estimator.track_min_inliers"] = integer(e.track_min_inliers, 3, 65534);
  m["estimator.track_gate_deg"] = num(e.track_gate_deg, 0.0, true);
  m["estimator.ambiguity_ratio"] = num(e.ambiguity_ratio, 0.0, true);
  m["estimator.switch_after_ticks"] = integer(e.switch_after_ticks, 1, 1'000'000);
  m["estimator.refine_inlier_px"] = num(e.refine_inlier_px, 0.0, true);
  // [scene]
  m["scene.name"] = text([&s](const std::string& v, const std::string&) { s.scene.scene = v; });
  m["scene.distractor"] = boolean(s.scene.distractor);
  m["scene.lens_calib"] = text([&s](const std::string& v, const std::string&) { s.lens_calib = v; });
  m["scene.camera_on_darker"] = boolean(s.scene.camera_on_darker);
}

/// [camera] keys.
void add_camera_keys(Setters& m, SimSettings& s) {
  sim::CameraConfig& cam = s.loop.camera;
  m["camera.contrast_on"] = num(cam.contrast_on, 0.0, true);
  m["camera.contrast_off"] = num(cam.contrast_off, 0.0, true);
  m["camera.contrast_sigma"] = num(cam.contrast_sigma, 0.0);
  m["camera.min_contrast"] = num(cam.min_contrast, 0.0, true);
  m["camera.blur_sigma_px"] = num(cam.blur_sigma_px, 0.0, true);
  m["camera.white_dark_ratio"] = num(cam.white_dark_ratio, 1.0, true);
  m["camera.refractory_us"] = num(cam.refractory_us, 0.0);
  m["camera.noise_rate_hz"] = num(cam.noise_rate_hz, 0.0);
  m["camera.noise_on_fraction"] = num(cam.noise_on_fraction, 0.0);
  m["camera.latency_us"] = num(cam.latency_us, 0.0);
  m["camera.jitter_mean_us"] = num(cam.jitter_mean_us, 0.0);
  m["camera.max_step_px"] = num(cam.max_step_px, 0.0, true);
  m["camera.band_sigmas"] = num(cam.band_sigmas, 0.0, true);
  m["camera.random_initial_reference"] = boolean(cam.random_initial_reference);
  m["camera.seed"] = integer(cam.seed, 0, std::numeric_limits<long long>::max());
}

/// [transport] keys.
void add_transport_keys(Setters& m, SimSettings& s) {
  sim::TransportConfig& tr = s.loop.transport;
  m["transport.preset"] = text([&tr](const std::string& v, const std::string& k) {
    // One spelling, as --driver and --transport: low-latency | paper-era (the older
    // low_latency / paper_era still read, so existing files keep working).
    if (v == "low-latency" || v == "low_latency")
      tr = sim::TransportConfig::low_latency();
    else if (v == "paper-era" || v == "paper_era")
      tr = sim::TransportConfig::paper_era();
    else
      fail(k, "expected 'low-latency' or 'paper-era', got '" + v + "'");
  });
  m["transport.early_packet_slices"] = integer(tr.early_packet_slices, 1, 8000);
  m["transport.transfer_bytes"] = integer(tr.transfer_bytes, 16, 1 << 20);
  m["transport.bytes_per_event"] = integer(tr.bytes_per_event, 1, 64);
  m["transport.bytes_per_timestamp"] = integer(tr.bytes_per_timestamp, 0, 64);
  m["transport.usb_latency_us"] = num(tr.usb_latency_us, 0.0);
  m["transport.usb_bandwidth_mb_s"] = num(tr.usb_bandwidth_mb_s, 0.0, true);
  m["transport.container_interval_us"] = num(tr.container_interval_us, 0.0);
  m["transport.container_max_events"] = integer(tr.container_max_events, 0, 1 << 24);
  m["transport.extra_delay_us"] = num(tr.extra_delay_us, 0.0);
}

/// [plant] keys.
void add_plant_keys(Setters& m, SimSettings& s) {
  sim::PlantConfig& pl = s.loop.plant;
  m["plant.inertia_kg_m2"] = num(pl.inertia_kg_m2, 0.0, true);
  m["plant.motor_tau_s"] = num(pl.motor_tau_s, 0.0);
  m["plant.imbalance_torque_nm"] = num(pl.imbalance_torque_nm);
  m["plant.viscous_friction_nm_s"] = num(pl.viscous_friction_nm_s, 0.0);
  m["plant.pendulum_torque_nm"] = num(pl.pendulum_torque_nm);
  m["plant.max_substep_s"] = num(pl.max_substep_s, 0.0, true);
  m["plant.torque_noise_nm"] = num(pl.torque_noise_nm, 0.0);
  m["plant.torque_noise_tau_s"] = num(pl.torque_noise_tau_s, 0.0, true);
  m["plant.seed"] = integer(pl.seed, 0, std::numeric_limits<long long>::max());
  m["plant.rotor0"] = quadratic(pl.rotor[0]);
  m["plant.rotor1"] = quadratic(pl.rotor[1]);
}

/// [encoder] keys.
void add_encoder_keys(Setters& m, SimSettings& s) {
  runtime::SimLoopConfig& c = s.loop;
  m["encoder.bits"] = integer(c.encoder.bits, 8, 16);
  m["encoder.harmonic1_deg"] = num(c.encoder.harmonic1_deg, 0.0);
  m["encoder.harmonic2_deg"] = num(c.encoder.harmonic2_deg, 0.0);
  m["encoder.noise_deg"] = num(c.encoder.noise_deg, 0.0);
  m["encoder.rate_hz"] = num(c.encoder.rate_hz, 0.0, true);
  m["encoder.seed"] = integer(c.encoder.seed, 0, std::numeric_limits<long long>::max());
}

/// [flight_controller] keys.
void add_flight_controller_keys(Setters& m, SimSettings& s) {
  runtime::SimLoopConfig& c = s.loop;
  m["flight_controller.uart_delay_us"] = num(c.flight_controller.uart_delay_us, 0.0);
  m["flight_controller.dshot_delay_us"] = num(c.flight_controller.dshot_delay_us, 0.0);
}

/// [control] keys.
void add_control_keys(Setters& m, SimSettings& s) {
  runtime::SimLoopConfig& c = s.loop;
  m["control.kp"] = num(c.pd.gains.kp, 0.0);
  m["control.kd"] = num(c.pd.gains.kd, 0.0);
  m["control.torque_limit_nm"] = num(c.pd.torque_limit_nm);
  m["control.gains_from_inertia"] = boolean(s.control_from_inertia);
  m["control.inertia_kg_m2"] = num(s.inertia_kg_m2, 0.0, true);
  m["control.tau_s"] = num(s.tau_s, 0.0, true);
  m["control.zeta"] = num(s.zeta, 0.0);
  m["control.arm_m"] = num(c.allocation.arm_m, 0.0, true);
  m["control.base_thrust_n"] = num(c.allocation.base_thrust_n, 0.0);
  m["control.min_thrust_n"] = num(c.allocation.min_thrust_n, 0.0);
  m["control.max_thrust_n"] = num(c.allocation.max_thrust_n, 0.0, true);
}

Setters setters(SimSettings& s) {
  Setters m;
  add_sim_keys(m, s);
  add_estimator_keys(m, s);
  add_camera_keys(m, s);
  add_transport_keys(m, s);
  add_plant_keys(m, s);
  add_encoder_keys(m, s);
  add_flight_controller_keys(m, s);
  add_control_keys(m, s);
  return m;
}

std::string read_file(const std::string& path, const char* what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, not a " + what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open " + what);
  std::ostringstream os;
  os << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read error");
  return os.str();
}

}  // namespace

void load_sim_toml(const std::string& path, SimSettings& settings) {
  const std::string text = runtime::read_config_text(path);
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << path << ":" << e.source().begin.line << ":" << e.source().begin.column << ": " << e.description();
    throw InputError(os.str());
  }
  auto m = setters(settings);
  try {
    // The presets go first so individual keys refine them.
    if (const toml::node* p = root.at_path("sim.preset").node()) {
      if (!p->is_string()) fail_at(*p, "sim.preset", "expected a string");
      const std::string name = *p->value<std::string>();
      if (name != "best" && name != "paper")
        fail_at(*p, "sim.preset", "expected 'best' or 'paper', got '" + name + "'");
      if (!settings.preset_from_flag)
        apply_sim_preset(settings, name == "paper" ? runtime::Preset::kPaper : runtime::Preset::kBest);
    }
    if (const toml::node* p = root.at_path("transport.preset").node()) {
      try {
        m.at("transport.preset")(*p, "transport.preset");
      } catch (const std::invalid_argument& e) {
        fail_at(*p, "", e.what());
      }
    }
    for (const auto& [section, node] : root) {
      const std::string sec(section.str());
      const toml::table* t = node.as_table();
      if (!t) fail_at(node, sec, "expected a [section] table");
      for (const auto& [key, value] : *t) {
        const std::string full = sec + "." + std::string(key.str());
        if (full == "transport.preset" || full == "sim.preset") continue;
        const auto it = m.find(full);
        if (it == m.end()) fail_at(value, full, "unknown key");
        try {
          it->second(value, full);
        } catch (const std::invalid_argument& e) {
          fail_at(value, "", e.what());
        }
      }
    }
  } catch (const std::invalid_argument& e) {
    throw InputError(path + ":" + e.what());
  }
}

void apply_sim_preset(SimSettings& s, runtime::Preset preset) {
  const bool paper = preset == runtime::Preset::kPaper;
  s.preset = preset;
  s.loop.estimator.mode = paper ? estimate::Mode::kPaper : estimate::Mode::kRefined;
  s.loop.transport = paper ? sim::TransportConfig::paper_era() : sim::TransportConfig::low_latency();
  s.loop.flight_controller = paper ? sim::FlightControllerConfig::paper_era() : sim::FlightControllerConfig::horizon();
}

std::string sim_settings_toml(const SimSettings& s) {
  const runtime::SimLoopConfig& c = s.loop;
  const sim::TransportConfig& t = c.transport;
  std::ostringstream o;
  o << "# effective `horizon sim` settings (control step on the " << c.tick_hz << " Hz tick)\n";
  o << "[sim]\n";
  if (s.preset) o << "preset = \"" << runtime::to_string(*s.preset) << "\"\n";
  o << "scenario = \"" << runtime::scenario_name(s.scenario.scenario) << "\"\n";
  o << "loop = \"" << (c.loop == runtime::SimLoopKind::kClosed ? "closed" : "estimate") << "\"\n";
  o << "feedback = \"" << (c.feedback == runtime::SimFeedback::kVision ? "vision" : "encoder") << "\"\n";
  o << "duration_s = " << c.duration_s << "\nseed = " << c.seed << "\ntick_hz = " << c.tick_hz
    << "\nextra_delay_us = " << c.extra_delay_us
    << "\ncontrol_per_packet = " << (c.control_per_packet ? "true" : "false") << "\n\n[estimator]\nmode = \""
    << (c.estimator.mode == estimate::Mode::kPaper ? "paper" : "refined")
    << "\"\nwindow_events = " << c.estimator.window_events << "\nwindow_us = " << c.estimator.window_us
    << "\nrho_bin_px = " << c.estimator.rho_bin_px << "\ntheta_bin_deg = " << c.estimator.theta_bin_deg
    << "\nmin_votes = " << c.estimator.min_votes
    << "\nlatency_compensation_us = " << c.estimator.latency_compensation_us
    << "\n\n[transport]\nearly_packet_slices = " << t.early_packet_slices << "\ntransfer_bytes = " << t.transfer_bytes
    << "\nusb_latency_us = " << t.usb_latency_us << "\ncontainer_interval_us = " << t.container_interval_us
    << "\n\n[flight_controller]\nuart_delay_us = " << c.flight_controller.uart_delay_us
    << "\ndshot_delay_us = " << c.flight_controller.dshot_delay_us << "\n";
  return o.str();
}

void finalize_sim_settings(SimSettings& s) {
  if (!s.lens_calib.empty()) {
    const std::string text = read_file(s.lens_calib, "lens calibration");
    try {
      s.scene.lens = sim::parse_calibration(text, s.lens_calib);
    } catch (const std::invalid_argument& e) {
      throw InputError(e.what());
    }
  }
  try {
    runtime::apply_scenario(s.scenario, s.loop);
    runtime::apply_scene(s.scene, s.loop);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (!s.profile_csv.empty()) {
    const std::string text = read_file(s.profile_csv, "profile CSV");
    try {
      s.loop.recorded_profile = sim::MotionProfile::from_csv(text, s.profile_csv);
    } catch (const std::invalid_argument& e) {
      throw InputError(e.what());
    }
  }
  if (s.control_from_inertia) {
    s.loop.pd.gains = control::gains_from_inertia(s.inertia_kg_m2, s.tau_s, s.zeta);
  }
  if (s.loop.estimator.mode == estimate::Mode::kRefined) {
    s.loop.estimator.latency_compensation_us =
        s.latency_compensation_us.value_or(runtime::nominal_pipeline_delay_us(s.loop));
  } else if (s.latency_compensation_us) {
    s.loop.estimator.latency_compensation_us = *s.latency_compensation_us;
  }
}

namespace {

/// The motion the settings ask for stays within what the simulator renders: the
/// peak disk/body rate (spin, ramp, sine 2π·f·A) ≤ kMaxRateDps, sine f ≤ tick_hz / 10.
void check_motion_bounds(const SimSettings& st) {
  const runtime::ScenarioOptions& o = st.scenario;
  const double tick_hz = st.loop.tick_hz;
  if (o.scenario == runtime::Scenario::kSine) {
    const double f = o.freq_hz, a = o.amplitude_deg < 0 ? 30.0 : o.amplitude_deg;
    if (f > tick_hz / 10.0)
      throw UsageError(fmt::format("--freq-hz (sim.freq_hz): expected a finite number of Hz ≤ {:g}, got {:g} ({})",
                                   tick_hz / 10.0, f, kMaxFreqWhy));
    const double peak = 2.0 * std::numbers::pi * f * a;
    if (peak > kMaxRateDps)
      throw UsageError(
          fmt::format("--freq-hz {:g} with --amplitude-deg {:g}: the sine's peak rate 2π·f·A = {:.0f} deg/s exceeds "
                      "{:g} deg/s ({})",
                      f, a, peak, kMaxRateDps, kMaxRateWhy));
  }
  if (o.max_rate_dps > kMaxRateDps)
    throw UsageError(
        fmt::format("--max-rate-dps (sim.max_rate_dps): expected a finite number of deg/s ≤ {:g}, got {:g} ({})",
                    kMaxRateDps, o.max_rate_dps, kMaxRateWhy));
  if (st.loop.duration_s > kMaxDurationS)
    throw UsageError(
        fmt::format("--duration-s (sim.duration_s): expected a finite number of seconds ≤ {:g}, got {:g} ({})",
                    kMaxDurationS, st.loop.duration_s, kMaxDurationWhy));
}

}  // namespace

SimSettings sim_settings(const SimOptions& fl) {
  SimSettings st;
  // --scenario (default step) is checked first and applied again after the file, which may name one too.
  const auto scenario = [&fl] {
    try {
      return runtime::parse_scenario(fl.scenario.value_or("step"));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--scenario: ") + e.what());
    }
  }();
  st.scenario.scenario = scenario;
  // The preset first (the flag's, else best; a config file's sim.preset replaces best), then the file, then flags.
  if (fl.preset) st.preset_from_flag = true;
  apply_sim_preset(
      st, fl.preset ? choose<runtime::Preset>("--preset", *fl.preset,
                                              {{"best", runtime::Preset::kBest}, {"paper", runtime::Preset::kPaper}})
                    : runtime::Preset::kBest);
  if (!fl.config_path.empty()) load_sim_toml(fl.config_path, st);
  if (fl.scenario) st.scenario.scenario = scenario;
  if (fl.mode)
    st.loop.estimator.mode = choose<estimate::Mode>(
        "--mode", *fl.mode, {{"paper", estimate::Mode::kPaper}, {"refined", estimate::Mode::kRefined}});
  if (fl.loop)
    st.scenario.loop = choose<runtime::SimLoopKind>(
        "--loop", *fl.loop, {{"estimate", runtime::SimLoopKind::kEstimate}, {"closed", runtime::SimLoopKind::kClosed}});
  if (fl.feedback)
    st.loop.feedback = choose<runtime::SimFeedback>(
        "--feedback", *fl.feedback,
        {{"vision", runtime::SimFeedback::kVision}, {"encoder", runtime::SimFeedback::kEncoder}});
  if (fl.fc) st.loop.firmware_in_loop = choose<bool>("--fc", *fl.fc, {{"delayed", false}, {"firmware", true}});
  if (fl.transport)
    st.loop.transport = choose<sim::TransportConfig>(
        "--transport", *fl.transport,
        {{"low-latency", sim::TransportConfig::low_latency()},
         {"paper-era", sim::TransportConfig::paper_era()},
         {"low_latency", sim::TransportConfig::low_latency()},  // the older spelling, still read
         {"paper_era", sim::TransportConfig::paper_era()}});
  if (fl.max_rate_dps) st.scenario.max_rate_dps = at_least("--max-rate-dps", *fl.max_rate_dps, 0.0);
  if (fl.amplitude_deg) st.scenario.amplitude_deg = at_least("--amplitude-deg", *fl.amplitude_deg, 0.0);
  if (fl.freq_hz) st.scenario.freq_hz = at_least("--freq-hz", *fl.freq_hz, 0.0);
  if (fl.duration_s) st.scenario.duration_s = at_least("--duration-s", *fl.duration_s, 0.0, true);
  if (fl.extra_delay_us) st.loop.extra_delay_us = at_least("--extra-delay-us", *fl.extra_delay_us, 0.0);
  if (fl.speed_bin_dps) st.loop.speed_bin_dps = at_least("--speed-bin-dps", *fl.speed_bin_dps, 0.0, true);
  if (fl.seed) st.loop.seed = *fl.seed;
  if (fl.scene) st.scene.scene = *fl.scene;
  if (fl.distractor) st.scene.distractor = true;
  if (fl.camera_on_darker) st.scene.camera_on_darker = true;
  if (fl.lens_calib) st.lens_calib = *fl.lens_calib;
  if (fl.no_hold_line) st.loop.estimator.hold_line = false;
  if (fl.polarity_convention)
    st.loop.estimator.polarity_convention =
        choose<estimate::PolarityConvention>("--polarity-convention", *fl.polarity_convention,
                                             {{"on_brighter", estimate::PolarityConvention::kOnBrighter},
                                              {"on_darker", estimate::PolarityConvention::kOnDarker}});
  finalize_sim_settings(st);
  check_motion_bounds(st);
  return st;
}

nlohmann::json sim_summary_json(const runtime::SimSummary& s, const SimSettings& cfg) {
  // A bin of fewer than exp::kMinBinTicks ticks is not reported; it is listed as too few.
  nlohmann::json bins = nlohmann::json::array(), too_few = nlohmann::json::array();
  for (const auto& b : s.rmse_by_speed) {
    if (b.ticks < exp::kMinBinTicks)
      too_few.push_back({{"speed_dps", b.speed_dps}, {"ticks", b.ticks}});
    else
      bins.push_back({{"speed_dps", b.speed_dps}, {"rmse_deg", b.rmse_deg}, {"ticks", b.ticks}});
  }
  nlohmann::json j = {{"ticks", s.ticks},
                      {"valid_fraction", s.valid_fraction},
                      {"locked_fraction", s.locked_fraction},
                      {"rmse_deg", s.rmse_deg},
                      {"max_abs_error_deg", s.max_abs_error_deg},
                      {"rmse_by_speed", bins},
                      {"rmse_by_speed_too_few", too_few},
                      {"events", s.events},
                      {"packets", s.packets},
                      {"wall_s", s.wall_s},
                      {"scenario", std::string(runtime::scenario_name(cfg.scenario.scenario))},
                      {"mode", cfg.loop.estimator.mode == estimate::Mode::kPaper ? "paper" : "refined"},
                      {"preset", cfg.preset ? std::string(runtime::to_string(*cfg.preset)) : std::string("none")},
                      {"trigger", "tick"},
                      {"loop", cfg.loop.loop == runtime::SimLoopKind::kClosed ? "closed" : "estimate"},
                      {"feedback", cfg.loop.feedback == runtime::SimFeedback::kVision ? "vision" : "encoder"},
                      {"duration_s", cfg.loop.duration_s},
                      {"seed", cfg.loop.seed},
                      {"scene", cfg.scene.scene},
                      {"distractor", cfg.scene.distractor},
                      {"line_switches", s.line_switches},
                      {"side_flips", s.side_flips}};
  if (cfg.loop.loop == runtime::SimLoopKind::kClosed) {
    j["tracking_rmse_deg"] = s.tracking_rmse_deg;
    j["final_error_deg"] = s.final_error_deg;
    if (s.settling_time_s != -1.0 || cfg.loop.reference.kind == sim::ProfileKind::kStep) {
      j["settling_time_s"] = s.settling_time_s;
    }
  }
  return j;
}

}  // namespace horizon::cli
