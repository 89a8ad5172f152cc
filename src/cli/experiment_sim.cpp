// src/cli/experiment_sim.cpp — the experiments' simulation runs on runtime::SimLoop.
#include "experiment_sim.hpp"

#include "command_files.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <stdexcept>
#include <tuple>

#include "flag_values.hpp"
#include "horizon/analysis/metrics.hpp"
#include "horizon/units.hpp"
#include "sim_config.hpp"

namespace horizon::cli::exp {

void add_rate_sweep_flags(CLI::App* sub, RmseSweepOptions& sweep, const char* rates_help, const char* duration_help) {
  sub->add_option("--rates-dps", sweep.rates_dps, rates_help)
      ->delimiter(',')
      ->capture_default_str()
      ->check(number(kSimRate));
  sub->add_option("--duration-s", sweep.duration_s, duration_help)->capture_default_str()->check(number(kSimSeconds));
}

void add_sim_flags(CLI::App* sub, SimOptions& o) {
  sub->add_option("--driver", o.driver, "camera driver settings: paper-era (libcaer defaults) | low-latency (horizon)")
      ->capture_default_str();
  // µs, as `horizon sim --extra-delay-us` and the key sim.extra_delay_us (one spelling per setting).
  sub->add_option_function<double>(
         "--extra-delay-us", [&o](const double& us) { o.extra_delay_ms = us / 1000.0; },
         "inject this extra camera→host delay [µs] (default 0)")
      ->check(number({"microseconds", 0.0, 1e6, false, "a second of delay; the estimator's window is 3 ms"}));
  sub->add_option("--mode", o.mode, "estimator mode: paper | refined")->capture_default_str();
  sub->add_option("--seed", o.seed, "simulation seed")->capture_default_str();
  sub->add_option("--config", o.config, "`horizon sim` TOML config applied before the flags (default: none)")
      ->each(input_path);
  sub->add_option(
         "--window-ref", o.window_ref,
         "estimator window cap measured from the tick (horizon) or, emulated, from the newest event (paper-style)")
      ->capture_default_str();
  sub->add_option(
         "--host-loop", o.host_loop,
         "immediate (packets reach the estimator on arrival) | paced (host loop paced in camera time behind the "
         "driver's worst-case delivery delay) | container (as immediate, but the control step — encoder read, PD, "
         "command — runs only when a packet container arrives, and the command is held in between)")
      ->capture_default_str();
  sub->add_option(
         "--actuator", o.actuator,
         "UART → flight controller → DShot chain: auto (follows --driver) | paper-era (4.1 kHz frames) | horizon")
      ->capture_default_str();
  sub->add_flag("--quiet", o.quiet, "no progress lines on stderr");
}

sim::TransportConfig driver_preset(const std::string& name) {
  if (name == "paper-era" || name == "paper") return sim::TransportConfig::paper_era();
  if (name == "low-latency" || name == "horizon") return sim::TransportConfig::low_latency();
  throw UsageError("--driver: unknown preset '" + name + "' (expected paper-era or low-latency)");
}

runtime::SimLoopConfig base_sim_config(const SimOptions& o) {
  SimSettings s;
  if (!o.config.empty()) load_sim_toml(o.config, s);
  runtime::SimLoopConfig c = s.loop;
  c.transport = driver_preset(o.driver);
  const bool paper_driver = o.driver == "paper-era" || o.driver == "paper";
  if (o.actuator == "paper-era" || (o.actuator == "auto" && paper_driver)) {
    c.flight_controller = sim::FlightControllerConfig::paper_era();
  } else if (o.actuator == "horizon" || o.actuator == "auto") {
    if (o.actuator == "horizon") c.flight_controller = sim::FlightControllerConfig::horizon();
  } else {
    throw UsageError("--actuator: unknown value '" + o.actuator + "' (expected auto, paper-era or horizon)");
  }
  if (!(o.extra_delay_ms >= 0.0)) throw UsageError("--extra-delay-us must be ≥ 0");
  c.extra_delay_us = o.extra_delay_ms * 1000.0;
  // The estimator caps its window at window_us before the tick. An injected
  // transport delay d would push every event past that cap, so the cap moves by
  // d: the estimator then holds the events it would hold without the delay.
  std::int64_t widen_us = static_cast<std::int64_t>(std::llround(c.extra_delay_us));
  if (o.host_loop == "paced") {
    // The loop steps one tick of camera time per tick, behind by the worst-case
    // delivery delay of the driver (it must never wait for a container).
    c.transport.paced_lag_us = c.transport.paced_lag_worst_case_us();
    widen_us += static_cast<std::int64_t>(std::llround(c.transport.paced_lag_us));
  } else if (o.host_loop == "container") {
    // A loop that wakes when libcaer hands over a packet container (every
    // container_interval_us in the paper era): encoder read, PD and command once
    // per container; the estimator ticks as in the immediate loop.
    c.control_per_packet = true;
  } else if (o.host_loop != "immediate") {
    throw UsageError("--host-loop: unknown value '" + o.host_loop + "' (expected immediate, paced or container)");
  }
  if (o.window_ref == "newest") {
    // Emulate a cap measured from the newest event: widen by the worst-case
    // batching delay so a stale batch stays in the window until the next one.
    widen_us += static_cast<std::int64_t>(
        std::llround(c.transport.container_interval_us + 125.0 * c.transport.early_packet_slices));
  } else if (o.window_ref != "tick") {
    throw UsageError("--window-ref: unknown value '" + o.window_ref + "' (expected tick or newest)");
  }
  c.estimator.window_us += widen_us;
  if (o.mode == "paper") {
    c.estimator.mode = estimate::Mode::kPaper;
  } else if (o.mode == "refined") {
    c.estimator.mode = estimate::Mode::kRefined;
  } else {
    throw UsageError("--mode: unknown estimator mode '" + o.mode + "' (expected paper or refined)");
  }
  c.seed = o.seed;
  return c;
}

void progress(const SimOptions& sim, const std::string& what) {
  if (!sim.quiet) std::fprintf(stderr, "  %s\n", what.c_str());
}

TickLog run_sim(const runtime::SimLoopConfig& config, runtime::SimSummary* summary) {
  runtime::SimLoop loop(config);
  TickLog log;
  log.source = "simulation";
  const auto n = static_cast<std::size_t>(config.duration_s * config.tick_hz) + 2;
  log.t_s.reserve(n);
  const bool closed = config.loop == runtime::SimLoopKind::kClosed;
  const runtime::SimSummary s = loop.run([&](const runtime::TickRecord& r) {
    log.t_s.push_back(static_cast<double>(r.t_us) * 1e-6);
    log.est_angle_rad.push_back(r.est_angle_deg * units::kRadPerDeg);
    log.est_rate_rad_s.push_back(r.est_rate_dps * units::kRadPerDeg);
    log.true_angle_rad.push_back(r.true_angle_deg * units::kRadPerDeg);
    log.true_rate_rad_s.push_back(r.true_rate_dps * units::kRadPerDeg);
    log.meas_valid.push_back(r.meas_valid ? 1 : 0);
    if (closed) log.ref_angle_rad.push_back(r.angle_des_deg * units::kRadPerDeg);
    log.enc_angle_rad.push_back(r.encoder_angle_deg * units::kRadPerDeg);
    log.feedback_angle_rad.push_back(r.feedback_angle_deg * units::kRadPerDeg);
  });
  if (summary) *summary = s;
  return log;
}

RmseSpeedResult rmse_speed_sim(const SimOptions& sim, const RmseSweepOptions& sw, std::vector<TickLog>* logs) {
  if (sw.rates_dps.size() < 3) throw UsageError("--rates-dps: need at least 3 rates");
  RmseSpeedResult res;
  std::size_t valid = 0, total = 0;
  const bool wrap180 = sim.mode == "paper";
  for (std::size_t i = 0; i < sw.rates_dps.size(); ++i) {
    const double rate = sw.rates_dps[i];
    if (!(rate >= 0.0)) throw UsageError("--rates-dps: rates must be ≥ 0");
    runtime::SimLoopConfig c = base_sim_config(sim);
    c.loop = runtime::SimLoopKind::kEstimate;
    c.profile = {};
    c.profile.kind = rate > 0 ? sim::ProfileKind::kSpin : sim::ProfileKind::kStatic;
    c.profile.rate_rad_s = rate * units::kRadPerDeg;
    c.duration_s = sw.duration_s;
    c.seed = sim.seed * 1000 + i;
    const TickLog log = run_sim(c);
    const auto e = angle_errors(log, sw.skip_s, wrap180);
    res.points.push_back({rate * units::kRadPerDeg, analysis::rmse(e), e.size()});
    res.point_bias.push_back(analysis::error_stats(e).mean);
    res.point_n.push_back(e.size());
    res.samples += e.size();
    for (auto v : log.meas_valid) valid += v;
    total += log.meas_valid.size();
    progress(sim, "rmse-speed [" + sim.driver + ", +" + fmt(sim.extra_delay_ms, 1) + " ms] " + fmt(rate, 0) +
                      " °/s: RMSE " + fmt(res.points.back().rmse / units::kRadPerDeg, 3) + "°, mean error " +
                      fmt(res.point_bias.back() / units::kRadPerDeg, 3) + "°");
    if (logs) logs->push_back(log);
  }
  res.valid_fraction = total ? static_cast<double>(valid) / static_cast<double>(total) : 0.0;
  res.linear = analysis::fit_delay_from_rmse(res.points, paper_method_options(sw.floor_ratio));
  analysis::DelayFitOptions quad;
  quad.model = analysis::DelayModel::kQuadrature;
  res.quadrature = analysis::fit_delay_from_rmse(res.points, quad);
  fit_bias(res);
  return res;
}

StepRun step_sim(const SimOptions& sim, runtime::SimFeedback feedback, double step_deg, double duration_s) {
  runtime::SimLoopConfig c = base_sim_config(sim);
  c.loop = runtime::SimLoopKind::kClosed;
  c.feedback = feedback;
  c.profile = {};  // disk still
  c.reference = {};
  c.reference.kind = sim::ProfileKind::kStep;
  c.reference.step_rad = step_deg * units::kRadPerDeg;
  c.reference.step_time_s = 0.5;
  c.duration_s = duration_s;
  StepRun r;
  r.label = feedback == runtime::SimFeedback::kVision ? "vision" : "encoder";
  r.log = run_sim(c);
  analysis::StepOptions so;
  so.t_step_s = 0.5;
  so.y0 = 0.0;
  so.y_ref = step_deg * units::kRadPerDeg;
  so.settle_band = 0.05;
  so.steady_window_s = std::min(1.0, duration_s - 1.5);
  r.metrics = analysis::step_metrics(r.log.t_s, r.log.true_angle_rad, so);
  progress(sim, "step [" + sim.driver + ", " + r.label + "]: rise " + fmt(r.metrics.rise_time_s * 1e3, 0) +
                    " ms, overshoot " + fmt(r.metrics.overshoot_pct, 1) + " %");
  return r;
}

std::vector<double> log_grid(double lo, double hi, int n) {
  std::vector<double> w;
  for (int i = 0; i < n; ++i) w.push_back(lo * std::pow(hi / lo, n > 1 ? static_cast<double>(i) / (n - 1) : 0.0));
  return w;
}

analysis::BodeFit fit_points(std::vector<analysis::BodePoint>& pts, int starts, double zero_s) {
  std::vector<double> raw;
  for (const auto& p : pts) raw.push_back(p.phase_deg);
  const auto un = analysis::unwrap_phase_deg(raw);
  for (std::size_t i = 0; i < pts.size(); ++i) pts[i].phase_deg = un[i];
  analysis::BodeFitOptions bo;
  bo.starts = starts;
  bo.zero_s = zero_s;
  return analysis::fit_bode(pts, bo);
}

double bode_run_seconds(const BodeSweepOptions& sw, double w) {
  const double period = 2 * units::kPi / w;
  const int periods = std::max(sw.min_periods, static_cast<int>(std::ceil(sw.min_analysis_s / period - 1e-9)));
  return sw.settle_s + periods * period;
}

void fit_additions(BodeResult& r, const BodeSweepOptions& sw) {
  analysis::BodeFitOptions bo;
  bo.starts = sw.starts;
  // Joint fit of the plain points (all weights 1): the paper's cost, two outputs.
  if (!r.points_feedback.empty()) {
    r.joint = analysis::fit_bode_joint(r.points, r.points_feedback, bo);
    r.has_joint = true;
  }
  if (r.rel_sigma.size() != r.points.size()) return;
  const auto wt = analysis::apply_snr_rule(r.points, r.rel_sigma, sw.snr_rule, &r.kept);
  if (wt.size() >= 4) {
    r.fit_weighted = analysis::fit_bode(wt, bo);
    r.has_weighted = true;
  }
  if (!r.points_feedback.empty() && r.rel_sigma_feedback.size() == r.points_feedback.size()) {
    const auto wf = analysis::apply_snr_rule(r.points_feedback, r.rel_sigma_feedback, sw.snr_rule, &r.kept_feedback);
    if (wf.size() >= 4) r.fit_feedback_weighted = analysis::fit_bode(wf, bo);
    if (wt.size() >= 4 && wf.size() >= 4) {
      r.joint_weighted = analysis::fit_bode_joint(wt, wf, bo);
      r.has_joint_weighted = true;
    }
  }
  if (!r.ratio.empty()) {
    std::vector<double> w, raw, sig;
    r.kept_ratio.assign(r.ratio.size(), false);
    std::vector<double> all_raw;
    for (const auto& q : r.ratio) all_raw.push_back(q.point.phase_deg);
    const auto un = analysis::unwrap_phase_deg(all_raw);
    for (std::size_t i = 0; i < r.ratio.size(); ++i) {
      const auto& q = r.ratio[i];
      if (!(q.rel_sigma > 0.0) || !(q.rel_sigma <= 1.0 / sw.snr_rule.min_snr)) continue;
      r.kept_ratio[i] = true;
      w.push_back(q.point.omega_rad_s);
      raw.push_back(un[i]);
      sig.push_back(std::max(q.rel_sigma, sw.snr_rule.rel_sigma_floor) * 180.0 / units::kPi);
    }
    if (w.size() >= 2) {
      r.ratio_delay = analysis::fit_phase_delay(w, raw, sig);
      r.has_ratio_delay = true;
    }
  }
}

BodeResult bode_sim(const SimOptions& sim, runtime::SimFeedback feedback, const BodeSweepOptions& sw,
                    const runtime::SimLoopConfig* override_config) {
  if (!(sw.w_min > 0) || !(sw.w_max > sw.w_min) || sw.points < 4) {
    throw UsageError("bode: need 0 < --w-min < --w-max and --points ≥ 4");
  }
  if (sw.min_periods < 1 || sw.segments < 2) throw UsageError("bode: need --min-periods ≥ 1 and --segments ≥ 2");
  BodeResult res;
  res.label = feedback == runtime::SimFeedback::kVision ? "vision" : "encoder";
  res.feedback = feedback;
  const auto grid = log_grid(sw.w_min, sw.w_max, sw.points);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const double w = grid[i];
    runtime::SimLoopConfig c = override_config ? *override_config : base_sim_config(sim);
    c.loop = runtime::SimLoopKind::kClosed;
    c.feedback = feedback;
    c.profile = {};
    c.reference = {};
    c.reference.kind = sim::ProfileKind::kSine;
    c.reference.amplitude_rad = sw.amplitude_deg * units::kRadPerDeg;
    c.reference.freq_hz = w / (2 * units::kPi);
    c.reference_rate_feedforward = sw.rate_feedforward;
    c.duration_s = bode_run_seconds(sw, w);
    c.seed = sim.seed * 1000 + 100 + i;
    const TickLog log = run_sim(c);
    res.sim_seconds += c.duration_s;
    // Analyse whole periods after the settling time.
    std::size_t first = 0;
    while (first < log.size() && log.t_s[first] < sw.settle_s) ++first;
    const std::span<const double> t(log.t_s), u(log.ref_angle_rad), y(log.true_angle_rad);
    const std::size_t n = log.size() - first;
    const auto ts = t.subspan(first, n), us = u.subspan(first, n), ys = y.subspan(first, n);
    const analysis::FrequencyPointStats fs = analysis::frequency_point_stats(ts, us, ys, w, sw.segments);
    const analysis::FrequencyPoint& fp = fs.point;
    res.raw.push_back(fp);
    res.rel_sigma.push_back(fs.rel_sigma);
    res.points.push_back({w, fp.gain_db, fp.phase_deg});
    // The signal the loop fed back: the vision estimate or the encoder reading, as
    // the controller used it (held between control steps with --host-loop container).
    const std::span<const double> fb(log.feedback_angle_rad);
    const auto fbs = fb.subspan(first, n);
    const analysis::FrequencyPointStats ffs = analysis::frequency_point_stats(ts, us, fbs, w, sw.segments);
    const analysis::FrequencyPoint& ff = ffs.point;
    res.raw_feedback.push_back(ff);
    res.rel_sigma_feedback.push_back(ffs.rel_sigma);
    res.points_feedback.push_back({w, ff.gain_db, ff.phase_deg});
    // Model-free: the feedback signal against the true angle of the same run.
    res.ratio.push_back(analysis::frequency_point_stats(ts, ys, fbs, w, sw.segments));
    const auto& rq = res.ratio.back();
    progress(sim, "bode [" + sim.driver + ", " + res.label + (sw.rate_feedforward ? ", rate ff" : ", no rate ff") +
                      "] ω = " + fmt(w, 2) + " rad/s: " + fmt(fp.gain_db, 2) + " dB, " + fmt(fp.phase_deg, 1) +
                      "° (SNR " + fmt(fs.snr, 0) + "); feedback signal " + fmt(ff.gain_db, 2) + " dB, " +
                      fmt(ff.phase_deg, 1) + "° (SNR " + fmt(ffs.snr, 0) + "); feedback/true " +
                      fmt(rq.point.phase_deg, 2) + "° ± " + fmt(rq.phase_sigma_deg, 2) + " → " +
                      fmt(-rq.point.phase_deg * units::kPi / 180.0 / w * 1e3, 2) + " ms");
  }
  res.rate_feedforward = sw.rate_feedforward;
  res.fit = fit_points(res.points, sw.starts);
  res.fit_feedback = fit_points(res.points_feedback, sw.starts);
  fit_additions(res, sw);
  const auto& gains = (override_config ? *override_config : base_sim_config(sim)).pd.gains;
  if (gains.kp > 0 && gains.kd > 0) {
    // With the reference rate fed forward the closed loop is
    // (kd·s + kp)/(J·s² + kd·s + kp): fit again with that known zero.
    if (sw.rate_feedforward) {
      res.fit_pd = fit_points(res.points, sw.starts, gains.kd / gains.kp);
      res.has_pd_fit = true;
    }
    analysis::BodeFitOptions lo;
    lo.starts = sw.starts;
    res.loop_fit = analysis::fit_pd_loop(res.points, gains.kp, gains.kd, lo, sw.rate_feedforward);
    res.has_loop_fit = true;
    const auto wt = analysis::apply_snr_rule(res.points, res.rel_sigma, sw.snr_rule);
    const auto wf = analysis::apply_snr_rule(res.points_feedback, res.rel_sigma_feedback, sw.snr_rule);
    if (wt.size() >= 4 && wf.size() >= 4) {
      res.loop_joint = analysis::fit_pd_loop_joint(wt, wf, gains.kp, gains.kd, lo, sw.rate_feedforward);
      res.has_loop_joint = true;
    }
  }
  return res;
}

