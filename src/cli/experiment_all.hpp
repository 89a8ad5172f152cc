// src/cli/experiment_all.hpp — `horizon experiment all`: the report, section by section.
//
// Each numbered section of report.md has one file, experiment_all_<section>.cpp,
// holding four functions: run_<section>() does the simulations and analyses
// and returns the section's typed result; <section>_markdown() writes its
// Markdown from that result; <section>_json() its part of results.json;
// <section>_figures() the data of its plots (drawn by tools/plot_*.py). Nothing
// searches results by label: runs are named by the Setting and Loop enums.
//
//   section 1  RMSE vs speed, injected delays, angle traces   experiment_all_rmse.cpp
//   section 2  90° step                                       experiment_all_step.cpp
//   section 3  Bode fits (3a–3d, fit recovery)                experiment_all_bode.cpp
//   section 4  inertia from the Bode fits                     experiment_all_inertia.cpp
//   section 5  latency budget                                 experiment_all_latency.cpp
//   section 6  summary: measured delays vs the paper          experiment_all_summary.cpp
//   section 7  what the paper's own numbers imply             experiment_all_paper.cpp
//
// experiment_all.cpp holds the options, the Plan and the order of the sections.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "experiment_common.hpp"
#include "experiment_latency.hpp"
#include "experiment_sim.hpp"
#include "horizon/analysis/inertia.hpp"
#include "horizon/analysis/metrics.hpp"

namespace horizon::cli::exp::all {

// --- the settings every section shares -----------------------------------------

/// The four simulated driver settings of sections 1 and 5.
enum class Setting { kLowLatency, kPaperEra, kPaperEraNewest, kPaperEraPaced };
inline constexpr std::array<Setting, 4> kSettings{Setting::kLowLatency, Setting::kPaperEra, Setting::kPaperEraNewest,
                                                  Setting::kPaperEraPaced};
/// "low_latency", "paper_era", ...: the key in results.json and the latency headings.
const char* key(Setting s);

/// The closed loops of section 3 (each one Bode sweep with the paper's method).
enum class Loop {
  kEncoderHorizon,        ///< encoder feedback, horizon actuator
  kEncoderPaperEra,       ///< encoder feedback, paper-era actuator
  kVisionLowLatency,      ///< vision, low-latency driver
  kVisionPaperEraNewest,  ///< vision, paper-era driver, window from the newest event (full run only)
  kVisionPaced,           ///< vision, paper-era driver, paced camera-time host loop
  kEncoderSampled,        ///< what-if: encoder sampled once per 10 ms container, control every tick
  kEncoderContainer,      ///< what-if: container host loop (read, PD, command once per container), encoder
  kVisionContainer,       ///< what-if: container host loop, vision
  kVisionPaced10Deg,      ///< the paced vision loop at 10° amplitude
  kVisionPacedOtherMode,  ///< the paced vision loop with the other estimator mode
  kEncoderFeedforward,    ///< 3b: encoder, α̇_des fed forward
  kVisionFeedforward,     ///< 3b: vision, low-latency, α̇_des fed forward
};
/// A container host loop: the control step (and so the command) runs once per container.
bool container_command_hold(Loop l);
/// The feedback is held for a container (the container host loops and the sampled encoder).
bool container_feedback_hold(Loop l);

/// What every section reads: the options and the derived simulation settings.
struct Plan {
  SimOptions base;  ///< --seed, --mode, --config, --quiet
  bool quick = false;
  RmseSweepOptions sweep;       ///< section 1
  RmseSweepOptions lat_sweep;   ///< section 5
  BodeSweepOptions bode;        ///< horizon's loop (α̇_des fed forward)
  BodeSweepOptions bode_paper;  ///< the paper's identification loop (α̇_des = 0)
  SimOptions low_latency, paper_era, paper_era_newest, paper_era_paced;
  double paced_lag_ms = 0.0;  ///< the paced loop's worst-case delivery lag
  int repeat_seeds = 2;       ///< 3d: seeds per repeated loop, the run of section 3 included

