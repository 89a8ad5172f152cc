// tests/runtime/amt22_spi_test.cpp — AMT22 decoding and the spidev path up to open().
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "horizon/protocol/amt22.hpp"
#include "horizon/runtime/amt22_spi.hpp"

namespace horizon::runtime {
namespace {

TEST(Amt22Spi, decodes_checked_words_and_rejects_bad_check_bits) {
  double a = 0;
  const std::uint16_t quarter = protocol::amt22_with_check_bits(4096);  // 90° on a 14-bit model
  ASSERT_TRUE(amt22_decode_angle(quarter, 14, 0.0, a));
  EXPECT_NEAR(a, std::numbers::pi / 2, 1e-9);
  ASSERT_TRUE(amt22_decode_angle(quarter, 14, 100.0, a));  // zero removed, wrapped
  EXPECT_NEAR(a * 180 / std::numbers::pi, -10.0, 1e-9);
  EXPECT_FALSE(amt22_decode_angle(static_cast<std::uint16_t>(quarter ^ 0x8000), 14, 0.0, a));
  EXPECT_FALSE(amt22_decode_angle(static_cast<std::uint16_t>(quarter ^ 0x0001), 14, 0.0, a));
}

TEST(Amt22Spi, missing_spidev_names_the_key_and_the_path) {
  EncoderSection e;
  e.kind = EncoderKind::kAmt22;
  e.body_device = "/dev/spidev-does-not-exist";
  try {
    Amt22Encoder enc(e);
    FAIL() << "expected an error";
  } catch (const ConfigError& err) {
    EXPECT_EQ(err.key(), "encoder.body_device");
    EXPECT_NE(std::string(err.what()).find("/dev/spidev-does-not-exist"), std::string::npos) << err.what();
  }
}

}  // namespace
}  // namespace horizon::runtime
