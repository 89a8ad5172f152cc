// src/cli/experiment_step_bode.cpp — `horizon experiment step | bode | inertia`.
//
// step: a closed-loop 90° step with vision and encoder feedback (paper Fig. 7).
// bode: sinusoidal references over a frequency grid, gain/phase of the true
// angle against the reference, fit of K·ωn²/(s²+2ζωn s+ωn²)·1/(Ts+1)·e^(−sTd)
// (paper Fig. 8: Td 13.8 ms vision, 5.9 ms encoder). `--plant model` replaces the
// simulator by the model itself with known parameters (fit-recovery check).
// inertia: J = kp/ωn² from a Bode fit (paper: 6.69 rad/s → 0.149 s → 0.00788 kg·m²).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <optional>
#include <random>
#include <span>

#include "experiment_common.hpp"
#include "experiment_sim.hpp"
#include "flag_values.hpp"
#include "guarded.hpp"
#include "horizon/analysis/inertia.hpp"
#include "horizon/analysis/metrics.hpp"
#include "horizon/analysis/sine_fit.hpp"
#include "horizon/analysis/transfer_model.hpp"
#include "horizon/units.hpp"

namespace horizon::cli::exp {

// The highest Bode frequency: a reference period must span at least 10 ticks of the 1 kHz loop.
constexpr double kMaxBodeW = 2.0 * std::numbers::pi * 100.0;
constexpr const char* kMaxBodeWhy = "2π·100 Hz: a reference period must span at least 10 ticks of the 1 kHz loop";

std::vector<runtime::SimFeedback> parse_feedback(const std::string& f) {
  if (f == "vision") return {runtime::SimFeedback::kVision};
  if (f == "encoder") return {runtime::SimFeedback::kEncoder};
  if (f == "both") return {runtime::SimFeedback::kVision, runtime::SimFeedback::kEncoder};
  throw UsageError("--feedback: unknown value '" + f + "' (expected vision, encoder or both)");
}

BodeResult bode_model(const analysis::ThirdOrderDelay& truth, const BodeSweepOptions& sw, double noise_deg,
                      std::uint64_t seed, double feedback_delay_s) {
  BodeResult res;
  res.label = "model";
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_deg * units::kRadPerDeg);
  const double dt = 0.001;
  analysis::ThirdOrderDelay delayed = truth;
  delayed.delay_s += feedback_delay_s;
  for (double w : log_grid(sw.w_min, sw.w_max, sw.points)) {
    const double dur = bode_run_seconds(sw, w);
    const auto n = static_cast<std::size_t>(dur / dt);
    std::vector<double> t(n), u(n);
    for (std::size_t k = 0; k < n; ++k) {
      t[k] = static_cast<double>(k) * dt;
      u[k] = sw.amplitude_deg * units::kRadPerDeg * std::sin(w * t[k]);
    }
    std::vector<double> y = analysis::simulate(truth, dt, u);
    for (double& v : y) v += noise(rng);
    const auto first = static_cast<std::size_t>(sw.settle_s / dt);
    const std::span<const double> ts(t), us(u), ys(y);
    const auto fs =
        analysis::frequency_point_stats(ts.subspan(first), us.subspan(first), ys.subspan(first), w, sw.segments);
    res.raw.push_back(fs.point);
    res.rel_sigma.push_back(fs.rel_sigma);
    res.points.push_back({w, fs.point.gain_db, fs.point.phase_deg});
    if (feedback_delay_s > 0.0) {
      // A second output: the same response seen through a pure delay (a
      // delayed measurement), with its own noise.
      std::vector<double> yb = analysis::simulate(delayed, dt, u);
      for (double& v : yb) v += noise(rng);
      const std::span<const double> bs(yb);
      const auto fb =
          analysis::frequency_point_stats(ts.subspan(first), us.subspan(first), bs.subspan(first), w, sw.segments);
      res.raw_feedback.push_back(fb.point);
      res.rel_sigma_feedback.push_back(fb.rel_sigma);
      res.points_feedback.push_back({w, fb.point.gain_db, fb.point.phase_deg});
      res.ratio.push_back(
          analysis::frequency_point_stats(ts.subspan(first), ys.subspan(first), bs.subspan(first), w, sw.segments));
    }
    res.sim_seconds += dur;
  }
  res.fit = fit_points(res.points, sw.starts);
  if (!res.points_feedback.empty()) res.fit_feedback = fit_points(res.points_feedback, sw.starts);
  fit_additions(res, sw);
  return res;
}

