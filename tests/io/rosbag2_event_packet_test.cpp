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

// Fuzz finding (fuzz_rosbag2): each message is decoded against the size it declares, and the
// recording's size is the first one declared; a later message declaring a larger size delivered
// events outside the recording's. They are dropped as address_out_of_range.
TEST(RosEventPacket, events_outside_the_recordings_size_are_dropped_whatever_their_message_declares) {
  const auto d = temp_dir();
  Bytes a, b;
  a.le<std::uint64_t>(1000ull | (7ull << 32) | (8ull << 48) | (1ull << 63));  // mono: (7, 8) ON
  b.le<std::uint64_t>(1000ull | (200ull << 32) | (8ull << 48));               // (200, 8): inside 640 x 480 only
  b.le<std::uint64_t>(2000ull | (9ull << 32) | (6ull << 48));                 // (9, 6)
  const auto p = d / "sizes.db3";
  make_db3(p, {{"/events", "event_camera_msgs/msg/EventPacket"}},
           {{1, packet_cdr("mono", 2'000'000'000ull, a.b, 121, 128)}, {1, packet_cdr("mono", 3'000'000'000ull, b.b)}});
  auto r = io::open_reader(p);
  const auto all = read_all(*r);
  EXPECT_EQ(r->info().geometry, (horizon::events::SensorGeometry{121, 128}));
  ASSERT_EQ(all.events.size(), 2U);
  EXPECT_EQ(all.events[0].x, 7);
  EXPECT_EQ(all.events[1].x, 9);
  EXPECT_EQ(r->violations().at("address_out_of_range"), 1U);
}

// The second fuzz_rosbag2 finding: a first message declaring no size (0 x 0) is decoded unchecked;
// when a later message of the same batch makes the size known, the batch's earlier events outside it
// are dropped too (events of batches delivered before the size was known cannot be recalled).
TEST(RosEventPacket, a_size_known_mid_batch_applies_to_the_batchs_earlier_events) {
  const auto d = temp_dir();
  Bytes a, b;
  a.le<std::uint64_t>(1000ull | (200ull << 32) | (8ull << 48));               // (200, 8), no size declared
  b.le<std::uint64_t>(1000ull | (7ull << 32) | (8ull << 48) | (1ull << 63));  // (7, 8) in 121 x 128
  const auto p = d / "late_size.db3";
  make_db3(
      p, {{"/events", "event_camera_msgs/msg/EventPacket"}},
      {{1, packet_cdr("mono", 2'000'000'000ull, a.b, 0, 0)}, {1, packet_cdr("mono", 3'000'000'000ull, b.b, 121, 128)}});
  auto r = io::open_reader(p);
  const auto all = read_all(*r);
  EXPECT_EQ(r->info().geometry, (horizon::events::SensorGeometry{121, 128}));
  ASSERT_EQ(all.events.size(), 1U);
  EXPECT_EQ(all.events[0].x, 7);
  EXPECT_EQ(r->violations().at("address_out_of_range"), 1U);
}

}  // namespace
