// Tests for the DAVIS USB word codec (the DAVIS and the DVXplorer formats): built from raw words with tiny helpers.
#include "horizon/protocol/davis_wire.hpp"

#include "horizon/events/event.hpp"
#include "horizon/protocol/dvxplorer.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace {

using horizon::protocol::DavisWireDecoder;
using horizon::protocol::DavisWireEncoder;
using horizon::protocol::OddBytePolicy;
using horizon::protocol::WireFormat;
using horizon::protocol::WireImuSample;
using horizon::protocol::WireViolation;
namespace wire = horizon::protocol::wire;

// The decoder is a template over the event type; the tests decode into horizon's own.
using Ev = horizon::events::Event;

// Byte builder: words → little-endian bytes.
struct Words {
  std::vector<std::byte> bytes;
  Words& w(std::uint16_t v) {
    bytes.push_back(static_cast<std::byte>(v & 0xFF));
    bytes.push_back(static_cast<std::byte>(v >> 8));
    return *this;
  }
  Words& ts(std::uint16_t low) { return w(static_cast<std::uint16_t>(0x8000 | low)); }
  Words& y(std::uint16_t row) { return w(wire::word(1, row)); }
  Words& x(std::uint16_t col, bool on) { return w(wire::word(on ? 3 : 2, col)); }
  Words& wrap(std::uint16_t n) { return w(wire::word(7, n)); }
  Words& special(std::uint16_t n) { return w(wire::word(0, n)); }
  Words& misc8(std::uint16_t sub, std::uint8_t b) {
    return w(wire::word(5, static_cast<std::uint16_t>((sub << 8) | b)));
  }
  // DVXplorer words: a column; the first group g1 (rows g1*8..) and the second at g1 ± offset
  // groups; group words (bit i = row group*8 + i, bit 8 set = OFF).
  Words& column(std::uint16_t x) { return w(wire::word(wire::kDvxColumn, x)); }
  Words& groups(std::uint16_t g1, std::uint16_t offset = 0, bool minus = false) {
    return w(wire::word(wire::kDvxGroupAddress, static_cast<std::uint16_t>(g1 | (offset << 6) | (minus ? 0x800 : 0))));
  }
  Words& group1(std::uint8_t bits, bool on) { return w(wire::word(wire::kDvxGroup1, bits | (on ? 0 : 0x100))); }
  Words& group2(std::uint8_t bits, bool on) { return w(wire::word(wire::kDvxGroup2, bits | (on ? 0 : 0x100))); }
};

std::vector<Ev> decode_all(DavisWireDecoder& d, std::span<const std::byte> b) {
  std::vector<Ev> out(b.size() * 4 + 16);  // a DVXplorer word carries up to 8 events
  auto r = d.decode(b, std::span<Ev>(out));
  EXPECT_EQ(r.bytes_consumed, b.size());
  out.resize(r.events);
  return out;
}

TEST(DavisWire, decodes_row_then_columns_with_polarity_and_time) {
  DavisWireDecoder d(240, 180);
  Words s;
  s.special(1).ts(100).y(7).x(3, true).x(4, false).ts(250).y(8).x(239, true);
  auto ev = decode_all(d, s.bytes);
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_EQ(ev[0], (Ev{100, 3, 7, 1}));
  EXPECT_EQ(ev[1], (Ev{100, 4, 7, 0}));
  EXPECT_EQ(ev[2], (Ev{250, 239, 8, 1}));
  EXPECT_EQ(d.counters().total_violations(), 0u);
}

TEST(DavisWire, wraps_add_multiples_of_2_pow_15_and_reset_zeroes) {
  DavisWireDecoder d(240, 180);
  Words s;
  s.ts(0x7FFF).y(1).x(1, true).wrap(1).x(2, true).ts(5).x(3, true).wrap(3).ts(1).x(4, false);
  s.special(1).ts(9).x(5, true);
  auto ev = decode_all(d, s.bytes);
  ASSERT_EQ(ev.size(), 5u);
  EXPECT_EQ(ev[0].t_us, 0x7FFF);
  EXPECT_EQ(ev[1].t_us, 0x8000);
  EXPECT_EQ(ev[2].t_us, 0x8005);
  EXPECT_EQ(ev[3].t_us, 4 * 0x8000 + 1);
  EXPECT_EQ(ev[4].t_us, 9);
  EXPECT_EQ(d.counters()[WireViolation::kNonMonotonicTime], 0u);
  EXPECT_EQ(d.counters().timestamp_resets, 1u);
}

