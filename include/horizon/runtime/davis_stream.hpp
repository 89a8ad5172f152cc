// horizon/runtime/davis_stream.hpp — the host side of a DAVIS transfer: decode, stamp, count, tap, shed.
//
// DavisStream turns each completed bulk transfer into an EventPacket: the raw bytes go to the
// tap (horizon record), protocol::DavisWireDecoder decodes them with its state kept across
// transfers, the packet is stamped with the host time the transfer landed and a unique,
// increasing id, the camera→host ClockMapping is fed, and the packet handler runs. When the
// host falls behind, stale transfers are shed unread (ShedConfig, docs/daemon.md "Overload"):
// protocol::scan_wire_state() keeps the decoder exact without decoding. No USB, no reactor:
// DavisCamera feeds it libusb completions, ReplayCamera recorded transfers. Allocation-free
// and exception-free per transfer; one thread.
#pragma once

#include <climits>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <utility>
#include <vector>

#include "horizon/protocol/davis_wire.hpp"
#include "horizon/runtime/clock_mapping.hpp"
#include "horizon/runtime/davis_protocol.hpp"
#include "horizon/runtime/devices.hpp"
#include "horizon/runtime/trace.hpp"

namespace horizon::runtime {

/// What DavisStream shed (cumulative; also in CameraCounters).
struct ShedCounters {
  std::uint64_t transfers = 0;
  std::uint64_t bytes = 0;
  std::uint64_t events_estimate = 0;  ///< bytes × decoded events/byte so far (bytes / 4 before any decode)
};

/// The transfer-completion logic: decode, stamp, count, tap, map clocks, shed. No libusb.
/// Shared by DavisCamera (libusb completions) and ReplayCamera (recorded transfers).
class DavisStream {
 public:
  enum class Verdict : std::uint8_t { kResubmit, kRetire, kLost };
  /// on_transfer()'s due_ns when the caller does not know when the data was due.
  static constexpr std::int64_t kDueUnknown = INT64_MIN;

  /// max_transfer_bytes sizes the event buffer once (bytes/2 + 1 events: one word per event at most).
  DavisStream(TraceRing& trace, std::size_t max_transfer_bytes);

  /// A new connection: fresh decoder state for a width × height array in `format` (counters and
  /// packet ids continue). A DVXplorer word carries up to 8 events: the event buffer grows for it
  /// here (start-up, allocates).
  void reset(std::uint16_t width, std::uint16_t height, protocol::WireFormat format = protocol::WireFormat::kDavis);
  /// Forgets the decoder's stream state only (a replay pass restarting the device clock).
  void restart_decoder() noexcept { decoder_.reset_state(); }
  /// Grows the event buffer for transfers of up to `max_transfer_bytes` (allocates; not on the hot path).
  void reserve(std::size_t max_transfer_bytes);
  void set_packet_handler(CameraSource::PacketHandler h) { on_packet_ = std::move(h); }
  void set_raw_tap(CameraSource::RawHandler tap) { tap_ = std::move(tap); }
  /// The IMU samples of a decoded transfer (camera time, with the time offset; DVXplorer axes
  /// already turned to the camera's), after its event packets. Without a handler the decoder
  /// only counts them (wire().imu_samples). Shed transfers hand none on.
  using ImuHandler = std::function<void(std::span<const protocol::WireImuSample>, std::int64_t arrival_ns)>;
  void set_imu_handler(ImuHandler h) { on_imu_ = std::move(h); }
  /// Added to every decoded event's time before it is handed on (replay: loop passes, file time base).
  void set_time_offset_us(std::int64_t add_us) noexcept { offset_us_ = add_us; }
  [[nodiscard]] std::int64_t time_offset_us() const noexcept { return offset_us_; }
  void set_shedding(const ShedConfig& c) noexcept { shed_config_ = c; }
  [[nodiscard]] const ShedConfig& shedding() const noexcept { return shed_config_; }

