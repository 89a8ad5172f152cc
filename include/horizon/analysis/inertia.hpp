// horizon/analysis/inertia.hpp — inertia from the natural frequency of a PD loop.
//
// A PD torque law T = kp·e + kd·ė on a pure inertia J·s² closes to
// ωn² = kp/J, 2ζωn = kd/J, so a Bode-fitted ωn gives J = kp/ωn² and τ = 1/ωn
// (paper Sec. V: 6.69 rad/s → τ = 0.149 s → J = 0.00788 kg·m²). Pure.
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

}  // namespace horizon::analysis
