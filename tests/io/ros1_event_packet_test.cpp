// event_camera_msgs/EventPacket (and event_array_msgs/EventArray) of every codec encoding in
// hand-built ROS 1 bags; an encoding horizon does not know is named and makes the recording
// incomplete.
#include <gtest/gtest.h>

#include <algorithm>

#include "horizon/io/event_reader.hpp"
#include "horizon/io/summary.hpp"
#include "ros_test_util.hpp"

namespace {

using namespace rostest;

TEST(RosEventPacket, every_encoding_in_a_ros1_bag_as_event_packet_and_event_array) {
  const auto d = temp_dir();
  for (const char* type : {"event_camera_msgs/EventPacket", "event_array_msgs/EventArray"})
    for (const auto& c : cases()) {
      SCOPED_TRACE(type);
      Ros1Bag bag;
      bag.connection(0, "/event_camera/events", type);
      bag.connection(1, "/camera/image", "sensor_msgs/Image");
      bag.message(0, packet_ros1(c.encoding, c.time_base, c.payload));
      bag.message(1, std::vector<std::byte>(10));
      const auto p = d / (c.encoding + ".bag");
      write_file(p, bag.out.b);
      expect_case(p, c);
      auto r = io::open_reader(p);
      const auto s = io::summarize(*r);
      EXPECT_TRUE(s.complete);  // the image topic is named, not event data
      EXPECT_EQ(r->skipped().at("topic /camera/image (sensor_msgs/Image) messages"), 1u);
    }
}

// Issue-14 row: a ROS 1 bag of EventPacket gave 0 events, complete, no error. An encoding
// horizon does not know is named and makes the recording incomplete; nothing else: an error.
TEST(RosEventPacket, unknown_encoding_is_named_and_incomplete) {
  const auto d = temp_dir();
  Ros1Bag bag;
  bag.connection(0, "/events", "event_array_msgs/EventArray");
  bag.message(0, packet_ros1("evt4", 0, words({1, 2, 3})));
  write_file(d / "x.bag", bag.out.b);
  auto r = io::open_reader(d / "x.bag");
  const auto s = io::summarize(*r);
  EXPECT_FALSE(s.complete);
  EXPECT_TRUE(r->skipped_event_data());
  EXPECT_EQ(r->skipped().count("encoding evt4 (topic /events) messages"), 1u);
  EXPECT_TRUE(std::any_of(r->warnings().begin(), r->warnings().end(),
                          [](const std::string& w) { return w.find("evt4") != std::string::npos; }));
  EXPECT_FALSE(s.problems.empty());
}

}  // namespace
