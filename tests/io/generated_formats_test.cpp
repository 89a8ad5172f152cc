// Formats without a real file in ../shared/data, built byte by byte here:
// AEDAT 3.1 and ROS 1 bags (uncompressed, lz4 and bz2 chunks); plus bad-input
// cases for every reader (violation kind and byte offset asserted).
#include <bzlib.h>
#include <gtest/gtest.h>
#include <lz4frame.h>
#include <sys/resource.h>

#include "horizon/io/event_reader.hpp"
#include "horizon/io/summary.hpp"
#include "test_util.hpp"

namespace {

using namespace iotest;
namespace io = horizon::io;

// ------------------------------------------------------------------ AEDAT 3.1

std::vector<std::byte> aedat31(const std::vector<Event>& ev, std::size_t per_packet, bool with_imu) {
  Bytes f;
  f.str(
      "#!AER-DAT3.1\r\n#Format: RAW\r\n#Source 1: DAVIS240C\r\n#Start-Time: 2020-01-01 00:00:00 "
      "(TZ+0000)\r\n#!END-HEADER\r\n");
  for (std::size_t i = 0; i < ev.size(); i += per_packet) {
    const std::size_t n = std::min(per_packet, ev.size() - i);
    const auto overflow = static_cast<std::int32_t>(ev[i].t_us >> 31);
    f.le<std::int16_t>(1).le<std::int16_t>(1).le<std::int32_t>(8).le<std::int32_t>(4).le<std::int32_t>(overflow);
    f.le<std::int32_t>(static_cast<std::int32_t>(n + 1))
        .le<std::int32_t>(static_cast<std::int32_t>(n + 1))
        .le<std::int32_t>(static_cast<std::int32_t>(n));
    for (std::size_t k = i; k < i + n; ++k) {
      const auto& e = ev[k];
      const std::uint32_t data = (static_cast<std::uint32_t>(e.x) << 17) | (static_cast<std::uint32_t>(e.y) << 2) |
                                 (static_cast<std::uint32_t>(e.polarity) << 1) | 1u;
      f.le<std::uint32_t>(data).le<std::int32_t>(static_cast<std::int32_t>(e.t_us & 0x7FFFFFFF));
    }
    f.le<std::uint32_t>(0x10u << 2).le<std::int32_t>(0);  // one invalid event (valid bit clear)
    if (with_imu) {
      f.le<std::int16_t>(3).le<std::int16_t>(1).le<std::int32_t>(36).le<std::int32_t>(4).le<std::int32_t>(overflow);
      f.le<std::int32_t>(1).le<std::int32_t>(1).le<std::int32_t>(1);
      f.le<std::uint32_t>(1).le<std::int32_t>(static_cast<std::int32_t>(ev[i].t_us & 0x7FFFFFFF));
      for (float v : {0.f, 0.f, 1.f, 10.f, 20.f, 30.f, 25.f}) f.le<float>(v);
    }
    // A special packet (timestamp wrap marker) to be skipped.
    f.le<std::int16_t>(0).le<std::int16_t>(1).le<std::int32_t>(8).le<std::int32_t>(4).le<std::int32_t>(overflow);
    f.le<std::int32_t>(1).le<std::int32_t>(1).le<std::int32_t>(1).le<std::uint32_t>(1).le<std::int32_t>(0);
  }
  return f.b;
}

TEST(Aedat31, reads_polarity_and_imu_packets_across_ts_overflow) {
  const auto dir = temp_dir();
  auto ev = random_events(5000, 240, 180, 11, (std::int64_t{1} << 31) - 20000);  // crosses 2^31 µs
  // Packets must not straddle an overflow boundary: split them where it changes.
  const auto p = dir / "a.aedat";
  write_file(p, aedat31(ev, 1, true));
  EXPECT_EQ(io::detect_format(p), io::Format::kAedat31);
  auto r = io::open_reader(p);
  EXPECT_EQ(r->info().camera, "DAVIS240C");
  EXPECT_EQ(r->info().geometry, horizon::events::kDavis240);
  const auto a = read_all(*r);
  EXPECT_TRUE(a.events == ev);
  ASSERT_EQ(a.imu.size(), ev.size());
  EXPECT_FLOAT_EQ(a.imu[0].gyro_dps[2], 30.f);
  EXPECT_EQ(r->skipped().at("special_packets"), ev.size());
}

TEST(Aedat31, truncated_packet_names_its_offset_and_keeps_earlier_events) {
  const auto dir = temp_dir();
  const auto ev = random_events(1000, 240, 180, 12);
  auto b = aedat31(ev, 100, false);
  const std::size_t header = b.size() - 10 * (28 + 101 * 8 + 36);
  b.resize(b.size() - 500);  // cut inside the last polarity packet
  const auto p = dir / "t.aedat";
  write_file(p, b);
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  EXPECT_EQ(a.last, io::ReadStatus::kError);
  EXPECT_EQ(a.events.size(), 900u);
  ASSERT_EQ(r->errors().size(), 1u);
  EXPECT_EQ(r->errors()[0].offset, header + 9 * (28 + 101 * 8 + 36));
}

// Fuzz finding (fuzz_aedat31, 5-minute run): a polarity packet header with eventCapacity 0 and
// eventSize 0x45230008 passed the "payload within the file" check (0 × size = 0 bytes) and the
// reader then allocated and zeroed one eventSize-byte record buffer (1.1 GiB, 22 s under ASan).
// Records are now read through a fixed 36-byte buffer and their extra bytes skipped. Also
// checks that records larger than the decoded fields (eventSize 16 / 40) and unused slots
// (eventNumber < eventCapacity) are skipped correctly.
TEST(Aedat31, huge_event_size_with_zero_capacity_allocates_nothing) {
  Bytes f;
  f.str("#!AER-DAT3.1\r\n#Source 1: DAVIS240C\r\n#!END-HEADER\r\n");
  auto header = [&](std::int16_t type, std::int32_t size, std::int32_t capacity, std::int32_t number) {
    f.le<std::int16_t>(type).le<std::int16_t>(1).le<std::int32_t>(size).le<std::int32_t>(4).le<std::int32_t>(0);
    f.le<std::int32_t>(capacity).le<std::int32_t>(number).le<std::int32_t>(number);
  };
  header(1, 0x7FFFFFF0, 0, 0);  // the crasher's shape, eventSize near INT32_MAX
  header(1, 0x45230008, 0, 0);  // the crasher's exact eventSize
  header(1, 16, 3, 2);          // two 16-byte records + one unused slot
  for (std::uint32_t k = 0; k < 3; ++k) {
    const std::uint32_t data = (10u + k) << 17 | (20u + k) << 2 | (k & 1u) << 1 | 1u;
    f.le<std::uint32_t>(data)
        .le<std::int32_t>(static_cast<std::int32_t>(100 + k))
        .le<std::uint64_t>(0xFFFFFFFFFFFFFFFFull);
  }
  header(3, 40, 1, 1);  // one IMU6 record with 4 extra bytes
  f.le<std::uint32_t>(1).le<std::int32_t>(105);
  for (float v : {0.f, 0.f, 1.f, 10.f, 20.f, 30.f, 25.f}) f.le<float>(v);
  f.le<std::uint32_t>(0xFFFFFFFFu);
  const auto p = temp_dir() / "huge.aedat";
  write_file(p, f.b);

  rusage before{};
  ::getrusage(RUSAGE_SELF, &before);
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  rusage after{};
  ::getrusage(RUSAGE_SELF, &after);
  EXPECT_EQ(a.last, io::ReadStatus::kEnd);
  EXPECT_TRUE(r->errors().empty());
  ASSERT_EQ(a.events.size(), 2u);
  EXPECT_EQ(a.events[0], (Event{100, 10, 20, 0}));
  EXPECT_EQ(a.events[1], (Event{101, 11, 21, 1}));
  ASSERT_EQ(a.imu.size(), 1u);
  EXPECT_EQ(a.imu[0].t_us, 105);
  EXPECT_FLOAT_EQ(a.imu[0].gyro_dps[2], 30.f);
  EXPECT_FLOAT_EQ(a.imu[0].temperature_c, 25.f);
  // The old reader's peak RSS grew by the 1.1–2 GiB record buffer; reading 200 bytes needs none.
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 256L * 1024);  // ru_maxrss is in KiB
}

