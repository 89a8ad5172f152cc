// EventWindow: eviction by count and by age, fixed slots.
#include "horizon/estimate/event_window.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace horizon::estimate {
namespace {

WindowEvent ev(std::int64_t t) {
  WindowEvent e;
  e.t_us = t;
  e.u_px = static_cast<float>(t);
  return e;
}

TEST(EventWindow, GIVEN_capacity_3_WHEN_5_events_pushed_THEN_the_2_oldest_are_evicted_in_order) {
  EventWindow w(3, 3000);
  std::vector<std::int64_t> evicted;
  std::vector<std::size_t> slots;
  auto cb = [&](std::size_t slot, const WindowEvent& e) {
    evicted.push_back(e.t_us);
    slots.push_back(slot);
  };
  std::vector<std::size_t> got;
  for (std::int64_t t = 1; t <= 5; ++t) got.push_back(w.push(ev(t), cb));
  EXPECT_EQ(evicted, (std::vector<std::int64_t>{1, 2}));
  EXPECT_EQ(got, (std::vector<std::size_t>{0, 1, 2, 0, 1}));  // a new event reuses the evicted slot
  EXPECT_EQ(slots, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(w.size(), 3U);
  EXPECT_EQ(w.oldest().t_us, 3);
  std::vector<std::int64_t> order;
  w.for_each([&](std::size_t, const WindowEvent& e) { order.push_back(e.t_us); });
  EXPECT_EQ(order, (std::vector<std::int64_t>{3, 4, 5}));
}

TEST(EventWindow, GIVEN_events_over_5ms_WHEN_evicting_at_a_3ms_window_THEN_only_the_recent_remain) {
  EventWindow w(80, 3000);
  auto none = [](std::size_t, const WindowEvent&) { FAIL() << "count eviction not expected"; };
  for (std::int64_t t = 0; t <= 5000; t += 500) w.push(ev(t), none);
  std::vector<std::int64_t> evicted;
  const std::size_t n = w.evict_expired(6000, [&](std::size_t, const WindowEvent& e) { evicted.push_back(e.t_us); });
  // Events older than 6000 − 3000 = 3000 leave; the one at exactly 3000 stays.
  EXPECT_EQ(n, 6U);
  EXPECT_EQ(evicted, (std::vector<std::int64_t>{0, 500, 1000, 1500, 2000, 2500}));
  EXPECT_EQ(w.size(), 5U);
  EXPECT_EQ(w.oldest().t_us, 3000);
  EXPECT_EQ(w.newest_t_us(), 5000);
}

TEST(EventWindow, GIVEN_a_wrapped_ring_WHEN_evicting_by_age_THEN_slots_stay_consistent) {
  EventWindow w(4, 100);
  auto cb = [](std::size_t, const WindowEvent&) {};
  for (std::int64_t t = 0; t < 10; ++t) w.push(ev(t * 10), cb);  // holds 60..90
  w.evict_older_than(75, cb);
  ASSERT_EQ(w.size(), 2U);
  EXPECT_EQ(w.oldest().t_us, 80);
  const std::size_t s = w.push(ev(100), cb);
  EXPECT_EQ(w.at_slot(s).t_us, 100);
  EXPECT_EQ(w.size(), 3U);
  w.clear();
  EXPECT_TRUE(w.empty());
}

}  // namespace
}  // namespace horizon::estimate
