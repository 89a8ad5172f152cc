// horizon/runtime/control_pipeline.hpp — the daemon's estimator + control step, traced.
//
// The pure part of the daemon's hot path, traced stage by stage: on_packet()
// feeds the estimator (window_hough span); step() runs peak + Kalman
// (peak_kalman), then control::ControlStep — feedback, PD, thrust allocation,
// duty maps — (pd_alloc), and returns the motor command. The simulator runs the
// same ControlStep (runtime::SimLoop). Allocation-free and exception-free after
// construction. Reactor thread only.
#pragma once

#include <cstdint>
#include <optional>

#include "horizon/control/control_step.hpp"
#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/protocol/motor_command.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/runtime/trace.hpp"

namespace horizon::runtime {

struct ControlOutput {
  estimate::Estimate estimate;
  double torque_nm = 0.0;
  protocol::MotorCommand command;
  bool have_feedback = false;
};

/// The control step's parameters from the daemon config: gains ([control] kp, kd or
/// gains_from_inertia), torque limit, [allocation], [thrust_map], feedback, encoder rate
/// cutoff, Kalman input and its inertia (control.inertia_kg_m2 with gains_from_inertia, else
/// plant.inertia_kg_m2).
[[nodiscard]] control::ControlStepConfig control_step_config(const DaemonConfig& config);

class ControlPipeline {
 public:
  /// Throws std::invalid_argument (from the layers) on a bad config.
  ControlPipeline(const DaemonConfig& config, TraceRing& trace);

  /// Adds a packet's events to the estimator window.
  void on_packet(const events::EventPacket& packet) noexcept;

  /// Estimate at camera time t_us, then the command. armed = false gives a
  /// disarmed zero command (the estimate still runs). encoder_rel_rad: relative
  /// roll from the encoders (used when feedback = encoder).
  ControlOutput step(std::int64_t t_us, std::uint64_t packet_id, bool armed,
                     std::optional<double> encoder_rel_rad) noexcept;

  [[nodiscard]] const estimate::HorizonEstimator& estimator() const noexcept { return estimator_; }
  void reset() noexcept;
  /// Rebuilds the estimator for another pixel array (its ρ range follows from the size), the
  /// rest of its configuration unchanged; false (nothing done) when it is already that size.
  /// Allocates: call when a camera connects, never per packet or tick. Throws
  /// std::invalid_argument on an empty geometry.
  bool set_geometry(const events::SensorGeometry& geometry);

 private:
  TraceRing& trace_;
  estimate::HorizonEstimator estimator_;
  control::ControlStep control_;
  double angle_des_rad_;
};

}  // namespace horizon::runtime