namespace {

BodeSweepOptions paper_method_sweep() {
  BodeSweepOptions s;
  s.rate_feedforward = false;  // α̇_des = 0: the loop the paper's model and J = kp/ωn² assume
  return s;
}

struct BodeFlags {
  std::string feedback = "both";
  std::string plant = "sim";
  BodeSweepOptions sweep = paper_method_sweep();
  analysis::ThirdOrderDelay model{1.0, 6.69, 0.7, 0.03, 0.0059};
  double noise_deg = 0.05;
  double model_feedback_delay_s = 0.0;
  double plant_inertia = 0.0;
  int seeds = 1;  ///< > 1: the sweep repeated with seeds seed … seed + seeds − 1 (repeatability)
};

void add_bode_flags(CLI::App* c, BodeFlags& b) {
  c->add_option("--feedback", b.feedback, "vision | encoder | both")->capture_default_str();
  c->add_option("--plant", b.plant, "sim (closed-loop simulator) | model (the fitted model itself, known parameters)")
      ->capture_default_str();
  const NumberRule w{"rad/s", 0.1, kMaxBodeW, false, kMaxBodeWhy};
  c->add_option("--w-min", b.sweep.w_min, "lowest frequency [rad/s]")->capture_default_str()->check(number(w));
  c->add_option("--w-max", b.sweep.w_max, "highest frequency [rad/s]")->capture_default_str()->check(number(w));
  c->add_option("--points", b.sweep.points, "log-spaced frequencies")
      ->capture_default_str()
      ->check(integer("frequencies", 2, 200));
  c->add_option("--amplitude-deg", b.sweep.amplitude_deg, "reference amplitude [°]")
      ->capture_default_str()
      ->check(number({"degrees", 0.0, 180.0, true}));
  c->add_option("--restarts", b.sweep.starts, "Nelder–Mead random restarts")
      ->capture_default_str()
      ->check(integer("restarts", 1, 10000));
  c->add_option("--min-periods", b.sweep.min_periods, "whole periods analysed per frequency, at least")
      ->capture_default_str();
  c->add_option("--min-analysis-s", b.sweep.min_analysis_s, "analysed time per frequency, at least [s] (whole periods)")
      ->capture_default_str()
      ->check(number({"seconds", 0.0, 3600.0, true, "an hour of simulated time per frequency"}));
  c->add_option("--settle-s", b.sweep.settle_s, "discarded start of each run [s]")
      ->capture_default_str()
      ->check(number({"seconds", 0.0, 3600.0}));
  c->add_option("--segments", b.sweep.segments, "batch-means parts for the per-point uncertainty")
      ->capture_default_str();
  c->add_option("--min-snr", b.sweep.snr_rule.min_snr, "weighted/joint fits drop points with |H|/σ below this")
      ->capture_default_str()
      ->check(number({"", 0.0, 1e6, true, "an SNR of 1e6 keeps no measured point"}));
  c->add_option(
       "--model-feedback-delay-s", b.model_feedback_delay_s,
       "--plant model: add a second output delayed by this [s] (checks the joint fit and the model-free delay)")
      ->capture_default_str()
      ->check(number({"seconds", 0.0, 10.0, false, "the loops identified here have delays of milliseconds"}));
  c->add_option(
       "--rate-feedforward", b.sweep.rate_feedforward,
       "sim: feed α̇_des forward into the PD (horizon's loop); false = α̇_des = 0, the paper's identification loop")
      ->capture_default_str();
  // The model's bounds: the sweep's frequencies lie in (0, 1e4) rad/s, so a plant outside them is not identifiable.
  c->add_option("--model-wn", b.model.wn_rad_s, "--plant model: ωn [rad/s]")
      ->capture_default_str()
      ->check(number({"rad/s", 0.0, 1e4, true, "the sweep's frequencies are below 1e4 rad/s"}));
  c->add_option("--model-zeta", b.model.zeta, "--plant model: ζ")
      ->capture_default_str()
      ->check(number({"", 0.0, 100.0, true, "ζ = 100 is already two real poles four decades apart"}));
  c->add_option("--model-t-s", b.model.t_pole_s, "--plant model: T [s]")
      ->capture_default_str()
      ->check(number({"seconds", 0.0, 10.0, false, "a 10 s pole is below every swept frequency"}));
  c->add_option("--model-td-s", b.model.delay_s, "--plant model: Td [s]")
      ->capture_default_str()
      ->check(number({"seconds", 0.0, 10.0, false, "the loops identified here have delays of milliseconds"}));
  c->add_option("--model-noise-deg", b.noise_deg, "--plant model: output noise σ [°]")
      ->capture_default_str()
      ->check(number({"deg", 0.0, 180.0}));
  c->add_option("--plant-inertia", b.plant_inertia,
                "sim: plant inertia [kg·m²] (gains stay at kp, kd; default: the plant's)")
      ->check(number({"kg·m²", 0.0, 10.0}));
}

void add_seeds_flag(CLI::App* c, BodeFlags& b) {
  c->add_option(
       "--seeds", b.seeds,
       "repeat the sweep with this many seeds (--seed, --seed + 1, …) and report median, quartiles and range of every "
       "fitted delay; the full results shown are the first seed's")
      ->capture_default_str();
}

std::vector<BodeResult> run_bode(const SimOptions& sim, const BodeFlags& b) {
  std::vector<BodeResult> out;
  if (!(b.sweep.w_min < b.sweep.w_max))
    throw UsageError(fmt::format("--w-min {:g} must be below --w-max {:g} (rad/s)", b.sweep.w_min, b.sweep.w_max));
  if (b.sweep.segments < 2) throw UsageError("--segments must be ≥ 2");
  if (b.sweep.min_periods < 1) throw UsageError("--min-periods must be ≥ 1");
  if (!(b.sweep.snr_rule.min_snr > 0)) throw UsageError("--min-snr must be > 0");
  if (b.plant == "model") {
    if (!(b.model.wn_rad_s > 0) || !(b.model.zeta > 0) || b.model.t_pole_s < 0 || b.model.delay_s < 0) {
      throw UsageError("--model-*: need ωn > 0, ζ > 0, T ≥ 0, Td ≥ 0");
    }
    if (b.model_feedback_delay_s < 0) throw UsageError("--model-feedback-delay-s must be ≥ 0");
    out.push_back(bode_model(b.model, b.sweep, b.noise_deg, sim.seed, b.model_feedback_delay_s));
    return out;
  }
  if (b.plant != "sim") throw UsageError("--plant: unknown value '" + b.plant + "' (expected sim or model)");
  for (auto fb : parse_feedback(b.feedback)) {
    runtime::SimLoopConfig c = base_sim_config(sim);
    if (b.plant_inertia > 0) c.plant.inertia_kg_m2 = b.plant_inertia;
    out.push_back(bode_sim(sim, fb, b.sweep, &c));
  }
  return out;
}

}  // namespace

