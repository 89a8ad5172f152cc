// src/sim/flight_controller_model.cpp — fixed-delay motor-command application.
#include "horizon/sim/flight_controller_model.hpp"

#include <stdexcept>

namespace horizon::sim {

DelayedFlightController::DelayedFlightController(const FlightControllerConfig& config) : config_(config) {
  if (!(config.uart_delay_us >= 0.0) || !(config.dshot_delay_us >= 0.0)) {
    throw std::invalid_argument("flight controller: uart_delay_us and dshot_delay_us must be >= 0");
  }
}

void DelayedFlightController::command(std::int64_t t_us, const protocol::MotorCommand& cmd) {
  queue_.push_back(Pending{static_cast<double>(t_us) + delay_us(), cmd});
}

protocol::MotorCommand DelayedFlightController::output(std::int64_t t_us) {
  while (!queue_.empty() && queue_.front().apply_us <= static_cast<double>(t_us)) {
    current_ = queue_.front().cmd;
    queue_.pop_front();
  }
  return current_;
}

}  // namespace horizon::sim
