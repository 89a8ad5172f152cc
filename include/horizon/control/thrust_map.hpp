// horizon/control/thrust_map.hpp — per-rotor quadratic thrust(duty) and its inverse.
//
// thrust(d) = a·d² + b·d + c [N] for duty d ∈ [0, 1], fitted from load-cell data
// (paper Sec. IV). duty(thrust) solves the quadratic for the root in [0, 1] and
// clamps, so out-of-range thrust requests give duty 0 or 1. The map must be
// strictly increasing on [0, 1]. Pure, allocation-free.
#pragma once

namespace horizon::control {

struct QuadraticThrust {
  double a = 4.0;  ///< [N]
  double b = 1.0;  ///< [N]
  double c = 0.0;  ///< [N] thrust at duty 0 (usually ~0)
};

class ThrustMap {
 public:
  /// Throws std::invalid_argument if the map is not strictly increasing on [0, 1].
  explicit ThrustMap(const QuadraticThrust& coeffs = {});

  /// Thrust [N] at duty d (d clamped to [0, 1]).
  [[nodiscard]] double thrust_n(double duty) const noexcept;
  /// Duty in [0, 1] that produces `thrust_n`; clamped at the ends of the range.
  [[nodiscard]] double duty(double thrust_n) const noexcept;
  [[nodiscard]] double min_thrust_n() const noexcept { return thrust_n(0.0); }
  [[nodiscard]] double max_thrust_n() const noexcept { return thrust_n(1.0); }
  [[nodiscard]] const QuadraticThrust& coeffs() const noexcept { return coeffs_; }

 private:
  QuadraticThrust coeffs_;
};

}  // namespace horizon::control
