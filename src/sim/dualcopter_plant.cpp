// src/sim/dualcopter_plant.cpp — RK4 integration of the roll-hinge plant.
#include "horizon/sim/dualcopter_plant.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace horizon::sim {

DualcopterPlant::DualcopterPlant(const PlantConfig& config)
    : config_(config),
      maps_{control::ThrustMap{config.rotor[0]}, control::ThrustMap{config.rotor[1]}},
      rng_(config.seed) {
  if (!(config.inertia_kg_m2 > 0.0)) throw std::invalid_argument("plant: inertia_kg_m2 must be > 0");
  if (!(config.arm_m > 0.0)) throw std::invalid_argument("plant: arm_m must be > 0");
  if (!(config.motor_tau_s >= 0.0)) throw std::invalid_argument("plant: motor_tau_s must be >= 0");
  if (!(config.viscous_friction_nm_s >= 0.0)) throw std::invalid_argument("plant: viscous_friction_nm_s must be >= 0");
  if (!(config.max_substep_s > 0.0)) throw std::invalid_argument("plant: max_substep_s must be > 0");
  if (!(config.torque_noise_nm >= 0.0)) throw std::invalid_argument("plant: torque_noise_nm must be >= 0");
  if (!(config.torque_noise_tau_s > 0.0)) throw std::invalid_argument("plant: torque_noise_tau_s must be > 0");
}

DualcopterPlant::Deriv DualcopterPlant::deriv(const PlantState& s) const noexcept {
  const PlantConfig& c = config_;
  const double torque = c.arm_m * (s.thrust_n[1] - s.thrust_n[0]) + c.imbalance_torque_nm + noise_torque_nm_ -
                        c.viscous_friction_nm_s * s.rate_rad_s - c.pendulum_torque_nm * std::sin(s.angle_rad);
  Deriv d{s.rate_rad_s, torque / c.inertia_kg_m2, 0.0, 0.0};
  if (c.motor_tau_s > 0.0) {
    d.df0 = (cmd_thrust_n_[0] - s.thrust_n[0]) / c.motor_tau_s;
    d.df1 = (cmd_thrust_n_[1] - s.thrust_n[1]) / c.motor_tau_s;
  }
  return d;
}

double DualcopterPlant::accel_rad_s2() const noexcept { return deriv(state_).dw; }

void DualcopterPlant::set_kinematic(double angle_rad, double rate_rad_s) noexcept {
  state_.angle_rad = angle_rad;
  state_.rate_rad_s = rate_rad_s;
}

void DualcopterPlant::step(double dt_s, double duty0, double duty1, bool armed) noexcept {
  if (!(dt_s > 0.0)) return;
  cmd_thrust_n_[0] = armed ? maps_[0].thrust_n(duty0) : 0.0;
  cmd_thrust_n_[1] = armed ? maps_[1].thrust_n(duty1) : 0.0;
  if (config_.motor_tau_s <= 0.0) {
    state_.thrust_n[0] = cmd_thrust_n_[0];
    state_.thrust_n[1] = cmd_thrust_n_[1];
  }
  const int n = std::max(1, static_cast<int>(std::ceil(dt_s / config_.max_substep_s - 1e-9)));
  const double h = dt_s / n;
  auto add = [](const PlantState& s, const Deriv& d, double k) {
    PlantState r = s;
    r.angle_rad += k * d.da;
    r.rate_rad_s += k * d.dw;
    r.thrust_n[0] += k * d.df0;
    r.thrust_n[1] += k * d.df1;
    return r;
  };
  for (int i = 0; i < n; ++i) {
    if (config_.torque_noise_nm > 0.0) {
      // Exact OU update over h, held constant within the RK4 step.
      const double a = std::exp(-h / config_.torque_noise_tau_s);
      noise_torque_nm_ = a * noise_torque_nm_ + config_.torque_noise_nm * std::sqrt(1.0 - a * a) * rng_.normal();
    }
    const PlantState& s = state_;
    const Deriv k1 = deriv(s);
    const Deriv k2 = deriv(add(s, k1, 0.5 * h));
    const Deriv k3 = deriv(add(s, k2, 0.5 * h));
    const Deriv k4 = deriv(add(s, k3, h));
    state_.angle_rad += h / 6.0 * (k1.da + 2.0 * k2.da + 2.0 * k3.da + k4.da);
    state_.rate_rad_s += h / 6.0 * (k1.dw + 2.0 * k2.dw + 2.0 * k3.dw + k4.dw);
    state_.thrust_n[0] += h / 6.0 * (k1.df0 + 2.0 * k2.df0 + 2.0 * k3.df0 + k4.df0);
    state_.thrust_n[1] += h / 6.0 * (k1.df1 + 2.0 * k2.df1 + 2.0 * k3.df1 + k4.df1);
  }
}

}  // namespace horizon::sim
