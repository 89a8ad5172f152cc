// horizon's ROS 2 writers (sqlite3 and MCAP, libcaer and evt3) round-trip events, IMU samples
// and triggers; an MCAP file without its summary reads by linear scan.
#include <gtest/gtest.h>

#include <cstring>

#include "horizon/io/writer.hpp"

#include "horizon/io/event_reader.hpp"
#include "horizon/io/summary.hpp"
#include "ros_test_util.hpp"

namespace {

using namespace rostest;

Recording recording(std::int64_t t0) {
  Recording r;
  r.events = random_events(30000, 346, 260, 77, t0);
  std::mt19937_64 rng(5);
  for (std::int64_t t = t0; t < r.events.back().t_us; t += 1000) {
    io::ImuSample s;
    s.t_us = t;
    for (std::size_t k = 0; k < 3; ++k) {
      s.accel_g[k] =
          static_cast<float>(static_cast<int>(rng() % 2000) - 1000) / 512.0f + 0.001f * static_cast<float>(k);
      s.gyro_dps[k] = static_cast<float>(static_cast<int>(rng() % 2000) - 1000) / 7.0f;
    }
    r.imu.push_back(s);  // temperature NaN: sensor_msgs/Imu has none
  }
  for (std::int64_t t = t0 + 7; t < r.events.back().t_us; t += 3333)
    r.triggers.push_back({t, static_cast<std::uint8_t>(t % 3), static_cast<std::uint8_t>(t & 1)});
  return r;
}

TEST(Rosbag2Writer, sqlite_and_mcap_with_libcaer_and_evt3_round_trip_everything) {
  const auto d = temp_dir();
  struct W {
    io::OutputFormat f;
    const char* ext;
    const char* encoding;
    const char* codec;
    std::int64_t t0;
  };
  for (const W w : {W{io::OutputFormat::kRosBag2Sqlite, ".db3", "libcaer", "", 1'700'000'000'000'000},
                    W{io::OutputFormat::kRosBag2Mcap, ".mcap", "libcaer", "zstd", 1'700'000'000'000'000},
                    W{io::OutputFormat::kRosBag2Mcap, ".mcap", "libcaer", "lz4", 1'700'000'000'000'000},
                    W{io::OutputFormat::kRosBag2Mcap, ".mcap", "evt3", "none", 1000},
                    W{io::OutputFormat::kRosBag2Sqlite, ".db3", "evt3", "", 20'000'000}}) {
    const auto r = recording(w.t0);
    const auto p = d / (std::string(w.encoding) + "_" + w.codec + w.ext);
    io::WriterOptions o;
    o.geometry = {346, 260};
    o.layout = w.encoding;
    o.codec = w.codec;
    write_batches(*io::open_writer(w.f, p, o), r, 10000);
    auto rd = io::open_reader(p);
    const auto a = read_all(*rd);
    EXPECT_EQ(a.last, io::ReadStatus::kEnd) << p;
    EXPECT_TRUE(rd->errors().empty()) << p;
    EXPECT_EQ(rd->info().geometry.width, 346);
    std::int64_t shift = 0;
    if (std::string(w.encoding) == "evt3") shift = (w.t0 >> 24) << 24;
    ASSERT_EQ(a.events.size(), r.events.size()) << p;
    for (std::size_t i = 0; i < a.events.size(); ++i) {
      auto e = r.events[i];
      e.t_us -= shift;
      ASSERT_EQ(a.events[i], e) << p << " event " << i;
    }
    ASSERT_EQ(a.imu.size(), r.imu.size()) << p;
    for (std::size_t i = 0; i < a.imu.size(); ++i) {
      EXPECT_EQ(a.imu[i].t_us, r.imu[i].t_us);
      EXPECT_EQ(a.imu[i].accel_g, r.imu[i].accel_g);
      EXPECT_EQ(a.imu[i].gyro_dps, r.imu[i].gyro_dps);
    }
    ASSERT_EQ(a.triggers.size(), r.triggers.size()) << p;
    for (std::size_t i = 0; i < a.triggers.size(); ++i) {
      auto t = r.triggers[i];
      t.t_us -= shift;
      EXPECT_EQ(a.triggers[i], t) << p << " trigger " << i;
    }
    const auto s = io::summarize(*io::open_reader(p));
    EXPECT_TRUE(s.complete) << p;
    EXPECT_GE(s.streams.size(), std::string(w.encoding) == "evt3" ? 2u : 3u) << p;  // evt3 carries triggers inline
  }
}

TEST(Rosbag2Writer, mcap_without_its_summary_reads_by_linear_scan) {
  const auto d = temp_dir();
  const auto r = recording(1'000'000);
  const auto p = d / "full.mcap";
  io::WriterOptions o;
  o.geometry = {346, 260};
  auto w = io::open_writer(io::OutputFormat::kRosBag2Mcap, p, o);
  w->write(r.events, r.imu, r.triggers, horizon::events::kUnknownHostTime);
  w->close();
  auto full = read_file(p);
  // Keep everything up to and including Data End (opcode 0x0F, 4-byte body); append an empty Footer.
  std::size_t end = 0;
  for (std::size_t at = 8; at + 9 <= full.size();) {
    std::uint64_t n = 0;
    std::memcpy(&n, full.data() + at + 1, 8);
    if (std::to_integer<int>(full[at]) == 0x0F) {
      end = at + 9 + n;
      break;
    }
    at += 9 + n;
  }
  ASSERT_GT(end, 0u);
  full.resize(end);
  Bytes tail;
  tail.le<std::uint8_t>(0x02).le<std::uint64_t>(20).le<std::uint64_t>(0).le<std::uint64_t>(0).le<std::uint32_t>(0);
  tail.raw(Mcap::magic());
  full.insert(full.end(), tail.b.begin(), tail.b.end());
  write_file(d / "linear.mcap", full);
  auto a = io::open_reader(p), b = io::open_reader(d / "linear.mcap");
  EXPECT_EQ(a->info().attributes.at("mcap_read"), "summary index");
  EXPECT_EQ(b->info().attributes.at("mcap_read"), "linear scan");
  const auto ra = read_all(*a), rb = read_all(*b);
  EXPECT_TRUE(ra.events == rb.events);
  EXPECT_EQ(ra.events.size(), r.events.size());
  EXPECT_EQ(ra.imu.size(), rb.imu.size());
  EXPECT_TRUE(ra.triggers == rb.triggers);
}

}  // namespace
