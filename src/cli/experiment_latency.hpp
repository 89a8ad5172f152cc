// src/cli/experiment_latency.hpp — latency budget of a simulated setting (see experiment_latency.cpp).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "experiment_common.hpp"
#include "experiment_sim.hpp"
#include "horizon/analysis/latency_budget.hpp"

namespace horizon::cli::exp {

struct LatencyResult {
  std::string label;
  analysis::LatencyBudget budget;            ///< estimation + actuation stages
  std::vector<analysis::LatencyStage> host;  ///< host compute stages from a trace (µs-level; informative)
  std::map<std::string, double> trace_end_to_end_us;
  double estimation_ms = 0.0;  ///< sum of the estimation-path stages
  double measured_ms = 0.0;    ///< mean-error slope with every stage on
  double measured_stderr_ms = 0.0;
  analysis::BudgetCheck check;
  double actuation_ms = 0.0;
  double motor_tau_ms = 0.0;
  double encoder_filter_ms = 0.0;
  RmseSpeedResult sweep;  ///< the all-on sweep
};

/// Budget by ablation for `sim`'s setting; `trace_path` optional.
LatencyResult latency_sim(const SimOptions& sim, const RmseSweepOptions& sweep, const std::string& trace_path);
nlohmann::json to_json(const LatencyResult& r);
nlohmann::json latency_plot_json(const std::vector<LatencyResult>& rs);
void print_latency(const LatencyResult& r);

}  // namespace horizon::cli::exp
