// tests/runtime/davis_protocol_test.cpp — DAVIS control requests as USB set-up packets, and the version check.
#include <gtest/gtest.h>

#include "horizon/runtime/davis_protocol.hpp"

namespace horizon::runtime::davis {
namespace {
namespace pd = protocol::davis;

TEST(DavisProtocol, single_write_is_vendor_out_0xbf_big_endian) {
  const auto r = config_write(pd::kModUsb, pd::usb::kEarlyPacketDelay, 0x01020304);
  EXPECT_EQ(r.request_type, 0x40);
  EXPECT_EQ(r.request, 0xBF);
  EXPECT_EQ(r.value, 9);
  EXPECT_EQ(r.index, 1);
  EXPECT_EQ(r.data, (std::vector<std::uint8_t>{1, 2, 3, 4}));
}

TEST(DavisProtocol, read_is_vendor_in_with_four_bytes) {
  const auto r = config_read(pd::kModSysInfo, pd::sysinfo::kLogicVersion);
  EXPECT_EQ(r.request_type, 0xC0);
  EXPECT_EQ(r.request, 0xBF);
  EXPECT_EQ(r.value, 6);
  EXPECT_EQ(r.index, 0);
  EXPECT_EQ(r.data.size(), 4U);
}

TEST(DavisProtocol, multiple_write_packs_six_byte_records) {
  const std::vector<ParamWrite> pulse{{0, 2, 1}, {0, 2, 0}};  // timestamp reset pulse
  const auto r = config_write_multiple(pulse);
  EXPECT_EQ(r.request_type, 0x40);
  EXPECT_EQ(r.request, 0xC2);
  EXPECT_EQ(r.value, 2);
  EXPECT_EQ(r.index, 0);
  EXPECT_EQ(r.data, (std::vector<std::uint8_t>{0, 2, 0, 0, 0, 1, 0, 2, 0, 0, 0, 0}));
  EXPECT_THROW((void)config_write_multiple(std::vector<ParamWrite>{}), std::invalid_argument);
  EXPECT_THROW((void)config_write_multiple(std::vector<ParamWrite>(86)), std::invalid_argument);
  EXPECT_EQ(config_write_multiple(std::vector<ParamWrite>(85)).data.size(), 510U);
}

TEST(DavisProtocol, version_check_explains_refusals) {
  EXPECT_EQ(check_versions(0x841B, 18, 1, 4, 2), "");
  EXPECT_EQ(check_versions(0x841A, 18, 1, 6, 2), "");
  EXPECT_NE(check_versions(0x841B, 17, 1, 4, 2).find("logic version 17"), std::string::npos);
  EXPECT_NE(check_versions(0x841B, 18, 0, 4, 2).find("logic patch 0"), std::string::npos);
  EXPECT_NE(check_versions(0x841A, 18, 1, 5, 2).find("needs ≥ 6"), std::string::npos);
  EXPECT_NE(check_versions(0x841B, 18, 1, 3, 2).find("needs ≥ 4"), std::string::npos);
  EXPECT_NE(check_versions(0x841B, 18, 1, 4, 6).find("chip id 6 is not supported"), std::string::npos);
  for (const std::uint32_t chip : {2U, 4U, 5U, 9U}) EXPECT_EQ(check_versions(0x841A, 18, 1, 6, chip), "") << chip;
  EXPECT_NE(check_versions(0x1234, 18, 1, 4, 2).find("not a DAVIS"), std::string::npos);
}

}  // namespace
}  // namespace horizon::runtime::davis