namespace {

nlohmann::json points_json(const std::vector<analysis::BodePoint>& points,
                           const std::vector<analysis::FrequencyPoint>& raw, const std::vector<double>& rel_sigma,
                           const std::vector<bool>& kept) {
  nlohmann::json pts = nlohmann::json::array();
  for (std::size_t i = 0; i < points.size(); ++i) {
    pts.push_back({{"omega_rad_s", points[i].omega_rad_s},
                   {"gain_db", points[i].gain_db},
                   {"phase_deg", points[i].phase_deg},
                   {"coherence", i < raw.size() ? raw[i].coherence : 1.0}});
  }
  for (std::size_t i = 0; i < pts.size() && i < rel_sigma.size(); ++i) {
    pts[i]["rel_sigma"] = rel_sigma[i];
    pts[i]["gain_sigma_db"] = 20.0 / std::log(10.0) * rel_sigma[i];
    pts[i]["phase_sigma_deg"] = std::min(180.0, rel_sigma[i] * 180.0 / units::kPi);
    if (i < kept.size()) pts[i]["kept"] = static_cast<bool>(kept[i]);
  }
  return pts;
}

/// The PD-loop model's parameters (both PD-loop fits).
template <class Model>
nlohmann::json pd_loop_json(const Model& m) {
  return {{"kp", m.kp},
          {"kd", m.kd},
          {"J_kg_m2", m.inertia_kg_m2},
          {"tau_m_s", m.motor_tau_s},
          {"Td_s", m.delay_s},
          {"rate_feedforward", m.rate_feedforward}};
}

nlohmann::json loop_fit_json(const analysis::PdLoopFit& f) {
  nlohmann::json j = pd_loop_json(f.model);
  j["cost"] = f.cost;
  j["mean_abs_gain_db"] = f.mean_abs_gain_db;
  j["mean_abs_phase_deg"] = f.mean_abs_phase_deg;
  return j;
}

nlohmann::json loop_joint_json(const analysis::PdLoopJointFit& f) {
  nlohmann::json j = pd_loop_json(f.model);
  j["D_s"] = f.model.feedback_delay_s;
  j["cost"] = f.cost;
  j["mean_abs_gain_db_true"] = f.mean_abs_gain_db_a;
  j["mean_abs_phase_deg_true"] = f.mean_abs_phase_deg_a;
  j["mean_abs_gain_db_feedback"] = f.mean_abs_gain_db_b;
  j["mean_abs_phase_deg_feedback"] = f.mean_abs_phase_deg_b;
  return j;
}

nlohmann::json joint_json(const analysis::JointBodeFit& f) {
  return {{"model_true", to_json(f.model_a)},
          {"model_feedback", to_json(f.model_b)},
          {"Td_true_s", f.model_a.delay_s},
          {"Td_feedback_s", f.model_b.delay_s},
          {"Td_difference_s", f.delay_difference_s()},
          {"cost", f.cost},
          {"mean_abs_gain_db_true", f.mean_abs_gain_db_a},
          {"mean_abs_phase_deg_true", f.mean_abs_phase_deg_a},
          {"mean_abs_gain_db_feedback", f.mean_abs_gain_db_b},
          {"mean_abs_phase_deg_feedback", f.mean_abs_phase_deg_b}};
}

nlohmann::json ratio_json(const BodeResult& r) {
  nlohmann::json rp = nlohmann::json::array();
  for (std::size_t i = 0; i < r.ratio.size(); ++i) {
    const auto& q = r.ratio[i];
    rp.push_back({{"omega_rad_s", q.point.omega_rad_s},
                  {"gain_db", q.point.gain_db},
                  {"phase_deg", q.point.phase_deg},
                  {"rel_sigma", q.rel_sigma},
                  {"phase_sigma_deg", q.phase_sigma_deg},
                  {"segments", q.segments},
                  {"kept", i < r.kept_ratio.size() && r.kept_ratio[i]}});
  }
  nlohmann::json j = {{"points", rp}};
  if (r.has_ratio_delay) {
    j["delay_s"] = r.ratio_delay.delay_s;
    j["delay_stderr_s"] = r.ratio_delay.delay_stderr_s;
    j["chi2_per_dof"] = r.ratio_delay.chi2_per_dof;
    j["n"] = r.ratio_delay.n;
  }
  return j;
}

}  // namespace

