// src/control/thrust_map.cpp — quadratic thrust curve and its inverse.
#include "horizon/control/thrust_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace horizon::control {

ThrustMap::ThrustMap(const QuadraticThrust& coeffs) : coeffs_(coeffs) {
  // Strictly increasing on [0, 1] iff the derivative 2a·d + b is > 0 at both ends
  // (it is linear in d).
  if (!(coeffs.b > 0.0 || (coeffs.b == 0.0 && coeffs.a > 0.0)) || !(2.0 * coeffs.a + coeffs.b > 0.0) ||
      !std::isfinite(coeffs.a) || !std::isfinite(coeffs.b) || !std::isfinite(coeffs.c)) {
    throw std::invalid_argument("ThrustMap: thrust(duty) = a*d^2 + b*d + c must be strictly increasing on [0, 1]");
  }
}

double ThrustMap::thrust_n(double duty) const noexcept {
  const double d = std::clamp(duty, 0.0, 1.0);
  return (coeffs_.a * d + coeffs_.b) * d + coeffs_.c;
}

double ThrustMap::duty(double thrust) const noexcept {
  if (!(thrust > min_thrust_n())) return 0.0;
  if (!(thrust < max_thrust_n())) return 1.0;
  const double a = coeffs_.a;
  const double b = coeffs_.b;
  const double c = coeffs_.c - thrust;  // < 0 here
  double d = 0.0;
  if (std::abs(a) < 1e-12) {
    d = -c / b;
  } else {
    // Numerically stable root of a·d² + b·d + c = 0 that lies in [0, 1]:
    // d = 2c / (−b − sqrt(b² − 4ac)) avoids cancellation when a is small.
    const double disc = std::max(0.0, b * b - 4.0 * a * c);
    d = (2.0 * c) / (-b - std::sqrt(disc));
  }
  return std::clamp(d, 0.0, 1.0);
}

}  // namespace horizon::control
