// src/cli/experiment_common.hpp — shared plumbing of `horizon experiment`.
//
// Tick-log CSV reading (the columns `horizon sim/replay/run --log` write),
// JSON/plot output helpers, the paper's reference numbers, and the analyses
// that turn logs into results (RMSE vs speed, step metrics, Bode points).
// CLI layer: does file IO and runs /usr/bin/python3 for plots.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <istream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "horizon/analysis/bode_fit.hpp"
#include "horizon/analysis/delay_regression.hpp"
#include "horizon/analysis/metrics.hpp"
#include "horizon/analysis/step_metrics.hpp"
#include "horizon/error.hpp"
#include "horizon/units.hpp"

namespace horizon::cli::exp {
struct Paper {
  static constexpr double floor_deg = 2.0;
  static constexpr double rmse_delay_ms = 12.0;
  static constexpr double rmse_delay_pm_ms = 1.0;
  static constexpr double bode_vision_td_ms = 13.8;
  static constexpr double bode_encoder_td_ms = 5.9;
  static constexpr double wn_rad_s = 6.69;
  static constexpr double tau_s = 0.149;
  static constexpr double inertia_kg_m2 = 0.00788;
  static constexpr double kp = 0.353;
  static constexpr double kd = 0.071;
};

/// One row per tick, in SI units. Columns absent from the file are empty vectors.
struct TickLog {
  std::string source;
  std::vector<double> t_s;
  std::vector<double> est_angle_rad, est_rate_rad_s;
  std::vector<double> true_angle_rad, true_rate_rad_s;  ///< NaN where the file had an empty cell
  std::vector<double> ref_angle_rad;
  std::vector<double> enc_angle_rad;  ///< simulation only: the encoder relative roll
  std::vector<double>
      feedback_angle_rad;  ///< simulation only: the angle the controller used (held between control steps)
  std::vector<std::uint8_t> meas_valid;
  [[nodiscard]] bool has_truth() const { return !true_angle_rad.empty(); }
  [[nodiscard]] bool has_ref() const { return !ref_angle_rad.empty(); }
  [[nodiscard]] std::size_t size() const { return t_s.size(); }
};

/// Reads a tick log: header row with at least `t_us` (or `t_s`) and
/// `est_angle_deg`; optional `est_rate_dps`, `meas_valid`, `true_angle_deg`,
/// `true_rate_dps`, `ref_angle_deg`. Throws InputError naming the file,
/// line and column on unreadable or malformed input.
TickLog read_tick_log(const std::filesystem::path& path);

/// The next line of a CSV file that is not blank or a # comment (line_no counts every line); false at the end.
bool next_csv_row(std::istream& in, std::string& line, std::size_t& line_no);
/// The cells of a CSV row, blanks and double quotes trimmed; a trailing comma gives a last empty cell.
std::vector<std::string> split_csv_row(const std::string& line);

/// Output options every subcommand has.
struct OutputFlags {
  std::string json;      ///< --json FILE: the result as JSON ("-" = on stdout instead of the text)
  std::string plot_dir;  ///< write PNG plots (and the JSON behind them) here
};
void add_output_flags(CLI::App* sub, OutputFlags& flags);
/// Writes `j` where --json says; true when it went to stdout (the caller prints no text).
bool emit_json(const OutputFlags& flags, const nlohmann::json& j);

/// Directory holding the plot_*.py scripts: $HORIZON_TOOLS_DIR, else
/// <exe dir>/../share/horizon/plot (installed), else <exe dir>/share/horizon/plot
/// (build tree). Empty if not found.
std::filesystem::path find_tools_dir();
/// True if /usr/bin/python3 can import matplotlib.
bool plotting_available();
/// A figure that failed its layout check (docs/figures.md: text clipped or
/// overlapping, a legend over data). A defect of the figure, never skipped quietly:
/// the PNG is written to be looked at and the problems are on stderr.
class LayoutFailure : public RuntimeFailure {
 public:
  using RuntimeFailure::RuntimeFailure;
};
/// Exit code of a plot script whose figure failed its layout check (plot_common.LAYOUT_EXIT).
inline constexpr int kPlotLayoutExit = 4;

/// Writes `data` to <dir>/<stem>.json and runs tools/<script> on it to produce
/// <dir>/<stem>.png. Throws LayoutFailure if the figure fails its layout check,
/// RuntimeFailure saying why a plot could not be drawn otherwise.
void make_plot(const std::string& script, const std::filesystem::path& dir, const std::string& stem,
               const nlohmann::json& data);
/// make_plot(), but a plot that cannot be drawn is a warning on stderr
/// ("horizon <command>: plot <stem> skipped: <why>"), not a failure. True if drawn.
/// A LayoutFailure is not caught: the command fails (exit 3).
bool plot_or_warn(const std::string& command, const std::string& script, const std::filesystem::path& dir,
                  const std::string& stem, const nlohmann::json& data);

void write_text(const std::filesystem::path& path, const std::string& text);
/// Opens a file the command reads; InputError (exit 2) naming `what` when it is
/// missing, a directory, a FIFO or device (they would block or never end), or unreadable.
std::ifstream open_input(const std::filesystem::path& path, const char* what);
std::string read_text(const std::filesystem::path& path);

// --- analyses on logs ---------------------------------------------------------

/// Honest statistics (docs/figures.md): a fit from fewer points, or a speed bin
/// of fewer ticks, is not reported as a number; it is listed as "too few".
inline constexpr std::size_t kMinFitPoints = 4;
inline constexpr std::size_t kMinBinTicks = 20;

/// The paper's method (a line through the points ≥ floor_ratio × floor) with the
/// reporting rules: at least kMinFitPoints points, and RMSE rising with speed.
analysis::DelayFitOptions paper_method_options(double floor_ratio, double min_speed_dps = 0.0);
/// Why a fit is not reported, for tables and plots: "too few points (3 above the floor, < 4)",
/// "RMSE falls with speed (slope −2.80 ms over 5 points)"; "ok" if it is.
std::string fit_verdict(const analysis::DelayFit& f);

/// A speed bin left out of a result for holding too few samples.
struct TooFewBin {
  double speed_lo_dps = 0.0, speed_hi_dps = 0.0;
  std::size_t samples = 0;
};

struct RmseSpeedResult {
  std::vector<analysis::SpeedRmsePoint> points;  ///< [rad/s, rad]
  std::vector<std::size_t> point_n;
  analysis::DelayFit linear;       ///< the paper's method
  analysis::DelayFit quadrature;   ///< RMSE² = c² + τ²v²
  std::vector<double> point_bias;  ///< mean signed error per point, sign-corrected by the rate [rad]
  analysis::LineFit bias_fit;      ///< −bias = a + τ·v: the lag read off the mean error
  bool bias_ok = false;
  double valid_fraction = 0.0;
  std::size_t samples = 0;
  std::vector<TooFewBin> too_few;  ///< logs: bins with fewer than min_samples ticks (not in points)
};

struct RmseSpeedOptions {
  double bin_dps = 100.0;
  std::size_t min_samples = 50;
  double skip_s = 0.2;  ///< ignore the start (lock-on)
  double floor_ratio = 1.5;
  double min_speed_dps = 0.0;
  bool wrap_180 = false;  ///< compare modulo 180° (paper mode without polarity)
};

/// Bins one or more logs with ground truth by |true rate| and fits the delay.
/// Throws InputError if a log has no truth columns.
RmseSpeedResult rmse_speed_from_logs(const std::vector<TickLog>& logs, const RmseSpeedOptions& options);
nlohmann::json to_json(const RmseSpeedResult& r);
/// Fits −bias = a + τ·v over the points (sets bias_fit, bias_ok).
void fit_bias(RmseSpeedResult& r);

/// Error between estimate and truth for one log (NaN truth rows skipped).
std::vector<double> angle_errors(const TickLog& log, double skip_s, bool wrap_180,
                                 std::vector<double>* rates_out = nullptr);

nlohmann::json to_json(const analysis::StepMetrics& m);
nlohmann::json to_json(const analysis::ThirdOrderDelay& m);
nlohmann::json to_json(const analysis::BodeFit& f);

/// Formats a double with `prec` decimals.
std::string fmt(double v, int prec = 2);

}  // namespace horizon::cli::exp

namespace horizon::cli::exp {

// Subcommand set-up functions (one per experiment_*.cpp file).
void setup_rmse_speed(CLI::App* parent, int& exit_code);
void setup_step(CLI::App* parent, int& exit_code);
void setup_bode(CLI::App* parent, int& exit_code);
void setup_inertia(CLI::App* parent, int& exit_code);
void setup_thrust_map(CLI::App* parent, int& exit_code);
void setup_latency(CLI::App* parent, int& exit_code);
void setup_all(CLI::App* parent, int& exit_code);
void setup_accuracy(CLI::App* parent, int& exit_code);

}  // namespace horizon::cli::exp
namespace horizon::cli::exp {
/// The data of plot_angle.py; `truth_label` names where the truth comes from.
nlohmann::json angle_plot_json(const TickLog& log, const std::string& label, double t_max_s,
                               const std::string& truth_label = "true angle (simulator)");
}  // namespace horizon::cli::exp