nlohmann::json to_json(const BodeResult& r) {
  nlohmann::json j = {{"label", r.label},
                      {"points", points_json(r.points, r.raw, r.rel_sigma, r.kept)},
                      {"fit", to_json(r.fit)},
                      {"sim_seconds", r.sim_seconds},
                      {"rate_feedforward", r.rate_feedforward}};
  if (r.has_pd_fit) j["fit_pd"] = to_json(r.fit_pd);
  if (r.has_loop_fit) j["fit_loop"] = loop_fit_json(r.loop_fit);
  if (r.has_weighted) j["fit_weighted"] = to_json(r.fit_weighted);
  if (r.has_joint_weighted) j["fit_joint"] = {{"model", to_json(r.joint_weighted.model_a)}};
  if (!r.points_feedback.empty()) {
    j["feedback_output"] = {
        {"points", points_json(r.points_feedback, r.raw_feedback, r.rel_sigma_feedback, r.kept_feedback)},
        {"fit", to_json(r.fit_feedback)}};
    if (r.has_weighted && !r.kept_feedback.empty())
      j["feedback_output"]["fit_weighted"] = to_json(r.fit_feedback_weighted);
  }
  if (r.has_joint) j["joint"] = joint_json(r.joint);
  if (r.has_loop_joint) j["fit_loop_joint"] = loop_joint_json(r.loop_joint);
  if (r.has_joint_weighted) j["joint_weighted"] = joint_json(r.joint_weighted);
  if (!r.ratio.empty()) j["ratio"] = ratio_json(r);
  return j;
}

