// horizon/runtime/devices.hpp — the daemon's device interfaces: camera, motors, encoders.
//
// Each has hardware, simulated and (camera) replay implementations chosen by
// the config; the daemon only sees these interfaces. All callbacks run on the
// reactor thread. A CameraSource stamps each packet with its host arrival time
// (CLOCK_MONOTONIC ns, taken when the transfer landed) and a unique,
// increasing packet id that tracing follows to the motor command.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "horizon/events/event_packet.hpp"
#include "horizon/events/sensor_geometry.hpp"
#include "horizon/protocol/motor_command.hpp"

namespace horizon::runtime {

struct CameraCounters {
  std::uint64_t packets = 0;
  std::uint64_t events = 0;
  std::uint64_t bytes = 0;
  std::uint64_t decode_violations = 0;  ///< wire-format violations (all kinds)
  std::uint64_t device_drops = 0;       ///< events the device reports dropped (DAVIS statistics)
  std::uint64_t disconnects = 0;
  std::uint64_t shed_transfers = 0;  ///< transfers not decoded because their data was stale (host overloaded)
  std::uint64_t shed_bytes = 0;
  std::uint64_t shed_events = 0;  ///< estimated events in them (bytes × decoded events/byte)
};

/// Load shedding (docs/daemon.md, "Overload"): a transfer whose newest data is already
/// older than `stale_ns` when its turn comes can never be voted (the estimator keeps only
/// events inside its window at the next tick), so it is not decoded: a cheap scan keeps the
/// decoder's stream state (time base, row, odd byte) exact, the transfer is counted
/// (transfers, bytes, events estimated from the decoded events/byte ratio) and traced
/// (Stage::kShed), the raw tap still sees it, and no packet is handed on. Never all of them:
/// a stale transfer is still decoded when nothing newer is waiting and none was decoded for
/// min_decode_period_ns (the newest data the host could get to), and in any case when none
/// was decoded for max_gap_ns (a backlog that never ends still feeds the estimator).
struct ShedConfig {
  bool enabled = true;
  std::int64_t stale_ns = 3'000'000;              ///< the estimator's window (estimator.window_us)
  std::int64_t min_decode_period_ns = 1'000'000;  ///< one tick
  std::int64_t max_gap_ns = 4'000'000;            ///< longest run without a decoded transfer
};

/// The device a camera source streams from, as a capture header states it (`horizon record`).
struct CameraDescription {
  std::string model;  ///< e.g. "DAVIS240C"
  std::string serial;
  std::uint16_t width = 0;
  std::uint16_t height = 0;
  std::vector<std::pair<std::string, std::string>> config;  ///< device configuration (key, value)
};

class CameraSource {
 public:
  using PacketHandler = std::function<void(const events::EventPacket&)>;
  /// connected = false: camera missing/unplugged (message says which and why).
  using StateHandler = std::function<void(bool connected, const std::string& message)>;
  /// Raw bytes of one transfer as the host received it (for `horizon record`).
  using RawHandler = std::function<void(events::HostTimeNs arrival_ns, std::span<const std::byte> bytes)>;

  virtual ~CameraSource() = default;
  /// Starts delivering packets; never throws for a missing device (reports it).
  virtual void start(PacketHandler on_packet, StateHandler on_state) = 0;
  virtual void stop() = 0;
  /// True when a finite source (replay) has delivered everything.
  [[nodiscard]] virtual bool finished() const noexcept { return false; }
  [[nodiscard]] virtual bool connected() const noexcept = 0;
  [[nodiscard]] virtual CameraCounters counters() const noexcept = 0;
  [[nodiscard]] virtual std::string_view kind() const noexcept = 0;
  /// Installs a tap for raw transfers; sources without wire bytes ignore it.
  virtual void set_raw_tap(RawHandler tap) { (void)tap; }
  /// Load shedding of stale transfers; sources that never fall behind (the simulated
  /// camera, stepped by the reactor itself) ignore it.
  virtual void set_shedding(const ShedConfig& config) noexcept { (void)config; }
  /// The physical device (as last opened); nullopt for sources that are not a device
  /// (simulation, replay).
  [[nodiscard]] virtual std::optional<CameraDescription> device_description() const { return std::nullopt; }
  /// A fault in the data the source reads (a recording cut short or corrupt), as the
  /// message of the newest one; nullopt when there was none (or the source reads no file).
  /// `horizon run` exits 2 (bad input data) after such a run.
  [[nodiscard]] virtual std::optional<std::string> input_fault() const { return std::nullopt; }
  /// The pixel array the packets come from, once known (a DAVIS: as its probe reported it; a
  /// replay: as the recording states it); nullopt when unknown. The daemon sizes the estimator
  /// with it when the camera connects.
  [[nodiscard]] virtual std::optional<events::SensorGeometry> geometry() const { return std::nullopt; }
};

struct SinkCounters {
  std::uint64_t commands = 0;
  std::uint64_t dropped = 0;  ///< older frames replaced, or sent while closed
  std::uint64_t writes_completed = 0;
  std::uint64_t disconnects = 0;
  std::uint64_t telemetry = 0;
};

class MotorSink {
 public:
  virtual ~MotorSink() = default;
  virtual void start() = 0;
  virtual void stop() = 0;
  /// Hands a command to the device without blocking. packet_id = newest event
  /// packet the command depends on (tracing).
  virtual void send(const protocol::MotorCommand& cmd, std::uint64_t packet_id) noexcept = 0;
  [[nodiscard]] virtual bool link_up() const noexcept = 0;
  [[nodiscard]] virtual SinkCounters counters() const noexcept = 0;
  [[nodiscard]] virtual std::string_view kind() const noexcept = 0;
};

struct EncoderReading {
  bool valid = false;     ///< false: read failed or check bits wrong (never use as truth)
  double body_rad = 0.0;  ///< body roll, zero removed, unwrapped
  double disk_rad = 0.0;  ///< disk roll (0 when no disk encoder)
};

struct EncoderCounters {
  std::uint64_t reads = 0;
  std::uint64_t invalid_reads = 0;   ///< reads that returned valid = false (any cause below)
  std::uint64_t failures = 0;        ///< ioctl errors (EIO, node vanished, ...) and reads while the node was closed
  std::uint64_t bad_check_bits = 0;  ///< K1/K0 mismatch (or a 12-bit word with its low bits set)
  std::uint64_t all_ones = 0;        ///< 0xFFFF words: MISO floating
  std::uint64_t all_zeros = 0;       ///< 0x0000 words: MISO held low
  std::uint64_t implausible = 0;     ///< valid words jumping faster than the part can turn
  std::uint64_t stuck = 0;           ///< words rejected as frozen (encoder.stuck_reads)
  std::uint64_t lost = 0;            ///< times a node was closed after it vanished or kept failing
  std::uint64_t reopened = 0;        ///< times it was reopened and reconfigured
};

class EncoderSource {
 public:
  virtual ~EncoderSource() = default;
  /// One synchronous read (≈ tens of µs on spidev); never throws.
  virtual EncoderReading read() noexcept = 0;
  [[nodiscard]] virtual EncoderCounters counters() const noexcept = 0;
  [[nodiscard]] virtual std::string_view kind() const noexcept = 0;
  /// Whether the motors are armed now (a frozen-word check only makes sense while they spin).
  virtual void set_motors_armed(bool armed) noexcept { (void)armed; }
};

}  // namespace horizon::runtime