/// Step metrics of closed-loop logs: the step is where the reference first moves by half its final change.
std::vector<StepRun> steps_from_logs(const std::vector<std::string>& logs) {
  std::vector<StepRun> runs;
  for (const auto& f : logs) {
    StepRun r;
    r.label = f;
    r.log = read_tick_log(f);
    if (!r.log.has_ref() || !r.log.has_truth())
      throw InputError(f + ": needs ref_angle_deg and true_angle_deg columns");
    const double y0 = r.log.ref_angle_rad.front(), y1 = r.log.ref_angle_rad.back();
    if (y1 == y0) throw InputError(f + ": the reference never steps");
    std::size_t k = 0;
    while (k < r.log.size() && std::abs(r.log.ref_angle_rad[k] - y0) < 0.5 * std::abs(y1 - y0)) ++k;
    analysis::StepOptions so;
    so.t_step_s = r.log.t_s[k];
    so.y0 = y0;
    so.y_ref = y1;
    so.steady_window_s = std::min(1.0, 0.3 * (r.log.t_s.back() - so.t_step_s));
    r.metrics = analysis::step_metrics(r.log.t_s, r.log.true_angle_rad, so);
    runs.push_back(std::move(r));
  }
  return runs;
}

void print_steps(const std::vector<StepRun>& runs, double step_deg, const std::string& driver) {
  std::printf("Step %.0f° (driver %s):\n  %-10s %9s %10s %11s %12s %12s\n", step_deg, driver.c_str(), "feedback",
              "rise ms", "overshoot", "settle ms", "fluct rms °", "fluct p-p °");
  for (const auto& r : runs) {
    const auto& m = r.metrics;
    std::printf("  %-10s %9.0f %9.1f%% %11s %12.3f %12.3f\n", r.label.c_str(), m.rise_time_s * 1e3, m.overshoot_pct,
                m.settled ? fmt(m.settling_time_s * 1e3, 0).c_str() : "never", m.steady_fluct_rms / units::kRadPerDeg,
                m.steady_fluct_pp / units::kRadPerDeg);
  }
}

