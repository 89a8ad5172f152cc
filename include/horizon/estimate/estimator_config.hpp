// horizon/estimate/estimator_config.hpp — the estimator's configuration and its validation.
//
// Paper mode is the paper's estimator (Sugimoto Dimitrova et al., ICRA 2020,
// Sec. III) and reads only the window, Hough and Kalman fields; the refined
// fields are documented in docs/estimator.md.
#pragma once

#include <cstddef>
#include <cstdint>

#include "horizon/estimate/hough_kernels.hpp"
#include "horizon/events/sensor_geometry.hpp"

namespace horizon::estimate {

/// What an event's polarity bit means. The dark-side logic (refined mode,
/// docs/conventions.md) assumes ON = the pixel got brighter; a camera or file
/// of the other convention is read with kOnDarker.
enum class PolarityConvention : std::uint8_t {
  kOnBrighter,  ///< polarity 1 = brighter (DAVIS, libcaer, AEDAT, the sim camera)
  kOnDarker,    ///< polarity 1 = darker
};

enum class Mode {
  kPaper,    ///< the paper's estimator, exactly
  kRefined,  ///< sub-bin refinement, gating, latency compensation, 360° polarity
};

struct EstimatorConfig {
  Mode mode = Mode::kPaper;
  events::SensorGeometry geometry = events::kDavis240;
  // --- window and Hough (paper Sec. III-A)
  std::size_t window_events = 80;  ///< N newest events kept
  std::int64_t window_us = 3000;   ///< max age relative to newest event / tick
  double rho_bin_px = 5.0;         ///< ρ bin width [px]
  double theta_bin_deg = 5.0;      ///< θ bin width [deg]
  int min_votes = 40;              ///< line accepted only with ≥ this many votes
  // --- Kalman (paper Sec. III-B), in degrees: Q = diag(q_angle, q_rate), R = r_meas
  double q_angle = 1.0;
  double q_rate = 10000.0;
  double r_meas = 10.0;
  // --- refined mode only
  double gate_deg = 25.0;                ///< peak search restricted to ±gate around the prediction once locked
  double latency_compensation_us = 0.0;  ///< predict the output forward by this pipeline delay
  bool polarity_disambiguation = true;   ///< resolve the 180° ambiguity from event polarity
  PolarityConvention polarity_convention = PolarityConvention::kOnBrighter;  ///< what polarity 1 means
  // --- refined mode tuning (see docs/estimator.md)
  double refine_inlier_px = 2.5;           ///< second-pass inlier distance of the line fit [px]
  double refine_candidate_fraction = 0.3;  ///< refined: a peak with ≥ this × min_votes is fitted
  int refine_min_inliers = 20;             ///< refined: the fit is accepted with ≥ this many inliers
  bool refine_split_polarity = true;       ///< refined: correct the ON/OFF line offset (slowly estimated)
  double refine_offset_gain = 0.05;        ///< refined: per-tick gain of that offset estimate
  int reacquire_ticks = 20;                ///< ticks without a gated line before a global search
  double polarity_min_rate_dps = 20.0;     ///< |rate| below which polarity gives no side evidence
  double polarity_flip_threshold = 6.0;    ///< accumulated evidence needed to flip the dark side
  double polarity_decay = 0.99;            ///< per-tick decay of the side evidence
  double r_meas_min = 1.0;                 ///< floor of the residual-scaled R [deg²]
  double r_fit_scale = 4.0;                ///< R = scale × fit angle variance, clamped to [r_meas_min, r_meas]
  // --- refined mode: holding one line among many (docs/estimator.md, "Holding one line")
  bool hold_line = true;         ///< track the line's support around the prediction (false: the gated Hough peak)
  double track_band_px = 3.0;    ///< support band around the predicted line [px]
  double track_inlier_px = 3.0;  ///< refit distance of the tracked line's fit [px] (a bar's two edges fit whole)
  int track_min_inliers = 10;    ///< the tracked line's fit is accepted with ≥ this many inliers
  double track_gate_deg = 3.0;   ///< smallest innovation gate of the tracked fit (4σ, at most gate_deg)
  double ambiguity_ratio = 0.6;  ///< another line in the gate with ≥ this × the tracked line's votes: ambiguous
  int switch_after_ticks = 250;  ///< lost this long: re-acquire the strongest line even if inconsistent (a switch)
  // --- refined mode: slow motion and rest (docs/estimator.md, "Line memory")
  bool line_memory = true;               ///< keep the events near the estimated line for slow motion / rest
  double line_band_px = 3.0;             ///< an event within this distance of the estimated line is remembered
  std::size_t line_memory_events = 256;  ///< newest remembered events (bounds the angle they span)
  std::int64_t line_memory_us = 60000;   ///< max age of a remembered event
  int line_memory_below_inliers = 0;     ///< main fits with fewer inliers yield to a fuller line memory (0: off)
  int line_memory_after_misses = 5;      ///< consecutive ticks without a main-window line before the memory is used
  std::int64_t rate_bound_us = 20000;    ///< span of the event-count bound on |rate|
  bool line_memory_fit_rate = true;      ///< also measure the rate from the remembered events' times
  double rate_floor_dps = 2.0;           ///< floor of the σ of a rate measurement / bound
  double subthreshold_motion_px = 0.5;   ///< edge motion that may fire no event at all (contrast threshold)
  // --- both modes
  std::int64_t nominal_dt_us = 1000;      ///< dt of the first step (no previous tick)
  std::int64_t max_dt_us = 50000;         ///< Kalman dt clamp [µs]
  HoughIsa hough_isa = hough_best_isa();  ///< Hough kernels (and packet check) used; all give the same outputs
};

/// Throws std::invalid_argument naming the first field out of range
/// ("EstimatorConfig.window_events: must be in [1, 65534], got 0").
void validate(const EstimatorConfig& config);

}  // namespace horizon::estimate
