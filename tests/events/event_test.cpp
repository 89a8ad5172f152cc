#include <gtest/gtest.h>

#include "horizon/events/event_packet.hpp"
#include "horizon/events/sensor_geometry.hpp"

namespace horizon::events {
namespace {

TEST(SensorGeometry, centre_is_between_middle_pixels) {
  EXPECT_DOUBLE_EQ(kDavis240.cx(), 119.5);
  EXPECT_DOUBLE_EQ(kDavis240.cy(), 89.5);
  EXPECT_TRUE(kDavis240.contains(239, 179));
  EXPECT_FALSE(kDavis240.contains(240, 0));
  EXPECT_FALSE(kDavis240.contains(0, -1));
}

TEST(EventPacket, reports_newest_time_and_unknown_arrival) {
  const Event evs[] = {{10, 1, 2, 1}, {12, 3, 4, 0}};
  EventPacket p{evs};
  EXPECT_EQ(p.size(), 2U);
  EXPECT_EQ(p.last_t_us(), 12);
  EXPECT_FALSE(p.has_arrival());
}

}  // namespace
}  // namespace horizon::events
