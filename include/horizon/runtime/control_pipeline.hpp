// horizon/runtime/control_pipeline.hpp — estimator + PD + allocation + thrust maps.
//
// The pure part of the daemon's hot path, traced stage by stage: on_packet()
// feeds the estimator (window_hough span); step() runs peak + Kalman
// (peak_kalman), then PD + thrust allocation + duty maps (pd_alloc), and
// returns the motor command. Allocation-free and exception-free after
// construction. Reactor thread only.
#pragma once

#include <cstdint>
#include <optional>

#include "horizon/control/attitude_pd.hpp"
#include "horizon/control/thrust_allocation.hpp"
#include "horizon/control/thrust_map.hpp"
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

 private:
  TraceRing& trace_;
  estimate::HorizonEstimator estimator_;
  control::AttitudePd pd_;
  control::AllocationConfig allocation_;
  control::ThrustMap maps_[2];
  double inertia_kg_m2_;
  double angle_des_rad_;
  bool encoder_feedback_;
  double last_torque_nm_ = 0.0;
  // encoder-feedback rate: finite difference, low-passed
  std::int64_t enc_t_us_ = 0;
  double enc_prev_ = 0.0;
  double enc_rate_ = 0.0;
  bool enc_have_ = false;
};

}  // namespace horizon::runtime