BodeRepeat bode_repeat(const std::vector<BodeResult>& runs, const std::vector<std::uint64_t>& seeds) {
  if (runs.empty() || runs.size() != seeds.size()) {
    throw std::invalid_argument("bode_repeat: need one run per seed (" + std::to_string(runs.size()) + " runs, " +
                                std::to_string(seeds.size()) + " seeds)");
  }
  BodeRepeat out;
  out.label = runs.front().label;
  out.seeds = seeds;
  using Get = std::function<std::optional<double>(const BodeResult&)>;
  using Q = RepeatQuantity;
  // A fitted delay in ms when the run produced that fit, else nothing.
  auto in_ms = [](bool have, double seconds) { return have ? std::optional<double>(seconds * 1e3) : std::nullopt; };
  const std::vector<std::tuple<Q, std::string, Get>> getters = {
      {Q::kPlainTdTrue, "plain fit Td, true angle [ms]",
       [&](const BodeResult& r) { return in_ms(true, r.fit.model.delay_s); }},
      {Q::kPlainTdFeedback, "plain fit Td, feedback signal [ms]",
       [&](const BodeResult& r) { return in_ms(!r.points_feedback.empty(), r.fit_feedback.model.delay_s); }},
      {Q::kWeightedTdTrue, "weighted fit Td, true angle [ms]",
       [&](const BodeResult& r) { return in_ms(r.has_weighted, r.fit_weighted.model.delay_s); }},
      {Q::kWeightedTdFeedback, "weighted fit Td, feedback signal [ms]",
       [&](const BodeResult& r) {
         return in_ms(r.has_weighted && !r.kept_feedback.empty(), r.fit_feedback_weighted.model.delay_s);
       }},
      {Q::kJointTdTrue, "joint fit Td (SNR rule), true angle [ms]",
       [&](const BodeResult& r) { return in_ms(r.has_joint_weighted, r.joint_weighted.model_a.delay_s); }},
      {Q::kJointTdFeedback, "joint fit Td (SNR rule), feedback signal [ms]",
       [&](const BodeResult& r) { return in_ms(r.has_joint_weighted, r.joint_weighted.model_b.delay_s); }},
      {Q::kLoopForwardTd, "PD-loop joint fit, forward Td [ms]",
       [&](const BodeResult& r) { return in_ms(r.has_loop_joint, r.loop_joint.model.delay_s); }},
      {Q::kLoopFeedbackD, "PD-loop joint fit, feedback delay D [ms]",
       [&](const BodeResult& r) { return in_ms(r.has_loop_joint, r.loop_joint.model.feedback_delay_s); }},
      {Q::kModelFreeD, "model-free D (feedback behind true) [ms]",
       [&](const BodeResult& r) { return in_ms(r.has_ratio_delay, r.ratio_delay.delay_s); }},
      {Q::kPlainWnTrue, "plain fit ωn, true angle [rad/s]",
       [](const BodeResult& r) { return std::optional<double>(r.fit.model.wn_rad_s); }},
  };
  for (const auto& [id, name, get] : getters) {
    std::vector<double> v;
    for (const auto& r : runs) {
      if (auto x = get(r); x && std::isfinite(*x)) v.push_back(*x);
    }
    if (!v.empty()) out.quantities.push_back({id, name, std::move(v)});
  }
  return out;
}

