// horizon/estimate/horizon_estimator.hpp — events in, relative roll out.
//
// Ties together the sliding EventWindow, the incremental HoughAccumulator, the
// angle extraction and the Kalman filter (Sugimoto Dimitrova et al., ICRA 2020,
// Sec. III). Events are fed per packet with on_packet(); on_tick(t_us) runs the
// peak search + Kalman step at the tick time and returns the estimate.
// Single-threaded; no allocation after construction; no exceptions on the hot
// path. Sign convention (docs/conventions.md): roll = -(image line angle).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "horizon/estimate/estimator_config.hpp"
#include "horizon/events/event_packet.hpp"

namespace horizon::estimate {

struct Estimate {
  std::int64_t t_us = 0;        ///< tick time [µs, camera clock]
  double angle_rad = 0.0;       ///< filtered relative roll [rad], unwrapped (continuous)
  double rate_rad_s = 0.0;      ///< filtered roll rate [rad/s]
  double meas_angle_rad = 0.0;  ///< this tick's raw measurement (valid only if meas_valid)
  bool meas_valid = false;      ///< a line with ≥ min_votes was accepted this tick
  bool locked = false;          ///< filter has been initialised by a measurement
  int votes = 0;                ///< votes of the peak bin
  std::size_t window_size = 0;  ///< events in the window at this tick
  // --- diagnostics (refined mode; zero in paper mode)
  int inliers = 0;                  ///< events used by the line fit
  double fit_residual_px = 0.0;     ///< RMS perpendicular distance of the inliers [px]
  double side_evidence = 0.0;       ///< dark-side confidence (> 0: current side confirmed)
  double polarity_offset_px = 0.0;  ///< estimated ON/OFF line offset (half the gap) [px]
  bool gated = false;               ///< the peak search was restricted around the prediction
  bool from_line_memory = false;    ///< the measurement is a fit over the line memory (slow motion)
  bool rate_bounded = false;        ///< starved: a rate ≈ 0 pseudo-measurement bounded by the event count was used
  double meas_rate_rad_s = 0.0;  ///< rate measured (or bound centre 0) this tick when from_line_memory / rate_bounded
  std::size_t line_memory_size = 0;  ///< events in the line memory at this tick
  // --- holding one line (refined, hold_line)
  bool tracked = false;             ///< the measurement is the tracked line's support around the prediction
  int support = 0;                  ///< window events within track_band_px of the predicted line
  int competitor_votes = 0;         ///< strongest other line within the gate [votes]
  bool ambiguous = false;           ///< another line in the gate is nearly as strong as the tracked one
  bool reacquired = false;          ///< the track was lost and found again from the Hough candidates this tick
  int candidates = 0;               ///< candidates fitted by that re-acquisition
  bool line_switch = false;         ///< ... onto a line inconsistent with the prediction (counted in line_switches)
  std::uint64_t line_switches = 0;  ///< switches so far (as HorizonEstimator::line_switches())
};

class HoughAccumulator;

/// The θ columns the last peak search looked at (refined, locked: ±gate_deg around the prediction).
struct HoughGate {
  bool active = false;    ///< false: the whole accumulator was searched
  int center_column = 0;  ///< θ column of the predicted line
  int half_width = 0;     ///< columns searched on each side (wrapping modulo 180°)
};

class HorizonEstimator {
 public:
  /// Allocates all storage. Throws std::invalid_argument on a config that is out
  /// of range (zero window, non-positive bins...), naming the field (validate()).
  explicit HorizonEstimator(const EstimatorConfig& config);
  ~HorizonEstimator();
  HorizonEstimator(HorizonEstimator&&) noexcept;
  HorizonEstimator& operator=(HorizonEstimator&&) noexcept;

  /// Adds the packet's events to the window (incremental Hough add/remove).
  /// Events out of the sensor or older than the newest one seen are counted and dropped.
  void on_packet(const events::EventPacket& packet) noexcept;

  /// Evicts events older than window_us before t_us, searches the peak, runs
  /// the Kalman step to t_us. `input_accel_rad_s2` is the model input u_k
  /// (commanded angular acceleration, 0 when unknown).
  Estimate on_tick(std::int64_t t_us, double input_accel_rad_s2 = 0.0) noexcept;

  /// Forget all state (window, accumulator, filter).
  void reset() noexcept;

  [[nodiscard]] const EstimatorConfig& config() const noexcept;
  [[nodiscard]] std::uint64_t dropped_events() const noexcept;
  /// Events dropped because x/y lie outside the sensor geometry.
  [[nodiscard]] std::uint64_t dropped_out_of_sensor() const noexcept;
  /// Events dropped because they are older than the newest event already seen.
  [[nodiscard]] std::uint64_t dropped_out_of_order() const noexcept;
  /// Side flips made by the polarity disambiguation (refined mode).
  [[nodiscard]] std::uint64_t side_flips() const noexcept;
  /// The Hough accumulator, read-only (a live view copies its counts; hough_accumulator.hpp).
  [[nodiscard]] const HoughAccumulator& accumulator() const noexcept;
  /// The columns the last on_tick() searched.
  [[nodiscard]] HoughGate last_gate() const noexcept;
  /// The Kalman covariance of (angle [rad], rate [rad/s]) after the last tick, row-major
  /// (P00 [rad²], P01, P10 [rad²/s], P11 [rad²/s²]); zero before the filter is locked.
  [[nodiscard]] std::array<double, 4> covariance() const noexcept;
  /// Line switches: re-acquisitions onto a line inconsistent with the prediction (refined mode).
  [[nodiscard]] std::uint64_t line_switches() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace horizon::estimate
