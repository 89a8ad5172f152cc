// src/cli/experiment_sim.hpp — running the experiments on runtime::SimLoop.
//
// SimOptions are the flags every simulated experiment shares (driver preset,
// injected delay, estimator mode, seed, optional `horizon sim` TOML config).
// The run_* functions build SimLoopConfigs, run them in virtual time and return
// tick logs or results. CLI layer.
#pragma once

#include <string>
#include <vector>

#include "experiment_common.hpp"
#include "horizon/analysis/bode_fit.hpp"
#include "horizon/analysis/sine_fit.hpp"
#include "horizon/runtime/sim_loop.hpp"

namespace horizon::cli::exp {

struct SimOptions {
  std::string driver = "low-latency";  ///< "paper-era" | "low-latency"
  double extra_delay_ms = 0.0;         ///< injected camera→host delay
  std::string mode = "paper";          ///< estimator mode: paper | refined
  std::uint64_t seed = 1;
  std::string config;                   ///< optional `horizon sim` TOML config applied first
  std::string window_ref = "tick";      ///< "tick" | "newest" (see base_sim_config)
  std::string host_loop = "immediate";  ///< "immediate" (estimator sees packets on arrival) | "paced" (camera-time
                                        ///< paced loop, worst-case lag)
  std::string actuator = "auto";        ///< "auto" (follows driver) | "paper-era" | "horizon": UART/FC/DShot chain
  bool quiet = false;                   ///< no progress on stderr
};
void add_sim_flags(CLI::App* sub, SimOptions& options);

/// The SimLoopConfig for these options (TOML, then driver preset, delay, mode).
/// Throws UsageError naming the bad flag.
runtime::SimLoopConfig base_sim_config(const SimOptions& options);

/// Transport preset by name; throws UsageError on an unknown name.
sim::TransportConfig driver_preset(const std::string& name);

/// Runs one simulation and returns its ticks as a TickLog (SI units).
TickLog run_sim(const runtime::SimLoopConfig& config, runtime::SimSummary* summary = nullptr);

// --- RMSE vs speed ------------------------------------------------------------
struct RmseSweepOptions {
  std::vector<double> rates_dps{50, 100, 200, 300, 400, 500, 600, 800, 1000};
  double duration_s = 1.2;  ///< per constant-rate run
  double skip_s = 0.3;      ///< lock-on time not scored
  double floor_ratio = 1.5;
};
/// --rates-dps (comma-separated) and --duration-s of a constant-rate sweep, with their ranges.
void add_rate_sweep_flags(CLI::App* sub, RmseSweepOptions& sweep, const char* rates_help, const char* duration_help);
/// Constant-rate spins, one RMSE point per rate, regression. Each run starts at
/// a seed derived from options.seed and the rate index.
RmseSpeedResult rmse_speed_sim(const SimOptions& sim, const RmseSweepOptions& sweep,
                               std::vector<TickLog>* logs = nullptr);

// --- step ---------------------------------------------------------------------
struct StepRun {
  std::string label;
  TickLog log;
  analysis::StepMetrics metrics;
};
/// Closed-loop step of `step_deg` at t = 0.5 s, duration_s total.
StepRun step_sim(const SimOptions& sim, runtime::SimFeedback feedback, double step_deg, double duration_s);

// --- Bode ---------------------------------------------------------------------
struct BodeSweepOptions {
  double w_min = 0.5, w_max = 30.0;  ///< [rad/s]
  int points = 14;
  double amplitude_deg = 30.0;  ///< 30°: the paper-mode vision points keep SNR ≥ 10 up to ~16 rad/s (10° loses half)
  int min_periods = 4;          ///< whole periods analysed at least (≥ 4 gives the batch-means σ 4+ parts)
  double min_analysis_s = 6.0;  ///< ... and at least this long (whole periods), so fast points get many cycles
  int segments = 8;             ///< batch-means parts for the per-point σ (fewer if a part would be < 1 period)
  analysis::SnrRule snr_rule;   ///< drop / weight rule of the weighted and joint fits
  double settle_s = 1.5;        ///< discarded start of each run
  int starts = 12;              ///< fit restarts
  /// Feed α̇_des forward into the PD (horizon's loop). false: α̇_des = 0, the
  /// loop kp/(J s² + kd s + kp) the paper's model and inertia formula assume.
  bool rate_feedforward = true;
};
struct BodeResult {
  std::string label;
  runtime::SimFeedback feedback = runtime::SimFeedback::kEncoder;  ///< the loop's feedback (bode_model: kEncoder)
  std::vector<analysis::FrequencyPoint> raw;
  std::vector<analysis::BodePoint> points;  ///< unwrapped
  analysis::BodeFit fit;                    ///< the paper's model
  analysis::BodeFit fit_pd;                 ///< with the PD loop's known zero (1 + s·kd/kp); has_pd_fit
  bool has_pd_fit = false;
  analysis::PdLoopFit loop_fit;  ///< J, τm, Td of the PD loop with known gains (has_loop_fit)
  bool has_loop_fit = false;
  bool rate_feedforward = true;
  /// The same runs with the loop's feedback signal (vision estimate or encoder
  /// reading) as the output instead of the true angle: a measurement delay in
  /// the feedback path shows up as dead time only in this response.
  std::vector<analysis::FrequencyPoint> raw_feedback;
  std::vector<analysis::BodePoint> points_feedback;
  analysis::BodeFit fit_feedback;
  // --- additions to the paper's method (the plain fits above stay as they are)
  /// Batch-means σ/|H| per point (true-angle output, feedback output).
  std::vector<double> rel_sigma, rel_sigma_feedback;
  std::vector<bool> kept, kept_feedback;                  ///< the SNR rule's verdict per point
  analysis::BodeFit fit_weighted, fit_feedback_weighted;  ///< SNR rule: low-SNR points dropped, 1/σ weights
  bool has_weighted = false;
  /// Both outputs together (K, ωn, ζ, T shared, Td each): plain points and SNR-ruled points.
  analysis::JointBodeFit joint, joint_weighted;
  bool has_joint = false, has_joint_weighted = false;
  /// Feedback signal over true angle, per frequency (model-free), and the delay from its phase slope.
  std::vector<analysis::FrequencyPointStats> ratio;
  std::vector<bool> kept_ratio;
  analysis::PhaseDelayFit ratio_delay;
  bool has_ratio_delay = false;
  /// The PD loop (kp, kd known) with forward Td and feedback delay D fitted to both outputs (SNR rule).
  analysis::PdLoopJointFit loop_joint;
  bool has_loop_joint = false;
  double sim_seconds = 0.0;
};
/// Closed-loop sinusoidal references, gain/phase of the true angle against the
/// reference at each frequency, unwrapped, fitted.
BodeResult bode_sim(const SimOptions& sim, runtime::SimFeedback feedback, const BodeSweepOptions& sweep,
                    const runtime::SimLoopConfig* override_config = nullptr);
/// Fits Bode points (unwrapping their phase first) with `starts` restarts.
analysis::BodeFit fit_points(std::vector<analysis::BodePoint>& points, int starts, double zero_s = 0.0);
/// Prints one sweep's points and fits on stdout (experiment_bode_print.cpp).
void print_bode(const BodeResult& r);
/// The additions of BodeResult (weighted, joint, ratio) from its points, σ's and ratio (points unwrapped).
void fit_additions(BodeResult& r, const BodeSweepOptions& sweep);
/// Run length of one frequency: settle + whole periods (≥ min_periods, ≥ min_analysis_s).
double bode_run_seconds(const BodeSweepOptions& sweep, double omega_rad_s);
/// The fitted model itself swept in the time domain (known parameters, white
/// output noise σ noise_deg); feedback_delay_s > 0 adds a second output delayed by it.
BodeResult bode_model(const analysis::ThirdOrderDelay& truth, const BodeSweepOptions& sweep, double noise_deg,
                      std::uint64_t seed, double feedback_delay_s = 0.0);
/// Log-spaced grid.
std::vector<double> log_grid(double lo, double hi, int n);

nlohmann::json to_json(const BodeResult& r);

/// The same Bode sweep repeated with different seeds: every fitted delay (and
/// the plain fit's ωn) per seed, so a reader can see which numbers are
/// repeatable and which are where the noise put them.
enum class RepeatQuantity {
  kPlainTdTrue,         ///< plain fit Td, true angle [ms]
  kPlainTdFeedback,     ///< plain fit Td, feedback signal [ms]
  kWeightedTdTrue,      ///< weighted fit Td, true angle [ms]
  kWeightedTdFeedback,  ///< weighted fit Td, feedback signal [ms]
  kJointTdTrue,         ///< joint fit Td (SNR rule), true angle [ms]
  kJointTdFeedback,     ///< joint fit Td (SNR rule), feedback signal [ms]
  kLoopForwardTd,       ///< PD-loop joint fit, forward Td [ms]
  kLoopFeedbackD,       ///< PD-loop joint fit, feedback delay D [ms]
  kModelFreeD,          ///< model-free D (feedback behind true) [ms]
  kPlainWnTrue,         ///< plain fit ωn, true angle [rad/s]
};
struct BodeRepeat {
  struct Quantity {
    RepeatQuantity id;
    std::string name;            ///< with its unit, as the tables show it
    std::vector<double> values;  ///< one per seed that produced it
  };
  std::string label;
  std::vector<std::uint64_t> seeds;
  /// In RepeatQuantity order; a quantity no run produced is left out.
  std::vector<Quantity> quantities;
  /// The quantity `id`, or nullptr if no run produced it.
  [[nodiscard]] const Quantity* find(RepeatQuantity id) const;
};
/// Collects the quantities of `runs` (one BodeResult per seed, same loop). Throws
/// std::invalid_argument if the sizes differ or runs is empty.
BodeRepeat bode_repeat(const std::vector<BodeResult>& runs, const std::vector<std::uint64_t>& seeds);
/// Per quantity: values, median, quartiles, min, max (analysis::spread).
nlohmann::json to_json(const BodeRepeat& r);
/// The repeat summary as a Markdown table (quantity | median | IQR | range | values).
std::string repeat_markdown(const BodeRepeat& r);

/// The feedback-output response of `r` as a plot series (label + " [output: feedback]").
nlohmann::json feedback_series_json(const BodeResult& r);
nlohmann::json step_plot_json(const std::vector<StepRun>& runs, double step_deg);

/// Progress line on stderr (unless quiet).
void progress(const SimOptions& sim, const std::string& what);

}  // namespace horizon::cli::exp