  [[nodiscard]] const SimOptions& sim(Setting s) const;
  /// The row label of a setting in sections 1 ("horizon low-latency (1 slice, ...)").
  [[nodiscard]] std::string label(Setting s) const;
};
Plan make_plan(const SimOptions& sim, bool quick);

/// A plot: tools/<script> draws <dir>/<stem>.png from <dir>/<stem>.json.
struct Figure {
  std::string script, stem;
  nlohmann::json data;
};
/// Draws a figure and returns its Markdown (the image, or why it was skipped).
using DrawFigure = std::function<std::string(const Figure&)>;

// --- section 1: RMSE vs speed ------------------------------------------------------
struct RmseRun {
  Setting setting;
  RmseSpeedResult result;
};
struct InjectedRun {
  double injected_ms = 0.0;
  RmseSpeedResult result;
};
struct AngleTrace {
  std::string title;
  TickLog log;
};
struct RmseSection {
  std::vector<RmseRun> runs;  ///< one per Setting, in kSettings order
  std::vector<InjectedRun> injected;
  double injected_baseline_ms = 0.0;  ///< mean-error delay of the low-latency run without injection
  std::vector<AngleTrace> angles;     ///< the ≥ 400 °/s spins of the low-latency and newest-event settings
  [[nodiscard]] const RmseSpeedResult& at(Setting s) const;
};
RmseSection run_rmse(const Plan& plan);
std::string rmse_markdown(const Plan& plan, const RmseSection& s, const DrawFigure& draw);
void rmse_json(const Plan& plan, const RmseSection& s, nlohmann::json& results);
std::vector<Figure> rmse_figures(const RmseSection& s);  ///< rmse_speed, then one angle_<i> per trace

// --- section 2: step -----------------------------------------------------------------
struct StepRow {
  std::string driver;  ///< "low-latency" | "paper-era"
  StepRun run;         ///< run.label names the feedback
  /// Cross-correlation lag of the response behind the encoder run's (not set for that run).
  std::optional<analysis::LagEstimate> lag;
};
struct StepSection {
  double step_deg = 90.0;
  std::vector<StepRow> rows;
};
StepSection run_step(const Plan& plan);
std::string step_markdown(const StepSection& s, const DrawFigure& draw);
void step_json(const StepSection& s, nlohmann::json& results);
Figure step_figure(const StepSection& s);

// --- section 3: Bode -----------------------------------------------------------------
struct BodeRun {
  Loop loop;
  BodeResult result;  ///< result.label: the row label in the report and results.json
  [[nodiscard]] bool encoder() const { return result.feedback == runtime::SimFeedback::kEncoder; }
};
struct BodeRepeatRun {
  Loop loop;
  std::vector<BodeResult> runs;  ///< one per seed; the first is the run of 3a
  std::vector<std::uint64_t> seeds;
  BodeRepeat table;
};
struct BodeSection {
  std::vector<BodeRun> paper_method;    ///< 3a and 3c, in report order
  std::vector<BodeRepeatRun> repeats;   ///< 3d
  std::vector<BodeRun> feedforward;     ///< 3b
  double feedforward_zero_rad_s = 0.0;  ///< kp/kd: the zero that α̇_des fed forward puts into the loop
  analysis::ThirdOrderDelay model_truth{};
  BodeResult model_fit;  ///< the fit recovery on the model itself
  [[nodiscard]] const BodeRun& at(Loop l) const;
  [[nodiscard]] const BodeRepeatRun* repeat(Loop l) const;
};
BodeSection run_bode(const Plan& plan);
std::string bode_markdown(const Plan& plan, const BodeSection& s, const DrawFigure& draw);
void bode_json(const BodeSection& s, nlohmann::json& results);
/// bode, bode_paper_era_vision, bode_paper_era_encoder, bode_repeat, bode_ff.
std::vector<Figure> bode_figures(const BodeSection& s);

// --- section 4: inertia --------------------------------------------------------------
struct InertiaRow {
  std::string label;
  analysis::PdInertia pd;
  analysis::ThirdOrderInertia third;
  double loop_fit_inertia_kg_m2 = 0.0;
};
struct InertiaSection {
  double kp = 0.0, kd = 0.0, plant_inertia_kg_m2 = 0.0, motor_tau_s = 0.0;
  std::vector<InertiaRow> rows;  ///< one per paper-method Bode run
};
InertiaSection run_inertia(const Plan& plan, const BodeSection& bode);
std::string inertia_markdown(const InertiaSection& s);
void inertia_json(const InertiaSection& s, nlohmann::json& results);

// --- section 5: latency budget -------------------------------------------------------
struct LatencySection {
  std::vector<LatencyResult> budgets;  ///< one per Setting, in kSettings order (label = key)
  [[nodiscard]] const LatencyResult& at(Setting s) const;
};
LatencySection run_latency(const Plan& plan);
std::string latency_markdown(const LatencySection& s, const DrawFigure& draw);
void latency_json(const LatencySection& s, nlohmann::json& results);
Figure latency_figure(const LatencySection& s);

// --- section 6: summary --------------------------------------------------------------
/// One row of the summary table: which runs it reads, and the paper's numbers.
struct SummaryRow {
  std::string setting, controller;
  std::optional<Setting> rmse;  ///< the constant-rate sweep (vision rows of section 1)
  Loop bode;
  Setting latency;
  bool vision = false;
  bool paper_actuator = false;  ///< forward Td from the paper-era encoder loop (else horizon's)
  std::string paper_rmse, paper_td;
};
struct SummaryLine {
  SummaryRow row;
  double estimation_ms = 0.0, actuation_ms = 0.0, budget_ms = 0.0;
  double td_true_ms = 0.0, td_feedback_ms = 0.0;
  std::optional<double> joint_td_true_ms, joint_td_feedback_ms;  ///< the SNR-ruled joint fit
  std::optional<double> model_free_d_ms, model_free_d_stderr_ms;
  std::optional<double> loop_joint_td_ms, loop_joint_d_ms;
  double predicted_d_ms = 0.0, forward_td_ms = 0.0, td_feedback_predicted_ms = 0.0;
  const RmseSpeedResult* rmse = nullptr;  ///< into the RmseSection, if the row has a sweep
};
struct SummarySection {
  double estimator_lag_at_frequency_ms = 0.0;  ///< model-free D of the low-latency vision loop − its budget
  std::vector<SummaryLine> lines;
};
/// Forward (actuation) dead time of an actuator: its encoder loop's Td, true angle, plain fit.
double forward_td_ms(const BodeSection& bode, bool paper_actuator);
SummarySection run_summary(const Plan& plan, const RmseSection& rmse, const BodeSection& bode,
                           const LatencySection& latency);
std::string summary_markdown(const SummarySection& s);
void summary_json(const SummarySection& s, nlohmann::json& results);

// --- section 7: what the paper's numbers imply ---------------------------------------
/// The spread over the seeds of 3d of one true-angle fit of the paced vision loop.
struct TrueFitSpread {
  std::string fit;  ///< "plain fit Td", "weighted fit Td", "joint fit Td (SNR rule)"
  analysis::Spread spread;
  bool paper_method = false, joint = false;
};
struct PaperSection {
  double forward_td_ms = 0.0;             ///< horizon's paper-era Tf (section 3a)
  double lag_ms = 0.0;                    ///< the paced loop's lag
  double forward_td_from_paper_ms = 0.0;  ///< Td(vision) − RMSE slope
  double vision_d_required_ms = 0.0, encoder_d_required_ms = 0.0;
  const BodeResult* paced_vision = nullptr;
  const BodeResult* paper_encoder = nullptr;
  const BodeResult* encoder_sampled = nullptr;
  const BodeResult* encoder_container = nullptr;
  const RmseSpeedResult* paced_rmse = nullptr;
  double estimator_lag_at_frequency_ms = 0.0;
  std::vector<TrueFitSpread> true_fits;  ///< empty: no repeat data
  std::size_t true_fit_seeds = 0;
};
PaperSection run_paper(const Plan& plan, const RmseSection& rmse, const BodeSection& bode,
                       const SummarySection& summary);
std::string paper_markdown(const PaperSection& s);
void paper_json(const PaperSection& s, nlohmann::json& results);

// --- shared formatting ---------------------------------------------------------------
/// Relative error of `got` against `want`: "−1.23 %".
std::string pct(double got, double want);
/// "d ± se" of a delay fit in ms, else "not reported: <why>" (fit_verdict).
std::string delay_pm(const analysis::DelayFit& f);
/// "b ± se" of the mean-error (bias) fit in ms, else "n/a".
std::string bias_pm(const RmseSpeedResult& r);

}  // namespace horizon::cli::exp::all