const BodeRepeat::Quantity* BodeRepeat::find(RepeatQuantity id) const {
  for (const auto& q : quantities)
    if (q.id == id) return &q;
  return nullptr;
}

nlohmann::json to_json(const BodeRepeat& r) {
  nlohmann::json q = nlohmann::json::array();
  for (const auto& [id, name, v] : r.quantities) {
    const analysis::Spread s = analysis::spread(v);
    q.push_back({{"name", name},
                 {"values", v},
                 {"median", s.median},
                 {"q1", s.q1},
                 {"q3", s.q3},
                 {"min", s.min},
                 {"max", s.max},
                 {"n", s.n}});
  }
  return {{"label", r.label}, {"seeds", r.seeds}, {"quantities", q}};
}

std::string repeat_markdown(const BodeRepeat& r) {
  std::string md = "| quantity | median | IQR | range | per seed |\n|---|---|---|---|---|\n";
  for (const auto& [id, name, v] : r.quantities) {
    const analysis::Spread s = analysis::spread(v);
    std::string per;
    for (double x : v) per += (per.empty() ? "" : ", ") + fmt(x, 2);
    md += "| " + name + " | **" + fmt(s.median, 2) + "** | " + fmt(s.q1, 2) + "–" + fmt(s.q3, 2) + " | " +
          fmt(s.min, 2) + "–" + fmt(s.max, 2) + " | " + per + " |\n";
  }
  return md;
}

