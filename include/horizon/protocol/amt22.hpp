// horizon/protocol/amt22.hpp — CUI AMT22 SPI encoder: response words, commands, timing.
//
// A 16-bit response (high byte first on the wire) carries two odd-parity check
// bits K1 (bit 15, over bits 13,11,..,1) and K0 (bit 14, over bits 12,10,..,0)
// and a 14-bit position (12-bit models: bits 13..2, bits 1..0 always 0). The
// turns word of multi-turn models uses the same check with a signed 14-bit
// count. Commands ride in the second MOSI byte of a two-byte read; the part's
// timing minima are below. The whole protocol is written out in
// docs/encoders.md. Pure, freestanding, header-only.
#pragma once

#include <cstdint>

#include "horizon/units.hpp"

namespace horizon::protocol {

/// Why a word was rejected (kOk when it was not). kAllOnes / kAllZeros are the
/// two words a dead bus gives (MISO floating high / held low); neither passes the check bits.
enum class Amt22Status : std::uint8_t { kOk, kBadCheckBits, kAllOnes, kAllZeros, kBadLowBits };

/// Second MOSI byte of a two-byte transfer (the first is always kAmt22Nop).
inline constexpr std::uint8_t kAmt22Nop = 0x00;        ///< plain position read
inline constexpr std::uint8_t kAmt22SetZero = 0x70;    ///< single-turn models: current position becomes 0, then reset
inline constexpr std::uint8_t kAmt22Reset = 0x60;      ///< restart the part
inline constexpr std::uint8_t kAmt22ReadTurns = 0xA0;  ///< multi-turn models: turns word follows in a second read

/// Timing the part needs (minima unless named max), in nanoseconds / hertz.
inline constexpr std::uint32_t kAmt22MaxClockHz = 2'000'000;   ///< SCK ≤ 2 MHz, SPI mode 0, 8-bit, MSB first
inline constexpr std::uint32_t kAmt22CsToClockNs = 2'500;      ///< t_clk: CS low → first SCK edge
inline constexpr std::uint32_t kAmt22ByteGapNs = 2'500;        ///< t_b: last SCK of byte 1 → first SCK of byte 2
inline constexpr std::uint32_t kAmt22ClockToCsNs = 3'000;      ///< t_r: last SCK → CS high
inline constexpr std::uint32_t kAmt22CsHighNs = 40'000;        ///< t_cs: CS high between two reads
inline constexpr std::uint32_t kAmt22TurnsGapNs = 40'000;      ///< 0xA0 read → turns read
inline constexpr std::uint32_t kAmt22StartupNs = 200'000'000;  ///< power-up (and reset) → first valid read
inline constexpr std::uint32_t kAmt22MaxRpm12 = 8000;          ///< rated shaft speed, 12-bit models
inline constexpr std::uint32_t kAmt22MaxRpm14 = 4000;          ///< rated shaft speed, 14-bit models

/// Word as received: first SPI byte is the high byte.
constexpr std::uint16_t amt22_word(std::uint8_t high, std::uint8_t low) noexcept {
  return static_cast<std::uint16_t>((static_cast<std::uint16_t>(high) << 8U) | low);
}

/// True when K1/K0 match the odd parity of the odd/even bits of bits 13..0.
constexpr bool amt22_check(std::uint16_t word) noexcept {
  std::uint16_t c = 0b11;
  for (unsigned i = 0; i <= 12; i += 2) {
    c = static_cast<std::uint16_t>(c ^ ((word >> i) & 0b11U));
  }
  return c == (word >> 14U);
}

/// Sets K1/K0 on a 14-bit payload (for tests and the encoder simulator).
constexpr std::uint16_t amt22_with_check_bits(std::uint16_t payload14) noexcept {
  const auto p = static_cast<std::uint16_t>(payload14 & 0x3FFFU);
  std::uint16_t c = 0b11;
  for (unsigned i = 0; i <= 12; i += 2) {
    c = static_cast<std::uint16_t>(c ^ ((p >> i) & 0b11U));
  }
  return static_cast<std::uint16_t>((c << 14U) | p);
}

/// The word a `resolution_bits` (12 or 14) model sends for position `counts` (taken modulo one turn).
constexpr std::uint16_t amt22_position_word(std::uint32_t counts, unsigned resolution_bits) noexcept {
  const std::uint32_t c = counts & ((1U << resolution_bits) - 1U);
  return amt22_with_check_bits(static_cast<std::uint16_t>(resolution_bits == 12 ? c << 2U : c));
}

/// What a received word is: kAllOnes / kAllZeros first (a dead bus), then the
/// check bits, then (12-bit models) the two low bits that must be 0.
constexpr Amt22Status amt22_classify(std::uint16_t word, unsigned resolution_bits) noexcept {
  if (word == 0xFFFFU) return Amt22Status::kAllOnes;
  if (word == 0x0000U) return Amt22Status::kAllZeros;
  if (!amt22_check(word)) return Amt22Status::kBadCheckBits;
  if (resolution_bits == 12 && (word & 0b11U) != 0) return Amt22Status::kBadLowBits;
  return Amt22Status::kOk;
}

/// A checked position or turns reading.
struct Amt22Reading {
  Amt22Status status = Amt22Status::kBadCheckBits;
  std::int32_t value = 0;  ///< position [counts] or turns; 0 when status != kOk
};

/// Position in counts of a `resolution_bits` (12 or 14) model; see amt22_classify.
constexpr Amt22Reading amt22_position(std::uint16_t word, unsigned resolution_bits) noexcept {
  const Amt22Status s = amt22_classify(word, resolution_bits);
  if (s != Amt22Status::kOk) {
    return {s, 0};
  }
  const auto raw = static_cast<std::int32_t>(word & 0x3FFFU);
  return {Amt22Status::kOk, resolution_bits == 12 ? raw >> 2 : raw};
}

/// Signed turns count from the second word of a 0xA0 read; checks K1/K0.
constexpr Amt22Reading amt22_turns(std::uint16_t word) noexcept {
  if (!amt22_check(word)) {
    return {};
  }
  auto raw = static_cast<std::int32_t>(word & 0x3FFFU);
  if ((raw & 0x2000) != 0) {
    raw -= 0x4000;  // sign-extend bit 13
  }
  return {Amt22Status::kOk, raw};
}

/// Position counts → angle [rad] in [0, 2π).
constexpr double amt22_angle_rad(std::int32_t counts, unsigned resolution_bits) noexcept {
  return static_cast<double>(counts) * 2.0 * units::kPi / static_cast<double>(1U << resolution_bits);
}

/// Most counts the shaft can turn in `elapsed_ns` at the model's rated speed (rounded up).
constexpr std::int64_t amt22_max_counts(std::int64_t elapsed_ns, unsigned resolution_bits) noexcept {
  const std::int64_t rpm = resolution_bits == 12 ? kAmt22MaxRpm12 : kAmt22MaxRpm14;
  const std::int64_t per_turn = std::int64_t{1} << resolution_bits;
  if (elapsed_ns >= 1'000'000'000) return per_turn;  // a second is many turns: anything goes
  if (elapsed_ns <= 0) return 0;
  // counts = rpm / 60 s · per_turn · elapsed
  return (rpm * per_turn * elapsed_ns + 60'000'000'000 - 1) / 60'000'000'000;
}

}  // namespace horizon::protocol