// Fuzz finding (fuzz_aedat4, UBSan): an AEDAT 4.0 file declaring a 0-byte IOHeader made the
// reader call BufferedInput::read(empty_vector.data(), 0), i.e. memcpy(nullptr, src, 0), which
// is undefined behaviour. A zero-length read is now a no-op that succeeds. (Under the asan
// preset, -fno-sanitize-recover=undefined turns the old behaviour into a test failure.)
TEST(ByteSource, zero_length_read_into_null_is_a_no_op) {
  const std::vector<std::byte> bytes{std::byte{1}, std::byte{2}};
  io::MemorySource src(bytes, "mem");
  io::BufferedInput in(src);
  std::vector<std::byte> empty;
  EXPECT_TRUE(in.read(empty.data(), 0));
  EXPECT_EQ(in.offset(), 0u);
  std::byte b[2];
  EXPECT_TRUE(in.read(b, 2));
  EXPECT_TRUE(in.read(empty.data(), 0));  // at the end, too
  EXPECT_EQ(b[1], std::byte{2});
  EXPECT_TRUE(in.at_end());
  // Fuzz finding (fuzz_capture, UBSan): MemorySource::read_at into an empty span did
  // memcpy(nullptr, src, 0) when the offset was inside the source.
  EXPECT_EQ(src.read_at(0, std::span<std::byte>()), 0u);
  EXPECT_EQ(src.read_at(1, std::span<std::byte>(empty)), 0u);
}

