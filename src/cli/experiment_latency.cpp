// src/cli/experiment_latency.cpp — `horizon experiment latency`: the delay, stage by stage.
//
// Estimation path (pixel → estimate): each device/host stage of the simulated
// driver is measured by ablation — the mean-error delay of a constant-rate
// sweep with that stage at its ideal value is subtracted from the delay with
// all stages on — and the estimator's own share (window age, tick wait,
// Kalman) is the delay with every stage ideal. The parts are summed and
// compared with the delay measured with everything on. Actuation path
// (estimate → thrust) comes from the simulator's flight-controller and plant
// config, and host compute stages from a daemon trace (--trace) if given.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "experiment_common.hpp"
#include "experiment_latency.hpp"
#include "experiment_sim.hpp"
#include "flag_values.hpp"
#include "guarded.hpp"
#include "horizon/analysis/latency_budget.hpp"
#include "horizon/runtime/trace_export.hpp"
#include "horizon/units.hpp"

namespace horizon::cli::exp {
namespace {

/// The mean-error delay of a sweep [ms] and its standard error.
struct SweepDelay {
  double ms = 0.0, stderr_ms = 0.0;
};

SweepDelay sweep_delay(const SimOptions& sim, const RmseSweepOptions& sw, const runtime::SimLoopConfig& cfg,
                       RmseSpeedResult* out = nullptr) {
  // rmse_speed_sim builds its config from SimOptions; run the sweep here on an explicit config.
  RmseSpeedResult res;
  const bool wrap180 = sim.mode == "paper";
  for (std::size_t i = 0; i < sw.rates_dps.size(); ++i) {
    runtime::SimLoopConfig c = cfg;
    c.loop = runtime::SimLoopKind::kEstimate;
    c.profile = {};
    c.profile.kind = sim::ProfileKind::kSpin;
    c.profile.rate_rad_s = sw.rates_dps[i] * units::kRadPerDeg;
    c.duration_s = sw.duration_s;
    c.seed = sim.seed * 1000 + i;
    const TickLog log = run_sim(c);
    const auto e = angle_errors(log, sw.skip_s, wrap180);
    res.points.push_back({sw.rates_dps[i] * units::kRadPerDeg, analysis::rmse(e), e.size()});
    res.point_bias.push_back(analysis::error_stats(e).mean);
  }
  fit_bias(res);
  if (out) *out = res;
  return res.bias_ok ? SweepDelay{res.bias_fit.b * 1e3, res.bias_fit.se_b * 1e3} : SweepDelay{};
}

/// Standard error of a difference of two fitted delays, taken as independent
/// (the sweeps share seeds, so this is an upper bound).
double diff_stderr(double a, double b) { return std::sqrt(a * a + b * b); }

/// A device/host stage measured by ablation: the sweep with `apply` (the stage ideal) against the sweep with all on.
struct Ablation {
  const char* name;
  std::function<void(runtime::SimLoopConfig&)> apply;
  bool active;
  std::string note;
};

// Ideal versions of each stage (what is left when it costs nothing).
void ideal_flush(runtime::SimLoopConfig& c) { c.transport.early_packet_slices = 1; }
void ideal_usb(runtime::SimLoopConfig& c) {
  c.transport.usb_latency_us = 0.0;
  c.transport.usb_bandwidth_mb_s = 1e6;
}
void ideal_batch(runtime::SimLoopConfig& c) {
  c.transport.container_interval_us = 0.0;
  c.transport.container_max_events = 0;
}

std::vector<Ablation> ablations(const runtime::SimLoopConfig& full) {
  const auto ideal_extra = [](runtime::SimLoopConfig& c) {
    c.estimator.window_us -= static_cast<std::int64_t>(std::llround(c.extra_delay_us));
    c.extra_delay_us = 0.0;
  };
  const auto& t = full.transport;
  // A paced host loop hides the device/host stages behind its fixed lag: every
  // event reaches the estimator at t + lag. Its stage is that lag (a model
  // value: the worst-case delivery delay), and the stages inside it are listed
  // in its note instead of being ablated.
  const bool paced = t.paced_lag_us > 0.0;
  return {
      {"device flush (early packet)", ideal_flush, !paced && t.early_packet_slices > 1,
       std::to_string(t.early_packet_slices) + " × 125 µs vs 1 slice; closed form P/2 = " +
           fmt(analysis::periodic_release_mean_wait_s(t.early_packet_slices * 125e-6) * 1e3, 3) + " ms"},
      {"USB transfer", ideal_usb, !paced,
       fmt(t.usb_latency_us, 0) + " µs fixed + bus time at " + fmt(t.usb_bandwidth_mb_s, 0) + " MB/s, " +
           std::to_string(t.transfer_bytes) + " B transfers"},
      {"host batching (packet containers)", ideal_batch,
       !paced && (t.container_interval_us > 0 || t.container_max_events > 0),
       t.container_interval_us > 0
           ? "containers committed every " + fmt(t.container_interval_us / 1000, 1) +
                 " ms; closed form mean wait P/2 = " + fmt(t.container_interval_us / 2000, 2) + " ms"
           : std::string("per-transfer packets")},
      {"injected extra delay", ideal_extra, full.extra_delay_us > 0,
       fmt(full.extra_delay_us / 1000, 2) + " ms injected"},
  };
}

/// Sensor, paced lag (a model value), the ablated stages and the estimator's share; `full` is the all-on config.
void add_estimation_stages(const SimOptions& sim, const RmseSweepOptions& sw, const runtime::SimLoopConfig& full,
                           LatencyResult& r) {
  const auto& t = full.transport;
  // A paced host loop hides the device/host stages behind its fixed lag (see ablations()).
  const bool paced = t.paced_lag_us > 0.0;
  std::vector<Ablation> abl = ablations(full);
  const double sensor_ms = (full.camera.latency_us + full.camera.jitter_mean_us) / 1000.0;
  r.budget.add({"sensor (pixel latency + arbitration)", sensor_ms, 0.0, analysis::StageSource::kModel,
                analysis::StagePath::kEstimation,
                "camera model: " + fmt(full.camera.latency_us, 0) + " µs latency + " +
                    fmt(full.camera.jitter_mean_us, 1) + " µs mean jitter (timestamps carry it)"});
  runtime::SimLoopConfig ideal = full;
  if (paced) {
    r.budget.add({"paced host loop (worst-case delivery lag)", t.paced_lag_us / 1000.0, 0.0,
                  analysis::StageSource::kModel, analysis::StagePath::kEstimation,
                  "container " + fmt(t.container_interval_us / 1000, 2) + " + early packet " +
                      fmt(0.125 * t.early_packet_slices, 3) + " + USB " + fmt(t.usb_latency_us / 1000, 3) +
                      " + bus time of a " + std::to_string(t.transfer_bytes) + " B transfer " +
                      fmt(static_cast<double>(t.transfer_bytes) / t.usb_bandwidth_mb_s / 1000, 3) + " ms"});
    // What is left without the loop's lag: the estimator on an ideal transport.
    ideal.estimator.window_us -= static_cast<std::int64_t>(std::llround(t.paced_lag_us));
    ideal.transport.paced_lag_us = 0.0;
    ideal_flush(ideal);
    ideal_usb(ideal);
    ideal_batch(ideal);
  }
  for (auto& a : abl) {
    if (!a.active) continue;
    runtime::SimLoopConfig c = full;
    a.apply(c);
    a.apply(ideal);
    progress(sim, std::string("latency [") + r.label + "]: without " + a.name);
    const SweepDelay d = sweep_delay(sim, sw, c);
    const double without = d.ms;
    r.budget.add({a.name, r.measured_ms - without, 0.0, analysis::StageSource::kSimulator,
                  analysis::StagePath::kEstimation,
                  "ablation: " + fmt(r.measured_ms, 3) + " − " + fmt(without, 3) + " ms; " + a.note,
                  diff_stderr(r.measured_stderr_ms, d.stderr_ms)});
  }
  progress(sim, "latency [" + r.label + "]: every device stage ideal");
  RmseSpeedResult ideal_sweep;
  const SweepDelay ideal_d = sweep_delay(sim, sw, ideal, &ideal_sweep);
  const double ideal_ms = ideal_d.ms;
  // The ideal transport still has a 1-slice flush and the camera's latency; the rest is the estimator.
  r.budget.add({"estimator (window age + tick wait + Kalman)", ideal_ms - sensor_ms, 0.0,
                analysis::StageSource::kSimulator, analysis::StagePath::kEstimation,
                "delay with every device stage ideal (" + fmt(ideal_ms, 3) +
                    " ms) minus the sensor; Kalman group delay "
                    "at 10 rad/s (closed form) " +
                    fmt(analysis::kalman_group_delay_s(full.estimator.q_angle, full.estimator.q_rate,
                                                       full.estimator.r_meas, 1.0 / full.tick_hz, 10.0) *
                            1e3,
                        3) +
                    " ms",
                ideal_d.stderr_ms});
}

/// Actuation path: estimate → thrust (model values of the simulator).
void add_actuation_stages(const runtime::SimLoopConfig& full, LatencyResult& r) {
  const double tick_ms = 1000.0 / full.tick_hz;
  if (full.control_per_packet && full.transport.container_interval_us > 0.0) {
    // --host-loop container: the control step runs once per packet container and
    // the command (with the reference and the reading it came from) is held.
    r.budget.add({"container hold (control step once per container)", full.transport.container_interval_us / 2000.0,
                  0.0, analysis::StageSource::kModel, analysis::StagePath::kActuation,
                  "zero-order hold of the command between containers (every " +
                      fmt(full.transport.container_interval_us / 1000.0, 1) + " ms): half the interval"});
  } else {
    r.budget.add({"tick hold (command held for one tick)", tick_ms / 2, 0.0, analysis::StageSource::kModel,
                  analysis::StagePath::kActuation,
                  full.control_per_packet
                      ? "zero-order hold of the command; per-transfer packets arrive about every tick"
                      : "zero-order hold of the 1 kHz command: half a tick"});
  }
  r.budget.add(
      {"UART frame", full.flight_controller.uart_delay_us / 1000, 0.0, analysis::StageSource::kModel,
       analysis::StagePath::kActuation,
       full.flight_controller.uart_delay_us > 200.0
           ? "paper-era frame rate (≤ 4.1 kHz, ≈ 11 bytes at 460800 baud) + driver slack (flight-controller model)"
           : "10-byte frame at 921600 baud + driver slack (flight-controller model)"});
  r.budget.add({"firmware + DShot150 frame", full.flight_controller.dshot_delay_us / 1000, 0.0,
                analysis::StageSource::kModel, analysis::StagePath::kActuation,
                "one DShot150 frame is " + fmt(analysis::dshot_frame_s(150000) * 1e6, 1) + " µs"});
  r.motor_tau_ms = full.plant.motor_tau_s * 1000;
  r.encoder_filter_ms = 1000.0 / (2 * units::kPi * full.encoder_rate_cutoff_hz);
}

/// --trace: host compute stages from a daemon trace (Chrome JSON or `horizon trace --json`).
void add_trace_stages(const std::string& trace_path, LatencyResult& r) {
  const std::string text = read_text(trace_path);
  nlohmann::json tj;
  try {
    tj = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw InputError(trace_path + ": not JSON: " + e.what());
  }
  std::vector<std::pair<std::string, double>> stage_us;
  if (tj.contains("traceEvents")) {
    const auto spans = runtime::read_chrome_trace(trace_path);
    const auto b = runtime::compute_budget(spans);
    for (const auto& s : b.stages) stage_us.emplace_back(s.name, s.count ? s.mean_ns / 1e3 : -1.0);
    for (const auto& s : b.end_to_end) {
      if (s.count > 0) r.trace_end_to_end_us[s.name] = s.mean_ns / 1e3;
    }
  } else if (tj.contains("stages") && tj["stages"].is_array()) {
    for (const auto& s : tj["stages"]) {
      if (!s.contains("name") || !s.contains("mean_us")) throw InputError(trace_path + ": stage without name/mean_us");
      stage_us.emplace_back(s["name"].get<std::string>(), s.value("count", 1) ? s["mean_us"].get<double>() : -1.0);
    }
    if (tj.contains("end_to_end")) {
      for (const auto& s : tj["end_to_end"]) {
        if (s.value("count", 0) > 0) r.trace_end_to_end_us[s.value("name", "?")] = s.value("mean_us", 0.0);
      }
    }
  } else {
    throw InputError(trace_path + ": neither a Chrome trace (traceEvents) nor `horizon trace --json` output (stages)");
  }
  for (const auto& [name, us] : stage_us) {
    if (us < 0) continue;
    const bool actuation =
        name == "pd_alloc" || name == "frame_encode" || name == "uart_submit" || name == "uart_complete";
    const bool estimation = name == "decode" || name == "window_hough" || name == "peak_kalman";
    if (!actuation && !estimation) continue;
    r.host.push_back({"host " + name, us / 1000.0, 0.0, analysis::StageSource::kTrace,
                      actuation ? analysis::StagePath::kActuation : analysis::StagePath::kEstimation,
                      "mean span duration in " + trace_path});
  }
}

}  // namespace

LatencyResult latency_sim(const SimOptions& sim, const RmseSweepOptions& sw, const std::string& trace_path) {
  LatencyResult r;
  r.label = sim.driver + (sim.window_ref == "newest" ? " (window from newest event)" : "") +
            (sim.host_loop == "paced" ? " (paced host loop)" : "") +
            (sim.extra_delay_ms > 0 ? " +" + fmt(sim.extra_delay_ms, 1) + " ms" : "");
  const runtime::SimLoopConfig full = base_sim_config(sim);
  progress(sim, "latency [" + r.label + "]: all stages on");
  const SweepDelay all_on = sweep_delay(sim, sw, full, &r.sweep);
  r.measured_ms = all_on.ms;
  r.measured_stderr_ms = all_on.stderr_ms;
  add_estimation_stages(sim, sw, full, r);
  r.estimation_ms = r.budget.total_ms(analysis::StagePath::kEstimation);
  r.check = analysis::check_budget(r.estimation_ms, r.measured_ms, 0.5);
  add_actuation_stages(full, r);
  if (!trace_path.empty()) add_trace_stages(trace_path, r);
  r.actuation_ms = r.budget.total_ms(analysis::StagePath::kActuation);
  return r;
}

nlohmann::json to_json(const LatencyResult& r) {
  nlohmann::json st = nlohmann::json::array();
  for (const auto& s : r.budget.stages) {
    st.push_back({{"name", s.name},
                  {"mean_ms", s.mean_ms},
                  {"stderr_ms", s.stderr_ms},
                  {"resolved", s.resolved()},
                  {"source", analysis::to_string(s.source)},
                  {"path", analysis::to_string(s.path)},
                  {"note", s.note}});
  }
  nlohmann::json host = nlohmann::json::array();
  for (const auto& s : r.host) {
    host.push_back({{"name", s.name},
                    {"mean_ms", s.mean_ms},
                    {"source", "trace"},
                    {"path", analysis::to_string(s.path)},
                    {"note", s.note}});
  }
  return {{"label", r.label},
          {"stages", st},
          {"host_trace_stages", host},
          {"trace_end_to_end_us", r.trace_end_to_end_us},
          {"estimation_budget_ms", r.estimation_ms},
          {"measured_estimation_ms", r.measured_ms},
          {"measured_estimation_stderr_ms", r.measured_stderr_ms},
          {"difference_ms", r.check.difference_ms},
          {"adds_up_within_0_5_ms", r.check.within},
          {"actuation_budget_ms", r.actuation_ms},
          {"motor_lag_tau_ms", r.motor_tau_ms},
          {"encoder_rate_filter_ms", r.encoder_filter_ms},
          {"sweep", to_json(r.sweep)}};
}

nlohmann::json latency_plot_json(const std::vector<LatencyResult>& rs) {
  nlohmann::json j = {{"budgets", nlohmann::json::array()}};
  for (const auto& r : rs) {
    nlohmann::json b = {{"label", r.label}, {"stages", nlohmann::json::array()}};
    for (const auto& s : r.budget.stages) {
      if (s.path == analysis::StagePath::kEstimation)
        b["stages"].push_back(
            {{"name", s.name}, {"mean_ms", s.mean_ms}, {"stderr_ms", s.stderr_ms}, {"resolved", s.resolved()}});
    }
    b["measured_ms"] = {{"measured (mean-error slope)", r.measured_ms}};
    b["measured_stderr_ms"] = {{"measured (mean-error slope)", r.measured_stderr_ms}};
    j["budgets"].push_back(b);
  }
  return j;
}

void print_latency(const LatencyResult& r) {
  std::printf("Latency budget (%s):\n", r.label.c_str());
  std::printf("  %-46s %9s  %-10s %s\n", "stage", "ms", "source", "how");
  for (const auto& s : r.budget.stages) {
    if (s.path != analysis::StagePath::kEstimation) continue;
    if (!s.resolved()) {
      std::printf("  %-46s %9s  %-10s not resolved: %.3f ± %.3f ms; %s\n", s.name.c_str(), "—",
                  analysis::to_string(s.source), s.mean_ms, s.stderr_ms, s.note.c_str());
      continue;
    }
    std::printf("  %-46s %9.3f  %-10s %s\n", s.name.c_str(), s.mean_ms, analysis::to_string(s.source), s.note.c_str());
  }
  std::printf("  %-46s %9.3f\n", "= estimation path (sum)", r.estimation_ms);
  std::printf("  %-46s %9.3f  -> difference %+.3f ms (%s 0.5 ms)\n", "  measured (mean-error slope, all on)",
              r.measured_ms, r.check.difference_ms, r.check.within ? "within" : "NOT within");
  for (const auto& s : r.budget.stages) {
    if (s.path != analysis::StagePath::kActuation) continue;
    std::printf("  %-46s %9.3f  %-10s %s\n", s.name.c_str(), s.mean_ms, analysis::to_string(s.source), s.note.c_str());
  }
  std::printf("  %-46s %9.3f\n", "= actuation path (sum, excl. motor lag)", r.actuation_ms);
  std::printf("  %-46s %9.3f  (first-order lag: appears as the Bode pole T, not as Td)\n", "motor lag τm",
              r.motor_tau_ms);
  for (const auto& s : r.host) std::printf("  %-46s %9.4f  trace      %s\n", s.name.c_str(), s.mean_ms, s.note.c_str());
  for (const auto& [k, v] : r.trace_end_to_end_us)
    std::printf("  trace end-to-end %-29s %9.4f ms\n", k.c_str(), v / 1000);
}

void setup_latency(CLI::App* parent, int& exit_code) {
  struct Opts {
    SimOptions sim;
    RmseSweepOptions sweep;
    std::string trace;
    bool both = false;
    OutputFlags out;
  };
  auto o = std::make_shared<Opts>();
  o->sweep.rates_dps = {200, 400, 600, 800, 1000};
  o->sweep.duration_s = 1.0;
  CLI::App* c = parent->add_subcommand(
      "latency", "latency budget pixel → thrust, stage by stage, checked against the measured delay");
  add_sim_flags(c, o->sim);
  add_rate_sweep_flags(c, o->sweep, "constant rates of each ablation sweep [°/s]", "seconds per rate");
  c->add_option("--trace", o->trace, "daemon trace: `horizon run --trace` Chrome JSON or `horizon trace --json` output")
      ->each(input_path);
  c->add_flag("--both", o->both, "budget both driver presets (paper-era and low-latency)");
  add_output_flags(c, o->out);
  on_run(c, exit_code, [o] {
    std::vector<LatencyResult> rs;
    std::vector<std::string> drivers =
        o->both ? std::vector<std::string>{"paper-era", "low-latency"} : std::vector<std::string>{o->sim.driver};
    for (const auto& d : drivers) {
      SimOptions s = o->sim;
      s.driver = d;
      rs.push_back(latency_sim(s, o->sweep, o->trace));
    }
    nlohmann::json j = {{"budgets", nlohmann::json::array()}};
    for (const auto& r : rs) j["budgets"].push_back(to_json(r));
    if (!o->out.plot_dir.empty()) {
      plot_or_warn("experiment latency", "plot_latency.py", o->out.plot_dir, "latency", latency_plot_json(rs));
    }
    if (!emit_json(o->out, j)) {
      for (const auto& r : rs) print_latency(r);
    }
    return 0;
  });
}

}  // namespace horizon::cli::exp
