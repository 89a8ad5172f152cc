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
  if (size_ == ring_.size()) {  // never in practice: see the header
    std::vector<Pending> bigger(2 * ring_.size());
    for (std::size_t i = 0; i < size_; ++i) bigger[i] = ring_[(head_ + i) % ring_.size()];
    ring_.swap(bigger);
    head_ = 0;
  }
  ring_[(head_ + size_) % ring_.size()] = Pending{static_cast<double>(t_us) + delay_us(), cmd};
  ++size_;
}

protocol::MotorCommand DelayedFlightController::output(std::int64_t t_us) {
  while (size_ > 0 && ring_[head_].apply_us <= static_cast<double>(t_us)) {
    current_ = ring_[head_].cmd;
    head_ = (head_ + 1) % ring_.size();
    --size_;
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