nlohmann::json feedback_series_json(const BodeResult& r) {
  nlohmann::json j = to_json(r);
  if (!j.contains("feedback_output"))
    return {{"label", r.label + " [output: feedback signal]"}, {"points", nlohmann::json::array()}};
  nlohmann::json s = {{"label", r.label + " [output: feedback signal]"},
                      {"points", j["feedback_output"]["points"]},
                      {"fit", j["feedback_output"]["fit"]},
                      {"rate_feedforward", r.rate_feedforward}};
  if (j["feedback_output"].contains("fit_weighted")) s["fit_weighted"] = j["feedback_output"]["fit_weighted"];
  if (r.has_joint_weighted) s["fit_joint"] = {{"model", to_json(r.joint_weighted.model_b)}};
  return s;
}

nlohmann::json step_plot_json(const std::vector<StepRun>& runs, double step_deg) {
  nlohmann::json j = {{"ref_deg", step_deg}, {"series", nlohmann::json::array()}};
  for (const auto& r : runs) {
    nlohmann::json s = {{"label", r.label}, {"metrics", to_json(r.metrics)}};
    // Every 5th tick keeps the JSON small and the curve smooth.
    for (std::size_t i = 0; i < r.log.size(); i += 5) {
      s["t_s"].push_back(r.log.t_s[i]);
      s["angle_deg"].push_back(r.log.true_angle_rad[i] / units::kRadPerDeg);
    }
    j["series"].push_back(s);
  }
  if (!runs.empty() && runs.front().log.has_ref()) {
    const auto& l = runs.front().log;
    for (std::size_t i = 0; i < l.size(); i += 5) {
      j["ref_t_s"].push_back(l.t_s[i]);
      j["ref_angle_deg"].push_back(l.ref_angle_rad[i] / units::kRadPerDeg);
    }
  }
  return j;
}

}  // namespace horizon::cli::exp
