// src/runtime/trace.cpp — trace ring storage and stage names.
#include "horizon/runtime/trace.hpp"

#include <bit>

namespace horizon::runtime {
namespace {
constexpr std::array<std::string_view, kStageCount> kStageNames = {
    "usb_complete", "decode",        "window_hough", "tick_wake",    "peak_kalman", "pd_alloc", "frame_encode",
    "uart_submit",  "uart_complete", "telemetry_rx", "encoder_read", "shed",        "command"};
constexpr std::array<std::string_view, kCounterCount> kCounterNames = {"event_rate", "queue_depth", "drops",
                                                                       "missed_ticks", "shed_events"};
}  // namespace

std::string_view stage_name(Stage s) noexcept {
  const auto i = static_cast<std::size_t>(s);
  return i < kStageCount ? kStageNames[i] : std::string_view{"unknown"};
}
std::string_view counter_name(Counter c) noexcept {
  const auto i = static_cast<std::size_t>(c);
  return i < kCounterCount ? kCounterNames[i] : std::string_view{"unknown"};
}
std::optional<Stage> stage_from_name(std::string_view name) noexcept {
  for (std::size_t i = 0; i < kStageCount; ++i)
    if (kStageNames[i] == name) return static_cast<Stage>(i);
  return std::nullopt;
}
std::optional<Counter> counter_from_name(std::string_view name) noexcept {
  for (std::size_t i = 0; i < kCounterCount; ++i)
    if (kCounterNames[i] == name) return static_cast<Counter>(i);
  return std::nullopt;
}

TraceRing::TraceRing(std::size_t capacity) {
  const std::size_t n = std::bit_ceil(capacity < 16 ? std::size_t{16} : capacity);
  spans_.assign(n, Span{});  // value-initialised: every page touched now, not on the hot path
  mask_ = n - 1;
}

void TraceRing::snapshot(std::vector<Span>& out) const {
  const std::uint64_t n = head_ < spans_.size() ? head_ : spans_.size();
  out.resize(n);
  const std::uint64_t first = head_ - n;
  for (std::uint64_t i = 0; i < n; ++i) out[i] = spans_[(first + i) & mask_];
}

}  // namespace horizon::runtime