void setup_step(CLI::App* parent, int& exit_code) {
  struct Opts {
    SimOptions sim;
    std::string feedback = "both";
    double step_deg = 90.0, duration_s = 3.0;
    std::vector<std::string> logs;
    OutputFlags out;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = parent->add_subcommand(
      "step", "closed-loop 90° step, vision vs encoder feedback: rise, overshoot, settling, fluctuation");
  add_sim_flags(c, o->sim);
  c->add_option("--feedback", o->feedback, "vision | encoder | both")->capture_default_str();
  c->add_option("--step-deg", o->step_deg, "step height [°]")
      ->capture_default_str()
      ->check(number({"degrees", -360.0, 360.0, false, "a step of at most one turn"}));
  c->add_option("--duration-s", o->duration_s, "run length [s] (step at 0.5 s)")
      ->capture_default_str()
      ->check(number({"seconds", 1.5, 3600.0, true, "an hour of simulated time"}));
  c->add_option("--log-in", o->logs, "analyse closed-loop logs with ref_angle_deg / angle_des_deg and true_angle_deg")
      ->each(input_path);
  add_output_flags(c, o->out);
  on_run(c, exit_code, [o] {
    if (!(o->duration_s > 1.5)) throw UsageError("--duration-s must be > 1.5");
    if (o->step_deg == 0.0) throw UsageError("--step-deg must not be 0");
    std::vector<StepRun> runs;
    if (!o->logs.empty()) {
      runs = steps_from_logs(o->logs);
    } else {
      for (auto fb : parse_feedback(o->feedback)) runs.push_back(step_sim(o->sim, fb, o->step_deg, o->duration_s));
    }
    nlohmann::json j = {{"step_deg", o->step_deg}, {"driver", o->sim.driver}, {"runs", nlohmann::json::array()}};
    for (const auto& r : runs) j["runs"].push_back({{"label", r.label}, {"metrics", to_json(r.metrics)}});
    nlohmann::json pj = step_plot_json(runs, o->step_deg);
    // With an encoder run: the lag of every other response behind it (what the eye sees between the curves).
    for (std::size_t k = 0; k < runs.size(); ++k) {
      if (runs[k].label != "encoder" || runs[k].log.size() < 2) continue;
      const auto& ref = runs[k].log;
      pj["lag_reference"] = "encoder";
      for (std::size_t i = 0; i < runs.size(); ++i) {
        const std::size_t n = std::min(ref.size(), runs[i].log.size());
        if (i == k || n < 2) continue;
        const auto lag = analysis::cross_correlation_lag(std::span(ref.true_angle_rad).first(n),
                                                         std::span(runs[i].log.true_angle_rad).first(n),
                                                         ref.t_s[1] - ref.t_s[0], 1.0);
        if (!lag.ok) continue;
        j["runs"][i]["lag_behind_encoder"] = {{"lag_ms", lag.lag_s * 1e3}, {"correlation", lag.correlation}};
        pj["series"][i]["lag_ms"] = lag.lag_s * 1e3;
      }
      break;
    }
    if (!o->out.plot_dir.empty()) plot_or_warn("experiment step", "plot_step.py", o->out.plot_dir, "step", pj);
    if (!emit_json(o->out, j)) print_steps(runs, o->step_deg, o->sim.driver);
    return 0;
  });
}

/// --seeds N: the same sweeps with seeds --seed+1 … --seed+N−1, one BodeRepeat per series of `first`.
std::vector<BodeRepeat> repeat_over_seeds(const SimOptions& sim, const BodeFlags& bode,
                                          const std::vector<BodeResult>& first) {
  std::vector<std::vector<BodeResult>> runs(first.size());  // runs[series][seed]
  std::vector<std::uint64_t> seeds{sim.seed};
  for (std::size_t i = 0; i < first.size(); ++i) runs[i].push_back(first[i]);
  for (int k = 1; k < bode.seeds; ++k) {
    SimOptions sk = sim;
    sk.seed = sim.seed + static_cast<std::uint64_t>(k);
    seeds.push_back(sk.seed);
    progress(sim, "bode: seed " + std::to_string(sk.seed));
    auto more = run_bode(sk, bode);
    for (std::size_t i = 0; i < more.size() && i < runs.size(); ++i) runs[i].push_back(std::move(more[i]));
  }
  std::vector<BodeRepeat> out;
  for (const auto& rs : runs) out.push_back(bode_repeat(rs, seeds));
  return out;
}

void print_repeat(const BodeRepeat& rep) {
  std::printf("Repeatability (%s), %zu seeds from %llu:\n  %-46s %9s %17s %17s\n", rep.label.c_str(), rep.seeds.size(),
              static_cast<unsigned long long>(rep.seeds.front()), "quantity", "median", "IQR", "range");
  for (const auto& [id, name, v] : rep.quantities) {
    const analysis::Spread sp = analysis::spread(v);
    std::printf("  %-46s %9.2f %8.2f–%-8.2f %8.2f–%-8.2f\n", name.c_str(), sp.median, sp.q1, sp.q3, sp.min, sp.max);
  }
}

void setup_bode(CLI::App* parent, int& exit_code) {
  struct Opts {
    SimOptions sim;
    BodeFlags bode;
    OutputFlags out;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = parent->add_subcommand("bode",
                                       "closed-loop Bode sweep and fit of K·ωn²/(s²+2ζωn s+ωn²)·1/(Ts+1)·e^(−sTd) "
                                       "(paper: Td 13.8 ms vision, 5.9 ms encoder)");
  add_sim_flags(c, o->sim);
  add_bode_flags(c, o->bode);
  add_seeds_flag(c, o->bode);
  add_output_flags(c, o->out);
  on_run(c, exit_code, [o] {
    if (o->bode.seeds < 1) throw UsageError("--seeds must be ≥ 1");
    const auto results = run_bode(o->sim, o->bode);
    nlohmann::json j = {{"driver", o->sim.driver}, {"plant", o->bode.plant}, {"series", nlohmann::json::array()}};
    for (const auto& r : results) j["series"].push_back(to_json(r));
    const std::vector<BodeRepeat> repeats =
        o->bode.seeds > 1 ? repeat_over_seeds(o->sim, o->bode, results) : std::vector<BodeRepeat>{};
    if (!repeats.empty()) {
      j["repeat"] = nlohmann::json::array();
      for (const auto& r : repeats) j["repeat"].push_back(to_json(r));
    }
    if (o->bode.plant == "model") j["true_model"] = to_json(o->bode.model);
    j["paper"] = {{"vision_td_ms", Paper::bode_vision_td_ms},
                  {"encoder_td_ms", Paper::bode_encoder_td_ms},
                  {"wn_rad_s", Paper::wn_rad_s}};
    if (!o->out.plot_dir.empty()) {
      // The paper's Fig. 8 numbers belong on the plot of its identification loop (α̇_des = 0) only.
      nlohmann::json pj = j;
      if (o->bode.plant == "model" || o->bode.sweep.rate_feedforward)
        pj.erase("paper");
      else
        pj["paper"]["td_ms"] = {{"vision", Paper::bode_vision_td_ms}, {"encoder", Paper::bode_encoder_td_ms}};
      plot_or_warn("experiment bode", "plot_bode.py", o->out.plot_dir, "bode", pj);
      if (j.contains("repeat")) {
        const nlohmann::json rj = {
            {"series", j["repeat"]},
            {"paper_td_ms", {{"vision", Paper::bode_vision_td_ms}, {"encoder", Paper::bode_encoder_td_ms}}}};
        plot_or_warn("experiment bode", "plot_repeat.py", o->out.plot_dir, "bode_repeat", rj);
      }
    }
    if (!emit_json(o->out, j)) {
      for (const auto& r : results) print_bode(r);
      for (const auto& rep : repeats) print_repeat(rep);
      if (o->bode.plant == "model") {
        const auto& m = o->bode.model;
        std::printf("  true model: ωn %.3f, ζ %.3f, T %.2f ms, Td %.2f ms\n", m.wn_rad_s, m.zeta, m.t_pole_s * 1e3,
                    m.delay_s * 1e3);
      }
    }
    return 0;
  });
}

struct InertiaOpts {
  SimOptions sim;
  BodeFlags bode;
  OutputFlags out;
  double wn = 0.0, kp = Paper::kp, kd = Paper::kd;
};

/// J from ωn (given, or fitted to a Bode sweep of the PD loop), with the plant's J when simulated.
struct InertiaEstimate {
  double wn = 0.0;
  double true_j = 0.0;  ///< the simulated plant's inertia (0: unknown)
  double loop_j = 0.0;  ///< J of the PD-loop fit (0: none)
  std::optional<nlohmann::json> bode;
  std::string wn_from;
  std::optional<analysis::ThirdOrderDelay> fitted;  ///< the paper model's fit (no PD zero)
  analysis::PdInertia pd;
  std::optional<analysis::ThirdOrderInertia> third;
};

InertiaEstimate estimate_inertia(InertiaOpts& o) {
  InertiaEstimate e;
  e.wn = o.wn;
  if (!(e.wn > 0.0)) {
    if (o.bode.feedback == "both") o.bode.feedback = "encoder";
    const auto results = run_bode(o.sim, o.bode);
    const BodeResult& b = results.front();
    e.wn = b.has_pd_fit ? b.fit_pd.model.wn_rad_s : b.fit.model.wn_rad_s;
    e.wn_from = b.has_pd_fit ? "fit with the PD zero" : "paper model fit";
    e.bode = to_json(b);
    if (!b.has_pd_fit) e.fitted = b.fit.model;
    if (o.bode.plant == "sim")
      e.true_j = o.bode.plant_inertia > 0 ? o.bode.plant_inertia : base_sim_config(o.sim).plant.inertia_kg_m2;
    if (e.bode->contains("fit_loop")) e.loop_j = (*e.bode)["fit_loop"]["J_kg_m2"].get<double>();
  }
  e.pd = analysis::inertia_from_pd(o.kp, o.kd, e.wn);
  // The paper's model fitted to the no-feed-forward loop: its lag T is the
  // actuator lag inside the loop; matching the cubic's coefficients corrects J.
  if (e.fitted)
    e.third = analysis::inertia_from_third_order(o.kp, e.fitted->wn_rad_s, e.fitted->zeta, e.fitted->t_pole_s);
  return e;
}

nlohmann::json inertia_json(const InertiaEstimate& e, const InertiaOpts& o) {
  nlohmann::json j;
  const auto error_pct = [&e](double v) { return 100.0 * (v - e.true_j) / e.true_j; };
  if (e.bode) {
    j["wn_from"] = e.wn_from;
    j["bode"] = *e.bode;
  }
  if (e.loop_j > 0) {
    j["loop_fit_inertia_kg_m2"] = e.loop_j;
    if (e.true_j > 0) j["loop_fit_inertia_error_pct"] = error_pct(e.loop_j);
  }
  j["wn_rad_s"] = e.pd.wn_rad_s;
  j["tau_s"] = e.pd.tau_s;
  j["inertia_kg_m2"] = e.pd.inertia_kg_m2;
  j["zeta_implied"] = e.pd.zeta_implied;
  j["kp"] = o.kp;
  j["kd"] = o.kd;
  if (e.true_j > 0) {
    j["plant_inertia_kg_m2"] = e.true_j;
    j["inertia_error_pct"] = error_pct(e.pd.inertia_kg_m2);
  }
  j["paper"] = {{"wn_rad_s", Paper::wn_rad_s}, {"tau_s", Paper::tau_s}, {"inertia_kg_m2", Paper::inertia_kg_m2}};
  if (e.third) {
    j["third_order"] = {{"inertia_kg_m2", e.third->inertia_kg_m2},
                        {"motor_tau_s", e.third->motor_tau_s},
                        {"kd_implied", e.third->kd_implied},
                        {"T_s", e.fitted->t_pole_s},
                        {"zeta", e.fitted->zeta}};
    if (e.true_j > 0) j["third_order"]["inertia_error_pct"] = error_pct(e.third->inertia_kg_m2);
  }
  return j;
}

void print_inertia(const InertiaEstimate& e, const InertiaOpts& o) {
  const double true_j = e.true_j;
  std::printf("Inertia from ωn: ωn %.3f rad/s → τ %.4f s → J = kp/ωn² = %.6f kg·m² (kp %.3f; implied ζ %.3f)\n",
              e.pd.wn_rad_s, e.pd.tau_s, e.pd.inertia_kg_m2, o.kp, e.pd.zeta_implied);
  if (true_j > 0)
    std::printf("  plant inertia %.6f kg·m²: error %+.2f %%\n", true_j, 100.0 * (e.pd.inertia_kg_m2 - true_j) / true_j);
  if (e.third) {
    std::printf("  with the fitted lag T %.2f ms in the loop: J = kp·(1 + 2ζωn·T)/ωn² = %.6f kg·m²",
                e.fitted->t_pole_s * 1e3, e.third->inertia_kg_m2);
    if (true_j > 0) std::printf(" (error %+.2f %%)", 100.0 * (e.third->inertia_kg_m2 - true_j) / true_j);
    std::printf(", τm %.2f ms, implied kd %.4f (known %.4f)\n", e.third->motor_tau_s * 1e3, e.third->kd_implied, o.kd);
  }
  if (e.loop_j > 0) {
    std::printf("  PD-loop fit (J, motor lag, Td free; kp, kd known): J %.6f kg·m²", e.loop_j);
    if (true_j > 0) std::printf(", error %+.2f %%", 100.0 * (e.loop_j - true_j) / true_j);
    std::printf("\n");
  }
  std::printf("  paper: %.2f rad/s → %.3f s → %.5f kg·m²\n", Paper::wn_rad_s, Paper::tau_s, Paper::inertia_kg_m2);
}

void setup_inertia(CLI::App* parent, int& exit_code) {
  auto o = std::make_shared<InertiaOpts>();
  o->bode.feedback = "encoder";
  CLI::App* c = parent->add_subcommand(
      "inertia",
      "inertia from the Bode-fitted ωn of the PD loop: J = kp/ωn², τ = 1/ωn (paper: 6.69 rad/s → 0.00788 kg·m²)");
  add_sim_flags(c, o->sim);
  add_bode_flags(c, o->bode);
  c->add_option("--wn", o->wn, "use this natural frequency [rad/s] instead of running a Bode sweep (default: none)")
      ->check(number({"rad/s", 0.0, 1e4, true, "the sweep's frequencies are below 1e4 rad/s"}));
  // Gains: the paper's are 0.353 and 0.071; 100 times the motors' whole torque per radian is no PD loop.
  c->add_option("--kp", o->kp, "PD proportional gain [N·m/rad]")
      ->capture_default_str()
      ->check(number({"N·m/rad", 0.0, 100.0, true, "the paper's kp is 0.353"}));
  c->add_option("--kd", o->kd, "PD derivative gain [N·m·s/rad]")
      ->capture_default_str()
      ->check(number({"N·m·s/rad", 0.0, 100.0, false, "the paper's kd is 0.071"}));
  add_output_flags(c, o->out);
  on_run(c, exit_code, [o] {
    const InertiaEstimate e = estimate_inertia(*o);
    const nlohmann::json j = inertia_json(e, *o);
    if (!o->out.plot_dir.empty() && e.bode) {
      const nlohmann::json pj = {{"series", nlohmann::json::array({*e.bode})}};
      plot_or_warn("experiment inertia", "plot_bode.py", o->out.plot_dir, "inertia_bode", pj);
    }
    if (!emit_json(o->out, j)) print_inertia(e, *o);
    return 0;
  });
}

}  // namespace horizon::cli::exp
