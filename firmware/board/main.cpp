// Flight-controller main loop: UART bytes → FlightController → DShot150,
// telemetry at 1 kHz, watchdog, debug log of state changes.
#include <cstdint>

#include "board.hpp"
#include "horizon/fw/flight_controller.hpp"
#include "horizon/protocol/dshot.hpp"
#include "horizon/protocol/telemetry_frame.hpp"

namespace {

constexpr std::uint64_t kTelemetryPeriodUs = 1000;

horizon::fw::FlightController g_fc;

const char* state_name(horizon::fw::FcState s) {
  switch (s) {
    case horizon::fw::FcState::kDisarmed: return "DISARMED";
    case horizon::fw::FcState::kArmed: return "ARMED";
    case horizon::fw::FcState::kFailsafe: return "FAILSAFE";
  }
  return "?";
}

}  // namespace

int main() {
  namespace board = horizon::board;
  namespace hp = horizon::protocol;
  const board::BoardInfo bi = board::init();
  board::debug_print("horizon fw: ");
  board::debug_print(bi.emulated ? "emulated (no RCC/DMA), polled+IRQ UART" : (bi.hse_ok ? "HSE PLL" : "HSI PLL"));
  board::debug_print(" sysclk=");
  board::debug_print_u32(bi.sysclk_hz);
  board::debug_print("\r\n");

  std::uint64_t next_telemetry_us = 0;
  horizon::fw::FcState last_state = g_fc.state();
  std::uint8_t rx[64];
  for (;;) {
    const std::uint64_t now = board::micros();
    for (std::size_t n = board::cmd_read(rx, sizeof rx); n != 0; n = board::cmd_read(rx, sizeof rx)) {
      g_fc.on_rx_bytes(std::span<const std::uint8_t>(rx, n), now);
    }
    if (const std::uint32_t lost = board::cmd_take_overruns(); lost != 0) {
      g_fc.note_overrun(lost);
    }
    const horizon::fw::MotorOutput out = g_fc.tick(now);
    if (out.send) {
      (void)board::dshot_send(hp::dshot_packet(out.value[0], false), hp::dshot_packet(out.value[1], false));
    }
    if (now >= next_telemetry_us) {
      // Fixed schedule (not "now + period"): waking on the 1 kHz SysTick must
      // not halve the telemetry rate through sub-µs phase jitter.
      next_telemetry_us += kTelemetryPeriodUs;
      if (next_telemetry_us <= now) {
        next_telemetry_us = now + kTelemetryPeriodUs;
      }
      const auto t = hp::encode_telemetry_frame(g_fc.make_telemetry(now));
      (void)board::cmd_write(t.bytes, t.size());
    }
    if (g_fc.state() != last_state) {
      last_state = g_fc.state();
      board::debug_print(state_name(last_state));
      board::debug_print(" t_us=");
      board::debug_print_u32(static_cast<std::uint32_t>(now));
      board::debug_print("\r\n");
    }
    board::watchdog_kick();
    board::debug_poll();
    board::idle_wait();
  }
}
