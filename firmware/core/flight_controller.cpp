// Flight-controller state machine; see flight_controller.hpp for the contract.
#include "horizon/fw/flight_controller.hpp"

namespace horizon::fw {

namespace {
constexpr std::uint16_t kStop[2] = {protocol::kDshotStop, protocol::kDshotStop};

std::uint16_t slew(std::uint16_t from, std::uint16_t to, std::uint16_t max_step) noexcept {
  // Slew only between throttle values; stop and commands apply at once (a
  // stop must never be delayed).
  if (max_step == 0 || !protocol::dshot_is_throttle(from) || !protocol::dshot_is_throttle(to)) {
    return to;
  }
  if (to > from && to - from > max_step) {
    return static_cast<std::uint16_t>(from + max_step);
  }
  if (from > to && from - to > max_step) {
    return static_cast<std::uint16_t>(from - max_step);
  }
  return to;
}

std::uint16_t wrap16(std::uint32_t v) noexcept { return static_cast<std::uint16_t>(v & 0xFFFFU); }
}  // namespace

FlightController::FlightController(const FcConfig& config) noexcept : config_(config) {
  if (config_.arm_frames == 0) {
    config_.arm_frames = 1;
  }
}

void FlightController::on_rx_bytes(std::span<const std::uint8_t> bytes, std::uint64_t now_us) noexcept {
  parser_.feed(bytes, [&](const protocol::MotorFrame& f) { on_frame(f, now_us); });
}

void FlightController::note_overrun(std::uint32_t lost_events) noexcept {
  counters_.overruns += lost_events;
  parser_.drop_partial();
}

void FlightController::check_link(std::uint64_t now_us) noexcept {
  if (!have_frame_ || now_us < last_valid_us_) {
    return;
  }
  const std::uint64_t silent_us = now_us - last_valid_us_;
  if (silent_us <= config_.failsafe_timeout_us) {
    return;
  }
  if (state_ == FcState::kArmed) {
    enter_failsafe(now_us);
  }
  arm_count_ = 0;  // an arming sequence must not span a link gap
}

void FlightController::enter_failsafe(std::uint64_t now_us) noexcept {
  state_ = FcState::kFailsafe;
  const std::uint64_t latency = now_us - last_valid_us_;
  failsafe_latency_us_ = latency > 0xFFFFFFFFULL ? 0xFFFFFFFFU : static_cast<std::uint32_t>(latency);
  ++counters_.failsafes;
  target_[0] = target_[1] = protocol::kDshotStop;
  set_outputs(kStop);
}

void FlightController::set_outputs(const std::uint16_t target[2]) noexcept {
  for (int i = 0; i < 2; ++i) {
    out_[i] = slew(out_[i], target[i], config_.max_step_per_output);
  }
}

void FlightController::on_frame(const protocol::MotorFrame& f, std::uint64_t now_us) noexcept {
  check_link(now_us);  // a late frame must not hide the gap before it
  if (have_frame_ && f.seq != static_cast<std::uint8_t>(last_seq_ + 1U)) {
    ++counters_.seq_gaps;
  }
  have_frame_ = true;
  last_seq_ = f.seq;
  last_valid_us_ = now_us;
  ++counters_.frames_applied;

  const bool arm_request = f.arm && protocol::is_zero_throttle(f);
  switch (state_) {
    case FcState::kArmed:
      if (!f.arm) {
        state_ = FcState::kDisarmed;
        arm_count_ = 0;
        target_[0] = target_[1] = protocol::kDshotStop;
      } else {
        target_[0] = f.value[0];
        target_[1] = f.value[1];
      }
      break;
    case FcState::kDisarmed:
    case FcState::kFailsafe:
      if (f.command && state_ == FcState::kDisarmed) {
        target_[0] = f.value[0];  // beeps etc.: only while disarmed
        target_[1] = f.value[1];
        arm_count_ = 0;
        break;
      }
      target_[0] = target_[1] = protocol::kDshotStop;
      arm_count_ = arm_request ? static_cast<std::uint16_t>(arm_count_ + 1U) : 0;
      if (arm_count_ >= config_.arm_frames) {
        state_ = FcState::kArmed;
        arm_count_ = 0;
        ++counters_.arms;
        target_[0] = f.value[0];
        target_[1] = f.value[1];
      }
      break;
  }
  if (f.command && state_ != FcState::kDisarmed) {
    ++counters_.refused_command_while_armed;
  }
  set_outputs(target_);
}

MotorOutput FlightController::tick(std::uint64_t now_us) noexcept {
  check_link(now_us);
  MotorOutput o;
  if (state_ != FcState::kArmed) {
    if (state_ == FcState::kFailsafe) {
      target_[0] = target_[1] = protocol::kDshotStop;
    }
  }
  set_outputs(target_);
  o.value[0] = out_[0];
  o.value[1] = out_[1];
  if (!have_output_ || now_us - last_output_us_ >= config_.output_period_us) {
    o.send = true;
    have_output_ = true;
    last_output_us_ = now_us;
  }
  return o;
}

protocol::TelemetryFrame FlightController::make_telemetry(std::uint64_t now_us) const noexcept {
  protocol::TelemetryFrame t;
  t.last_seq = last_seq_;
  t.state = state_;
  t.dshot[0] = out_[0];
  t.dshot[1] = out_[1];
  t.time_us = static_cast<std::uint32_t>(now_us & 0xFFFFFFFFULL);
  t.failsafe_latency_us = failsafe_latency_us_;
  const protocol::ParserCounters& p = parser_.counters();
  t.counters.frames_ok = wrap16(p.frames_ok);
  t.counters.bad_crc = wrap16(p.bad_crc);
  t.counters.resyncs = wrap16(p.resyncs);
  t.counters.overruns = wrap16(counters_.overruns);
  t.counters.range_errors = wrap16(p.out_of_range);
  t.counters.field_errors = wrap16(p.bad_version + p.bad_flags + counters_.refused_command_while_armed);
  t.counters.seq_gaps = wrap16(counters_.seq_gaps);
  t.counters.failsafes = wrap16(counters_.failsafes);
  return t;
}

}  // namespace horizon::fw
