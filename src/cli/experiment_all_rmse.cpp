// src/cli/experiment_all_rmse.cpp — report section 1: RMSE vs angular speed → delay (paper Fig. 6).
//
// Constant-rate spins (estimation only) for every Setting, the delay fitted by
// the paper's method (RMSE slope) and by the mean error; injected delays on the
// low-latency setting; the angle traces of one spin per setting shown.
#include <sstream>
#include <stdexcept>

#include "experiment_all.hpp"
#include "horizon/units.hpp"

namespace horizon::cli::exp::all {

namespace {
/// The spin whose lag shows best: the first at ≥ 400 °/s, else the fastest.
std::size_t shown_spin(const RmseSweepOptions& sweep) {
  for (std::size_t i = 0; i < sweep.rates_dps.size(); ++i)
    if (sweep.rates_dps[i] >= 400) return i;
  return sweep.rates_dps.size() - 1;
}
}  // namespace

const RmseSpeedResult& RmseSection::at(Setting s) const {
  for (const auto& r : runs)
    if (r.setting == s) return r.result;
  throw std::logic_error(std::string("experiment all: no RMSE sweep for ") + key(s));
}

RmseSection run_rmse(const Plan& plan) {
  RmseSection s;
  for (Setting setting : kSettings) {
    std::vector<TickLog> logs;
    s.runs.push_back({setting, rmse_speed_sim(plan.sim(setting), plan.sweep, &logs)});
    const std::string at = ", constant spin at " + fmt(plan.sweep.rates_dps[shown_spin(plan.sweep)], 0) + " °/s";
    if (setting == Setting::kLowLatency)
      s.angles.push_back({"low-latency driver" + at, logs[shown_spin(plan.sweep)]});
    else if (setting == Setting::kPaperEraNewest)
      s.angles.push_back({"paper-era driver (window from the newest event)" + at, logs[shown_spin(plan.sweep)]});
  }
  s.injected_baseline_ms = s.at(Setting::kLowLatency).bias_fit.b * 1e3;
  for (double d : {3.0, 6.0, 12.0}) {
    SimOptions sim = plan.low_latency;
    sim.extra_delay_ms = d;
    s.injected.push_back({d, rmse_speed_sim(sim, plan.sweep)});
  }
  return s;
}

std::string rmse_markdown(const Plan& plan, const RmseSection& s, const DrawFigure& draw) {
  const std::vector<Figure> figures = rmse_figures(s);
  std::ostringstream md;
  md << "## 1. RMSE vs angular speed → delay (paper Fig. 6: 2.0° floor, 12 ± 1 ms)\n\n";
  md << "Constant-rate spins, estimation only. *Paper method*: line through the points above the floor (RMSE ≥ "
     << fmt(plan.sweep.floor_ratio, 1)
     << " × floor). *Mean-error method*: slope of −mean(error) vs speed (a pure lag τ gives "
        "error −τ·v, noise averages out).\n\n";
  md << "| setting | floor ° | RMSE-slope delay ms (paper method) | mean-error delay ms | valid fraction "
        "|\n|---|---|---|---|---|\n";
  for (const auto& run : s.runs) {
    const auto& r = run.result;
    md << "| " << plan.label(run.setting) << " | " << fmt(r.linear.floor / units::kRadPerDeg, 2) << " | "
       << delay_pm(r.linear) << " | " << bias_pm(r) << " | " << fmt(r.valid_fraction, 3) << " |\n";
  }
  md << "| paper (DAVIS240C, libcaer) | 2.0 | 12 ± 1 | — | — |\n\n";
  md << draw(figures.front());

  md << "### Injected delays (low-latency setting + extra transport delay)\n\n| injected ms | mean-error delay ms "
        "| recovered ms (− baseline) | error ms | RMSE-slope delay ms |\n|---|---|---|---|---|\n";
  for (const auto& inj : s.injected) {
    const double got = inj.result.bias_fit.b * 1e3, base = s.injected_baseline_ms;
    md << "| " << fmt(inj.injected_ms, 1) << " | " << fmt(got, 2) << " | " << fmt(got - base, 2) << " | "
       << fmt(got - base - inj.injected_ms, 2) << " | " << delay_pm(inj.result.linear) << " |\n";
  }
  md << "\n";
  for (std::size_t i = 1; i < figures.size(); ++i) md << draw(figures[i]);
  return md.str();
}

void rmse_json(const Plan& plan, const RmseSection& s, nlohmann::json& results) {
  for (const auto& run : s.runs) {
    auto& j = results["rmse_speed"][key(run.setting)];
    j = to_json(run.result);
    j["label"] = plan.label(run.setting);
  }
  for (const auto& inj : s.injected) {
    const double got = inj.result.bias_fit.b * 1e3;
    results["injected"].push_back(
        {{"injected_ms", inj.injected_ms},
         {"mean_error_delay_ms", got},
         {"recovered_ms", got - s.injected_baseline_ms},
         {"rmse_slope_delay_ms", inj.result.linear.ok ? inj.result.linear.delay_s * 1e3 : -1.0},
         {"rmse", to_json(inj.result)}});
  }
}

std::vector<Figure> rmse_figures(const RmseSection& s) {
  nlohmann::json speed = {{"series", nlohmann::json::array()},
                          {"paper", {{"floor_deg", Paper::floor_deg}, {"delay_ms", Paper::rmse_delay_ms}}}};
  for (const auto& run : s.runs) {
    nlohmann::json series = to_json(run.result);
    series["label"] = key(run.setting);
    speed["series"].push_back(series);
  }
  std::vector<Figure> figures{{"plot_rmse_speed.py", "rmse_speed", speed}};
  for (std::size_t i = 0; i < s.angles.size(); ++i)
    figures.push_back(
        {"plot_angle.py", "angle_" + std::to_string(i), angle_plot_json(s.angles[i].log, s.angles[i].title, 0.6)});
  return figures;
}

}  // namespace horizon::cli::exp::all
