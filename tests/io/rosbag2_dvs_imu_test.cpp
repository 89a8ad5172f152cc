// dvs_msgs / prophesee_event_msgs EventArray and sensor_msgs/Imu, CDR built by hand, in
// sqlite3 and in MCAP (unchunked, and in chunks uncompressed, LZ4 frame and zstd with their
// CRC); the real libcaer rosbag2 recording's checksums.
#include <gtest/gtest.h>
#include <lz4frame.h>
#include <zstd.h>

#include <cmath>

#include "horizon/io/event_reader.hpp"
#include "horizon/io/summary.hpp"
#include "ros_test_util.hpp"

namespace {

using namespace rostest;

// CRC-32 (IEEE 802.3, reflected, as MCAP uses it), bit by bit.
std::uint32_t crc32(const std::vector<std::byte>& b) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (auto x : b) {
    c ^= std::to_integer<std::uint32_t>(x);
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

// dvs_msgs/msg/EventArray: header (stamp, frame_id), height, width, Event[] {x u16, y u16, ts
// (sec i32, nanosec u32), polarity bool}, each element aligned as its members are.
std::vector<std::byte> dvs_array_cdr() {
  Cdr c;
  c.put<std::int32_t>(100).put<std::uint32_t>(0).str("dvs");
  c.put<std::uint32_t>(180).put<std::uint32_t>(240).put<std::uint32_t>(4);
  c.put<std::uint16_t>(3).put<std::uint16_t>(4).put<std::int32_t>(100).put<std::uint32_t>(1'500).put<std::uint8_t>(1);
  c.put<std::uint16_t>(239).put<std::uint16_t>(179).put<std::int32_t>(100).put<std::uint32_t>(999'999'999);
  c.put<std::uint8_t>(0);
  c.put<std::uint16_t>(240).put<std::uint16_t>(0).put<std::int32_t>(101).put<std::uint32_t>(0).put<std::uint8_t>(1);
  c.put<std::uint16_t>(0).put<std::uint16_t>(0).put<std::int32_t>(101).put<std::uint32_t>(2'000).put<std::uint8_t>(0);
  return c.b.b;
}
// The events above: 1.5 µs floors to 1 µs; (240, 0) lies outside 240×180 and is dropped, counted.
const std::vector<Event> kDvsEvents = {{100'000'001, 3, 4, 1}, {100'999'999, 239, 179, 0}, {101'000'002, 0, 0, 0}};

// sensor_msgs/msg/Imu: header, orientation (4 f64) + covariance (9), angular_velocity (3, rad/s)
// + covariance, linear_acceleration (3, m/s²) + covariance; f64 aligned to 8.
std::vector<std::byte> imu_cdr(std::int32_t sec, std::uint32_t nsec) {
  Cdr c;
  c.put<std::int32_t>(sec).put<std::uint32_t>(nsec).str("imu");
  for (int i = 0; i < 4; ++i) c.put<double>(i == 3 ? 1.0 : 0.0);
  for (int i = 0; i < 9; ++i) c.put<double>(i == 0 ? -1.0 : 0.0);
  for (double v : {M_PI / 2, -M_PI, M_PI / 180}) c.put<double>(v);
  for (int i = 0; i < 9; ++i) c.put<double>(0.0);
  for (double v : {9.80665 * 0.5, -9.80665, 9.80665 * 2}) c.put<double>(v);
  for (int i = 0; i < 9; ++i) c.put<double>(0.0);
  return c.b.b;
}

void expect_dvs_and_imu(const fs::path& p, const std::string& what) {
  SCOPED_TRACE(what);
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  EXPECT_EQ(a.last, io::ReadStatus::kEnd);
  EXPECT_TRUE(r->errors().empty());
  EXPECT_TRUE(a.events == kDvsEvents) << a.events.size() << " events";
  EXPECT_EQ(r->violations().at("address_out_of_range"), 1u);
  ASSERT_EQ(a.imu.size(), 2u);
  EXPECT_EQ(a.imu[0].t_us, 100'000'500);
  EXPECT_EQ(a.imu[1].t_us, 101'000'000);
  for (const auto& s : a.imu) {
    EXPECT_FLOAT_EQ(s.gyro_dps[0], 90.0f);
    EXPECT_FLOAT_EQ(s.gyro_dps[1], -180.0f);
    EXPECT_FLOAT_EQ(s.gyro_dps[2], 1.0f);
    EXPECT_FLOAT_EQ(s.accel_g[0], 0.5f);
    EXPECT_FLOAT_EQ(s.accel_g[1], -1.0f);
    EXPECT_FLOAT_EQ(s.accel_g[2], 2.0f);
    EXPECT_TRUE(std::isnan(s.temperature_c));
  }
  EXPECT_FALSE(r->skipped_event_data());
  EXPECT_TRUE(io::summarize(*io::open_reader(p)).complete);
}

TEST(RosDvsArrayAndImu, hand_built_cdr_in_sqlite_and_in_every_mcap_chunk_compression) {
  const auto d = temp_dir();
  for (const char* type : {"dvs_msgs/msg/EventArray", "prophesee_event_msgs/msg/EventArray"}) {
    const auto db = d / "dvs.db3";
    make_db3(db, {{"/dvs/events", type}, {"/dvs/imu", "sensor_msgs/msg/Imu"}},
             {{2, imu_cdr(100, 500'000)}, {1, dvs_array_cdr()}, {2, imu_cdr(101, 0)}});
    expect_dvs_and_imu(db, std::string(type) + " sqlite3");
  }
  // The records of one MCAP data section: two schemas, two channels, three messages.
  Bytes records;
  records.raw(Mcap::schema_channel("dvs_msgs/msg/EventArray", "/dvs/events", 1, 1).b);
  records.raw(Mcap::schema_channel("sensor_msgs/msg/Imu", "/dvs/imu", 2, 2).b);
  records.raw(Mcap::message(100'000'500'000, imu_cdr(100, 500'000), 2).b);
  records.raw(Mcap::message(100'000'600'000, dvs_array_cdr(), 1).b);
  records.raw(Mcap::message(101'000'000'000, imu_cdr(101, 0), 2).b);
  {
    Mcap m;
    m.b.raw(records.b);
    m.end(false);
    write_file(d / "linear.mcap", m.b.b);
    expect_dvs_and_imu(d / "linear.mcap", "mcap, unchunked");
  }
  for (const std::string compression : {"", "lz4", "zstd"}) {
    std::vector<std::byte> packed = records.b;
    if (compression == "lz4") {
      LZ4F_preferences_t prefs{};
      packed.resize(LZ4F_compressFrameBound(records.b.size(), &prefs));
      packed.resize(LZ4F_compressFrame(packed.data(), packed.size(), records.b.data(), records.b.size(), &prefs));
    } else if (compression == "zstd") {
      packed.resize(ZSTD_compressBound(records.b.size()));
      packed.resize(ZSTD_compress(packed.data(), packed.size(), records.b.data(), records.b.size(), 3));
    }
    for (bool indexed : {false, true}) {
      Mcap m;
      Bytes chunk;
      chunk.le<std::uint64_t>(100'000'500'000).le<std::uint64_t>(101'000'000'000);
      chunk.le<std::uint64_t>(records.b.size()).le<std::uint32_t>(crc32(records.b));
      chunk.le<std::uint32_t>(static_cast<std::uint32_t>(compression.size())).str(compression);
      chunk.le<std::uint64_t>(packed.size()).raw(packed);
      const std::uint64_t at = m.b.b.size();
      Mcap::rec(m.b, 0x06, chunk);
      m.end(indexed, at, m.b.b.size() - at);
      const auto p = d / ("chunk_" + compression + (indexed ? "_indexed" : "_linear") + ".mcap");
      write_file(p, m.b.b);
      expect_dvs_and_imu(p, "mcap chunk '" + compression + (indexed ? "', summary index" : "', linear scan"));
      EXPECT_EQ(io::open_reader(p)->info().attributes.at("mcap_read"), indexed ? "summary index" : "linear scan");
      // One flipped bit in the chunk's records fails its CRC: a fault at the chunk, not wrong events.
      if (compression.empty()) {
        auto bad = m.b.b;
        bad[at + 9 + 8 + 8 + 8 + 4 + 4 + 8 + 40] ^= std::byte{0x10};
        write_file(d / "bad_crc.mcap", bad);
        auto r = io::open_reader(d / "bad_crc.mcap");
        const auto a = read_all(*r);
        EXPECT_EQ(a.last, io::ReadStatus::kError);
        ASSERT_FALSE(r->errors().empty());
        EXPECT_EQ(r->errors()[0].offset, at);
        EXPECT_FALSE(io::summarize(*io::open_reader(d / "bad_crc.mcap")).complete);
      }
    }
  }
}

TEST(Rosbag2Reader, real_libcaer_bag_checksums) {
  const fs::path p = fs::path(HORIZON_SHARED_DATA_DIR) / "ros2-bag/libcaer_rollover_0.db3";
  if (!fs::exists(p)) GTEST_SKIP();
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  std::uint64_t sx = 0, sy = 0, sp = 0;
  for (const auto& e : a.events)
    sx += static_cast<std::uint64_t>(e.x), sy += static_cast<std::uint64_t>(e.y), sp += e.polarity;
  // The README's sums of x, y and polarity over all events.
  EXPECT_EQ(sx, 111651612u);
  EXPECT_EQ(sy, 82801007u);
  EXPECT_EQ(sp, 181908u);
}

}  // namespace
