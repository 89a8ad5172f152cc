// horizon/analysis/thrust_map_fit.hpp — per-rotor quadratic thrust(duty) fit.
//
// Input: load-cell samples (duty ∈ [0, 1], thrust [N]). Output: thrust =
// a2·d² + a1·d + a0 by linear least squares, its residuals, and the inverse
// used by the control layer (thrust → duty). Pure.
#pragma once

#include <cstddef>
#include <span>

namespace horizon::analysis {

struct ThrustSample {
  double duty = 0.0;
  double thrust_n = 0.0;
};

struct QuadraticThrustFit {
  double a2 = 0.0, a1 = 0.0, a0 = 0.0;  ///< thrust [N] = a2·d² + a1·d + a0
  double rms_residual_n = 0.0;
  double max_residual_n = 0.0;
  std::size_t n = 0;
};

/// Throws std::invalid_argument on fewer than 3 samples, duty outside [0, 1],
/// non-finite values, or fewer than 3 distinct duties.
[[nodiscard]] QuadraticThrustFit fit_thrust_quadratic(std::span<const ThrustSample> samples);

/// Thrust at a duty.
[[nodiscard]] double thrust_at(const QuadraticThrustFit& fit, double duty);

/// The smallest duty in [0, 1] producing `thrust_n`, clamped to [0, 1] when
/// the thrust is out of the fitted range.
[[nodiscard]] double duty_for_thrust(const QuadraticThrustFit& fit, double thrust_n);

}  // namespace horizon::analysis
