// horizon/protocol/frame_codec.hpp — shared layout rules of the UART frames.
//
// Every frame is: sync 0xA5, a type byte (0x5A motor command host → FC, 0x5B
// telemetry FC → host), a fixed-size little-endian body, then CRC-16/CCITT-FALSE
// over the body (bytes 2 .. size−3), stored little-endian. A Codec type (see
// motor_frame.hpp, telemetry_frame.hpp) supplies kSync1, kSize, Frame,
// encode() and a field check; FrameParser<Codec> does the rest.
// Reference: docs/protocol.md. Freestanding, header-only.
#pragma once

#include <cstddef>
#include <cstdint>

#include "horizon/protocol/crc.hpp"

namespace horizon::protocol {

inline constexpr std::uint8_t kFrameSync0 = 0xA5;
inline constexpr std::uint8_t kProtocolVersion = 1;  ///< carried in bits 4..7 of the flags byte

/// Why a frame whose CRC matched was still refused.
enum class FrameError : std::uint8_t {
  kNone = 0,
  kBadVersion,  ///< flags bits 4..7 are not kProtocolVersion
  kBadFlags,    ///< reserved flag bits set, or a contradictory combination
  kOutOfRange,  ///< a field outside its allowed values (e.g. DShot 1..47 as throttle)
};

namespace wire {

constexpr void put_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v & 0xFFU);
  p[1] = static_cast<std::uint8_t>(v >> 8U);
}
constexpr void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  put_u16(p, static_cast<std::uint16_t>(v & 0xFFFFU));
  put_u16(p + 2, static_cast<std::uint16_t>(v >> 16U));
}
constexpr std::uint16_t get_u16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (static_cast<std::uint16_t>(p[1]) << 8U));
}
constexpr std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(get_u16(p)) | (static_cast<std::uint32_t>(get_u16(p + 2)) << 16U);
}

/// Writes sync bytes and the trailing CRC around a body already in `frame`.
constexpr void seal(std::uint8_t* frame, std::size_t size, std::uint8_t sync1) noexcept {
  frame[0] = kFrameSync0;
  frame[1] = sync1;
  put_u16(frame + size - 2, crc16_ccitt(frame + 2, size - 4));
}

/// True when the trailing CRC matches the body.
constexpr bool crc_ok(const std::uint8_t* frame, std::size_t size) noexcept {
  return crc16_ccitt(frame + 2, size - 4) == get_u16(frame + size - 2);
}

/// What every frame's flags byte must hold: kProtocolVersion in bits 4..7, bits 2..3 clear.
constexpr FrameError check_flags(std::uint8_t flags) noexcept {
  if ((flags >> 4U) != kProtocolVersion) {
    return FrameError::kBadVersion;
  }
  if ((flags & 0x0CU) != 0) {
    return FrameError::kBadFlags;
  }
  return FrameError::kNone;
}

}  // namespace wire

/// Encoded bytes of one frame of a Codec.
template <class Codec>
struct FrameBytes {
  std::uint8_t bytes[Codec::kSize] = {};
  static constexpr std::size_t size() noexcept { return Codec::kSize; }
  const std::uint8_t* data() const noexcept { return bytes; }
};

/// Encodes `f` into a fresh byte array.
template <class Codec>
constexpr FrameBytes<Codec> encode_frame(const typename Codec::Frame& f) noexcept {
  FrameBytes<Codec> b;
  Codec::encode(f, b.bytes);
  return b;
}
}  // namespace horizon::protocol
