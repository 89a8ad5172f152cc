// src/cli/experiment_rmse.cpp — `horizon experiment rmse-speed`: delay from the RMSE slope.
//
// Simulation: constant-rate spins (estimation only), one RMSE per rate. Logs
// (--log-in, repeatable): ticks binned by |true rate|. Either way the RMSE-vs-
// speed points are fitted with the paper's line above the floor (and the
// quadrature model) and the slope is reported as the delay.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <tuple>

#include "experiment_common.hpp"
#include "experiment_sim.hpp"
#include "flag_values.hpp"
#include "guarded.hpp"
#include "horizon/units.hpp"

namespace horizon::cli::exp {
namespace {

void print_text(const RmseSpeedResult& r, const std::string& what) {
  std::printf("RMSE vs speed (%s): %zu samples, valid fraction %.3f\n", what.c_str(), r.samples, r.valid_fraction);
  std::printf("  %10s %10s %10s %8s %5s\n", "speed °/s", "RMSE °", "mean err °", "samples", "fit");
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    std::printf("  %10.1f %10.3f %10.3f %8zu %5s\n", r.points[i].speed / units::kRadPerDeg,
                r.points[i].rmse / units::kRadPerDeg,
                i < r.point_bias.size() ? r.point_bias[i] / units::kRadPerDeg : 0.0, r.points[i].n,
                r.linear.used.size() > i && r.linear.used[i] ? "yes" : "-");
  }
  if (r.linear.ok) {
    std::printf("  linear fit (paper method): floor %.2f°, delay %.2f ± %.2f ms (r² %.4f, %zu points)\n",
                r.linear.floor / units::kRadPerDeg, r.linear.delay_s * 1e3, r.linear.delay_stderr_s * 1e3, r.linear.r2,
                r.linear.n_used);
  } else {
    std::printf("  linear fit (paper method): not reported: %s\n", fit_verdict(r.linear).c_str());
  }
  for (const auto& b : r.too_few)
    std::printf("  bin %.0f–%.0f °/s: too few ticks (%zu), not reported\n", b.speed_lo_dps, b.speed_hi_dps, b.samples);
  if (r.bias_ok) {
    std::printf("  mean-error fit (lag = −mean error / speed): delay %.2f ± %.2f ms\n", r.bias_fit.b * 1e3,
                r.bias_fit.se_b * 1e3);
  }
  if (r.quadrature.ok) {
    std::printf("  quadrature fit: noise %.2f°, delay %.2f ± %.2f ms\n", r.quadrature.intercept / units::kRadPerDeg,
                r.quadrature.delay_s * 1e3, r.quadrature.delay_stderr_s * 1e3);
  }
  std::printf("  paper: %.1f° floor, %.0f ± %.0f ms\n", Paper::floor_deg, Paper::rmse_delay_ms,
              Paper::rmse_delay_pm_ms);
}

}  // namespace

nlohmann::json angle_plot_json(const TickLog& log, const std::string& label, double t_max_s,
                               const std::string& truth_label) {
  nlohmann::json j = {{"label", label}, {"truth_label", truth_label}};
  const double t0 = log.t_s.front();
  const std::size_t stride = log.size() > 4000 ? log.size() / 4000 : 1;
  for (std::size_t i = 0; i < log.size(); i += stride) {
    if (log.t_s[i] - t0 > t_max_s) break;
    if (!std::isfinite(log.true_angle_rad[i])) continue;
    j["t_s"].push_back(log.t_s[i]);
    j["est_deg"].push_back(log.est_angle_rad[i] / units::kRadPerDeg);
    j["true_deg"].push_back(log.true_angle_rad[i] / units::kRadPerDeg);
  }
  return j;
}

void setup_rmse_speed(CLI::App* parent, int& exit_code) {
  struct Opts {
    std::vector<std::string> logs;
    SimOptions sim;
    RmseSweepOptions sweep;
    RmseSpeedOptions log_opts;
    OutputFlags out;
    bool wrap_180 = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = parent->add_subcommand(
      "rmse-speed", "RMSE vs angular speed and the delay from its slope (paper Fig. 6: 2.0° floor, 12 ± 1 ms)");
  c->add_option("--log-in", o->logs, "analyse these tick logs (with true_* columns) instead of simulating")
      ->each(input_path);
  add_sim_flags(c, o->sim);
  add_rate_sweep_flags(c, o->sweep, "simulation: constant roll rates [°/s]", "simulation: seconds per rate");
  c->add_option("--skip-s", o->sweep.skip_s, "seconds at the start of each run/log not scored")
      ->capture_default_str()
      ->check(number({"seconds", 0.0, 3600.0, false, "a run is at most an hour (and must be longer than this)"}));
  c->add_option("--floor-ratio", o->sweep.floor_ratio, "a point enters the linear fit if RMSE ≥ ratio × floor")
      ->capture_default_str()
      ->check(number({"", 0.0, 1e3, false, "no rate's RMSE is 1000 times the floor"}));
  c->add_option("--bin-dps", o->log_opts.bin_dps, "logs: speed-bin width [°/s]")
      ->capture_default_str()
      ->check(number({"deg/s", 0.0, 20000.0, true, "the simulated rates stop at 20000 deg/s"}));
  c->add_option("--min-samples", o->log_opts.min_samples, "logs: minimum ticks per bin")->capture_default_str();
  c->add_flag("--wrap-180", o->wrap_180, "logs: compare angles modulo 180° (paper-mode estimates)");
  add_output_flags(c, o->out);
  on_run(c, exit_code, [o] {
    RmseSpeedResult r;
    std::vector<TickLog> logs;
    std::string what;
    if (!o->logs.empty()) {
      for (const auto& f : o->logs) logs.push_back(read_tick_log(f));
      RmseSpeedOptions lo = o->log_opts;
      lo.skip_s = o->sweep.skip_s;
      lo.floor_ratio = o->sweep.floor_ratio;
      lo.wrap_180 = o->wrap_180;
      r = rmse_speed_from_logs(logs, lo);
      what = std::to_string(logs.size()) + " log(s)";
    } else {
      if (o->sweep.skip_s >= o->sweep.duration_s)
        throw UsageError(fmt::format("--skip-s {:g} must be below --duration-s {:g}: nothing would be scored",
                                     o->sweep.skip_s, o->sweep.duration_s));
      (void)base_sim_config(o->sim);  // validate flags before the long run
      r = rmse_speed_sim(o->sim, o->sweep, &logs);
      what = "simulation, driver " + o->sim.driver + ", extra delay " + fmt(o->sim.extra_delay_ms, 1) + " ms, mode " +
             o->sim.mode;
    }
    nlohmann::json j = to_json(r);
    j["source"] = what;
    if (!o->out.plot_dir.empty()) {
      nlohmann::json pj = j;
      pj["label"] = o->logs.empty() ? o->sim.driver : std::string("log");
      for (const auto& [stem, script, data] :
           {std::tuple{std::string("rmse_speed"), std::string("plot_rmse_speed.py"), pj},
            std::tuple{std::string("angle"), std::string("plot_angle.py"),
                       angle_plot_json(
                           logs.back(), "estimated vs true angle (" + what + ")", 2.0,
                           o->logs.empty() ? "true angle (simulator)" : "true_angle_deg of " + logs.back().source)}}) {
        plot_or_warn("experiment rmse-speed", script, o->out.plot_dir, stem, data);
      }
    }
    if (!emit_json(o->out, j)) print_text(r, what);
    return r.linear.ok || r.quadrature.ok ? 0 : 3;
  });
}

}  // namespace horizon::cli::exp