TEST(Aedat4, zero_size_io_header_is_a_clear_error) {
  Bytes f;
  f.str("#!AER-DAT4.0\r\n").le<std::uint32_t>(0);  // IOHeader of 0 bytes, then nothing
  const auto p = temp_dir() / "empty_header.aedat4";
  write_file(p, f.b);
  try {
    auto r = io::open_reader(p);
    (void)read_all(*r);  // a reader that accepts it must still not crash
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("empty_header.aedat4"), std::string::npos) << e.what();
  }
}

// ------------------------------------------------------------------ ROS 1 bag

namespace ros1 = horizon::test::ros1;

std::vector<std::byte> event_array_msg(std::span<const Event> ev, std::uint32_t seq) {
  return ros1::event_array(ev, seq, static_cast<std::uint32_t>(ev.front().t_us / 1000000), "dvs");
}

std::vector<std::byte> imu_msg(std::int64_t t_us) {
  Bytes m;
  m.le<std::uint32_t>(0)
      .le<std::uint32_t>(static_cast<std::uint32_t>(t_us / 1000000))
      .le<std::uint32_t>(static_cast<std::uint32_t>(t_us % 1000000 * 1000));
  m.le<std::uint32_t>(3).str("imu");
  for (int i = 0; i < 4 + 9; ++i) m.le<double>(0.0);
  for (double v : {0.1, 0.2, 0.5}) m.le<double>(v);
  for (int i = 0; i < 9; ++i) m.le<double>(0.0);
  for (double v : {0.0, 0.0, 9.80665}) m.le<double>(v);
  for (int i = 0; i < 9; ++i) m.le<double>(0.0);
  return m.b;
}

