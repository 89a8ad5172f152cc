// horizon/control/attitude_pd.hpp — the paper's PD roll law.
//
// T* = kp (α_des − α) + kd (α̇_des − α̇), optionally clamped to ±torque_limit.
// Gains are given directly or derived from the inertia J and a desired closed-loop
// time constant τ and damping ζ: kp = J/τ², kd = 2ζJ/τ (Sugimoto Dimitrova et al.,
// ICRA 2020, Sec. IV; J = 0.00788 kg·m², τ = 0.149 s, ζ = 0.7). Angles in rad,
// rates in rad/s, torque in N·m. Pure, allocation-free, single-threaded.
#pragma once

#include <stdexcept>

namespace horizon::control {

struct PdGains {
  double kp = 0.353;  ///< [N·m/rad]
  double kd = 0.071;  ///< [N·m·s/rad]
};

/// kp = J/τ², kd = 2ζJ/τ. Throws std::invalid_argument unless J > 0, τ > 0, ζ ≥ 0.
[[nodiscard]] PdGains gains_from_inertia(double inertia_kg_m2, double tau_s, double zeta);

struct AttitudePdConfig {
  PdGains gains{};
  double torque_limit_nm = 1.0;  ///< |T*| clamp [N·m]; ≤ 0 disables the clamp
};

class AttitudePd {
 public:
  /// Throws std::invalid_argument on negative gains.
  explicit AttitudePd(const AttitudePdConfig& config = {});

  /// Torque demand [N·m] for the given desired/actual angle [rad] and rate [rad/s].
  [[nodiscard]] double torque_nm(double angle_des_rad, double angle_rad, double rate_des_rad_s,
                                 double rate_rad_s) const noexcept;
  /// True when the last-computed torque would exceed the limit (for diagnostics).
  [[nodiscard]] bool saturates(double raw_torque_nm) const noexcept;

  [[nodiscard]] const AttitudePdConfig& config() const noexcept { return config_; }

 private:
  AttitudePdConfig config_;
};

}  // namespace horizon::control
