// horizon/runtime/encoder_guard.hpp — what the daemon does with missed encoder reads.
//
// Every tick's reading goes through the guard. A valid reading is used as it
// is. An invalid one (failed ioctl, rejected word, node gone: EncoderReading
// says valid = false) is never used; the last valid reading is held instead,
// for at most encoder.max_missed_reads reads in a row. One more and the encoder
// is *lost*: the guard hands out an invalid reading, and when the encoder
// drives the controller (control.feedback = "encoder") the daemon sends only
// disarmed frames. The first valid reading after that ends the loss; the
// daemon then waits daemon.arm_delay_s before arming again. Each loss and
// return is logged once. Before the first valid reading the encoder counts as
// lost (silently). Allocation-free; reactor thread only.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>

#include "horizon/runtime/devices.hpp"

namespace spdlog {
class logger;
}

namespace horizon::runtime {

/// Trace payload of an `encoder_read` span whose reading was invalid (valid ones carry body − disk [nrad]).
inline constexpr std::int64_t kEncoderInvalidPayload = std::numeric_limits<std::int64_t>::min();

class EncoderGuard {
 public:
  /// drives_control: the controller's feedback is the encoder (a loss disarms).
  EncoderGuard(int max_missed_reads, bool drives_control);
  ~EncoderGuard();

  /// The reading to use after this read (see above).
  const EncoderReading& update(const EncoderReading& read, std::int64_t now_ns) noexcept;

  [[nodiscard]] bool lost() const noexcept { return lost_; }
  /// The controller's feedback is the encoder.
  [[nodiscard]] bool drives_control() const noexcept { return drives_control_; }
  /// True when a loss blocks arming (encoder feedback and lost).
  [[nodiscard]] bool blocks_arming() const noexcept { return drives_control_ && lost_; }
  /// True right after the update that ended a loss (not for the very first valid reading).
  [[nodiscard]] bool regained() const noexcept { return regained_; }
  [[nodiscard]] std::uint64_t losses() const noexcept { return losses_; }
  [[nodiscard]] std::uint64_t missed() const noexcept { return missed_total_; }
  [[nodiscard]] std::uint64_t held() const noexcept { return held_total_; }

 private:
  int max_missed_;
  bool drives_control_;
  std::shared_ptr<spdlog::logger> log_;
  EncoderReading use_;
  EncoderReading invalid_;
  bool lost_ = true;
  bool ever_valid_ = false;
  bool regained_ = false;
  std::uint32_t in_row_ = 0;
  std::int64_t lost_ns_ = 0;
  std::uint64_t losses_ = 0;
  std::uint64_t missed_total_ = 0;
  std::uint64_t held_total_ = 0;
};

}  // namespace horizon::runtime