// A bag as rosbag writes it: header record, chunks (connection + messages), index section.
std::vector<std::byte> make_bag(const std::vector<Event>& ev, const std::string& compression, std::size_t per_msg) {
  Bytes out;
  out.str("#ROSBAG V2.0\n");
  ros1::record(out,
               ros1::fields({{"op", ros1::u8(3)},
                             {"index_pos", ros1::u64(0)},
                             {"conn_count", ros1::u32(2)},
                             {"chunk_count", ros1::u32(1)}}),
               std::vector<std::byte>(4000, std::byte{' '}));
  auto conn = [](std::uint32_t id, const char* topic, const char* type, const char* md5) {
    Bytes c;
    ros1::record(c, ros1::fields({{"op", ros1::u8(7)}, {"conn", ros1::u32(id)}, {"topic", ros1::s(topic)}}),
                 ros1::fields({{"topic", ros1::s(topic)},
                               {"type", ros1::s(type)},
                               {"md5sum", ros1::s(md5)},
                               {"message_definition", ros1::s("...")}})
                     .b);
    return c;
  };
  for (std::size_t chunk0 = 0; chunk0 < ev.size(); chunk0 += 4 * per_msg) {
    Bytes inner;
    if (chunk0 == 0) {
      inner.raw(conn(0, "/dvs/events", "dvs_msgs/EventArray", "5e8beee5a6c107e504c2e78903c224b8").b);
      inner.raw(conn(1, "/dvs/imu", "sensor_msgs/Imu", "6a62c6daae103f4ff57a132d6f95cec2").b);
    }
    for (std::size_t i = chunk0; i < std::min(ev.size(), chunk0 + 4 * per_msg); i += per_msg) {
      const std::span<const Event> part(ev.data() + i, std::min(per_msg, ev.size() - i));
      const auto t = static_cast<std::uint64_t>(part.front().t_us);
      ros1::record(inner, ros1::fields({{"op", ros1::u8(2)}, {"conn", ros1::u32(0)}, {"time", ros1::u64(t)}}),
                   event_array_msg(part, static_cast<std::uint32_t>(i)));
      ros1::record(inner, ros1::fields({{"op", ros1::u8(2)}, {"conn", ros1::u32(1)}, {"time", ros1::u64(t)}}),
                   imu_msg(part.back().t_us));
    }
    std::vector<std::byte> data = inner.b;
    if (compression == "lz4") {
      LZ4F_preferences_t prefs{};
      std::vector<std::byte> c(LZ4F_compressFrameBound(inner.b.size(), &prefs));
      c.resize(LZ4F_compressFrame(c.data(), c.size(), inner.b.data(), inner.b.size(), &prefs));
      data = c;
    } else if (compression == "bz2") {
      std::vector<std::byte> c(inner.b.size() + inner.b.size() / 100 + 600);
      auto n = static_cast<unsigned int>(c.size());
      EXPECT_EQ(BZ2_bzBuffToBuffCompress(reinterpret_cast<char*>(c.data()), &n, reinterpret_cast<char*>(inner.b.data()),
                                         static_cast<unsigned int>(inner.b.size()), 9, 0, 30),
                BZ_OK);
      c.resize(n);
      data = c;
    }
    ros1::record(out,
                 ros1::fields({{"op", ros1::u8(5)},
                               {"compression", ros1::s(compression)},
                               {"size", ros1::u32(static_cast<std::uint32_t>(inner.b.size()))}}),
                 data);
    ros1::record(
        out,
        ros1::fields({{"op", ros1::u8(4)}, {"ver", ros1::u32(1)}, {"conn", ros1::u32(0)}, {"count", ros1::u32(0)}}),
        {});
  }
  const std::uint64_t index_pos = out.b.size();
  std::memcpy(out.b.data() + 13 + 4 + 8 + 4 + 10, &index_pos, 8);  // bag header field index_pos
  out.raw(conn(0, "/dvs/events", "dvs_msgs/EventArray", "5e8beee5a6c107e504c2e78903c224b8").b);
  out.raw(conn(1, "/dvs/imu", "sensor_msgs/Imu", "6a62c6daae103f4ff57a132d6f95cec2").b);
  ros1::record(out, ros1::fields({{"op", ros1::u8(6)}, {"ver", ros1::u32(1)}}), {});
  return out.b;
}

class RosBag1 : public ::testing::TestWithParam<const char*> {};

