// horizon/sim/flight_controller_model.hpp — the motor-command sink in simulation.
//
// The runner hands each MotorCommand to a FlightControllerModel at its command
// time; the model decides when the ESCs see it. DelayedFlightController applies
// a command after a fixed UART + firmware + DShot delay (a DShot150 frame is
// 106.7 µs). The interface is small so the firmware engineer's host-built core
// (firmware/core) can replace it. Virtual time in µs. Pure.
#pragma once

#include <cstdint>
#include <vector>

#include "horizon/protocol/motor_command.hpp"
#include "horizon/sim/dualcopter_plant.hpp"

namespace horizon::sim {

class FlightControllerModel {
 public:
  virtual ~FlightControllerModel() = default;
  /// The host sent `cmd` at `t_us`.
  virtual void command(std::int64_t t_us, const protocol::MotorCommand& cmd) = 0;
  /// What the ESCs are driving at `t_us` (non-decreasing t_us).
  virtual protocol::MotorCommand output(std::int64_t t_us) = 0;
};

struct FlightControllerConfig {
  double uart_delay_us = 120.0;   ///< 10-byte frame at 921600 baud ≈ 109 µs + driver slack
  double dshot_delay_us = 160.0;  ///< firmware loop + one DShot150 frame (106.7 µs)

  /// horizon: 10-byte frames at 921600 baud, DShot150.
  static FlightControllerConfig horizon() { return FlightControllerConfig{}; }
  /// The paper's chain as far as it is documented: UART frames at "up to 4.1 kHz"
  /// (≈ an 11-byte frame at 460800 baud, 239 µs; a guess at the paper's link, not a documented fact) to
  /// an STM32F405 emitting DShot150 ("up to 9.4 kHz": back-to-back 106.7 µs frames; docs/protocol.md).
  static FlightControllerConfig paper_era() {
    FlightControllerConfig c;
    c.uart_delay_us = 250.0;
    return c;
  }
};

class DelayedFlightController final : public FlightControllerModel {
 public:
  explicit DelayedFlightController(const FlightControllerConfig& config = {});
  void command(std::int64_t t_us, const protocol::MotorCommand& cmd) override;
  protocol::MotorCommand output(std::int64_t t_us) override;
  [[nodiscard]] double delay_us() const noexcept { return config_.uart_delay_us + config_.dshot_delay_us; }

 private:
  struct Pending {
    double apply_us;
    protocol::MotorCommand cmd;
  };
  // The commands not applied yet, oldest first: a ring whose slots are made at construction
  // (a std::deque allocates a block every few commands, which the daemon's tick must not).
  // A handful are ever in flight (the delay is a few hundred µs, commands come at ≤ 4 kHz);
  // a full ring doubles.
  std::vector<Pending> ring_ = std::vector<Pending>(64);
  std::size_t head_ = 0, size_ = 0;
  FlightControllerConfig config_;
  protocol::MotorCommand current_{};
};

/// Advances `plant` from t0_s to t1_s [s, the controller's clock / 1e6] in equal sub-steps
/// of at most max_step_s, each with the controller's output at the sub-step's start held
/// (the ESCs see a command between DShot frames, not mid-step). Nothing if t1_s ≤ t0_s.
void step_plant(DualcopterPlant& plant, FlightControllerModel& fc, double t0_s, double t1_s, double max_step_s = 1e-4);

}  // namespace horizon::sim
