// src/sim/flight_controller_model.cpp — fixed-delay motor-command application.
#include "horizon/sim/flight_controller_model.hpp"

#include <algorithm>
#include <cmath>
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

void step_plant(DualcopterPlant& plant, FlightControllerModel& fc, double t0_s, double t1_s, double max_step_s) {
  if (!(t1_s > t0_s)) return;
  const double span = t1_s - t0_s;
  const int sub = std::max(1, static_cast<int>(std::ceil(span / max_step_s)));
  const double h = span / sub;
  for (int i = 0; i < sub; ++i) {
    const double ta = t0_s + i * h;
    const protocol::MotorCommand out = fc.output(static_cast<std::int64_t>(std::llround(ta * 1e6)));
    plant.step(h, out.duty[0], out.duty[1], out.armed);
  }
}

}  // namespace horizon::sim
