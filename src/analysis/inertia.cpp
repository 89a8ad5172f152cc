// src/analysis/inertia.cpp — J from the Bode-fitted natural frequency of a PD loop.
#include "horizon/analysis/inertia.hpp"

#include <stdexcept>

namespace horizon::analysis {

PdInertia inertia_from_pd(double kp, double kd, double wn) {
  if (!(kp > 0.0)) throw std::invalid_argument("inertia_from_pd: kp must be > 0");
  if (!(wn > 0.0)) throw std::invalid_argument("inertia_from_pd: wn must be > 0");
  PdInertia r;
  r.wn_rad_s = wn;
  r.tau_s = 1.0 / wn;
  r.inertia_kg_m2 = kp / (wn * wn);
  r.zeta_implied = kd * wn / (2.0 * kp);
  return r;
}

ThirdOrderInertia inertia_from_third_order(double kp, double wn, double zeta, double t) {
  if (!(kp > 0.0)) throw std::invalid_argument("inertia_from_third_order: kp must be > 0");
  if (!(wn > 0.0)) throw std::invalid_argument("inertia_from_third_order: wn must be > 0");
  if (!(zeta >= 0.0)) throw std::invalid_argument("inertia_from_third_order: zeta must be >= 0");
  if (!(t >= 0.0)) throw std::invalid_argument("inertia_from_third_order: T must be >= 0");
  // (s² + 2ζωn s + ωn²)(T s + 1)/ωn² = (T/ωn²)s³ + ((1 + 2ζωn T)/ωn²)s² + (2ζ/ωn + T)s + 1
  //                                  ≡ (J τm/kp)s³ + (J/kp)s² + (kd/kp)s + 1.
  const double a = 1.0 + 2.0 * zeta * wn * t;
  ThirdOrderInertia r;
  r.inertia_kg_m2 = kp * a / (wn * wn);
  r.motor_tau_s = t / a;
  r.kd_implied = kp * (2.0 * zeta / wn + t);
  return r;
}

}  // namespace horizon::analysis
