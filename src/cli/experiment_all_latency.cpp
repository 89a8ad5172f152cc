// src/cli/experiment_all_latency.cpp — report section 5: the latency budget, stage by stage.
//
// For every Setting: the estimation-path stages measured by ablation
// (experiment_latency.cpp), their sum checked against the delay measured with
// everything on, and the actuation stages.
#include <sstream>

#include "experiment_all.hpp"

namespace horizon::cli::exp::all {

const LatencyResult& LatencySection::at(Setting s) const {
  return budgets.at(static_cast<std::size_t>(s));  // kSettings order is the enum's order
}

LatencySection run_latency(const Plan& plan) {
  LatencySection s;
  for (Setting setting : kSettings) {
    s.budgets.push_back(latency_sim(plan.sim(setting), plan.lat_sweep, ""));
    s.budgets.back().label = key(setting);
  }
  return s;
}

namespace {
/// A stage's time; a negative one cannot be a delay: not resolved, with its uncertainty (not drawn either).
std::string stage_ms(const analysis::LatencyStage& s) {
  if (s.resolved()) return fmt(s.mean_ms, 3);
  return "not resolved (" + fmt(s.mean_ms, 3) + " ± " + fmt(s.stderr_ms, 3) + ")";
}

std::string budget_table(const LatencyResult& l) {
  std::ostringstream md;
  md << "### " << l.label << "\n\n| stage | ms | source | how |\n|---|---|---|---|\n";
  for (const auto& s : l.budget.stages) {
    if (s.path == analysis::StagePath::kEstimation)
      md << "| " << s.name << " | " << stage_ms(s) << " | " << analysis::to_string(s.source) << " | " << s.note
         << " |\n";
  }
  md << "| **sum (estimation path)** | **" << fmt(l.estimation_ms, 3) << "** | | |\n| measured, all on | "
     << fmt(l.measured_ms, 3) << " | simulator | difference " << fmt(l.check.difference_ms, 3)
     << " ms: " << (l.check.within ? "adds up" : "does NOT add up") << " within 0.5 ms |\n";
  for (const auto& s : l.budget.stages) {
    if (s.path == analysis::StagePath::kActuation)
      md << "| " << s.name << " (actuation) | " << fmt(s.mean_ms, 3) << " | " << analysis::to_string(s.source) << " | "
         << s.note << " |\n";
  }
  md << "| motor lag τm (actuation, first order) | " << fmt(l.motor_tau_ms, 1)
     << " | model | a pole, fitted as T |\n\n";
  return md.str();
}
}  // namespace

std::string latency_markdown(const LatencySection& s, const DrawFigure& draw) {
  std::ostringstream md;
  md << "## 5. Latency budget, stage by stage\n\nEach device/host stage is measured by ablation (delay with all "
        "stages on minus "
        "the delay with that stage ideal); the estimator's share is the delay with every device stage ideal minus "
        "the sensor. "
        "The sum is checked against the delay measured with everything on (tolerance 0.5 ms). A stage measured "
        "below zero cannot be a delay: it is *not resolved* from zero, given with ± its standard error (the two "
        "mean-error fits taken as independent), kept in the sum and not drawn as a bar.\n\n";
  for (const auto& l : s.budgets) md << budget_table(l);
  md << draw(latency_figure(s));
  return md.str();
}

void latency_json(const LatencySection& s, nlohmann::json& results) {
  for (const auto& l : s.budgets) results["latency"].push_back(to_json(l));
}

Figure latency_figure(const LatencySection& s) { return {"plot_latency.py", "latency", latency_plot_json(s.budgets)}; }

}  // namespace horizon::cli::exp::all