TEST(DavisWire, time_is_64_bit_beyond_int32) {
  DavisWireDecoder d(240, 180);
  Words s;
  for (int i = 0; i < 20; ++i) s.wrap(0xFFF);  // 20 * 4095 * 32768 µs ≈ 2.68e9 > INT32_MAX
  s.ts(42).y(0).x(0, true);
  auto ev = decode_all(d, s.bytes);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].t_us, std::int64_t{20} * 0xFFF * 0x8000 + 42);
  EXPECT_GT(ev[0].t_us, std::int64_t{INT32_MAX});
}

TEST(DavisWire, drops_row_only_words_and_counts_them) {
  DavisWireDecoder d(240, 180);
  Words s;
  s.ts(1).y(10).y(11).x(5, true);
  auto ev = decode_all(d, s.bytes);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].y, 11);
  EXPECT_EQ(d.counters()[WireViolation::kRowOnly], 1u);
}

TEST(DavisWire, counts_out_of_range_addresses_and_x_before_y) {
  DavisWireDecoder d(240, 180);
  Words s;
  s.ts(1).x(5, true).y(180).y(3).x(240, false).x(239, false);
  auto ev = decode_all(d, s.bytes);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0], (Ev{1, 239, 3, 0}));
  EXPECT_EQ(d.counters()[WireViolation::kXWithoutY], 1u);
  EXPECT_EQ(d.counters()[WireViolation::kYOutOfRange], 1u);
  EXPECT_EQ(d.counters()[WireViolation::kXOutOfRange], 1u);
}

TEST(DavisWire, counts_backwards_time_and_unknown_specials) {
  DavisWireDecoder d(240, 180);
  Words s;
  s.ts(500).ts(400).special(0).special(99).special(9).w(wire::word(4, 77)).w(wire::word(6, 3));
  decode_all(d, s.bytes);
  EXPECT_EQ(d.counters()[WireViolation::kNonMonotonicTime], 1u);
  EXPECT_EQ(d.counters()[WireViolation::kReservedSpecial], 1u);
  EXPECT_EQ(d.counters()[WireViolation::kUnknownSpecial], 1u);
  EXPECT_EQ(d.counters().aps_words, 1u);
  EXPECT_EQ(d.counters().misc_words, 1u);
}

TEST(DavisWire, row_state_and_odd_byte_carry_across_transfers) {
  Words s;
  s.ts(10).y(20).x(1, true).x(2, false).x(3, true);
  // Split after the Y word and in the middle of a word.
  const std::span<const std::byte> all(s.bytes);
  DavisWireDecoder d(240, 180);
  std::vector<Ev> got;
  for (auto part : {all.subspan(0, 4), all.subspan(4, 3), all.subspan(7)}) {
    auto ev = decode_all(d, part);
    got.insert(got.end(), ev.begin(), ev.end());
  }
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[1], (Ev{10, 2, 20, 0}));
  EXPECT_EQ(got[2], (Ev{10, 3, 20, 1}));
  EXPECT_EQ(d.counters()[WireViolation::kOddLength], 1u);
}

TEST(DavisWire, drop_policy_discards_the_odd_byte) {
  Words s;
  s.ts(10).y(20).x(1, true);
  std::vector<std::byte> a(s.bytes.begin(), s.bytes.begin() + 5);  // ts, y, half of x
  DavisWireDecoder d(240, 180, OddBytePolicy::kDrop);
  EXPECT_TRUE(decode_all(d, a).empty());
  EXPECT_FALSE(d.has_pending_byte());
  EXPECT_EQ(d.counters()[WireViolation::kOddLength], 1u);
}

TEST(DavisWire, resumes_exactly_when_the_output_span_fills) {
  Words s;
  s.ts(1).y(0);
  for (std::uint16_t c = 0; c < 100; ++c) s.x(c, c % 2);
  DavisWireDecoder d(240, 180);
  std::vector<Ev> got;
  std::array<Ev, 7> buf{};
  std::span<const std::byte> in(s.bytes);
  while (!in.empty()) {
    auto r = d.decode(in, std::span<Ev>(buf));
    got.insert(got.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(r.events));
    in = in.subspan(r.bytes_consumed);
  }
  ASSERT_EQ(got.size(), 100u);
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].x, static_cast<std::int16_t>(i));
}

