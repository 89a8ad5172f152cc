// tests/protocol/amt22_test.cpp — AMT22 word classification, position words and the speed bound.
#include <gtest/gtest.h>

#include <cstdint>

#include "horizon/protocol/amt22.hpp"

namespace hp = horizon::protocol;

// A dead bus gives all ones (MISO floating) or all zeros (held low): neither passes the
// check bits, and each is named for what it says about the wiring.
TEST(Amt22Words, dead_bus_words_are_named_before_the_check_bits) {
  EXPECT_FALSE(hp::amt22_check(0xFFFF));
  EXPECT_FALSE(hp::amt22_check(0x0000));
  EXPECT_EQ(hp::amt22_classify(0xFFFF, 14), hp::Amt22Status::kAllOnes);
  EXPECT_EQ(hp::amt22_classify(0x0000, 14), hp::Amt22Status::kAllZeros);
  EXPECT_EQ(hp::amt22_classify(0xC001, 14), hp::Amt22Status::kBadCheckBits);
  EXPECT_EQ(hp::amt22_classify(hp::amt22_with_check_bits(0x1235), 14), hp::Amt22Status::kOk);
  // 12-bit models keep bits 1..0 at zero: a valid-looking word with them set is not a position.
  EXPECT_EQ(hp::amt22_classify(hp::amt22_with_check_bits(0x1235), 12), hp::Amt22Status::kBadLowBits);
  EXPECT_EQ(hp::amt22_classify(hp::amt22_with_check_bits(0x1234), 12), hp::Amt22Status::kOk);
  EXPECT_EQ(hp::amt22_position(0xFFFF, 14).status, hp::Amt22Status::kAllOnes);
  EXPECT_EQ(hp::amt22_position(0xFFFF, 14).value, 0);
}

TEST(Amt22Words, position_words_round_trip_at_both_resolutions) {
  for (std::uint32_t c = 0; c < 16384; ++c) {
    const std::uint16_t w = hp::amt22_position_word(c, 14);
    ASSERT_EQ(hp::amt22_position(w, 14).status, hp::Amt22Status::kOk) << c;
    ASSERT_EQ(hp::amt22_position(w, 14).value, static_cast<std::int32_t>(c));
  }
  for (std::uint32_t c = 0; c < 4096; ++c) {
    const std::uint16_t w = hp::amt22_position_word(c, 12);
    ASSERT_EQ(w & 0x3U, 0U);
    ASSERT_EQ(hp::amt22_position(w, 12).value, static_cast<std::int32_t>(c));
  }
  EXPECT_EQ(hp::amt22_position_word(16384 + 5, 14), hp::amt22_position_word(5, 14));  // one turn wraps
}

// 14-bit: 4000 rpm = 66.7 turns/s → 1092.3 counts per ms; 12-bit: 8000 rpm → 546.1 counts per ms.
TEST(Amt22Words, max_counts_follow_the_rated_speed) {
  EXPECT_EQ(hp::amt22_max_counts(1'000'000, 14), 1093);
  EXPECT_EQ(hp::amt22_max_counts(1'000'000, 12), 547);
  EXPECT_EQ(hp::amt22_max_counts(0, 14), 0);
  EXPECT_EQ(hp::amt22_max_counts(-5, 14), 0);
  EXPECT_EQ(hp::amt22_max_counts(2'000'000'000, 14), 16384);  // long gaps: anything goes
  EXPECT_NEAR(hp::amt22_angle_rad(8192, 14), 3.14159265358979, 1e-12);
}
