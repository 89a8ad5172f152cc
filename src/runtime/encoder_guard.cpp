// src/runtime/encoder_guard.cpp — hold, then lose, then regain the encoder reading.
#include "horizon/runtime/encoder_guard.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace horizon::runtime {

EncoderGuard::EncoderGuard(int max_missed_reads, bool drives_control)
    : max_missed_(max_missed_reads < 0 ? 0 : max_missed_reads), drives_control_(drives_control) {
  log_ = spdlog::get("encoder");
  if (!log_) log_ = spdlog::stderr_color_mt("encoder");
}

EncoderGuard::~EncoderGuard() = default;

const EncoderReading& EncoderGuard::update(const EncoderReading& read, std::int64_t now_ns) noexcept {
  regained_ = false;
  if (read.valid) {
    if (lost_ && ever_valid_) {
      regained_ = true;
      log_->info("encoder: valid again after {:.3f} s ({} reads missed){}",
                 static_cast<double>(now_ns - lost_ns_) * 1e-9, in_row_,
                 drives_control_ ? "; arming again after daemon.arm_delay_s" : "");
    }
    lost_ = false;
    ever_valid_ = true;
    in_row_ = 0;
    use_ = read;
    return use_;
  }
  ++missed_total_;
  ++in_row_;
  if (lost_) return invalid_;
  if (in_row_ <= static_cast<std::uint32_t>(max_missed_)) {
    ++held_total_;
    return use_;  // the last valid reading, held
  }
  lost_ = true;
  ++losses_;
  lost_ns_ = now_ns;
  log_->warn("encoder: {} invalid reads in a row (encoder.max_missed_reads = {}): reading lost{}", in_row_, max_missed_,
             drives_control_ ? "; the encoder-driven controller sends disarmed frames until it is back"
                             : "; no ground truth until it is back");
  return invalid_;
}

}  // namespace horizon::runtime
