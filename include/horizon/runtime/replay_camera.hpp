// horizon/runtime/replay_camera.hpp — a recording played back as a live camera, in real time.
//
// ReplayCamera is the CameraSource for camera.kind = "replay". Horizon
// captures (raw USB transfers + host arrival times) are delivered transfer by
// transfer at their original arrival offsets (divided by camera.replay.speed);
// every other format io::open_reader() reads is cut into packets of
// camera.replay.batch_us camera time, each turned into DAVIS wire bytes ahead
// of time (the device side, untraced, as SimCamera does) and delivered when
// its window closes. Delivery runs on the reactor from a one-shot absolute
// CLOCK_MONOTONIC timerfd (no sleeps); on delivery the bytes are decoded with
// a DavisStream, exactly as the real camera's transfers are (raw tap, decode
// span, counters, packet ids, load shedding): the packet is stamped with the
// actual delivery time as host arrival and a new id, and handed on. At most a
// few transfers are delivered (and read) per reactor wake; a transfer whose
// scheduled time is older than the estimator's window when its turn comes is
// shed unread and counted (ShedConfig), so an overloaded host falls behind by
// at most that window and still stops, ticks and writes on time. Read-ahead is bounded (a few dozen transfers / a few
// MiB), so memory is constant for any file length. A capture's next chunk is loaded ahead in steps of ~64 KiB of work,
// one per posted handler (io::CaptureReader::prefetch), so no handler reads, checks and decompresses a whole chunk (1–2
// ms); with loop the reader is rewound per pass. loop = true replays forever with camera time kept increasing across
// passes; otherwise finished() turns true after the last packet (the Daemon then stops). A bad or empty file is a
// ConfigError naming camera.replay.file, the file and the byte offset; a fault
// later in the file ends the pass after everything before it was delivered.
// Reactor thread only.
#pragma once

#include <boost/asio/io_context.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "horizon/runtime/config.hpp"
#include "horizon/runtime/devices.hpp"
#include "horizon/runtime/trace.hpp"

namespace horizon::runtime {

class DavisStream;

struct ReplayStats {
  std::uint64_t passes_started = 0;  ///< passes over the file begun (1 without loop)
  std::uint64_t transfers = 0;       ///< transfers delivered (including those decoding to no event)
  std::uint64_t late = 0;            ///< delivered > 1 ms after their scheduled time
  std::int64_t max_late_ns = 0;      ///< worst delivery time − scheduled time
  std::uint64_t read_errors = 0;     ///< faults met while reading (each ends a pass)
  std::string last_error;            ///< message of the newest fault (file, offset, expected)
};

class ReplayCamera final : public CameraSource {
 public:
  /// Opens config.file and reads ahead. Throws ConfigError (key
  /// "camera.replay.file") if it cannot be opened, is malformed before its
  /// first packet, or holds no events.
  ReplayCamera(boost::asio::io_context& io, const ReplaySection& config, TraceRing& trace);
  ~ReplayCamera() override;
  ReplayCamera(const ReplayCamera&) = delete;
  ReplayCamera& operator=(const ReplayCamera&) = delete;

  /// Schedule origin = now; the first packet follows its offset in the file.
  void start(PacketHandler on_packet, StateHandler on_state) override;
  void stop() override;
  [[nodiscard]] bool finished() const noexcept override;
  [[nodiscard]] bool connected() const noexcept override;
  [[nodiscard]] CameraCounters counters() const noexcept override;
  [[nodiscard]] std::string_view kind() const noexcept override { return "replay"; }
  void set_raw_tap(RawHandler tap) override;
  /// Load shedding of transfers delivered later than their schedule + stale_ns (on by default, 3 ms).
  void set_shedding(const ShedConfig& c) noexcept override;
  /// The recording's size when it states one (capture header, AEDAT/HDF5/... geometry).
  [[nodiscard]] std::optional<events::SensorGeometry> geometry() const override;
  /// The host-side stream (decode, counters, shed counts).
  [[nodiscard]] const DavisStream& stream() const noexcept;

  [[nodiscard]] const ReplayStats& stats() const noexcept;
  /// stats().last_error once a read fault ended a pass.
  [[nodiscard]] std::optional<std::string> input_fault() const override;
  /// True when the file is a horizon capture (original USB transfers and arrival times).
  [[nodiscard]] bool from_capture() const noexcept;
  /// Scheduled host time [CLOCK_MONOTONIC ns] of the packet being delivered
  /// (valid inside the packet handler; its arrival_ns is ≥ this).
  [[nodiscard]] std::int64_t current_scheduled_ns() const noexcept;
  /// Host time [ns] that file offset 0 maps to (set by start()).
  [[nodiscard]] std::int64_t origin_ns() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace horizon::runtime
