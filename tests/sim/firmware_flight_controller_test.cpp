// tests/sim/firmware_flight_controller_test.cpp — firmware/core as the simulator's FC.
#include <gtest/gtest.h>

#include "horizon/protocol/dshot.hpp"
#include "horizon/sim/firmware_flight_controller.hpp"

using namespace horizon;

namespace {

protocol::MotorCommand armed(float d0, float d1) {
  protocol::MotorCommand c;
  c.armed = true;
  c.duty[0] = d0;
  c.duty[1] = d1;
  return c;
}

}  // namespace

TEST(FirmwareFlightController, GIVEN_first_armed_command_WHEN_handshake_done_THEN_motors_follow_exact_dshot_values) {
  sim::FirmwareFlightController fc;
  fc.command(0, armed(0.5F, 0.25F));
  // Before the handshake (11 frames × 0.5 ms) and the UART/DShot delays: stopped.
  EXPECT_FALSE(fc.output(1000).armed);
  EXPECT_EQ(fc.firmware().state(), protocol::FcState::kDisarmed);
  protocol::MotorCommand out;
  for (std::int64_t t = 1000; t <= 10000; t += 100) out = fc.output(t);
  EXPECT_EQ(fc.firmware().state(), protocol::FcState::kArmed);
  ASSERT_TRUE(out.armed);
  // 48 + round(0.5·1999) = 1048 and 48 + round(0.25·1999) = 548, as the firmware sends them.
  EXPECT_EQ(fc.firmware().output()[0], 1048);
  EXPECT_EQ(fc.firmware().output()[1], 548);
  EXPECT_FLOAT_EQ(out.duty[0], protocol::dshot_duty_from_value(1048));
  EXPECT_FLOAT_EQ(out.duty[1], protocol::dshot_duty_from_value(548));
}

TEST(FirmwareFlightController, GIVEN_armed_WHEN_new_command_THEN_applied_after_uart_and_dshot_delay_not_before) {
  sim::FirmwareFlightControllerConfig cfg;
  sim::FirmwareFlightController fc(cfg);
  fc.command(0, armed(0.3F, 0.3F));
  for (std::int64_t t = 0; t <= 20000; t += 50) (void)fc.output(t);
  fc.command(20000, armed(0.6F, 0.6F));
  const std::uint16_t before = protocol::dshot_value_from_duty(0.3F, true);
  const std::uint16_t after = protocol::dshot_value_from_duty(0.6F, true);
  // Just before the frame can have reached the ESC: still the old value.
  const auto old_out = fc.output(20000 + static_cast<std::int64_t>(cfg.uart_delay_us) - 10);
  EXPECT_FLOAT_EQ(old_out.duty[0], protocol::dshot_duty_from_value(before));
  protocol::MotorCommand out;
  for (std::int64_t t = 20000; t <= 21000; t += 10) out = fc.output(t);
  EXPECT_FLOAT_EQ(out.duty[0], protocol::dshot_duty_from_value(after));
  EXPECT_EQ(fc.firmware().parser_counters().bad_crc, 0U);
}

TEST(FirmwareFlightController, GIVEN_disarmed_command_THEN_motors_stay_stopped) {
  sim::FirmwareFlightController fc;
  protocol::MotorCommand c;
  c.duty[0] = c.duty[1] = 0.7F;
  c.armed = false;
  for (std::int64_t t = 0; t <= 50000; t += 1000) {
    fc.command(t, c);
    EXPECT_FALSE(fc.output(t + 500).armed);
  }
  EXPECT_EQ(fc.firmware().state(), protocol::FcState::kDisarmed);
}
