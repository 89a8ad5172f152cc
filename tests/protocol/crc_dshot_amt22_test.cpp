// CRC-16/CCITT-FALSE, DShot packet/DMA encoding and AMT22 check bits against
// worked examples computed by hand from the rules in docs/protocol.md ("DShot", "AMT22").
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <random>

#include "horizon/protocol/amt22.hpp"
#include "horizon/protocol/crc.hpp"
#include "horizon/protocol/dshot.hpp"

namespace hp = horizon::protocol;

TEST(Crc16, matches_ccitt_false_check_value) {
  static constexpr std::uint8_t msg[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(hp::crc16_ccitt(msg, sizeof msg), 0x29B1);
  EXPECT_EQ(hp::crc16_ccitt(msg, 0), 0xFFFF);
  // Incremental == one-shot.
  const auto part = hp::crc16_ccitt_update(hp::kCrc16Init, msg, 4);
  EXPECT_EQ(hp::crc16_ccitt_update(part, msg + 4, 5), 0x29B1);
  static_assert(hp::crc16_ccitt(msg, 9) == 0x29B1);
}

// Throttle 1046 = 0b100_0001_0110 = 0x416.
//  no telemetry: v = 1046 << 1 | 0 = 0x82C
//    v ^ (v >> 4) ^ (v >> 8) = 0x82C ^ 0x082 ^ 0x008 = 0x8A6 → crc = 0x6
//    packet = 0x82C << 4 | 0x6 = 0x82C6 = 1000 0010 1100 0110
//  telemetry:    v = 0x82D; 0x82D ^ 0x082 ^ 0x008 = 0x8A7 → crc = 0x7 → 0x82D7
TEST(Dshot, throttle_1046_worked_example) {
  EXPECT_EQ(hp::dshot_packet(1046, false), 0x82C6);
  EXPECT_EQ(hp::dshot_packet(1046, true), 0x82D7);
  static_assert(hp::dshot_packet(1046, false) == 0x82C6);
}

// More hand-computed packets:
//  value 0 (stop): v = 0 → crc 0 → 0x0000.
//  value 48, no T: v = 96 = 0x060; 0x060 ^ 0x006 ^ 0x000 = 0x066 → crc 6 → 0x0606.
//  value 2047, no T: v = 0xFFE; 0xFFE ^ 0x0FF ^ 0x00F = 0xF0E → crc 0xE → 0xFFEE.
//  value 1 (beep1) with T: v = 0x003; 0x003 ^ 0 ^ 0 → crc 3 → 0x0033.
TEST(Dshot, more_worked_examples) {
  EXPECT_EQ(hp::dshot_packet(0, false), 0x0000);
  EXPECT_EQ(hp::dshot_packet(48, false), 0x0606);
  EXPECT_EQ(hp::dshot_packet(2047, false), 0xFFEE);
  EXPECT_EQ(hp::dshot_packet(1, true), 0x0033);
}

TEST(Dshot, decode_round_trips_and_detects_crc_errors) {
  for (std::uint16_t v = 0; v <= 2047; ++v) {
    for (const bool t : {false, true}) {
      const auto p = hp::dshot_packet(v, t);
      const auto d = hp::dshot_decode(p);
      ASSERT_TRUE(d.crc_ok);
      ASSERT_EQ(d.value, v);
      ASSERT_EQ(d.telemetry, t);
      // CRC4 catches every single-bit flip of the 12 data bits.
      for (unsigned bit = 4; bit < 16; ++bit) {
        ASSERT_FALSE(hp::dshot_decode(static_cast<std::uint16_t>(p ^ (1U << bit))).crc_ok);
      }
    }
  }
}

TEST(Dshot, value_ranges) {
  EXPECT_TRUE(hp::dshot_is_command(0));
  EXPECT_TRUE(hp::dshot_is_command(47));
  EXPECT_FALSE(hp::dshot_is_command(48));
  EXPECT_TRUE(hp::dshot_is_throttle(48));
  EXPECT_TRUE(hp::dshot_is_throttle(2047));
  EXPECT_FALSE(hp::dshot_is_throttle(2048));
  EXPECT_FALSE(hp::dshot_is_throttle(47));
}

TEST(Dshot, duty_mapping) {
  EXPECT_EQ(hp::dshot_value_from_duty(0.7F, false), 0);  // disarmed → stop
  EXPECT_EQ(hp::dshot_value_from_duty(0.0F, true), 48);
  EXPECT_EQ(hp::dshot_value_from_duty(1.0F, true), 2047);
  EXPECT_EQ(hp::dshot_value_from_duty(0.5F, true), 48 + 1000);  // 999.5 rounds up
  EXPECT_EQ(hp::dshot_value_from_duty(0.25F, true), 48 + 500);  // 499.75 → 500
  EXPECT_EQ(hp::dshot_value_from_duty(-1.0F, true), 48);
  EXPECT_EQ(hp::dshot_value_from_duty(2.0F, true), 2047);
  EXPECT_EQ(hp::dshot_value_from_duty(std::numeric_limits<float>::quiet_NaN(), true), 48);
  for (std::uint16_t v = 48; v <= 2047; ++v) {
    ASSERT_EQ(hp::dshot_value_from_duty(hp::dshot_duty_from_value(v), true), v);
  }
}

TEST(Dshot, dma_buffer_is_msb_first_with_two_reset_slots) {
  // 0x82C6 = 1000 0010 1100 0110
  const auto buf = hp::dshot_dma_buffer(0x82C6);
  const std::uint32_t expected[18] = {14, 7, 7, 7, 7, 7, 14, 7, 14, 14, 7, 7, 7, 14, 14, 7, 0, 0};
  for (std::size_t i = 0; i < 18; ++i) {
    EXPECT_EQ(buf[i], expected[i]) << "slot " << i;
  }
  const auto custom = hp::dshot_dma_buffer(0x8001, hp::DshotBitTiming{3, 9});
  EXPECT_EQ(custom[0], 9U);
  EXPECT_EQ(custom[1], 3U);
  EXPECT_EQ(custom[15], 9U);
  EXPECT_EQ(custom[16], 0U);
}

TEST(Dshot, prescaler_for_f405_timers) {
  EXPECT_EQ(hp::dshot_prescaler(84'000'000, 150'000), 27U);   // APB1 timers
  EXPECT_EQ(hp::dshot_prescaler(168'000'000, 150'000), 55U);  // APB2 timers
}

// Check bits: K1 = NOT(b13^b11^...^b1), K0 = NOT(b12^b10^...^b0).
//  position 0: all XORs 0 → K1 = K0 = 1 → word 0xC000.
//  position 1 (b0): K0 = NOT 1 = 0, K1 = 1 → 0x8001.
//  position 0x3FFF: 7 odd bits → XOR 1 → K1 0; 7 even → K0 0 → 0x3FFF.
//  position 0x0003: K1 = NOT 1 = 0, K0 = 0 → 0x0003.
TEST(Amt22, check_bits_worked_examples) {
  EXPECT_TRUE(hp::amt22_check(0xC000));
  EXPECT_TRUE(hp::amt22_check(0x8001));
  EXPECT_TRUE(hp::amt22_check(0x3FFF));
  EXPECT_TRUE(hp::amt22_check(0x0003));
  EXPECT_FALSE(hp::amt22_check(0x0000));
  EXPECT_FALSE(hp::amt22_check(0xC001));
  EXPECT_EQ(hp::amt22_with_check_bits(1), 0x8001);
  EXPECT_EQ(hp::amt22_word(0x80, 0x01), 0x8001);
}

TEST(Amt22, every_single_bit_flip_is_detected) {
  std::mt19937 rng(22);
  for (int i = 0; i < 2000; ++i) {
    const auto w = hp::amt22_with_check_bits(static_cast<std::uint16_t>(rng() & 0x3FFFU));
    ASSERT_TRUE(hp::amt22_check(w));
    for (unsigned bit = 0; bit < 16; ++bit) {
      ASSERT_FALSE(hp::amt22_check(static_cast<std::uint16_t>(w ^ (1U << bit))));
    }
  }
}

TEST(Amt22, position_and_turns) {
  const auto w14 = hp::amt22_with_check_bits(0x1234);
  EXPECT_EQ(hp::amt22_position(w14, 14).value, 0x1234);
  EXPECT_EQ(hp::amt22_position(w14, 14).status, hp::Amt22Status::kOk);
  EXPECT_EQ(hp::amt22_position(w14, 12).value, 0x1234 >> 2);
  EXPECT_EQ(hp::amt22_position(0x0000, 14).status, hp::Amt22Status::kAllZeros);
  EXPECT_EQ(hp::amt22_position(0xC001, 14).status, hp::Amt22Status::kBadCheckBits);
  EXPECT_EQ(hp::amt22_turns(hp::amt22_with_check_bits(0x3FFF)).value, -1);
  EXPECT_EQ(hp::amt22_turns(hp::amt22_with_check_bits(0x2000)).value, -8192);
  EXPECT_EQ(hp::amt22_turns(hp::amt22_with_check_bits(5)).value, 5);
  EXPECT_NEAR(hp::amt22_angle_rad(4096, 14), 3.14159265358979 / 2.0, 1e-12);
}
