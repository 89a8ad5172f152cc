// src/cli/experiment_all_summary.cpp — report section 6: measured delays vs the paper.
//
// One row per (setting, controller): the constant-rate delays of section 1, the
// Bode delays of section 3, the budget of section 5, and two predictions
// checked against the measurement (the Bode budget and Td of the feedback output).
#include <sstream>

#include "experiment_all.hpp"

namespace horizon::cli::exp::all {

namespace {

std::vector<SummaryRow> summary_rows() {
  using S = Setting;
  return {
      {"paper era (libcaer defaults, paced host loop, 4.1 kHz UART)", "vision", S::kPaperEraPaced, Loop::kVisionPaced,
       S::kPaperEraPaced, true, true, "12 ± 1", "13.8"},
      {"paper era", "encoder", std::nullopt, Loop::kEncoderPaperEra, S::kPaperEra, false, true, "—", "5.9"},
      {"paper era, what-if: encoder sampled once per 10 ms container, control every tick", "encoder", std::nullopt,
       Loop::kEncoderSampled, S::kPaperEra, false, true, "—", "5.9"},
      {"paper era, what-if: container host loop (read, PD and command once per 10 ms container)", "encoder",
       std::nullopt, Loop::kEncoderContainer, S::kPaperEra, false, true, "—", "5.9"},
      {"paper era, what-if: container host loop", "vision", std::nullopt, Loop::kVisionContainer, S::kPaperEra, true,
       true, "—", "13.8"},
      {"horizon low latency", "vision", S::kLowLatency, Loop::kVisionLowLatency, S::kLowLatency, true, false, "—", "—"},
      {"horizon low latency", "encoder", std::nullopt, Loop::kEncoderHorizon, S::kLowLatency, false, false, "—", "—"},
  };
}

std::optional<double> ms_if(bool have, double seconds) {
  return have ? std::optional<double>(seconds * 1e3) : std::nullopt;
}

SummaryLine summary_line(const SummaryRow& row, const Plan& plan, const RmseSection& rmse, const BodeSection& bode,
                         const LatencySection& latency, double est_lag_freq_ms) {
  // Mean command hold of a container host loop and of the per-tick loop.
  const double container_hold_ms = 0.5e-3 * sim::TransportConfig::paper_era().container_interval_us;
  const double tick_hold_ms = 0.5 * 1000.0 / base_sim_config(plan.paper_era).tick_hz;
  const BodeResult& b = bode.at(row.bode).result;
  const LatencyResult& l = latency.at(row.latency);
  SummaryLine s;
  s.row = row;
  s.estimation_ms = row.vision ? l.estimation_ms : 0.0;
  // A container host loop (control step once per container) holds its command
  // for a container instead of a tick: the actuation path's hold grows by
  // half the interval minus half a tick, and so does the forward Td.
  const double extra_forward_ms = container_command_hold(row.bode) ? container_hold_ms - tick_hold_ms : 0.0;
  s.actuation_ms = l.actuation_ms + extra_forward_ms;
  s.budget_ms = s.estimation_ms + s.actuation_ms;
  if (row.rmse) s.rmse = &rmse.at(*row.rmse);
  s.td_true_ms = b.fit.model.delay_s * 1e3;
  s.td_feedback_ms = b.fit_feedback.model.delay_s * 1e3;
  s.joint_td_true_ms = ms_if(b.has_joint_weighted, b.joint_weighted.model_a.delay_s);
  s.joint_td_feedback_ms = ms_if(b.has_joint_weighted, b.joint_weighted.model_b.delay_s);
  s.model_free_d_ms = ms_if(b.has_ratio_delay, b.ratio_delay.delay_s);
  s.model_free_d_stderr_ms = ms_if(b.has_ratio_delay, b.ratio_delay.delay_stderr_s);
  s.loop_joint_td_ms = ms_if(b.has_loop_joint, b.loop_joint.model.delay_s);
  s.loop_joint_d_ms = ms_if(b.has_loop_joint, b.loop_joint.model.feedback_delay_s);
  // A container host loop holds its feedback for one container: mean wait half the interval.
  const double hold_ms = container_feedback_hold(row.bode) ? container_hold_ms : 0.0;
  s.predicted_d_ms = (row.vision ? s.estimation_ms + est_lag_freq_ms : 0.0) + hold_ms;
  s.forward_td_ms = forward_td_ms(bode, row.paper_actuator) + extra_forward_ms;
  s.td_feedback_predicted_ms = s.forward_td_ms + s.model_free_d_ms.value_or(0.0);
  return s;
}

std::string or_na(const std::optional<double>& v) { return v ? fmt(*v, 2) : "n/a"; }

std::string summary_table_row(const SummaryLine& s) {
  std::string slope = "—", bias = "—";
  if (s.rmse) {
    slope = delay_pm(s.rmse->linear);
    bias = bias_pm(*s.rmse);
  }
  const double d_meas = s.model_free_d_ms.value_or(0.0);
  const std::string dmf = s.model_free_d_ms ? fmt(d_meas, 2) + " ± " + fmt(*s.model_free_d_stderr_ms, 2) : "n/a";
  std::ostringstream md;
  md << "| " << s.row.setting << " | " << s.row.controller << " | " << slope << " | " << bias << " | "
     << fmt(s.td_true_ms, 2) << " / " << fmt(s.td_feedback_ms, 2) << " | "
     << (s.joint_td_true_ms ? or_na(s.joint_td_true_ms) + " / " + or_na(s.joint_td_feedback_ms) : "n/a") << " | **"
     << dmf << "** | " << fmt(s.estimation_ms, 2) << " + " << fmt(s.actuation_ms, 2) << " = " << fmt(s.budget_ms, 2)
     << " | " << fmt(s.predicted_d_ms, 2) << " / " << fmt(d_meas, 2) << " / " << fmt(d_meas - s.predicted_d_ms, 2)
     << " | " << fmt(s.forward_td_ms, 2) << " + " << fmt(d_meas, 2) << " = **" << fmt(s.td_feedback_predicted_ms, 2)
     << "** | " << s.row.paper_rmse << " | " << s.row.paper_td << " |\n";
  return md.str();
}

}  // namespace

double forward_td_ms(const BodeSection& bode, bool paper_actuator) {
  return bode.at(paper_actuator ? Loop::kEncoderPaperEra : Loop::kEncoderHorizon).result.fit.model.delay_s * 1e3;
}

SummarySection run_summary(const Plan& plan, const RmseSection& rmse, const BodeSection& bode,
                           const LatencySection& latency) {
  SummarySection s;
  // The estimator's own lag under sinusoidal motion (which constant-rate spins
  // do not show): model-free D of the low-latency vision loop minus that
  // setting's delivery budget. Added to another setting's constant-rate
  // budget it predicts that setting's model-free D (a check of additivity).
  const BodeResult& ll_vis = bode.at(Loop::kVisionLowLatency).result;
  s.estimator_lag_at_frequency_ms =
      ll_vis.has_ratio_delay ? ll_vis.ratio_delay.delay_s * 1e3 - latency.at(Setting::kLowLatency).estimation_ms : 0.0;
  for (const auto& row : summary_rows())
    s.lines.push_back(summary_line(row, plan, rmse, bode, latency, s.estimator_lag_at_frequency_ms));
  return s;
}

std::string summary_markdown(const SummarySection& s) {
  std::ostringstream md;
  md << "## 6. Summary: measured delays vs the paper\n\n"
        "*Budget* = estimation-path stages (measured by ablation at constant rates, section 5; vision only) + "
        "actuation "
        "stages (half-tick hold, UART, firmware + DShot). The 30 ms motor lag is a pole (T), not dead time.\n\n"
        "Bode columns: plain fit (the paper's method) of the true-angle / feedback-signal output; joint "
        "third-order fit of "
        "both outputs under the SNR rule (section 3c); model-free D = phase slope of feedback/true. *Bode budget*: "
        "the "
        "constant-rate estimation budget + the estimator's lag under sinusoidal motion ("
     << fmt(s.estimator_lag_at_frequency_ms, 2)
     << " ms: model-free D of the low-latency vision loop minus its delivery budget, so that row is the "
        "definition, "
        "not a check) predicts D (container host loops add the mean hold of their feedback, half the 10 ms "
        "container interval). *Td(feedback) predicted* = forward Td (encoder loop of the same actuator, plain fit) "
        "+ "
        "measured D: the Td a noise-free fit of the feedback-signal output would read (container host loops: + the "
        "4.5 ms by which "
        "their command hold exceeds the tick hold, in the budget and in the forward Td).\n\n"
        "| setting | controller | RMSE-slope delay ms | mean-error delay ms | Bode Td ms plain, true / feedback | "
        "Bode Td ms joint "
        "(SNR rule), true / feedback | model-free D ms | budget ms (estimation + actuation) | Bode budget: "
        "predicted D / "
        "measured D / difference ms | Td(feedback) predicted ms | paper RMSE slope | paper Bode Td |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& line : s.lines) md << summary_table_row(line);
  md << "\n";
  return md.str();
}

void summary_json(const SummarySection& s, nlohmann::json& results) {
  for (const auto& l : s.lines) {
    results["summary"].push_back(
        {{"setting", l.row.setting},
         {"controller", l.row.controller},
         {"bode_td_true_ms", l.td_true_ms},
         {"bode_td_feedback_ms", l.td_feedback_ms},
         {"bode_joint_td_true_ms", l.joint_td_true_ms.value_or(-1.0)},
         {"bode_joint_td_feedback_ms", l.joint_td_feedback_ms.value_or(-1.0)},
         {"model_free_delay_ms", l.model_free_d_ms.value_or(-1.0)},
         {"model_free_delay_stderr_ms", l.model_free_d_stderr_ms.value_or(-1.0)},
         {"pd_loop_joint_td_ms", l.loop_joint_td_ms.value_or(-1.0)},
         {"pd_loop_joint_d_ms", l.loop_joint_d_ms.value_or(-1.0)},
         {"estimator_lag_at_frequency_ms", s.estimator_lag_at_frequency_ms},
         {"bode_budget_predicted_d_ms", l.predicted_d_ms},
         {"forward_td_ms", l.forward_td_ms},
         {"td_feedback_predicted_ms", l.td_feedback_predicted_ms},
         {"budget_estimation_ms", l.estimation_ms},
         {"budget_actuation_ms", l.actuation_ms},
         {"budget_ms", l.budget_ms},
         {"rmse_slope_ms", l.rmse && l.rmse->linear.ok ? l.rmse->linear.delay_s * 1e3 : -1.0},
         {"mean_error_delay_ms", l.rmse && l.rmse->bias_ok ? l.rmse->bias_fit.b * 1e3 : -1.0}});
  }
}

}  // namespace horizon::cli::exp::all
