// horizon/protocol/telemetry_frame.hpp — the 34-byte telemetry frame (FC → host).
//
//   0 0xA5  1 0x5B  2 last seq applied  3 flags (bits0..1 FcState, bits4..7 version)
//   4..7 DShot values sent (2 × u16)  8..11 FC time [µs] (u32, wraps)
//   12..15 latency of the last failsafe [µs] (last valid frame → failsafe entry)
//   16..31 counters, u16 each, wrapping: frames_ok, bad_crc, resyncs, overruns,
//          range_errors, field_errors, seq_gaps, failsafes
//   32..33 CRC-16/CCITT-FALSE over 2..31 (LE)
// Reference: docs/protocol.md. Freestanding, header-only.
#pragma once

#include <cstddef>
#include <cstdint>

#include "horizon/protocol/frame_codec.hpp"

namespace horizon::protocol {

/// Flight-controller arming state as reported in telemetry.
enum class FcState : std::uint8_t {
  kDisarmed = 0,  ///< motors stopped; commands allowed
  kArmed = 1,     ///< motor values follow the frames
  kFailsafe = 2,  ///< link lost while armed: DShot 0, latched until re-armed
};

/// Counters carried in telemetry; each wraps modulo 2^16 (diff them on the host).
struct TelemetryCounters {
  std::uint16_t frames_ok = 0;     ///< frames accepted
  std::uint16_t bad_crc = 0;       ///< frames with a CRC mismatch
  std::uint16_t resyncs = 0;       ///< times the parser lost sync and hunted again
  std::uint16_t overruns = 0;      ///< UART/DMA bytes lost before the parser saw them
  std::uint16_t range_errors = 0;  ///< CRC-valid frames with out-of-range values
  std::uint16_t field_errors = 0;  ///< CRC-valid frames with bad version/flags or refused by the FC
  std::uint16_t seq_gaps = 0;      ///< accepted frames whose seq was not last + 1
  std::uint16_t failsafes = 0;     ///< failsafe entries since boot

  friend constexpr bool operator==(const TelemetryCounters&, const TelemetryCounters&) = default;
};

/// One decoded telemetry frame.
struct TelemetryFrame {
  std::uint8_t last_seq = 0;
  FcState state = FcState::kDisarmed;
  std::uint16_t dshot[2] = {0, 0};        ///< DShot values being sent
  std::uint32_t time_us = 0;              ///< FC clock
  std::uint32_t failsafe_latency_us = 0;  ///< last failsafe: last valid frame → entry
  TelemetryCounters counters;

  friend constexpr bool operator==(const TelemetryFrame&, const TelemetryFrame&) = default;
};

/// Layout of TelemetryFrame on the wire; used by FrameParser<TelemetryFrameCodec>.
struct TelemetryFrameCodec {
  using Frame = TelemetryFrame;
  static constexpr std::uint8_t kSync1 = 0x5B;
  static constexpr std::size_t kSize = 34;

  /// Writes exactly kSize bytes to `out`.
  static constexpr void encode(const TelemetryFrame& f, std::uint8_t* out) noexcept {
    out[2] = f.last_seq;
    out[3] = static_cast<std::uint8_t>((kProtocolVersion << 4U) | (static_cast<std::uint8_t>(f.state) & 0x03U));
    wire::put_u16(out + 4, f.dshot[0]);
    wire::put_u16(out + 6, f.dshot[1]);
    wire::put_u32(out + 8, f.time_us);
    wire::put_u32(out + 12, f.failsafe_latency_us);
    const TelemetryCounters& c = f.counters;
    const std::uint16_t cs[8] = {c.frames_ok,    c.bad_crc,      c.resyncs,  c.overruns,
                                 c.range_errors, c.field_errors, c.seq_gaps, c.failsafes};
    for (std::size_t i = 0; i < 8; ++i) {
      wire::put_u16(out + 16 + 2 * i, cs[i]);
    }
    wire::seal(out, kSize, kSync1);
  }

  /// Decodes a CRC-checked frame into `f` and validates its fields.
  static constexpr FrameError decode(const std::uint8_t* in, TelemetryFrame& f) noexcept {
    const std::uint8_t flags = in[3];
    if (const FrameError e = wire::check_flags(flags); e != FrameError::kNone) {
      return e;
    }
    if ((flags & 0x03U) == 3U) {  // state 3 is not defined
      return FrameError::kBadFlags;
    }
    f.last_seq = in[2];
    f.state = static_cast<FcState>(flags & 0x03U);
    f.dshot[0] = wire::get_u16(in + 4);
    f.dshot[1] = wire::get_u16(in + 6);
    f.time_us = wire::get_u32(in + 8);
    f.failsafe_latency_us = wire::get_u32(in + 12);
    std::uint16_t cs[8] = {};
    for (std::size_t i = 0; i < 8; ++i) {
      cs[i] = wire::get_u16(in + 16 + 2 * i);
    }
    f.counters = TelemetryCounters{cs[0], cs[1], cs[2], cs[3], cs[4], cs[5], cs[6], cs[7]};
    if (f.dshot[0] > 2047 || f.dshot[1] > 2047) {
      return FrameError::kOutOfRange;
    }
    return FrameError::kNone;
  }
};

using TelemetryFrameBytes = FrameBytes<TelemetryFrameCodec>;

/// Encodes `f` into a fresh byte array.
constexpr TelemetryFrameBytes encode_telemetry_frame(const TelemetryFrame& f) noexcept {
  return encode_frame<TelemetryFrameCodec>(f);
}

}  // namespace horizon::protocol
