// src/analysis/inertia.cpp — J = kp/ωn² for a PD loop on a pure inertia.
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

}  // namespace horizon::analysis
