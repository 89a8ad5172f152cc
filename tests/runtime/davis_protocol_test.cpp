// tests/runtime/davis_protocol_test.cpp — DAVIS control-request bytes and defaults.
#include <gtest/gtest.h>

#include "horizon/runtime/davis_protocol.hpp"

namespace horizon::runtime::davis {
namespace {

TEST(DavisProtocol, single_write_is_vendor_out_0xbf_big_endian) {
  const auto r = config_write(kModUsb, 1, 0x01020304);
  EXPECT_EQ(r.request_type, 0x40);
  EXPECT_EQ(r.request, 0xBF);
  EXPECT_EQ(r.value, 9);
  EXPECT_EQ(r.index, 1);
  EXPECT_EQ(r.data, (std::vector<std::uint8_t>{1, 2, 3, 4}));
}

TEST(DavisProtocol, read_is_vendor_in_with_four_bytes) {
  const auto r = config_read(kModSysInfo, 0);
  EXPECT_EQ(r.request_type, 0xC0);
  EXPECT_EQ(r.data.size(), 4U);
  const std::uint8_t v[4] = {0, 0, 0, 18};
  EXPECT_EQ(be32(v), 18U);
}

TEST(DavisProtocol, multiple_write_packs_six_byte_records) {
  const auto r = config_write_multiple({{0, 2, 1}, {0, 2, 0}});  // timestamp reset pulse
  EXPECT_EQ(r.request, 0xC2);
  EXPECT_EQ(r.value, 2);
  EXPECT_EQ(r.index, 0);
  EXPECT_EQ(r.data, (std::vector<std::uint8_t>{0, 2, 0, 0, 0, 1, 0, 2, 0, 0, 0, 0}));
  EXPECT_THROW((void)config_write_multiple({}), std::invalid_argument);
  EXPECT_THROW((void)config_write_multiple(std::vector<ParamWrite>(86)), std::invalid_argument);
}

TEST(DavisProtocol, bias_encodings_match_the_bit_layout) {
  // DiffBn N(4,39): enabled | N | normal | normal current | fine 39 << 4 | coarse 4 << 12
  EXPECT_EQ(coarse_fine_bias(4, 39, true), 0x1 | 0x2 | 0x4 | 0x8 | (39 << 4) | (4 << 12));
  // P-type cascode bit clear
  EXPECT_EQ(coarse_fine_bias(2, 58, false) & 0x2, 0);
  EXPECT_EQ(shifted_source_bias(1, 33), (1 << 4) | (33 << 10));
  const auto w = default_bias_writes();
  ASSERT_GE(w.size(), 22U);
  EXPECT_EQ(w[0], (ParamWrite{kModBias, 0, coarse_fine_bias(4, 39, true)}));
  EXPECT_EQ(w[3].value & 0x4, 0U);  // ApsCasEpc is a cascode
}

TEST(DavisProtocol, early_packet_delay_in_usb_clock_cycles) {
  // 1 slice = 125 µs at 30 MHz (deviation 1.000) = 3750 cycles; libcaer default 8 slices = 1 ms.
  EXPECT_EQ(early_packet_cycles(1, 30, 1000), 3750U);
  EXPECT_EQ(early_packet_cycles(8, 30, 1000), 30000U);
  EXPECT_EQ(early_packet_cycles(1, 30, 1001), 3754U);
}

TEST(DavisProtocol, start_sequence_turns_dvs_on_and_aps_imu_only_when_asked) {
  const auto w = run_writes(false, false);
  EXPECT_EQ(w.back(), (ParamWrite{kModDvs, 3, 1}));
  for (const auto& x : w) EXPECT_NE(x.module, kModAps);
  EXPECT_EQ(run_writes(true, true).size(), w.size() + 4);
  const auto off = all_off_writes();
  EXPECT_EQ(off.front(), (ParamWrite{kModDvs, 3, 0}));
  EXPECT_EQ(off.back(), (ParamWrite{kModMux, 3, 0}));
}

TEST(DavisProtocol, version_check_explains_refusals) {
  EXPECT_EQ(check_versions(0x841B, 18, 1, 4, 2), "");
  EXPECT_NE(check_versions(0x841B, 17, 1, 4, 2).find("logic version 17"), std::string::npos);
  EXPECT_NE(check_versions(0x841A, 18, 1, 5, 2).find("needs ≥ 6"), std::string::npos);
  EXPECT_NE(check_versions(0x841B, 18, 1, 4, 5).find("not a DAVIS240C"), std::string::npos);
  EXPECT_NE(check_versions(0x1234, 18, 1, 4, 2).find("not a DAVIS"), std::string::npos);
}

}  // namespace
}  // namespace horizon::runtime::davis
