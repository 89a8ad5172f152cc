// horizon/analysis/step_metrics.hpp — metrics of a step response (paper Fig. 7).
//
// Input: a time series (t, y) of a step from y0 to a reference y_ref applied at
// t_step. Output: 10–90 % rise time, overshoot, settling time into a band, and
// the steady-state fluctuation over a trailing window. Pure.
#pragma once

#include <span>

namespace horizon::analysis {

struct StepOptions {
  double t_step_s = 0.0;         ///< time the reference steps [s]
  double y0 = 0.0;               ///< value before the step
  double y_ref = 0.0;            ///< commanded final value
  double settle_band = 0.05;     ///< settling band as a fraction of |y_ref − y0|
  double steady_window_s = 1.0;  ///< trailing window for steady-state statistics [s]
};

struct StepMetrics {
  bool rose = false;              ///< reached 90 % of the step
  double rise_time_s = 0.0;       ///< time from 10 % to 90 % of the step
  double overshoot_pct = 0.0;     ///< max excursion beyond y_ref, % of the step (≥ 0)
  double peak_time_s = 0.0;       ///< time of the maximum excursion after t_step
  bool settled = false;           ///< stays inside the band until the end
  double settling_time_s = 0.0;   ///< from t_step to entering the band for good
  double steady_error = 0.0;      ///< mean(y) − y_ref over the trailing window
  double steady_fluct_rms = 0.0;  ///< std dev of y over the trailing window
  double steady_fluct_pp = 0.0;   ///< peak-to-peak of y over the trailing window
};

/// Throws std::invalid_argument on mismatched sizes, fewer than 3 samples,
/// non-increasing time, or y_ref == y0.
[[nodiscard]] StepMetrics step_metrics(std::span<const double> t_s, std::span<const double> y,
                                       const StepOptions& options);

/// How far one response runs behind another: the lag that maximises their correlation.
struct LagEstimate {
  bool ok = false;           ///< false if no lag had an overlap of ≥ 2 samples with variance
  double lag_s = 0.0;        ///< y(t) ≈ x(t − lag): positive when y runs behind x
  double correlation = 0.0;  ///< Pearson correlation of the overlap at that lag
};

/// The cross-correlation lag of `y` behind `x`, both sampled every `dt_s` on the
/// same grid (same length), searched over |lag| ≤ max_lag_s at the sample
/// resolution: the lag L maximising the Pearson correlation of x[i] and y[i + L]
/// over their overlap. Throws std::invalid_argument on mismatched sizes,
/// dt_s ≤ 0 or max_lag_s < 0.
[[nodiscard]] LagEstimate cross_correlation_lag(std::span<const double> x, std::span<const double> y, double dt_s,
                                                double max_lag_s);

}  // namespace horizon::analysis