TEST(DavisWire, decodes_imu_sample_big_endian_pairs) {
  Words s;
  s.ts(77).special(5).misc8(3, 0xE0 | (2 << 2) | 3);
  const std::int16_t v[7] = {100, -200, 16384, -340, 131, -1, 0x1234};
  for (auto x : v) {
    const auto u = static_cast<std::uint16_t>(x);
    s.misc8(0, static_cast<std::uint8_t>(u >> 8)).misc8(0, static_cast<std::uint8_t>(u & 0xFF));
  }
  s.special(7);
  DavisWireDecoder d(240, 180);
  std::vector<Ev> ev(64);
  std::array<WireImuSample, 2> imu{};
  auto r = d.decode(std::span<const std::byte>(s.bytes), std::span<Ev>(ev), std::span<WireImuSample>(imu));
  ASSERT_EQ(r.imu_samples, 1u);
  EXPECT_EQ(imu[0].t_us, 77);
  EXPECT_EQ(imu[0].accel_raw[1], -200);
  EXPECT_EQ(imu[0].temperature_raw, -340);
  EXPECT_EQ(imu[0].gyro_raw[2], 0x1234);
  EXPECT_EQ(imu[0].accel_scale, 2);
  EXPECT_EQ(imu[0].gyro_scale, 3);
  EXPECT_DOUBLE_EQ(imu[0].temperature_c(), 34.0);
}

TEST(DavisWire, counts_truncated_imu_sample) {
  Words s;
  s.ts(1).special(5).misc8(0, 1).misc8(0, 2).special(7).special(7);
  DavisWireDecoder d(240, 180);
  decode_all(d, s.bytes);
  EXPECT_EQ(d.counters()[WireViolation::kImuMalformed], 2u);
  EXPECT_EQ(d.counters().imu_samples, 0u);
}

TEST(DavisWire, encoder_round_trip_is_exact_for_random_streams) {
  std::mt19937_64 rng(1234);
  std::vector<Ev> in;
  std::int64_t t = 5'000'000'000;  // beyond 2^32 µs
  for (int i = 0; i < 20000; ++i) {
    const auto r = rng();
    if (r % 7 == 0) t += static_cast<std::int64_t>(r % 100000);
    if (r % 997 == 0) t -= 12345;  // occasional backwards step (encoded as a reset)
    in.push_back({t, static_cast<std::int16_t>((r >> 8) % 240), static_cast<std::int16_t>((r >> 20) % 180),
                  static_cast<std::uint8_t>((r >> 40) & 1)});
  }
  DavisWireEncoder enc;
  std::vector<std::byte> stream;
  std::array<std::byte, 512> chunk{};  // small chunks exercise the resume path
  std::span<const Ev> rest(in);
  while (!rest.empty()) {
    auto r = enc.encode(rest, std::span<std::byte>(chunk));
    stream.insert(stream.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(r.bytes_written));
    rest = rest.subspan(r.items_consumed);
  }
  DavisWireDecoder dec(240, 180);
  // Decode in odd-sized transfers to exercise the carry rule.
  std::vector<Ev> out;
  std::span<const std::byte> s(stream);
  while (!s.empty()) {
    const std::size_t n = std::min<std::size_t>(s.size(), 511);
    auto ev = decode_all(dec, s.subspan(0, n));
    out.insert(out.end(), ev.begin(), ev.end());
    s = s.subspan(n);
  }
  ASSERT_EQ(out.size(), in.size());
  EXPECT_TRUE(out == in);
  EXPECT_EQ(dec.counters()[WireViolation::kNonMonotonicTime], 0u);
  EXPECT_EQ(dec.counters()[WireViolation::kRowOnly], 0u);
}

TEST(DavisWire, encoder_round_trips_imu) {
  DavisWireEncoder enc;
  WireImuSample s;
  s.t_us = 123456;
  s.accel_raw = {1, -2, 3};
  s.temperature_raw = 4;
  s.gyro_raw = {-5, 6, -7};
  std::array<std::byte, 256> buf{};
  auto r = enc.encode_imu(std::span<const WireImuSample>(&s, 1), std::span<std::byte>(buf));
  ASSERT_EQ(r.items_consumed, 1u);
  DavisWireDecoder dec(240, 180);
  std::array<Ev, 4> ev{};
  std::array<WireImuSample, 2> imu{};
  auto d = dec.decode(std::span<const std::byte>(buf.data(), r.bytes_written), std::span<Ev>(ev),
                      std::span<WireImuSample>(imu));
  ASSERT_EQ(d.imu_samples, 1u);
  EXPECT_EQ(imu[0].t_us, 123456);
  EXPECT_EQ(imu[0].gyro_raw, s.gyro_raw);
  EXPECT_EQ(imu[0].accel_raw, s.accel_raw);
}

