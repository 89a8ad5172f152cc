// src/runtime/control_pipeline.cpp — the traced estimate → command path.
#include "horizon/runtime/control_pipeline.hpp"

#include "horizon/units.hpp"

namespace horizon::runtime {

control::ControlStepConfig control_step_config(const DaemonConfig& config) {
  const ControlSection& c = config.control;
  control::ControlStepConfig s;
  s.pd.gains = c.gains_from_inertia ? control::gains_from_inertia(c.inertia_kg_m2, c.tau_s, c.zeta)
                                    : control::PdGains{c.kp, c.kd};
  s.pd.torque_limit_nm = c.torque_limit_nm;
  s.allocation = config.allocation;
  s.rotor = config.thrust_map;
  s.feedback = c.feedback == "encoder" ? control::Feedback::kEncoder : control::Feedback::kVision;
  s.encoder_rate_cutoff_hz = c.encoder_rate_cutoff_hz;
  s.reference_rate_feedforward = true;  // the daemon's reference is a constant angle: α̇_des = 0
  s.kalman_input = c.kalman_input;
  s.inertia_kg_m2 = c.gains_from_inertia ? c.inertia_kg_m2 : config.plant.inertia_kg_m2;
  return s;
}

ControlPipeline::ControlPipeline(const DaemonConfig& config, TraceRing& trace)
    : trace_(trace),
      estimator_(config.estimator),
      control_(control_step_config(config)),
      angle_des_rad_(config.control.angle_des_deg * units::kPi / 180.0) {}

void ControlPipeline::on_packet(const events::EventPacket& packet) noexcept {
  ScopedSpan span(trace_, Stage::kWindowHough, packet.id, static_cast<std::int64_t>(packet.size()));
  estimator_.on_packet(packet);
}

ControlOutput ControlPipeline::step(std::int64_t t_us, std::uint64_t packet_id, bool armed,
                                    std::optional<double> encoder_rel_rad) noexcept {
  ControlOutput out;
  {
    ScopedSpan span(trace_, Stage::kPeakKalman, packet_id);
    out.estimate = estimator_.on_tick(t_us, control_.kalman_input_rad_s2());
    span.set_payload(out.estimate.votes);
  }
  ScopedSpan span(trace_, Stage::kPdAlloc, packet_id);
  control::ControlInput in;
  in.t_us = t_us;
  in.angle_des_rad = angle_des_rad_;
  in.vision_angle_rad = out.estimate.angle_rad;
  in.vision_rate_rad_s = out.estimate.rate_rad_s;
  in.vision_locked = out.estimate.locked;
  in.have_encoder = encoder_rel_rad.has_value();
  in.encoder_rel_rad = encoder_rel_rad.value_or(0.0);
  in.armed = armed;
  const control::ControlCommand c = control_.step(in);
  out.torque_nm = c.torque_nm;
  out.command = c.command;
  out.have_feedback = c.have_feedback;
  return out;
}

bool ControlPipeline::set_geometry(const events::SensorGeometry& geometry) {
  if (geometry == estimator_.config().geometry) return false;
  estimate::EstimatorConfig c = estimator_.config();
  c.geometry = geometry;
  estimator_ = estimate::HorizonEstimator(c);
  return true;
}

void ControlPipeline::reset() noexcept {
  estimator_.reset();
  control_.reset();
}

}  // namespace horizon::runtime
