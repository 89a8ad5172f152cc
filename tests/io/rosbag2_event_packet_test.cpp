// event_camera_msgs/EventPacket (and event_array_msgs/EventArray) of every codec encoding in
// sqlite3 rosbag2 tables and in hand-built MCAP files, linear and summary-indexed.
#include <gtest/gtest.h>

#include "horizon/io/event_reader.hpp"
#include "horizon/io/summary.hpp"
#include "ros_test_util.hpp"

namespace {

using namespace rostest;

TEST(RosEventPacket, every_encoding_in_a_sqlite_bag_and_as_event_array) {
  const auto d = temp_dir();
  for (const auto& c : cases())
    for (const char* type : {"event_camera_msgs/msg/EventPacket", "event_array_msgs/msg/EventArray"}) {
      const auto p = d / (c.encoding + ".db3");
      make_db3(p, {{"/events", type}}, {{1, packet_cdr(c.encoding, c.time_base, c.payload)}});
      expect_case(p, c);
    }
}

TEST(RosEventPacket, every_encoding_in_hand_built_mcap_linear_and_indexed) {
  const auto d = temp_dir();
  for (const auto& c : cases()) {
    const auto msg = packet_cdr(c.encoding, c.time_base, c.payload);
    {  // unchunked records, no summary: linear scan
      Mcap m;
      m.b.raw(Mcap::schema_channel("event_camera_msgs/msg/EventPacket", "/events").b);
      m.b.raw(Mcap::message(1, msg).b);
      m.end(false);
      const auto p = d / (c.encoding + "_linear.mcap");
      write_file(p, m.b.b);
      EXPECT_EQ(io::detect_format(p), io::Format::kMcap);
      expect_case(p, c);
      EXPECT_EQ(io::open_reader(p)->info().attributes.at("mcap_read"), "linear scan");
    }
    {  // one uncompressed chunk (uncompressed_crc 0 = not checked) found through its chunk index
      Mcap m;
      Bytes records;
      records.raw(Mcap::schema_channel("event_camera_msgs/msg/EventPacket", "/events").b);
      records.raw(Mcap::message(1, msg).b);
      Bytes chunk;
      chunk.le<std::uint64_t>(1).le<std::uint64_t>(1).le<std::uint64_t>(records.b.size()).le<std::uint32_t>(0);
      chunk.le<std::uint32_t>(0).le<std::uint64_t>(records.b.size()).raw(records.b);
      const std::uint64_t at = m.b.b.size();
      Mcap::rec(m.b, 0x06, chunk);
      m.end(true, at, m.b.b.size() - at);
      const auto p = d / (c.encoding + "_indexed.mcap");
      write_file(p, m.b.b);
      expect_case(p, c);
      EXPECT_EQ(io::open_reader(p)->info().attributes.at("mcap_read"), "summary index");
    }
  }
}

}  // namespace