  /// One completed transfer: `bytes` landed at host time arrival_ns. Completed / timed-out
  /// transfers are decoded and should be resubmitted; cancelled ones are decoded and retired;
  /// stall / no-device / overflow / error mean the stream is lost (data still decoded).
  /// due_ns: host time the transfer's newest data was due (replay: its scheduled time). Stale
  /// when arrival_ns − due_ns > stale_ns. With kDueUnknown (live camera) due is the transfer's
  /// newest timestamp through mapping() (the on-time arrival), found by a scan only while the
  /// last decoded transfer showed the stream lagging by more than stale_ns (behind()).
  /// newer_waiting: a newer transfer is already due (replay knows; live: assumed while behind).
  /// A stale transfer is shed unless the last decoded one landed ≥ min_decode_period_ns before
  /// it (nothing newer waiting) or ≥ max_gap_ns before it (newer waiting). Allocation-free;
  /// the packet handler runs inside.
  Verdict on_transfer(DavisTransferStatus status, std::span<const std::byte> bytes, std::int64_t arrival_ns,
                      std::int64_t due_ns = kDueUnknown, bool newer_waiting = true) noexcept;

  [[nodiscard]] const CameraCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const ShedCounters& shed() const noexcept { return shed_; }
  [[nodiscard]] const protocol::WireCounters& wire() const noexcept { return decoder_.counters(); }
  [[nodiscard]] const ClockMapping& mapping() const noexcept { return mapping_; }
  [[nodiscard]] std::uint64_t transfers() const noexcept { return transfers_; }
  [[nodiscard]] std::uint64_t empty_transfers() const noexcept { return empty_transfers_; }
  [[nodiscard]] std::uint64_t failed_transfers() const noexcept { return failed_transfers_; }
  [[nodiscard]] std::uint64_t next_packet_id() const noexcept { return next_id_; }
  /// Camera time [µs] of the newest timestamp seen by the decoder (without the offset; shed transfers included).
  [[nodiscard]] std::int64_t decoder_time_us() const noexcept { return decoder_.current_time_us(); }
  /// True while the last decoded transfer of a live stream showed it lagging by more than stale_ns.
  [[nodiscard]] bool behind() const noexcept { return behind_; }

 private:
  [[nodiscard]] bool stale(std::span<const std::byte> bytes, std::int64_t arrival_ns, std::int64_t due_ns,
                           bool newer_waiting) const noexcept;
  protocol::DecodeResult decode_some(std::span<const std::byte>& rest) noexcept;
  void decode(std::span<const std::byte> bytes, std::int64_t arrival_ns, std::uint64_t id) noexcept;
  void skip(std::span<const std::byte> bytes, std::uint64_t id) noexcept;
  void hand_imu(const protocol::DecodeResult& r, std::int64_t arrival_ns) const noexcept;
  void count_shed(std::size_t bytes) noexcept;

  TraceRing& trace_;
  protocol::DavisWireDecoder decoder_{240, 180};
  std::vector<events::Event> decoded_;
  std::vector<protocol::WireImuSample> imu_;  // one sample takes 17 words: bytes / 34 + 1 per transfer
  std::size_t max_transfer_bytes_ = 0;
  CameraSource::PacketHandler on_packet_;
  CameraSource::RawHandler tap_;
  ImuHandler on_imu_;
  ClockMapping mapping_;
  CameraCounters counters_;
  ShedCounters shed_;
  ShedConfig shed_config_;
  std::int64_t offset_us_ = 0;
  std::int64_t last_decode_arrival_ns_ = INT64_MIN / 2;
  std::uint64_t earlier_violations_ = 0;  // violations of decoders of earlier connections
  std::uint64_t next_id_ = 1;
  std::uint64_t transfers_ = 0;
  std::uint64_t empty_transfers_ = 0;
  std::uint64_t failed_transfers_ = 0;
  bool behind_ = false;
};

}  // namespace horizon::runtime
