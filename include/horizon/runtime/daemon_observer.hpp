// horizon/runtime/daemon_observer.hpp — what the daemon tells an observer (the live view).
//
// The daemon calls an observer on its reactor thread, always after the work it
// reports is done: on_packet() after the packet fed the estimator and (packet
// trigger) its command left, on_command() with the USB arrival → command latency
// the daemon measured, on_tick() at the end of the tick handler, after the
// tick's command was sent. An observer must return at once: no allocation, no
// lock, no system call, no exception (docs/view.md: it copies what it needs
// into preallocated memory and publishes to another thread without waiting).
// The pointers in DaemonTickInfo are valid during the call only.
#pragma once

#include <cstdint>
#include <string_view>

#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/events/event_packet.hpp"
#include "horizon/runtime/control_pipeline.hpp"
#include "horizon/runtime/devices.hpp"
#include "horizon/runtime/trace.hpp"

namespace horizon::runtime {

/// The daemon's state and counters at a tick (cumulative since the start).
struct DaemonStatus {
  bool armed = false;                 ///< the tick's command was armed
  bool camera_connected = false;      ///< false between a disconnect and the reconnect
  bool has_uart = false;              ///< the motors are driven over a UART
  bool uart_up = false;               ///< ... and its link is up
  bool stopping = false;              ///< a stop was requested (the motors are commanded to zero)
  CameraCounters camera;              ///< packets, events, drops, shed transfers, disconnects
  std::uint64_t ticks = 0;            ///< tick handlers run
  std::uint64_t missed_ticks = 0;     ///< timer expirations no handler ran for
  std::uint64_t estimator_drops = 0;  ///< events the estimator refused (outside the sensor, out of order)
  std::uint64_t sink_drops = 0;       ///< motor frames the UART sink dropped
  std::uint64_t commands = 0;         ///< commands sent
};

/// One tick as the daemon saw it.
struct DaemonTickInfo {
  std::int64_t wake_ns = 0;                               ///< host time of the tick's wake (CLOCK_MONOTONIC)
  std::int64_t start_ns = 0;                              ///< host time the daemon started
  const ControlOutput* output = nullptr;                  ///< the newest control output (estimate + command)
  const EncoderReading* encoder = nullptr;                ///< the newest valid encoder reading (valid = false: none)
  const estimate::HorizonEstimator* estimator = nullptr;  ///< its accumulator is read, never changed
  const TraceRing* trace = nullptr;                       ///< the spans recorded so far (reactor thread only)
  bool has_truth = false;                                 ///< simulated world: truth_rel_rad is the true relative roll
  double truth_rel_rad = 0.0;
  DaemonStatus status;
};

class DaemonObserver {
 public:
  virtual ~DaemonObserver() = default;
  /// After the packet's work (estimator, and in packet trigger its command).
  virtual void on_packet(const events::EventPacket& packet) noexcept = 0;
  /// A command carried a new packet: its USB arrival → command submitted latency [ns].
  virtual void on_command(std::int64_t usb_to_command_ns) noexcept = 0;
  /// At the end of the tick handler.
  virtual void on_tick(const DaemonTickInfo& tick) noexcept = 0;
};

}  // namespace horizon::runtime
