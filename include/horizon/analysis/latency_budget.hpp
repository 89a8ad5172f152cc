// horizon/analysis/latency_budget.hpp — the pixel-to-thrust delay, stage by stage.
//
// A budget is a list of stages (sensor, device flush, USB transfer, host
// batching, window age, tick quantisation, Kalman lag, control, UART, DShot,
// motor lag), each with a mean delay and where the number came from (model,
// simulator, trace). Sums per path are compared with the delays measured by
// the RMSE-slope and Bode methods. Also the closed-form stage models. Pure.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace horizon::analysis {

enum class StageSource { kModel, kSimulator, kTrace, kMeasured };

/// Which measured delay a stage contributes to.
enum class StagePath {
  kEstimation,  ///< pixel → estimate (what rmse-speed measures)
  kActuation,   ///< estimate → thrust (the encoder-driven loop also sees these)
};

struct LatencyStage {
  std::string name;
  double mean_ms = 0.0;    ///< mean delay added by the stage [ms]
  double jitter_ms = 0.0;  ///< standard deviation, if known [ms]
  StageSource source = StageSource::kModel;
  StagePath path = StagePath::kEstimation;
  std::string note;        ///< how the number was obtained
  double stderr_ms = 0.0;  ///< standard error of mean_ms, if measured [ms] (0: a model value)
  /// A delay cannot be negative: a negative measured stage is not resolved from zero.
  [[nodiscard]] bool resolved() const { return mean_ms >= 0.0; }
};

struct LatencyBudget {
  std::vector<LatencyStage> stages;

  void add(LatencyStage stage) { stages.push_back(std::move(stage)); }
  [[nodiscard]] double total_ms(StagePath path) const;
  [[nodiscard]] double total_ms() const;
  /// Index of the stage named `name`, or stages.size() if absent.
  [[nodiscard]] std::size_t find(const std::string& name) const;
};

struct BudgetCheck {
  double budget_ms = 0.0;
  double measured_ms = 0.0;
  double difference_ms = 0.0;  ///< budget − measured
  bool within = false;         ///< |difference| ≤ tolerance
};

/// Compares a budget sum with a measured delay.
[[nodiscard]] BudgetCheck check_budget(double budget_ms, double measured_ms, double tolerance_ms = 0.5);

[[nodiscard]] const char* to_string(StageSource source);
[[nodiscard]] const char* to_string(StagePath path);

// --- closed-form stage models (all return seconds) ---------------------------

/// Mean wait of a sample arriving uniformly at random until the next periodic
/// release with period `period_s` (flush timers, container commits, ticks): P/2.
[[nodiscard]] double periodic_release_mean_wait_s(double period_s);

/// Mean age of the events in the estimator's window: the window holds the
/// `window_events` newest events not older than `window_s`; at a steady event
/// rate its span is min(N/rate, window) and the line it votes for sits at the
/// mean event age, half the span. Throws std::invalid_argument on rate ≤ 0.
[[nodiscard]] double window_mean_age_s(double event_rate_hz, double window_events, double window_s);

/// Serialisation time of `bytes` over a UART at `baud` with 10 bits per byte (8N1).
[[nodiscard]] double uart_frame_s(double bytes, double baud);

/// Duration of one 16-bit DShot frame at `bitrate_bps` (DShot150: 150 000).
[[nodiscard]] double dshot_frame_s(double bitrate_bps);

/// Low-frequency group delay of the steady-state 2-state (angle, rate)
/// constant-velocity Kalman filter run every dt_s with process noise
/// diag(q_angle, q_rate) and measurement noise r (same units as the
/// estimator's config), evaluated at ω: −∠H(e^{jωdt})/ω of the measurement →
/// angle-estimate transfer function. Throws std::invalid_argument on bad input.
[[nodiscard]] double kalman_group_delay_s(double q_angle, double q_rate, double r_meas, double dt_s,
                                          double omega_rad_s);

}  // namespace horizon::analysis
