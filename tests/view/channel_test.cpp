// The view's lock-free structures: triple buffer, event and tick rings, latency bins.
#include "horizon/view/channel.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

namespace horizon::view {
namespace {

HoughShape small_shape() {
  HoughShape s;
  s.theta_columns = 4;
  s.rho_bins = 8;
  s.buffer_size = 32 + 64;
  return s;
}

TEST(SnapshotBuffer, GIVEN_publications_WHEN_taken_THEN_the_newest_is_read_and_unread_ones_are_counted) {
  SnapshotBuffer b(small_shape());
  EXPECT_FALSE(b.take());
  b.back().seq = 1;
  b.publish();
  b.back().seq = 2;
  b.publish();  // replaces 1 unread
  ASSERT_TRUE(b.take());
  EXPECT_EQ(b.front().seq, 2U);
  EXPECT_FALSE(b.take());  // nothing new
  EXPECT_EQ(b.front().seq, 2U);
  b.back().seq = 3;
  b.publish();
  ASSERT_TRUE(b.take());
  EXPECT_EQ(b.front().seq, 3U);
  EXPECT_EQ(b.published(), 3U);
  EXPECT_EQ(b.replaced(), 1U);
}

TEST(SnapshotBuffer, GIVEN_a_writer_and_a_reader_thread_WHEN_racing_THEN_every_snapshot_read_is_whole_and_in_order) {
  SnapshotBuffer b(small_shape());
  constexpr std::uint64_t kN = 200000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t i = 1; i <= kN; ++i) {
      Snapshot& s = b.back();
      s.seq = i;
      for (auto& c : s.counts) c = static_cast<std::uint16_t>(i);
      b.publish();
    }
    done = true;
  });
  std::uint64_t last = 0, reads = 0;
  bool torn = false, backwards = false;
  for (;;) {
    const bool finished = done.load();
    if (!b.take()) {
      if (finished) break;
      continue;
    }
    const Snapshot& s = b.front();
    backwards = backwards || s.seq <= last;
    last = s.seq;
    for (auto c : s.counts) torn = torn || c != static_cast<std::uint16_t>(s.seq);
    ++reads;
  }
  writer.join();
  EXPECT_FALSE(torn);
  EXPECT_FALSE(backwards);
  EXPECT_GT(reads, 0U);
  EXPECT_EQ(b.published(), kN);
}

events::Event ev(std::int64_t t, int x, int y, int p) {
  events::Event e;
  e.t_us = t;
  e.x = static_cast<std::int16_t>(x);
  e.y = static_cast<std::int16_t>(y);
  e.polarity = static_cast<std::uint8_t>(p);
  return e;
}

TEST(EventRing, GIVEN_events_WHEN_the_newest_are_copied_THEN_window_and_limit_apply_oldest_first) {
  EventRing r(64);
  std::vector<events::Event> evs;
  for (int i = 0; i < 100; ++i) evs.push_back(ev(1000 + 10 * i, i % 240, i % 180, i % 2));
  r.push(events::EventPacket{evs, 0, 1});
  std::vector<std::uint64_t> out(50);
  // Window 95 µs: events at t ≥ newest − 90 → 10 events.
  ASSERT_EQ(r.copy_newest(95, out), 10U);
  EXPECT_EQ(PackedEvent::t_us(out[0]), 1000 + 10 * 90);
  EXPECT_EQ(PackedEvent::t_us(out[9]), 1000 + 10 * 99);
  EXPECT_EQ(PackedEvent::x(out[9]), 99);
  EXPECT_EQ(PackedEvent::y(out[9]), 99);
  EXPECT_EQ(PackedEvent::polarity(out[9]), 1);
  // Long window: bounded by out.size() (50) and the capacity (64).
  EXPECT_EQ(r.copy_newest(1'000'000, out), 50U);
  std::vector<std::uint64_t> big(1000);
  EXPECT_EQ(r.copy_newest(1'000'000, big), 64U);
  EXPECT_EQ(PackedEvent::t_us(big[0]), 1000 + 10 * 36);
}

TEST(EventRing, GIVEN_large_coordinates_WHEN_packed_THEN_they_round_trip) {
  const std::uint64_t w = PackedEvent::pack(ev(123456789012LL, 2047, 1023, 1));
  EXPECT_EQ(PackedEvent::x(w), 2047);
  EXPECT_EQ(PackedEvent::y(w), 1023);
  EXPECT_EQ(PackedEvent::polarity(w), 1);
  EXPECT_EQ(PackedEvent::t_us(w), 123456789012LL);
}

