// tests/io/reader_base_test.cpp — the checks every reader shares (src/io/readers.hpp).
#include <gtest/gtest.h>

#include "io/readers.hpp"

namespace {

namespace io = horizon::io;

struct Probe final : io::detail::ReaderBase {
  explicit Probe(horizon::events::SensorGeometry g) : ReaderBase({}, io::Format::kRosBag1, "probe") {
    info_.geometry = g;
    info_.geometry_known = true;
  }
  io::ReadStatus next(io::Batch&) override { return io::ReadStatus::kEnd; }
  bool add(io::Batch& b, int x, int y) { return emit_inside(b, 1, x, y, 1); }
};

// Fuzz finding (fuzz_rosbag1): a dvs_msgs/EventArray declaring a height of 43,264 rows made that
// the recording's size, and an event at y = 40,000 — inside it — came out at y = −25,536 (an
// Event holds 16-bit signed coordinates). Such an address is out of range whatever the size.
TEST(ReaderBase, an_address_beyond_what_an_event_holds_is_dropped_even_inside_a_huge_geometry) {
  Probe r({240, 43264});
  io::Batch b;
  EXPECT_TRUE(r.add(b, 5, 32767));
  EXPECT_FALSE(r.add(b, 5, 40000));
  EXPECT_FALSE(r.add(b, 5, 43263));
  EXPECT_FALSE(r.add(b, -1, 5));
  ASSERT_EQ(b.events.size(), 1U);
  EXPECT_EQ(b.events[0].y, 32767);
  EXPECT_EQ(r.violations().at("address_out_of_range"), 3U);
}

}  // namespace
