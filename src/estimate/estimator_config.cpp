// EstimatorConfig validation: every field's range, the error naming the field.
#include <cmath>
#include <stdexcept>
#include <string>

#include "horizon/estimate/estimator_config.hpp"

namespace horizon::estimate {
namespace {

void require(bool ok, const char* field, const std::string& what) {
  if (!ok) throw std::invalid_argument(std::string("EstimatorConfig.") + field + ": " + what);
}

void validate_paper(const EstimatorConfig& c) {
  require(c.geometry.width > 0 && c.geometry.height > 0, "geometry", "width and height must be > 0");
  require(c.window_events >= 1 && c.window_events < 65535, "window_events",
          "must be in [1, 65534], got " + std::to_string(c.window_events));
  require(c.window_us > 0, "window_us", "must be > 0, got " + std::to_string(c.window_us));
  require(c.rho_bin_px > 0.0 && std::isfinite(c.rho_bin_px), "rho_bin_px", "must be > 0");
  require(c.theta_bin_deg > 0.0 && c.theta_bin_deg <= 90.0, "theta_bin_deg", "must be in (0, 90]");
  require(c.min_votes >= 1, "min_votes", "must be >= 1, got " + std::to_string(c.min_votes));
  require(c.q_angle >= 0.0 && c.q_rate >= 0.0, "q_angle/q_rate", "must be >= 0");
  require(c.r_meas > 0.0, "r_meas", "must be > 0");
  require(c.nominal_dt_us > 0, "nominal_dt_us", "must be > 0");
  require(c.max_dt_us >= c.nominal_dt_us, "max_dt_us", "must be >= nominal_dt_us");
  require(hough_isa_supported(c.hough_isa), "hough_isa",
          std::string("this CPU does not support ") + hough_isa_name(c.hough_isa) +
              " (best: " + hough_isa_name(hough_best_isa()) + ")");
}

void validate_refined(const EstimatorConfig& c) {
  require(c.gate_deg > 0.0 && c.gate_deg <= 90.0, "gate_deg", "must be in (0, 90]");
  require(std::isfinite(c.latency_compensation_us), "latency_compensation_us", "must be finite");
  require(c.refine_inlier_px > 0.0, "refine_inlier_px", "must be > 0");
  require(c.refine_candidate_fraction > 0.0 && c.refine_candidate_fraction <= 1.0, "refine_candidate_fraction",
          "must be in (0, 1]");
  require(c.refine_min_inliers >= 3, "refine_min_inliers", "must be >= 3");
  require(c.refine_offset_gain >= 0.0 && c.refine_offset_gain <= 1.0, "refine_offset_gain", "must be in [0, 1]");
  require(c.reacquire_ticks >= 1, "reacquire_ticks", "must be >= 1");
  require(c.polarity_min_rate_dps >= 0.0, "polarity_min_rate_dps", "must be >= 0");
  require(c.polarity_flip_threshold > 0.0, "polarity_flip_threshold", "must be > 0");
  require(c.polarity_decay > 0.0 && c.polarity_decay <= 1.0, "polarity_decay", "must be in (0, 1]");
  require(c.r_meas_min > 0.0 && c.r_meas_min <= c.r_meas, "r_meas_min", "must be in (0, r_meas]");
  require(c.r_fit_scale > 0.0, "r_fit_scale", "must be > 0");
  require(c.polarity_convention == PolarityConvention::kOnBrighter ||
              c.polarity_convention == PolarityConvention::kOnDarker,
          "polarity_convention", "must be on_brighter or on_darker");
  require(c.track_band_px > 0.0 && std::isfinite(c.track_band_px), "track_band_px", "must be > 0");
  require(c.track_inlier_px > 0.0 && std::isfinite(c.track_inlier_px), "track_inlier_px", "must be > 0");
  require(c.track_min_inliers >= 3, "track_min_inliers", "must be >= 3");
  require(c.track_gate_deg > 0.0 && c.track_gate_deg <= c.gate_deg, "track_gate_deg", "must be in (0, gate_deg]");
  require(c.ambiguity_ratio > 0.0 && c.ambiguity_ratio <= 1.0, "ambiguity_ratio", "must be in (0, 1]");
  require(c.switch_after_ticks >= c.reacquire_ticks, "switch_after_ticks", "must be >= reacquire_ticks");
}

void validate_line_memory(const EstimatorConfig& c) {
  require(c.line_band_px > 0.0 && std::isfinite(c.line_band_px), "line_band_px", "must be > 0");
  require(c.line_memory_events >= 8 && c.line_memory_events < 65535, "line_memory_events",
          "must be in [8, 65534], got " + std::to_string(c.line_memory_events));
  require(c.line_memory_us > 0, "line_memory_us", "must be > 0, got " + std::to_string(c.line_memory_us));
  require(c.line_memory_after_misses >= 1, "line_memory_after_misses", "must be >= 1");
  require(c.rate_bound_us > 0, "rate_bound_us", "must be > 0, got " + std::to_string(c.rate_bound_us));
  require(c.rate_floor_dps > 0.0 && std::isfinite(c.rate_floor_dps), "rate_floor_dps", "must be > 0");
  require(c.subthreshold_motion_px >= 0.0 && std::isfinite(c.subthreshold_motion_px), "subthreshold_motion_px",
          "must be >= 0");
}

}  // namespace

// Every field is checked in both modes (a paper config switched to refined must not surprise).
void validate(const EstimatorConfig& c) {
  validate_paper(c);
  validate_refined(c);
  validate_line_memory(c);
}

}  // namespace horizon::estimate
