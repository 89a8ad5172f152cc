// horizon/protocol/motor_command.hpp — what the controller asks of the motors.
//
// Two normalised duties (rotor 0 = left, rotor 1 = right, seen from behind the
// camera) in [0, 1] plus an arm flag. The UART frame (motor_frame.hpp) carries
// it to the flight controller as DShot values. Freestanding, header-only.
#pragma once

#include <cstdint>

namespace horizon::protocol {

struct MotorCommand {
  float duty[2] = {0.0F, 0.0F};  ///< normalised throttle per rotor, [0, 1]
  bool armed = false;            ///< false = motors stopped (DShot 0)
};

}  // namespace horizon::protocol
