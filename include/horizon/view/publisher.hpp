// horizon/view/publisher.hpp — the reactor's side of the live view.
//
// Publisher copies what the view needs into a Channel on the reactor thread:
// every packet's events into the event ring, every tick into the tick ring,
// stage latencies into the latency table, and at most Channel::Config::rate_hz
// times a second a Snapshot (status, estimate, Hough counts) into the triple
// buffer. All of it is stores into memory allocated before the run: no
// allocation, no lock, no system call, no exception. DaemonFeed adapts the
// daemon's observer hook (runtime/daemon_observer.hpp) to it and turns the
// daemon's trace spans into stage latencies.
#pragma once

#include <cstdint>

#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/runtime/daemon_observer.hpp"
#include "horizon/view/channel.hpp"

namespace horizon::view {

/// The accumulator shape of an estimator (for Channel).
[[nodiscard]] HoughShape hough_shape(const estimate::HorizonEstimator& est);

class Publisher {
 public:
  explicit Publisher(Channel& channel) noexcept : ch_(channel) {}
  void on_packet(const events::EventPacket& packet) noexcept { ch_.events.push(packet); }
  void on_stage(runtime::Stage stage, std::int64_t duration_ns) noexcept {
    ch_.latency.add(static_cast<std::size_t>(stage), duration_ns);
  }
  void on_usb_to_command(std::int64_t ns) noexcept { ch_.latency.add(kUsbToCommandRow, ns); }
  /// Records the tick; publishes a snapshot when 1/rate_hz has passed since the last one.
  void on_tick(const TickInput& tick, const estimate::HorizonEstimator& est) noexcept;
  /// Stage latencies of the spans recorded since the last call (reactor thread).
  void scan_trace(const runtime::TraceRing& trace) noexcept;
  [[nodiscard]] std::uint64_t ticks_seen() const noexcept { return tick_index_; }

 private:
  Channel& ch_;
  std::uint64_t tick_index_ = 0;
  std::int64_t last_publish_ns_ = INT64_MIN;
  std::uint64_t trace_seen_ = 0;
};

/// The daemon's observer: feeds a Publisher.
class DaemonFeed final : public runtime::DaemonObserver {
 public:
  explicit DaemonFeed(Channel& channel) noexcept : pub_(channel) {}
  void on_packet(const events::EventPacket& packet) noexcept override { pub_.on_packet(packet); }
  void on_command(std::int64_t usb_to_command_ns) noexcept override { pub_.on_usb_to_command(usb_to_command_ns); }
  void on_tick(const runtime::DaemonTickInfo& tick) noexcept override;

 private:
  Publisher pub_;
};

}  // namespace horizon::view