// ---- the DVXplorer's format (WireFormat::kDvxplorer, docs/dvxplorer.md) ----

DavisWireDecoder dvx(std::uint16_t w = 640, std::uint16_t h = 480) {
  return DavisWireDecoder(w, h, OddBytePolicy::kCarry, WireFormat::kDvxplorer);
}

TEST(DvxplorerWire, a_group_word_carries_up_to_eight_rows_of_one_polarity_at_the_column) {
  Words w;
  w.ts(100).column(17).groups(3).group1(0b1000'0101, true).ts(101).group1(0b0000'0010, false);
  auto d = dvx();
  const auto ev = decode_all(d, w.bytes);
  ASSERT_EQ(ev.size(), 4U);
  EXPECT_EQ(ev[0], (Ev{100, 17, 24, 1}));
  EXPECT_EQ(ev[1], (Ev{100, 17, 26, 1}));
  EXPECT_EQ(ev[2], (Ev{100, 17, 31, 1}));
  EXPECT_EQ(ev[3], (Ev{101, 17, 25, 0}));
  EXPECT_EQ(d.counters().total_violations(), 0U);
}

TEST(DvxplorerWire, the_second_group_is_at_a_signed_offset_from_the_first) {
  Words w;
  w.ts(5).column(3).groups(10, 4).group2(0x01, true).groups(10, 4, true).group2(0x80, false).group1(0x01, true);
  auto d = dvx();
  const auto ev = decode_all(d, w.bytes);
  ASSERT_EQ(ev.size(), 3U);
  EXPECT_EQ(ev[0].y, (10 + 4) * 8);
  EXPECT_EQ(ev[1].y, (10 - 4) * 8 + 7);
  EXPECT_EQ(ev[2].y, 80);
}

TEST(DvxplorerWire, out_of_range_addresses_are_counted_and_keep_the_previous_ones) {
  Words w;
  w.ts(1).column(5).groups(1).column(320).groups(30).group1(0x01, true);  // 320 ≥ width, 240 ≥ height
  auto d = dvx(320, 240);
  const auto ev = decode_all(d, w.bytes);
  ASSERT_EQ(ev.size(), 1U);
  EXPECT_EQ(ev[0], (Ev{1, 5, 8, 1}));
  EXPECT_EQ(d.counters()[WireViolation::kXOutOfRange], 1U);
  EXPECT_EQ(d.counters()[WireViolation::kYOutOfRange], 1U);
  Words early;
  early.group1(0x01, true);
  auto d2 = dvx();
  EXPECT_TRUE(decode_all(d2, early.bytes).empty());
  EXPECT_EQ(d2.counters()[WireViolation::kXWithoutY], 1U);
}

TEST(DvxplorerWire, the_same_words_mean_davis_rows_and_columns_in_the_davis_format) {
  Words w;
  w.ts(1).column(5).groups(1).group1(0x01, true);  // DAVIS: Y 5, APS word, X 1 ON
  DavisWireDecoder d(640, 480);
  const auto ev = decode_all(d, w.bytes);
  ASSERT_EQ(ev.size(), 1U);
  EXPECT_EQ(ev[0], (Ev{1, 1, 5, 1}));
}

TEST(DvxplorerWire, resumes_exactly_when_the_output_span_fills) {
  Words w;
  w.ts(1).column(2).groups(0);
  for (int i = 0; i < 20; ++i) w.group1(0xFF, i % 2 == 0);
  auto whole = dvx();
  const auto all = decode_all(whole, w.bytes);
  ASSERT_EQ(all.size(), 160U);
  auto d = dvx();
  std::vector<Ev> got;
  std::span<const std::byte> in(w.bytes);
  std::vector<Ev> buf(13);  // not a multiple of 8: a group word never splits
  while (!in.empty()) {
    const auto r = d.decode(in, std::span<Ev>(buf));
    got.insert(got.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(r.events));
    in = in.subspan(r.bytes_consumed);
  }
  EXPECT_EQ(got, all);
}

