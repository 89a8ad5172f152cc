// horizon/units.hpp — the one place for angle units and π.
//
// Every layer may include this header (std only, header-only).
// Math runs in radians; degrees appear only at the edges (config keys, CLI
// flags, logs, plots: docs/conventions.md, "Units"). Convert with these
// constants or functions, never with a local copy of π / 180.
#pragma once

#include <cmath>
#include <numbers>

namespace horizon::units {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;  ///< multiply degrees by this to get radians
inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;  ///< multiply radians by this to get degrees

[[nodiscard]] constexpr double deg_to_rad(double deg) noexcept { return deg * kRadPerDeg; }
[[nodiscard]] constexpr double rad_to_deg(double rad) noexcept { return rad * kDegPerRad; }

/// `x` wrapped into [−period/2, period/2): an angle or an angle difference in
/// any unit (period 360 for degrees, 2π for radians, 180 for a line's angle).
[[nodiscard]] inline double wrap(double x, double period) noexcept {
  const double half = period / 2.0;
  double r = std::fmod(x + half, period);
  if (r < 0) r += period;
  return r - half;
}

}  // namespace horizon::units
