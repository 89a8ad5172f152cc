// src/estimate/window_fit.hpp — private: the refined estimator's line fit over
// the main window, around a Hough peak (docs/estimator.md, "Sub-bin refinement").
#pragma once

#include <cstdint>

#include "horizon/estimate/event_window.hpp"
#include "horizon/estimate/hough_accumulator.hpp"

namespace horizon::estimate::detail {

/// The fitted line and what the fusion needs from it.
struct WindowFit {
  bool ok = false;
  double alpha_raw = 0.0;  ///< −β of the fitted line [rad], modulo π
  double beta = 0.0;
  double var_angle = 0.0;  ///< rad²
  double residual_px = 0.0;
  double t_mean_rel_us = 0.0;  ///< mean inlier time relative to the tick
  double polarity_sum = 0.0;   ///< Σ sign(r)·(ON ? +1 : −1) along direction β
  int polarity_n = 0;
  bool offset_valid = false;        ///< both polarities well represented
  double offset_residual_px = 0.0;  ///< remaining (ON − OFF)/2 normal offset, n_ref frame
  int inliers = 0;
  double mu_u = 0.0;  ///< inlier centroid [px]
  double mu_v = 0.0;
  double var_along = 0.0;  ///< px²
};

/// Inlier line fit around the peak: pass 1 takes the window events whose ρ-bin
/// in the peak column is within ±1 of the peak, then two refits within tol_px
/// of the previous line (keeping the last with ≥ min_inliers). Events are
/// ON/OFF offset-corrected by offset_px along the normal of the predicted line
/// (roll pred_angle). Also sums the polarity evidence along the fitted line.
WindowFit fit_window_line(const EventWindow& window, const HoughAccumulator& acc, const HoughPeak& peak,
                          std::int64_t t_us, double pred_angle, double offset_px, double tol_px,
                          int min_inliers) noexcept;

/// The same fit, pass 1 taking the events within band_px of the line
/// nu·u + nv·v = c (the tracked line as predicted) instead of a Hough peak;
/// `support` receives how many events that band holds.
WindowFit fit_band_line(const EventWindow& window, double nu, double nv, double c, double band_px, std::int64_t t_us,
                        double pred_angle, double offset_px, double tol_px, int min_inliers, int& support) noexcept;

}  // namespace horizon::estimate::detail
