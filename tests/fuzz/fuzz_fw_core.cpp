// tests/fuzz/fuzz_fw_core.cpp — libFuzzer target: the firmware core's UART parser and state machine.
//
// FlightController (firmware/core) fed hostile UART bytes, overruns and clock
// jumps. Input: 4 config bytes (arm_frames, failsafe timeout, output period,
// slew step), then operations, each one byte `op` and its arguments:
//   op & 3 == 0  rx: the next 1 + op/4 bytes arrive now (fed one byte at a time)
//   op & 3 == 1  tick: time advances by u16 << ((op/4) & 15) µs, then tick()
//   op & 3 == 2  overrun: note_overrun(1 + op/4), then a telemetry round trip
//   op & 3 == 3  frame: 6 bytes (seq, flags, m1, m2) sealed into a CRC-valid
//               motor frame, which then arrives like rx bytes
// Checks: the parser's frames and counters equal the offline model of
// frame_reference.hpp over the same bytes (overruns are its drop points);
// motors never get a throttle value unless ARMED; ARMED only after arm_frames
// consecutive ARM + zero-throttle frames with no link gap; ARMED after tick()
// only while the link is fresh; telemetry encodes and parses back unchanged.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "frame_reference.hpp"
#include "horizon/fw/flight_controller.hpp"
#include "horizon/protocol/telemetry_frame.hpp"

namespace {

using namespace horizon;
using protocol::FcState;

struct Harness {
  fw::FlightController fc;
  fw::FcConfig cfg;
  fuzz::FrameReference<protocol::MotorFrameCodec> model;
  protocol::FrameParser<protocol::MotorFrameCodec> shadow;  // sees frames one by one
  std::vector<std::uint8_t> segment;
  std::uint64_t now = 1'000;
  std::uint64_t last_frame_us = 0;
  bool have_frame = false;
  unsigned consecutive_arm = 0;  // ARM + zero-throttle frames in a row, no link gap

  explicit Harness(const fw::FcConfig& c) : fc(c), cfg(fc.config()) {}

  void check_outputs() const {
    for (int i = 0; i < 2; ++i) {
      if (fc.output()[i] > 2047) __builtin_trap();
      if (fc.state() != FcState::kArmed && protocol::dshot_is_throttle(fc.output()[i])) __builtin_trap();
    }
  }

  void link_gap_check() {  // at a tick: a gap ends any arming sequence
    if (have_frame && now >= last_frame_us && now - last_frame_us > cfg.failsafe_timeout_us) consecutive_arm = 0;
  }

  void rx(std::span<const std::uint8_t> bytes) {
    for (const std::uint8_t b : bytes) {
      segment.push_back(b);
      const FcState before = fc.state();
      const std::uint32_t arms_before = fc.counters().arms;
      const std::uint8_t one[1] = {b};
      fc.on_rx_bytes(std::span<const std::uint8_t>(one, 1), now);
      if (shadow.push(b) == protocol::ParseResult::kFrame) {
        const protocol::MotorFrame& f = shadow.frame();
        const bool gap = have_frame && now >= last_frame_us && now - last_frame_us > cfg.failsafe_timeout_us;
        if (gap) consecutive_arm = 0;
        const bool arm_request = f.arm && protocol::is_zero_throttle(f);
        consecutive_arm = arm_request ? consecutive_arm + 1 : 0;
        have_frame = true;
        last_frame_us = now;
        if (before != FcState::kArmed || gap) {  // applied while not ARMED (a gap failsafes first)
          const bool armed = fc.state() == FcState::kArmed;
          if (armed != (arm_request && consecutive_arm >= cfg.arm_frames)) __builtin_trap();
          if (fc.counters().arms != arms_before + (armed ? 1U : 0U)) __builtin_trap();
          if (armed) consecutive_arm = 0;
        } else {
          // ARMED and the link fresh: a frame without ARM disarms, one with ARM keeps it.
          if (fc.state() != (f.arm ? FcState::kArmed : FcState::kDisarmed)) __builtin_trap();
        }
        if (fc.last_valid_us() != now) __builtin_trap();
      } else if (fc.state() != before || fc.counters().arms != arms_before) {
        __builtin_trap();  // only an applied frame changes the arming state
      }
      check_outputs();
    }
  }

  void overrun(std::uint32_t n) {
    fc.note_overrun(n);
    shadow.drop_partial();
    model.segment(segment, true);
    segment.clear();
  }

  void tick(std::uint64_t dt) {
    now += dt;
    link_gap_check();
    (void)fc.tick(now);
    if (fc.state() == FcState::kArmed && now - fc.last_valid_us() > cfg.failsafe_timeout_us) __builtin_trap();
    check_outputs();
  }

  void telemetry_round_trip() const {
    const protocol::TelemetryFrame t = fc.make_telemetry(now);
    const auto bytes = protocol::encode_telemetry_frame(t);
    protocol::FrameParser<protocol::TelemetryFrameCodec> p;
    if (p.feed(std::span<const std::uint8_t>(bytes.data(), bytes.size()), [](const auto&) {}) != 1) __builtin_trap();
    if (!(p.frame() == t)) __builtin_trap();
    if (t.counters.frames_ok != static_cast<std::uint16_t>(fc.parser_counters().frames_ok)) __builtin_trap();
  }

  void finish() {
    model.segment(segment, false);
    if (!fuzz::same_counters(fc.parser_counters(), model.counters)) __builtin_trap();
    if (fc.counters().frames_applied != model.frames.size()) __builtin_trap();
    telemetry_round_trip();
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  fw::FcConfig c;
  c.arm_frames = static_cast<std::uint16_t>(data[0] % 16);  // 0 is raised to 1 by the FC
  c.failsafe_timeout_us = 1'000U + 500U * data[1];
  c.output_period_us = data[2];
  c.max_step_per_output = static_cast<std::uint16_t>(data[3] * 4U);
  Harness h(c);
  std::size_t i = 4;
  const auto rest = [&] { return size - i; };
  while (i < size) {
    const std::uint8_t op = data[i++];
    const unsigned arg = op >> 2U;
    switch (op & 3U) {
      case 0: {
        const std::size_t n = std::min<std::size_t>(1 + arg, rest());
        h.rx(std::span<const std::uint8_t>(data + i, n));
        i += n;
        break;
      }
      case 1: {
        if (rest() < 2) {
          i = size;
          break;
        }
        const std::uint64_t dt = (static_cast<std::uint64_t>(data[i]) | (static_cast<std::uint64_t>(data[i + 1]) << 8U))
                                 << (arg & 15U);
        i += 2;
        h.tick(dt);
        break;
      }
      case 2:
        h.overrun(1 + arg);
        h.telemetry_round_trip();
        break;
      case 3: {
        if (rest() < 6) {
          i = size;
          break;
        }
        std::uint8_t f[protocol::MotorFrameCodec::kSize] = {};
        for (std::size_t k = 0; k < 6; ++k) f[2 + k] = data[i + k];
        i += 6;
        protocol::wire::seal(f, sizeof f, protocol::MotorFrameCodec::kSync1);
        h.rx(std::span<const std::uint8_t>(f, sizeof f));
        break;
      }
    }
  }
  h.finish();
  return 0;
}