TEST_P(RosBag1, reads_event_arrays_and_imu_from_chunks) {
  const auto dir = temp_dir();
  const auto ev = random_events(3000, 240, 180, 21, 1'600'000'000'000'000);
  const auto p = dir / "x.bag";
  write_file(p, make_bag(ev, GetParam(), 250));
  EXPECT_EQ(io::detect_format(p), io::Format::kRosBag1);
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  EXPECT_EQ(a.last, io::ReadStatus::kEnd);
  EXPECT_TRUE(a.events == ev);
  EXPECT_EQ(a.imu.size(), 12u);
  ASSERT_FALSE(a.imu.empty());
  EXPECT_NEAR(a.imu[0].accel_g[2], 1.0, 1e-6);
  EXPECT_NEAR(a.imu[0].gyro_dps[2], 0.5 * 180 / M_PI, 1e-4);
  EXPECT_EQ(r->info().geometry, horizon::events::kDavis240);
  EXPECT_EQ(r->info().attributes.at("topic"), "/dvs/events");
}

INSTANTIATE_TEST_SUITE_P(Compression, RosBag1, ::testing::Values("none", "lz4", "bz2"));

TEST(RosBag1Bad, corrupt_lz4_chunk_names_the_chunk_offset) {
  const auto dir = temp_dir();
  const auto ev = random_events(2000, 240, 180, 22, 1'600'000'000'000'000);
  auto b = make_bag(ev, "lz4", 250);
  // Find the second record (first chunk): header length at 13.
  std::uint32_t hl = 0, dl = 0;
  std::memcpy(&hl, b.data() + 13, 4);
  std::memcpy(&dl, b.data() + 13 + 4 + hl, 4);
  const std::size_t first_chunk = 13 + 4 + hl + 4 + dl;
  std::uint32_t chl = 0;
  std::memcpy(&chl, b.data() + first_chunk, 4);
  b[first_chunk + 4 + chl + 4] ^= std::byte{0xFF};  // the LZ4 frame magic
  const auto p = dir / "bad.bag";
  write_file(p, b);
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  EXPECT_EQ(a.last, io::ReadStatus::kError);
  ASSERT_EQ(r->errors().size(), 1u);
  EXPECT_EQ(r->errors()[0].offset, first_chunk);
  // With keep_going the later chunks are still read.
  io::ReaderOptions o;
  o.keep_going = true;
  auto r2 = io::open_reader(p, o);
  const auto a2 = read_all(*r2);
  EXPECT_EQ(a2.last, io::ReadStatus::kEnd);
  EXPECT_EQ(a2.events.size(), 1000u);  // chunk 1 of 2 lost
}

// ------------------------------------------------------------------ bad input, other readers

TEST(BadInput, truncated_aedat4_packet_keeps_earlier_packets_and_names_offset) {
  const fs::path src = fs::path(HORIZON_SHARED_DATA_DIR) / "dvxplorer/sample.aedat4";
  if (!fs::exists(src)) GTEST_SKIP();
  auto b = read_file(src);
  b.resize(b.size() / 2);
  const auto p = temp_dir() / "cut.aedat4";
  write_file(p, b);
  auto r = io::open_reader(p);
  const auto s = io::summarize(*r);
  EXPECT_FALSE(s.complete);
  EXPECT_GT(s.events, 10000u);
  EXPECT_LT(s.events, 111954u);
  ASSERT_EQ(r->errors().size(), 1u);
  EXPECT_NE(r->errors()[0].expected.find("truncated"), std::string::npos);
  EXPECT_LT(r->errors()[0].offset, b.size());
  EXPECT_GT(r->errors()[0].offset, b.size() - 40000);
}

TEST(BadInput, corrupt_lz4_in_aedat4_is_reported_and_skipped_with_keep_going) {
  const fs::path src = fs::path(HORIZON_SHARED_DATA_DIR) / "dvxplorer/sample.aedat4";
  if (!fs::exists(src)) GTEST_SKIP();
  auto b = read_file(src);
  // Corrupt the middle of the file (inside some packet's LZ4 data).
  for (std::size_t i = 0; i < 64; ++i) b[b.size() / 2 + i] = std::byte{0xFF};
  const auto p = temp_dir() / "bad.aedat4";
  write_file(p, b);
  auto strict = io::open_reader(p);
  const auto s1 = io::summarize(*strict);
  ASSERT_FALSE(strict->errors().empty());
  EXPECT_NE(strict->errors()[0].expected.find("LZ4"), std::string::npos);
  io::ReaderOptions o;
  o.keep_going = true;
  auto lenient = io::open_reader(p, o);
  const auto s2 = io::summarize(*lenient);
  EXPECT_GT(s2.events, s1.events);
  EXPECT_LT(s2.events, 111954u);
}

TEST(BadInput, ecd_bad_line_offset_and_keep_going) {
  const auto p = temp_dir() / "events.txt";
  write_file(p, std::string("0.000001000 1 2 1\r\n0.000002000 3 4 0\r\n0.00000x 5 6 1\r\n0.000004000 7 8 1\r\n"));
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  EXPECT_EQ(a.events.size(), 2u);
  EXPECT_EQ(a.last, io::ReadStatus::kError);
  ASSERT_EQ(r->errors().size(), 1u);
  EXPECT_EQ(r->errors()[0].offset, 38u);
  io::ReaderOptions o;
  o.keep_going = true;
  auto r2 = io::open_reader(p, o);
  const auto a2 = read_all(*r2);
  ASSERT_EQ(a2.events.size(), 3u);
  EXPECT_EQ(a2.events[2].t_us, 4);
}

TEST(BadInput, evt3_odd_tail_and_evt2_partial_word) {
  const auto dir = temp_dir();
  Bytes e3;
  e3.str("% evt 3.0\n% format EVT3;height=720;width=1280\n");
  const std::size_t data = e3.b.size();
  e3.le<std::uint16_t>(0x8001).le<std::uint16_t>(0x6005).le<std::uint16_t>(0x0010).le<std::uint16_t>(0x2800 | 7);
  e3.le<std::uint16_t>(0x3000 | 100).le<std::uint16_t>(0x4000 | 0x5);  // vector: x 100 and 102, OFF
  e3.b.push_back(std::byte{0x12});
  write_file(dir / "a.raw", e3.b);
  auto r = io::open_reader(dir / "a.raw");
  const auto a = read_all(*r);
  ASSERT_EQ(a.events.size(), 3u);
  EXPECT_EQ(a.events[0].t_us, (1 << 12) | 5);
  EXPECT_EQ(a.events[0].x, 7);
  EXPECT_EQ(a.events[0].polarity, 1);
  EXPECT_EQ(a.events[2].x, 102);
  EXPECT_EQ(r->info().geometry.width, 1280);
  ASSERT_EQ(r->errors().size(), 1u);
  EXPECT_EQ(r->errors()[0].offset, data + 12);

  Bytes e2;
  e2.str("% evt 2.0\n% geometry 640x480\n");
  e2.le<std::uint32_t>(0x80000001u).le<std::uint32_t>((1u << 28) | (3u << 22) | (10u << 11) | 20u);
  e2.le<std::uint32_t>((0u << 28) | (4u << 22) | (700u << 11) | 20u);  // x out of range
  e2.b.resize(e2.b.size() + 2);
  write_file(dir / "b.raw", e2.b);
  auto r2 = io::open_reader(dir / "b.raw");
  const auto b2 = read_all(*r2);
  ASSERT_EQ(b2.events.size(), 1u);
  EXPECT_EQ(b2.events[0].t_us, 64 + 3);
  EXPECT_EQ(r2->violations().at("address_out_of_range"), 1u);
  EXPECT_EQ(r2->errors().size(), 1u);
}

TEST(BadInput, unknown_format_names_the_file) {
  const auto p = temp_dir() / "mystery.bin";
  write_file(p, std::string("\x01\x02\x03 not an event file"));
  try {
    io::open_reader(p);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("mystery.bin"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("byte 0"), std::string::npos);
  }
}

TEST(BadInput, mislabelled_format_override_fails_with_offset) {
  const fs::path src = fs::path(HORIZON_SHARED_DATA_DIR) / "prophesee/evt2_sample.raw";
  if (!fs::exists(src)) GTEST_SKIP();
  io::ReaderOptions o;
  o.format = io::Format::kAedat4;
  EXPECT_THROW(io::open_reader(src, o), std::runtime_error);
}

TEST(Detection, content_not_name_decides) {
  const fs::path src = fs::path(HORIZON_SHARED_DATA_DIR) / "ecd-text/boxes_rotation/events.txt";
  if (!fs::exists(src)) GTEST_SKIP();
  const auto p = temp_dir() / "looks_like.aedat4";
  fs::copy_file(src, p, fs::copy_options::overwrite_existing);
  EXPECT_EQ(io::detect_format(p), io::Format::kEcdText);
  EXPECT_EQ(io::detect_format(src.parent_path()), io::Format::kEcdText);
}

TEST(Ecd, side_files_calib_imu_groundtruth) {
  const auto dir = temp_dir();
  write_file(dir / "events.txt", std::string("1.000000000 1 2 1\n1.000500000 3 4 0\n1.002000000 5 6 1\n"));
  write_file(dir / "calib.txt", std::string("199.0 199.5 120.0 90.0 -0.3 0.1 0 0 0\n"));
  write_file(dir / "imu.txt",
             std::string("1.0001 0 0 9.80665 0 0 1.0\n1.0011 0 0 9.80665 0 0 1.0\n1.0021 0 0 9.8 0 0 1.0\n"));
  write_file(dir / "groundtruth.txt", std::string("1.0 0 0 0 0 0 0 1\n1.001 0 0 0 0 0 0.0087265 0.99996\n"));
  auto r = io::open_reader(dir);
  ASSERT_TRUE(r->info().calibration.has_value());
  EXPECT_DOUBLE_EQ((*r->info().calibration)[1], 199.5);
  EXPECT_EQ(r->ground_truth().size(), 2u);
  const auto a = read_all(*r);
  EXPECT_EQ(a.events.size(), 3u);
  ASSERT_EQ(a.imu.size(), 3u);
  EXPECT_NEAR(a.imu[0].accel_g[2], 1.0, 1e-6);
  EXPECT_NEAR(a.imu[0].gyro_dps[2], 57.29578, 1e-3);
}

}  // namespace
