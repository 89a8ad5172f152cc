// Publisher: the reactor side allocates nothing and publishes at most rate_hz; frames decode.
#include "horizon/view/publisher.hpp"

#include <gtest/gtest.h>
#include <linux/seccomp.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <string>

#include "allocation_counter.hpp"  // the replaced operator new of this test program
#include "horizon/estimate/hough_accumulator.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/runtime/daemon.hpp"
#include "horizon/runtime/reactor.hpp"
#include "horizon/view/frame.hpp"
#include "synthetic_horizon.hpp"

namespace horizon::view {
namespace {

namespace alloc = horizon::test::allocations;

template <typename T>
T read_at(const std::string& s, std::size_t off) {
  T v;
  std::memcpy(&v, s.data() + off, sizeof(T));
  return v;
}

struct Feed {
  estimate::HorizonEstimator est{estimate::EstimatorConfig{}};
  Channel ch{Channel::Config{}, Source::kReplay, events::kDavis240, hough_shape(est), "test"};
  Publisher pub{ch};
  std::vector<events::Event> evs;
  std::int64_t host0 = 1'000'000'000;
  int tick_ = 0;  // ticks fed so far (1 ms apart, in camera and host time)

  Feed() {
    estimate::testing::SyntheticHorizon scene;
    scene.seed = 3;
    evs = estimate::testing::generate_horizon(
        scene, [](double t) { return 0.4 + 0.5 * t; }, 0, 1'000'000);
  }
  /// Feeds `ms` ticks of 1 ms (host time in step), counting allocations in the feed only.
  long feed(int ms, std::size_t& next) {
    long allocs = 0;
    for (const int end = tick_ + ms; tick_ < end;) {
      const int k = ++tick_;
      const std::int64_t t = static_cast<std::int64_t>(k) * 1000;
      std::size_t j = next;
      while (j < evs.size() && evs[j].t_us <= t) ++j;
      const events::EventPacket p{std::span<const events::Event>(evs.data() + next, j - next), host0,
                                  static_cast<std::uint64_t>(k)};
      next = j;
      est.on_packet(p);
      TickInput ti;
      ti.host_ns = host0 + t * 1000;
      ti.start_ns = host0;
      ti.estimate = est.on_tick(t);
      ti.reference = Reference::kTruth;
      ti.ref_rad = 0.4;
      ti.status.camera.events = next;
      const std::uint64_t before = alloc::counted();
      alloc::count_this_thread(true);
      pub.on_packet(p);
      pub.on_stage(runtime::Stage::kWindowHough, 1500);
      pub.on_usb_to_command(80'000);
      pub.on_tick(ti, est);
      alloc::count_this_thread(false);
      allocs += static_cast<long>(alloc::counted() - before);
    }
    return allocs;
  }
};

TEST(Publisher, GIVEN_a_second_of_ticks_WHEN_published_THEN_nothing_is_allocated_and_at_most_rate_hz_snapshots_go_out) {
  Feed r;
  std::size_t next = 0;
  EXPECT_EQ(r.feed(1000, next), 0);
  // 1 s of 1 ms ticks at 30 Hz: the first tick and then every ≥ 33.3 ms → 31 at most.
  EXPECT_GE(r.ch.snapshots.published(), 29U);
  EXPECT_LE(r.ch.snapshots.published(), 31U);
  EXPECT_EQ(r.pub.ticks_seen(), 1000U);
  // A tick a second later is published whatever the rate: its counts are the accumulator's bins.
  TickInput late;
  late.host_ns = r.host0 + 2'000'000'000;
  late.estimate = r.est.on_tick(1'001'000);
  r.pub.on_tick(late, r.est);
  ASSERT_TRUE(r.ch.snapshots.take());
  const Snapshot& s = r.ch.snapshots.front();
  EXPECT_TRUE(s.input.estimate.locked);
  EXPECT_EQ(s.tick_index, 1001U);
  std::vector<std::uint16_t> now(r.est.accumulator().counts_buffer_size());
  r.est.accumulator().copy_counts(now.data());
  const HoughShape& h = r.ch.shape();
  const std::size_t bins = static_cast<std::size_t>(h.theta_columns) * static_cast<std::size_t>(h.rho_bins);
  for (std::size_t f = 0; f < bins; ++f) ASSERT_EQ(s.counts[f], now[f]) << f;
  EXPECT_GT(find_peak(s, h).votes, 0);
}

// No system call either: a forked child enters seccomp strict mode (read, write and exit only;
// any other system call kills it) and then runs the estimator and the publisher for a second of
// ticks, snapshots included.
TEST(Publisher, GIVEN_seccomp_strict_mode_WHEN_a_second_of_ticks_is_published_THEN_no_system_call_is_made) {
  Feed r;
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (::prctl(PR_SET_SECCOMP, SECCOMP_MODE_STRICT) != 0) ::_exit(3);
    std::size_t next = 0;
    const long allocs = r.feed(1000, next);
    ::syscall(SYS_exit, allocs == 0 && r.ch.snapshots.published() >= 29 ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the child was killed by signal " << WTERMSIG(status)
                                 << ": a system call on the tick path";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: allocations or too few snapshots, 3: no seccomp";
}

// The daemon with the view's observer: the tick handler (observer included) allocates
// nothing, and the channel fills with snapshots, ticks and latencies of every kind.
TEST(DaemonFeed, GIVEN_the_simulated_daemon_WHEN_observed_THEN_its_ticks_allocate_nothing_and_the_channel_fills) {
  runtime::DaemonConfig c = runtime::parse_config("", "");
  c.daemon.duration_s = 30.0;  // a cap: the run stops after the counted ticks
  c.daemon.status_period_s = 0;
  c.rt.enabled = false;
  runtime::Reactor reactor;
  runtime::Daemon d(c, reactor);
  d.set_status_output(false);
  Channel ch(Channel::Config{}, Source::kDaemon, d.estimator().config().geometry, hough_shape(d.estimator()), "sim");
  DaemonFeed feed(ch);
  d.set_observer(&feed);
  constexpr std::uint64_t kWarm = 300, kCounted = 400;
  std::uint64_t ticks = 0;
  d.set_tick_probe([&](bool entering) {
    if (entering) {
      ++ticks;
      alloc::count_this_thread(ticks > kWarm && ticks <= kWarm + kCounted);
    } else {
      alloc::count_this_thread(false);
      if (ticks == kWarm + kCounted) d.request_stop("test: enough ticks counted");
    }
  });
  const std::uint64_t before = alloc::counted();
  EXPECT_EQ(d.run(), 0);
  alloc::count_this_thread(false);
  EXPECT_GE(ticks, kWarm + kCounted);
  EXPECT_EQ(alloc::counted() - before, 0U) << "operator new on the tick path with the view on";
  // At most rate_hz snapshots a second of host time (the run's wall time bounds it), at least a few.
  EXPECT_GT(ch.snapshots.published(), 5U);
  EXPECT_GE(ch.ticks.pushed(), ticks);
  EXPECT_GT(ch.events.pushed(), 1000U);
  ASSERT_TRUE(ch.snapshots.take());
  const Snapshot& s = ch.snapshots.front();
  EXPECT_TRUE(s.input.has_command);
  EXPECT_GT(s.input.status.ticks, kWarm);
  EXPECT_EQ(s.input.reference, Reference::kEncoder);  // the simulated encoders
  std::vector<std::uint32_t> lat;
  ch.latency.copy(lat);
  const auto row_count = [&](std::size_t row) {
    std::uint64_t n = 0;
    for (std::size_t b = 0; b < LatencyBins::kCount; ++b) n += lat[row * LatencyBins::kCount + b];
    return n;
  };
  EXPECT_GT(row_count(static_cast<std::size_t>(runtime::Stage::kWindowHough)), 100U);
  EXPECT_GT(row_count(static_cast<std::size_t>(runtime::Stage::kPeakKalman)), 100U);
  EXPECT_GT(row_count(kUsbToCommandRow), 100U);
}

TEST(FrameBuilder, GIVEN_a_published_snapshot_WHEN_encoded_THEN_header_events_hough_ticks_and_latency_decode) {
  Feed r;
  std::size_t next = 0;
  r.feed(200, next);
  FrameBuilder fb(r.ch, 1);
  std::string f;
  ServerStats st;
  ASSERT_TRUE(fb.next(st, 0.0, f));
  EXPECT_FALSE(fb.next(st, 0.0, f));  // nothing new
  r.feed(40, next);
  ASSERT_TRUE(fb.next(st, 0.0, f));
  EXPECT_EQ(read_at<std::uint32_t>(f, 0), kFrameMagic);
  EXPECT_EQ(read_at<std::uint16_t>(f, 4), kFrameVersion);
  EXPECT_EQ(read_at<std::uint16_t>(f, 6), kSectionEvents | kSectionHough | kSectionTicks | kSectionLatency);
  const Snapshot& s = r.ch.snapshots.front();
  EXPECT_EQ(read_at<std::int64_t>(f, 20), s.tick.t_us);
  EXPECT_FLOAT_EQ(read_at<float>(f, 32),
                  static_cast<float>(s.input.estimate.angle_rad * 180.0 / 3.14159265358979323846));
  EXPECT_EQ(read_at<double>(f, 68 + 8), static_cast<double>(s.input.status.camera.events));
  // Events: 240 × 180, 2-byte indices, all within the sensor.
  std::size_t o = 228;
  EXPECT_EQ(read_at<std::uint16_t>(f, o), 240);
  EXPECT_EQ(read_at<std::uint16_t>(f, o + 2), 180);
  const auto n_on = read_at<std::uint32_t>(f, o + 8), n_off = read_at<std::uint32_t>(f, o + 12);
  EXPECT_GT(n_on + n_off, 0U);
  EXPECT_LE(n_on + n_off, r.ch.config().max_events);
  EXPECT_EQ(read_at<std::uint8_t>(f, o + 16), 2);
  o += 18;
  for (std::uint32_t i = 0; i < n_on + n_off; ++i) EXPECT_LT(read_at<std::uint16_t>(f, o + 2 * i), 240 * 180);
  o += 2 * (n_on + n_off);
  // Hough: shape, maximum = the snapshot's, peak votes.
  const HoughShape& h = r.ch.shape();
  EXPECT_EQ(read_at<std::uint16_t>(f, o), h.theta_columns);
  EXPECT_EQ(read_at<std::uint16_t>(f, o + 2), h.rho_bins);
  const AccumulatorPeak pk = find_peak(s, h);
  EXPECT_EQ(read_at<std::uint16_t>(f, o + 12), pk.votes);
  const std::size_t cells = static_cast<std::size_t>(h.theta_columns * h.rho_bins);
  o += 20;
  const std::size_t peak = static_cast<std::size_t>(pk.theta * h.rho_bins + pk.rho);
  EXPECT_EQ(static_cast<std::uint8_t>(f[o + peak]), 255);  // the maximum scales to 255
  o += cells;
  // Ticks: those since the previous frame (40 at most), the last one the newest tick.
  const auto nt = read_at<std::uint32_t>(f, o);
  EXPECT_GE(nt, 1U);
  EXPECT_LE(nt, 40U);
  o += 4 + (nt - 1) * 37;
  EXPECT_EQ(read_at<std::uint32_t>(f, o), r.pub.ticks_seen());  // up to the newest tick, past the snapshot's
  EXPECT_GE(r.pub.ticks_seen(), s.tick_index);
  o += 37;
  // Latency: every row, the window stage and USB → command carry their durations.
  EXPECT_EQ(read_at<std::uint8_t>(f, o), kLatencyRows);
  const auto bins = read_at<std::uint16_t>(f, o + 2);
  EXPECT_EQ(bins, WireLatency::kBins);
  o += 8;
  const std::size_t row = 4 + 8 + 12 + 2 * static_cast<std::size_t>(bins);
  const std::size_t wh = o + row * static_cast<std::size_t>(runtime::Stage::kWindowHough);
  EXPECT_GT(read_at<std::uint32_t>(f, wh), 0U);
  EXPECT_NEAR(read_at<float>(f, wh + 12), 1500.0F, 1500.0F * 0.07F);  // p50 within one bin
  const std::size_t e2e = o + row * kUsbToCommandRow;
  EXPECT_NEAR(read_at<float>(f, e2e + 16), 80000.0F, 80000.0F * 0.07F);  // p99
  EXPECT_EQ(o + row * kLatencyRows, f.size());
}

}  // namespace
}  // namespace horizon::view