TEST(DvxplorerWire, encoder_round_trip_is_exact_for_random_streams_and_packs_groups) {
  std::mt19937 rng(7);
  std::vector<Ev> ev;
  std::int64_t t = 0;
  for (int i = 0; i < 20000; ++i) {
    t += std::uniform_int_distribution<int>(0, 3)(rng) == 0 ? std::uniform_int_distribution<int>(1, 70000)(rng) : 0;
    ev.push_back({t, static_cast<std::int16_t>(std::uniform_int_distribution<int>(0, 639)(rng)),
                  static_cast<std::int16_t>(std::uniform_int_distribution<int>(0, 479)(rng)),
                  static_cast<std::uint8_t>(rng() & 1)});
  }
  // A run of one column's group, same time and polarity, rows rising: one group word.
  for (int y = 40; y < 48; ++y) ev.push_back({t + 5, 9, static_cast<std::int16_t>(y), 1});
  DavisWireEncoder enc(WireFormat::kDvxplorer);
  std::vector<std::byte> bytes(ev.size() * 12 + 64);
  const auto r = enc.encode(std::span<const Ev>(ev), std::span<std::byte>(bytes));
  ASSERT_EQ(r.items_consumed, ev.size());
  bytes.resize(r.bytes_written);
  auto d = dvx();
  const auto back = decode_all(d, std::span<const std::byte>(bytes));
  EXPECT_EQ(back, ev);
  EXPECT_EQ(d.counters().total_violations(), 0U);
  // The last 8 events took one word (after a timestamp and a column word; the group is new).
  const auto last = static_cast<std::uint16_t>(std::to_integer<unsigned>(bytes[bytes.size() - 2]) |
                                               (std::to_integer<unsigned>(bytes.back()) << 8));
  EXPECT_EQ(last, wire::word(wire::kDvxGroup1, 0xFF));
}

TEST(DvxplorerWire, imu_samples_round_trip_with_bosch_scales_and_the_rotated_axes) {
  WireImuSample s;
  s.t_us = 1234;
  s.accel_raw = {1000, -2000, 16384};
  s.gyro_raw = {-5, 70, 32767};
  s.temperature_raw = 512;
  s.accel_scale = 1;  // ±4 g
  s.gyro_scale = 2;   // ±500 °/s
  DavisWireEncoder enc(WireFormat::kDvxplorer);
  std::vector<std::byte> bytes(256);
  const auto r = enc.encode_imu(std::span<const WireImuSample>(&s, 1), std::span<std::byte>(bytes));
  bytes.resize(r.bytes_written);
  // On the wire the first accelerometer pair is the camera's Y axis.
  auto d = dvx();
  std::vector<Ev> ev(16);
  std::vector<WireImuSample> imu(2);
  const auto dr = d.decode(std::span<const std::byte>(bytes), std::span<Ev>(ev), std::span<WireImuSample>(imu));
  ASSERT_EQ(dr.imu_samples, 1U);
  EXPECT_EQ(imu[0].accel_raw, s.accel_raw);
  EXPECT_EQ(imu[0].gyro_raw, s.gyro_raw);
  EXPECT_TRUE(imu[0].bosch);
  EXPECT_NEAR(imu[0].accel_g(2), 2.0, 1e-9);  // 16384 at 8192 LSB/g
  EXPECT_NEAR(imu[0].gyro_dps(2), 32767 / 65.6, 1e-6);
  EXPECT_NEAR(imu[0].temperature_c(), 24.0, 1e-9);
  // Read as a DAVIS stream the same bytes give the axes in wire order.
  DavisWireDecoder davis(640, 480);
  davis.decode(std::span<const std::byte>(bytes), std::span<Ev>(ev), std::span<WireImuSample>(imu));
  EXPECT_EQ(imu[0].accel_raw[0], -2000);
}

TEST(DvxplorerWire, subsample_none_keeps_the_other_bits_and_counts_the_lite_from_one) {
  namespace x = horizon::protocol::dvxplorer;
  EXPECT_EQ(x::subsample_none(x::kChipDvxplorer, 0xFF), 0xC0);
  EXPECT_EQ(x::subsample_none(x::kChipDvxplorerLite, 0x00), 0x09);
  EXPECT_STREQ(x::model_name(x::kChipDvxplorerLite), "DVXplorer Lite");
  EXPECT_EQ(x::model_name(5), nullptr);
}

}  // namespace