TEST(EventRing, GIVEN_a_writer_thread_WHEN_copying_concurrently_THEN_copies_are_contiguous_and_whole) {
  EventRing r(1024);
  std::atomic<bool> done{false}, reading{false};
  std::thread writer([&] {
    while (!reading.load()) std::this_thread::yield();  // race the reader, not an idle ring
    std::vector<events::Event> pk(37);
    std::int64_t t = 0;
    for (int n = 0; n < 20000; ++n) {
      for (auto& e : pk) {
        e = ev(t, static_cast<int>(t % 240), static_cast<int>((t / 240) % 180), static_cast<int>(t % 2));
        ++t;
      }
      r.push(events::EventPacket{pk, 0, static_cast<std::uint64_t>(n)});
    }
    done = true;
  });
  std::vector<std::uint64_t> out(2048);
  bool bad = false;
  int copies = 0;
  reading = true;
  while (!done.load()) {
    const std::size_t n = r.copy_newest(1'000'000, out);
    for (std::size_t i = 0; i < n; ++i) {
      const std::int64_t t = PackedEvent::t_us(out[i]);
      bad = bad || PackedEvent::x(out[i]) != t % 240 || PackedEvent::y(out[i]) != (t / 240) % 180 ||
            PackedEvent::polarity(out[i]) != t % 2 || (i > 0 && t != PackedEvent::t_us(out[i - 1]) + 1);
    }
    ++copies;
  }
  writer.join();
  EXPECT_FALSE(bad);
  EXPECT_GT(copies, 0);
}

TEST(TickRing, GIVEN_ticks_WHEN_copied_after_an_index_THEN_only_newer_retained_ones_come_in_order) {
  TickRing r(16);
  for (std::uint64_t i = 1; i <= 40; ++i) {
    TickSample s;
    s.index = i;
    s.t_us = static_cast<std::int64_t>(i) * 1000;
    s.est_deg = static_cast<float>(i);
    r.push(s);
  }
  std::vector<TickSample> out;
  r.copy_after(30, out);
  ASSERT_EQ(out.size(), 10U);
  EXPECT_EQ(out.front().index, 31U);
  EXPECT_EQ(out.back().index, 40U);
  EXPECT_EQ(out.back().est_deg, 40.0F);
  r.copy_after(0, out);  // only the 16 retained
  ASSERT_EQ(out.size(), 16U);
  EXPECT_EQ(out.front().index, 25U);
}

TEST(TickRing, GIVEN_a_writer_thread_WHEN_copying_concurrently_THEN_every_sample_copied_is_whole) {
  TickRing r(64);  // small: the writer laps the reader often
  std::atomic<bool> done{false}, reading{false};
  std::thread writer([&] {
    while (!reading.load()) std::this_thread::yield();
    for (std::uint64_t i = 1; i <= 300000; ++i) {
      TickSample s;
      s.index = i;
      s.t_us = static_cast<std::int64_t>(i) * 1000;
      s.host_ns = static_cast<std::int64_t>(i) * 7;
      s.est_deg = static_cast<float>(i % 1000);
      s.rate_dps = -static_cast<float>(i % 1000);
      s.flags = static_cast<std::uint8_t>(i & 0xFFU);
      r.push(s);
    }
    done = true;
  });
  std::vector<TickSample> out;
  out.reserve(64);
  bool torn = false, unordered = false;
  int copies = 0;
  reading = true;
  while (!done.load()) {
    r.copy_after(0, out);
    for (std::size_t k = 0; k < out.size(); ++k) {
      const TickSample& s = out[k];
      torn = torn || s.t_us != static_cast<std::int64_t>(s.index) * 1000 ||
             s.host_ns != static_cast<std::int64_t>(s.index) * 7 || s.est_deg != static_cast<float>(s.index % 1000) ||
             s.rate_dps != -static_cast<float>(s.index % 1000) || s.flags != (s.index & 0xFFU);
      unordered = unordered || (k > 0 && s.index != out[k - 1].index + 1);
    }
    ++copies;
  }
  writer.join();
  EXPECT_FALSE(torn);
  EXPECT_FALSE(unordered);
  EXPECT_GT(copies, 0);
}

TEST(LatencyBins, GIVEN_durations_WHEN_binned_THEN_each_falls_in_its_bin_and_bins_are_narrow) {
  for (std::int64_t ns : {0LL, 63LL, 64LL, 65LL, 100LL, 1000LL, 1500LL, 4096LL, 123456LL, 9'999'999LL, 67'000'000LL}) {
    const std::size_t b = LatencyBins::bin(ns);
    ASSERT_LT(b, LatencyBins::kCount);
    EXPECT_LE(LatencyBins::lower_ns(b), static_cast<double>(ns)) << ns;
    EXPECT_GT(LatencyBins::upper_ns(b), static_cast<double>(ns)) << ns;
    if (b > 0 && b + 1 < LatencyBins::kCount) {
      EXPECT_LE(LatencyBins::upper_ns(b) / LatencyBins::lower_ns(b), 1.0 + 1.0 / 16 + 1e-12);
    }
  }
  EXPECT_EQ(LatencyBins::bin(1LL << 40), LatencyBins::kCount - 1);
  for (std::size_t b = 1; b + 1 < LatencyBins::kCount; ++b)
    EXPECT_EQ(LatencyBins::bin(static_cast<std::int64_t>(LatencyBins::lower_ns(b))), b);
}

}  // namespace
}  // namespace horizon::view
