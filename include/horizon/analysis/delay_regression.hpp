// horizon/analysis/delay_regression.hpp — delay from the slope of RMSE vs speed.
//
// If an estimate lags truth by τ, e(t) ≈ τ·θ̇(t), so RMSE grows linearly with
// the angular speed and the slope is the delay (docs/experiments.md; paper Fig. 6:
// 2.0° floor, 12 ± 1 ms). Inputs: (speed, RMSE) points. Output: floor, slope =
// delay with its standard error. Pure.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace horizon::analysis {

struct SpeedRmsePoint {
  double speed = 0.0;  ///< angular speed [rad/s] (constant rate, RMS or mean |θ̇|, see SpeedAxis)
  double rmse = 0.0;   ///< RMSE [rad]
  std::size_t n = 0;   ///< samples behind the point (informative)
};

enum class SpeedAxis {
  kConstantOrRms,    ///< x is the constant rate or RMS(θ̇): slope = τ
  kMeanAbsSinusoid,  ///< x is mean |θ̇| of sinusoids: slope = τ·π/(2√2), corrected
};

enum class DelayModel {
  kLinear,      ///< the paper: RMSE = c + τ·v through the points above the floor
  kQuadrature,  ///< RMSE² = c² + τ²·v² (noise and lag add in quadrature), all points
};

struct DelayFitOptions {
  SpeedAxis axis = SpeedAxis::kConstantOrRms;
  DelayModel model = DelayModel::kLinear;
  /// Linear model: a point is "above the floor" if rmse ≥ floor_ratio × floor,
  /// where floor = RMSE of the slowest point (or the minimum, if smaller).
  double floor_ratio = 1.5;
  double min_speed = 0.0;  ///< points below this speed are never used for the slope
  /// Fewest points a fit may be reported from (2 fits a line through any two points,
  /// with no uncertainty; 4 leaves two degrees of freedom for the standard error).
  std::size_t min_points = 2;
  /// Linear model: a slope ≤ 0 (RMSE not rising with speed) is no delay; the fit is not ok.
  bool require_rising = false;
};

/// Why a fit is or is not reported.
enum class DelayFitStatus {
  kOk,
  kTooFewPoints,    ///< fewer than min_points usable points
  kNoSpread,        ///< all usable speeds equal
  kFallsWithSpeed,  ///< require_rising and the slope is ≤ 0: the method does not apply
};

struct DelayFit {
  bool ok = false;              ///< false if fewer than 2 usable points
  double floor = 0.0;           ///< delay-free floor [rad] (RMSE at the lowest speed)
  double intercept = 0.0;       ///< c [rad]
  double delay_s = 0.0;         ///< τ [s] (axis correction applied)
  double delay_stderr_s = 0.0;  ///< standard error of τ [s] (0 with exactly 2 points)
  double r2 = 0.0;              ///< coefficient of determination of the fit
  std::size_t n_used = 0;       ///< points in the regression
  std::vector<bool> used;       ///< per input point: used in the regression
  DelayFitStatus status = DelayFitStatus::kTooFewPoints;
};

/// "ok", "too few points", "no spread in speed", "RMSE falls with speed".
[[nodiscard]] const char* to_string(DelayFitStatus status);

/// Fits the delay. Returns ok = false (never throws) when fewer than
/// options.min_points (at least two) points qualify, or, with require_rising, when
/// the slope is not positive (status says which); the fitted numbers are filled in
/// whenever a line could be fitted. Throws std::invalid_argument on negative speed or RMSE.
[[nodiscard]] DelayFit fit_delay_from_rmse(std::span<const SpeedRmsePoint> points, const DelayFitOptions& options = {});

/// Ordinary least squares y = a + b·x with standard errors. Exposed for tests.
struct LineFit {
  double a = 0.0, b = 0.0;
  double se_a = 0.0, se_b = 0.0;
  double r2 = 0.0;
  std::size_t n = 0;
};
/// Throws std::invalid_argument if fewer than 2 points or all x equal.
[[nodiscard]] LineFit fit_line(std::span<const double> x, std::span<const double> y);

}  // namespace horizon::analysis
