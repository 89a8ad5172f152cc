// horizon/analysis/inertia.hpp — inertia from the natural frequency of a PD loop.
//
// A PD torque law T = kp·e + kd·ė on a pure inertia J·s² closes to
// ωn² = kp/J, 2ζωn = kd/J, so a Bode-fitted ωn gives J = kp/ωn² and τ = 1/ωn
// (paper Sec. V: 6.69 rad/s → τ = 0.149 s → J = 0.00788 kg·m²). With a
// first-order actuator lag τm inside the loop (no rate feed-forward) the closed
// loop kp/(J·τm·s³ + J·s² + kd·s + kp) is exactly the paper's third-order model
// K·ωn²/(s²+2ζωn s+ωn²)·1/(Ts+1); matching coefficients gives
// J = kp·(1 + 2ζωn·T)/ωn², τm = T/(1 + 2ζωn·T), kd = kp·(2ζ/ωn + T). Pure.
#pragma once

namespace horizon::analysis {

struct PdInertia {
  double wn_rad_s = 0.0;
  double tau_s = 0.0;          ///< 1/ωn
  double inertia_kg_m2 = 0.0;  ///< kp/ωn²
  double zeta_implied = 0.0;   ///< kd/(2·J·ωn) = kd·ωn/(2·kp)
};

/// Throws std::invalid_argument if kp ≤ 0 or ωn ≤ 0.
[[nodiscard]] PdInertia inertia_from_pd(double kp, double kd, double wn_rad_s);

struct ThirdOrderInertia {
  double inertia_kg_m2 = 0.0;  ///< kp·(1 + 2ζωn·T)/ωn²
  double motor_tau_s = 0.0;    ///< T/(1 + 2ζωn·T)
  double kd_implied = 0.0;     ///< kp·(2ζ/ωn + T): compare with the known kd (consistency)
};

/// J, τm and the implied kd from a third-order fit (ωn, ζ, T) of a PD loop
/// without rate feed-forward; T = 0 reduces to inertia_from_pd.
/// Throws std::invalid_argument if kp ≤ 0, ωn ≤ 0, ζ < 0 or T < 0.
[[nodiscard]] ThirdOrderInertia inertia_from_third_order(double kp, double wn_rad_s, double zeta, double t_pole_s);

}  // namespace horizon::analysis
