// src/cli/experiment_all_step.cpp — report section 2: 90° step, vision vs encoder feedback (paper Fig. 7).
#include <sstream>

#include "experiment_all.hpp"
#include "horizon/units.hpp"

namespace horizon::cli::exp::all {

StepSection run_step(const Plan& plan) {
  StepSection s;
  const auto step = [&](const char* driver, const SimOptions& sim, runtime::SimFeedback feedback, const char* label) {
    StepRow row{driver, step_sim(sim, feedback, s.step_deg, 3.0)};
    row.run.label = label;
    s.rows.push_back(std::move(row));
  };
  step("low-latency", plan.low_latency, runtime::SimFeedback::kEncoder, "encoder");
  step("low-latency", plan.low_latency, runtime::SimFeedback::kVision, "vision, low-latency");
  step("paper-era", plan.paper_era_newest, runtime::SimFeedback::kVision, "vision, paper-era (newest)");
  return s;
}

std::string step_markdown(const StepSection& s, const DrawFigure& draw) {
  std::ostringstream md;
  md << "## 2. 90° step, vision vs encoder feedback (paper Fig. 7)\n\n| driver | feedback | rise ms | overshoot % "
        "| settling (5 %) ms | fluctuation rms ° | p-p ° |\n|---|---|---|---|---|---|---|\n";
  for (const auto& row : s.rows) {
    const auto& m = row.run.metrics;
    md << "| " << row.driver << " | " << row.run.label << " | " << fmt(m.rise_time_s * 1e3, 0) << " | "
       << fmt(m.overshoot_pct, 1) << " | " << (m.settled ? fmt(m.settling_time_s * 1e3, 0) : std::string("never"))
       << " | " << fmt(m.steady_fluct_rms / units::kRadPerDeg, 3) << " | "
       << fmt(m.steady_fluct_pp / units::kRadPerDeg, 3) << " |\n";
  }
  md << "\n" << draw(step_figure(s));
  return md.str();
}

void step_json(const StepSection& s, nlohmann::json& results) {
  for (const auto& row : s.rows)
    results["step"].push_back({{"label", row.run.label}, {"metrics", to_json(row.run.metrics)}});
}

Figure step_figure(const StepSection& s) {
  std::vector<StepRun> runs;
  for (const auto& row : s.rows) runs.push_back(row.run);
  return {"plot_step.py", "step", step_plot_json(runs, s.step_deg)};
}

}  // namespace horizon::cli::exp::all
