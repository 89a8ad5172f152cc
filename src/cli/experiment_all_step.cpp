// src/cli/experiment_all_step.cpp — report section 2: 90° step, vision vs encoder feedback (paper Fig. 7).
#include <algorithm>
#include <span>
#include <sstream>

#include "experiment_all.hpp"
#include "horizon/units.hpp"

namespace horizon::cli::exp::all {

StepSection run_step(const Plan& plan) {
  StepSection s;
  const auto step = [&](const char* driver, const SimOptions& sim, runtime::SimFeedback feedback, const char* label) {
    StepRow row{driver, step_sim(sim, feedback, s.step_deg, 3.0), std::nullopt};
    row.run.label = label;
    s.rows.push_back(std::move(row));
  };
  step("low-latency", plan.low_latency, runtime::SimFeedback::kEncoder, "encoder");
  step("low-latency", plan.low_latency, runtime::SimFeedback::kVision, "vision, low-latency");
  step("paper-era", plan.paper_era_newest, runtime::SimFeedback::kVision, "vision, paper-era (newest)");
  // The delay the eye sees between the curves: each vision response against the encoder run.
  const TickLog& ref = s.rows.front().run.log;
  const double dt = ref.t_s[1] - ref.t_s[0];
  for (std::size_t i = 1; i < s.rows.size(); ++i) {
    const std::vector<double>& y = s.rows[i].run.log.true_angle_rad;
    const std::size_t n = std::min(ref.true_angle_rad.size(), y.size());
    s.rows[i].lag =
        analysis::cross_correlation_lag(std::span(ref.true_angle_rad).first(n), std::span(y).first(n), dt, 1.0);
  }
  return s;
}

namespace {
std::string lag_cell(const StepRow& row) {
  if (!row.lag) return "— (reference)";
  if (!row.lag->ok) return "not resolved";
  return fmt(row.lag->lag_s * 1e3, 0) + " (r " + fmt(row.lag->correlation, 3) + ")";
}
}  // namespace

std::string step_markdown(const StepSection& s, const DrawFigure& draw) {
  std::ostringstream md;
  md << "## 2. 90° step, vision vs encoder feedback (paper Fig. 7)\n\n| driver | feedback | rise ms | overshoot % "
        "| settling (5 %) ms | fluctuation rms ° | p-p ° | lag behind encoder ms (cross-correlation) "
        "|\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& row : s.rows) {
    const auto& m = row.run.metrics;
    md << "| " << row.driver << " | " << row.run.label << " | " << fmt(m.rise_time_s * 1e3, 0) << " | "
       << fmt(m.overshoot_pct, 1) << " | " << (m.settled ? fmt(m.settling_time_s * 1e3, 0) : std::string("never"))
       << " | " << fmt(m.steady_fluct_rms / units::kRadPerDeg, 3) << " | "
       << fmt(m.steady_fluct_pp / units::kRadPerDeg, 3) << " | " << lag_cell(row) << " |\n";
  }
  md << "\nLag: the shift of the true-angle response that best matches the encoder run's (maximum of the "
        "normalised cross-correlation over ±1 s at 1 ms steps; r is that correlation). Rise time alone hides a "
        "response that rises as fast but later.\n\n"
     << draw(step_figure(s));
  return md.str();
}

void step_json(const StepSection& s, nlohmann::json& results) {
  for (const auto& row : s.rows) {
    nlohmann::json j = {{"label", row.run.label}, {"metrics", to_json(row.run.metrics)}};
    if (row.lag && row.lag->ok)
      j["lag_behind_encoder"] = {{"lag_ms", row.lag->lag_s * 1e3}, {"correlation", row.lag->correlation}};
    results["step"].push_back(j);
  }
}

Figure step_figure(const StepSection& s) {
  std::vector<StepRun> runs;
  for (const auto& row : s.rows) runs.push_back(row.run);
  nlohmann::json j = step_plot_json(runs, s.step_deg);
  j["lag_reference"] = s.rows.front().run.label;
  for (std::size_t i = 0; i < s.rows.size(); ++i)
    if (s.rows[i].lag && s.rows[i].lag->ok) j["series"][i]["lag_ms"] = s.rows[i].lag->lag_s * 1e3;
  return {"plot_step.py", "step", j};
}

}  // namespace horizon::cli::exp::all
