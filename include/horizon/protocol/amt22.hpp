// horizon/protocol/amt22.hpp — CUI AMT22 SPI encoder response words.
//
// A 16-bit response (high byte first on the wire) carries two odd-parity check
// bits K1 (bit 15, over bits 13,11,..,1) and K0 (bit 14, over bits 12,10,..,0)
// and a 14-bit position (12-bit models: bits 13..2). The turns word of
// multi-turn models uses the same check with a signed 14-bit count.
// Reference: hardware.md §3.3. Pure, freestanding, header-only.
#pragma once

#include <cstdint>

namespace horizon::protocol {

/// Why a word was rejected (kOk when it was not).
enum class Amt22Status : std::uint8_t { kOk, kBadCheckBits };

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

/// A checked position or turns reading.
struct Amt22Reading {
  Amt22Status status = Amt22Status::kBadCheckBits;
  std::int32_t value = 0;  ///< position [counts] or turns; 0 when status != kOk
};

/// Position in counts of a `resolution_bits` (12 or 14) model; checks K1/K0.
constexpr Amt22Reading amt22_position(std::uint16_t word, unsigned resolution_bits) noexcept {
  if (!amt22_check(word)) {
    return {};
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
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  return static_cast<double>(counts) * kTwoPi / static_cast<double>(1U << resolution_bits);
}

}  // namespace horizon::protocol
