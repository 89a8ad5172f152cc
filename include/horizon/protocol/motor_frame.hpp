// horizon/protocol/motor_frame.hpp — the 10-byte motor-command frame (host → FC).
//
//   0 0xA5  1 0x5A  2 seq  3 flags (bit0 ARM, bit1 COMMAND, bits4..7 version)
//   4..5 m1 (u16 LE DShot value)  6..7 m2  8..9 CRC-16/CCITT-FALSE over 2..7 (LE)
// Throttle frames carry 0 (stop) or 48..2047; COMMAND frames carry DShot
// commands 0..47 and must not have ARM set. 9216 frames/s fit in 921600 baud 8N1.
// Reference: docs/protocol.md. Freestanding, header-only.
#pragma once

#include <cstddef>
#include <cstdint>

#include "horizon/protocol/dshot.hpp"
#include "horizon/protocol/frame_codec.hpp"
#include "horizon/protocol/motor_command.hpp"

namespace horizon::protocol {

inline constexpr std::uint8_t kMotorFlagArm = 0x01;      ///< motors may spin
inline constexpr std::uint8_t kMotorFlagCommand = 0x02;  ///< values are DShot commands 0..47

/// One decoded motor-command frame.
struct MotorFrame {
  std::uint8_t seq = 0;
  bool arm = false;
  bool command = false;             ///< values are DShot commands (disarmed only)
  std::uint16_t value[2] = {0, 0};  ///< DShot value per rotor (0 = left, 1 = right)

  friend constexpr bool operator==(const MotorFrame&, const MotorFrame&) = default;
};

/// Layout of MotorFrame on the wire; used by FrameParser<MotorFrameCodec>.
struct MotorFrameCodec {
  using Frame = MotorFrame;
  static constexpr std::uint8_t kSync1 = 0x5A;
  static constexpr std::size_t kSize = 10;

  /// Writes exactly kSize bytes to `out`. Does not validate (see check()).
  static constexpr void encode(const MotorFrame& f, std::uint8_t* out) noexcept {
    out[2] = f.seq;
    out[3] = static_cast<std::uint8_t>((kProtocolVersion << 4U) | (f.arm ? kMotorFlagArm : 0U) |
                                       (f.command ? kMotorFlagCommand : 0U));
    wire::put_u16(out + 4, f.value[0]);
    wire::put_u16(out + 6, f.value[1]);
    wire::seal(out, kSize, kSync1);
  }

  /// Decodes a CRC-checked frame into `f` and validates its fields.
  static constexpr FrameError decode(const std::uint8_t* in, MotorFrame& f) noexcept {
    const std::uint8_t flags = in[3];
    if (const FrameError e = wire::check_flags(flags); e != FrameError::kNone) {
      return e;
    }
    f.seq = in[2];
    f.arm = (flags & kMotorFlagArm) != 0;
    f.command = (flags & kMotorFlagCommand) != 0;
    f.value[0] = wire::get_u16(in + 4);
    f.value[1] = wire::get_u16(in + 6);
    if (f.arm && f.command) {
      return FrameError::kBadFlags;
    }
    for (const std::uint16_t v : f.value) {
      const bool ok = f.command ? dshot_is_command(v) : (v == kDshotStop || dshot_is_throttle(v));
      if (!ok) {
        return FrameError::kOutOfRange;
      }
    }
    return FrameError::kNone;
  }
};

using MotorFrameBytes = FrameBytes<MotorFrameCodec>;

/// Encodes `f` into a fresh byte array.
constexpr MotorFrameBytes encode_motor_frame(const MotorFrame& f) noexcept { return encode_frame<MotorFrameCodec>(f); }

/// Controller command → frame: duties map to 48 + round(t·1999) when armed,
/// 0 (stop) when disarmed (dshot_value_from_duty).
constexpr MotorFrame make_motor_frame(const MotorCommand& cmd, std::uint8_t seq) noexcept {
  MotorFrame f;
  f.seq = seq;
  f.arm = cmd.armed;
  f.value[0] = dshot_value_from_duty(cmd.duty[0], cmd.armed);
  f.value[1] = dshot_value_from_duty(cmd.duty[1], cmd.armed);
  return f;
}

/// True when both values mean "no thrust" (stop or minimum throttle); arming
/// requires frames like this.
constexpr bool is_zero_throttle(const MotorFrame& f) noexcept {
  return !f.command && (f.value[0] == kDshotStop || f.value[0] == kDshotMinThrottle) &&
         (f.value[1] == kDshotStop || f.value[1] == kDshotMinThrottle);
}

}  // namespace horizon::protocol
