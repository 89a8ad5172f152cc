// tests/runtime/amt22_spidev_umockdev_test.cpp — runtime::Amt22Encoder through the real
// spidev ioctl path (open, SPI_IOC_WR_*, SPI_IOC_MESSAGE) against two emulated AMT22s.
//
// Runs under umockdev-wrapper (docs/umockdev.md): this process's open()/ioctl() on
// /dev/spidev0.{0,1} go to the emulated chips in the same process. Checked: every
// message keeps the part's timing, angles are exact (the quantised truth, unwrapped),
// each fault is counted by kind and never used, the node vanishing and coming back is
// survived with the settings restored, garbage answers rule-breaking transfers, and
// the zero-set / reset commands behave as the part does.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/spi/spidev.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include "horizon/protocol/amt22.hpp"
#include "horizon/runtime/amt22_spi.hpp"
#include "horizon/runtime/clock.hpp"
#include "horizon/units.hpp"
#include "umockdev_amt22.hpp"

namespace horizon::test {
namespace {
namespace hp = horizon::protocol;
using runtime::Amt22Encoder;
using runtime::EncoderSection;

constexpr double kRes14 = 2.0 * units::kPi / 16384.0;

void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

// What the reader must report for a true angle: floor to counts, then counts × resolution − zero.
double quantised(double truth_rad, unsigned bits, double zero_rad = 0.0) {
  const double n = static_cast<double>(1U << bits);
  const double k = std::floor(truth_rad / (2.0 * units::kPi) * n);
  return k * 2.0 * units::kPi / n - zero_rad;
}

class Amt22Spidev : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!umockdev_preloaded()) GTEST_SKIP() << "needs libumockdev-preload: run under umockdev-wrapper (CTest does)";
    if (Amt22SpidevPair::real_device_exists()) GTEST_SKIP() << "this machine has a real /dev/spidev0.x";
    make(Amt22Emulation{});
  }
  void make(Amt22Emulation e) {
    pair_.reset();
    tb_.reset();  // one testbed at a time: UMOCKDEV_DIR is per process
    tb_ = std::make_unique<UmockdevTestbed>();
    e.power_on_ns = runtime::monotonic_ns() - 1'000'000'000;  // powered up a second ago
    pair_ = std::make_unique<Amt22SpidevPair>(
        *tb_,
        std::array<std::function<double(std::int64_t)>, 2>{[this](std::int64_t) { return body_.load(); },
                                                           [this](std::int64_t) { return disk_.load(); }},
        e);
  }
  void TearDown() override {
    pair_.reset();
    tb_.reset();
  }
  EncoderSection section(unsigned speed = 1'000'000) const {
    EncoderSection s;
    s.kind = runtime::EncoderKind::kAmt22;
    s.body_device = Amt22SpidevPair::devnode(0);
    s.disk_device = Amt22SpidevPair::devnode(1);
    s.speed_hz = speed;
    return s;
  }
  void expect_no_violations(int cs) {
    for (const Amt22Message& m : pair_->chip(cs).log())
      ASSERT_EQ(m.violations, 0U) << "cs " << cs << ": " << amt22_violation_names(m.violations);
  }

  std::unique_ptr<UmockdevTestbed> tb_;
  std::unique_ptr<Amt22SpidevPair> pair_;
  std::atomic<double> body_{0.3}, disk_{-0.2};
};

TEST_F(Amt22Spidev, configures_mode_0_and_reads_exact_angles_keeping_every_timing_rule) {
  for (const unsigned speed : {1'000'000U, 2'000'000U}) {
    make(Amt22Emulation{});
    Amt22Encoder enc(section(speed));
    for (int cs = 0; cs < 2; ++cs) {
      const SpiSettings s = pair_->node(cs).settings();
      EXPECT_EQ(s.mode, 0U);
      EXPECT_EQ(s.bits_per_word, 8);
      EXPECT_EQ(s.max_speed_hz, speed);
    }
    // Body and disk sweep back and forth over several turns in steps < 180°, a read every 4 ms.
    double b = 0.3, d = -0.2;
    for (int i = 0; i < 60; ++i) {
      b += 0.9 * std::sin(0.37 * i) + 0.4;
      d -= 0.7 * std::cos(0.21 * i) + 0.3;
      body_ = b;
      disk_ = d;
      sleep_ms(4);
      const runtime::EncoderReading r = enc.read();
      ASSERT_TRUE(r.valid) << i;
      ASSERT_DOUBLE_EQ(r.body_rad, quantised(b, 14)) << i;
      ASSERT_DOUBLE_EQ(r.disk_rad, quantised(d, 14)) << i;
    }
    EXPECT_GT(std::abs(b), 4 * units::kPi);  // it did cross turns
    EXPECT_GT(std::abs(d), 4 * units::kPi);
    for (int cs = 0; cs < 2; ++cs) {
      expect_no_violations(cs);
      EXPECT_EQ(pair_->chip(cs).log_size(), 60U);
      for (const Amt22Message& m : pair_->chip(cs).log()) EXPECT_EQ(m.sent, m.truth);
    }
    const runtime::EncoderCounters c = enc.counters();
    EXPECT_EQ(c.reads, 60U);
    EXPECT_EQ(c.invalid_reads, 0U);
  }
}

TEST_F(Amt22Spidev, twelve_bit_parts_and_zero_offsets) {
  EncoderSection s = section();
  s.resolution_bits = 12;
  s.body_zero_deg = 10.0;
  s.disk_zero_deg = -20.0;
  body_ = 1.0;
  disk_ = 2.9;
  Amt22Emulation e;
  e.resolution_bits = 12;
  make(e);
  Amt22Encoder enc(s);
  const runtime::EncoderReading r = enc.read();
  ASSERT_TRUE(r.valid);
  EXPECT_DOUBLE_EQ(r.body_rad, quantised(1.0, 12, 10.0 * units::kRadPerDeg));
  // 2.9 rad + 20° is past π: the first reading is wrapped into (−π, π].
  EXPECT_NEAR(r.disk_rad, quantised(2.9, 12, -20.0 * units::kRadPerDeg) - 2.0 * units::kPi, 1e-12);
  expect_no_violations(0);
}

TEST_F(Amt22Spidev, bad_words_are_counted_by_kind_and_never_used) {
  Amt22Encoder enc(section());
  ASSERT_TRUE(enc.read().valid);
  struct Case {
    Amt22Fault fault;
    std::uint64_t runtime::EncoderCounters::*counter;
  };
  const Case cases[] = {{Amt22Fault::kBadCheckBits, &runtime::EncoderCounters::bad_check_bits},
                        {Amt22Fault::kAllOnes, &runtime::EncoderCounters::all_ones},
                        {Amt22Fault::kAllZeros, &runtime::EncoderCounters::all_zeros}};
  for (const Case& c : cases) {
    const runtime::EncoderCounters before = enc.counters();
    pair_->chip(1).set_fault(c.fault);  // the disk encoder
    for (int i = 0; i < 7; ++i) EXPECT_FALSE(enc.read().valid);
    pair_->chip(1).set_fault(Amt22Fault::kNone);
    const runtime::EncoderCounters after = enc.counters();
    EXPECT_EQ(after.*(c.counter) - before.*(c.counter), 7U);
    EXPECT_EQ(after.invalid_reads - before.invalid_reads, 7U);
    EXPECT_EQ(after.failures, 0U);
    const runtime::EncoderReading r = enc.read();
    ASSERT_TRUE(r.valid);
    EXPECT_DOUBLE_EQ(r.disk_rad, quantised(disk_.load(), 14));
  }
  expect_no_violations(1);
}

TEST_F(Amt22Spidev, a_frozen_body_word_is_rejected_after_stuck_reads_while_armed) {
  EncoderSection s = section();
  s.stuck_reads = 5;
  Amt22Encoder enc(s);
  // Disarmed: a still body is fine however long.
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(enc.read().valid);
  enc.set_motors_armed(true);
  double b = body_;
  for (int i = 0; i < 10; ++i) {  // moving: every word differs
    b += 3 * kRes14;
    body_ = b;
    ASSERT_TRUE(enc.read().valid);
  }
  pair_->chip(0).set_fault(Amt22Fault::kStuck);
  int valid = 0;
  for (int i = 0; i < 12; ++i) {
    b += 3 * kRes14;
    body_ = b;
    if (enc.read().valid) ++valid;
  }
  EXPECT_EQ(valid, 4);  // 5 identical words in a row are taken (the last moving one + 4), then rejected
  EXPECT_EQ(enc.counters().stuck, 8U);
  pair_->chip(0).set_fault(Amt22Fault::kNone);
  const runtime::EncoderReading r = enc.read();
  ASSERT_TRUE(r.valid);
  EXPECT_DOUBLE_EQ(r.body_rad, quantised(b, 14));
  // The disk encoder is never checked: a still disk is normal.
  pair_->chip(1).set_fault(Amt22Fault::kStuck);
  for (int i = 0; i < 20; ++i) {
    b += 3 * kRes14;
    body_ = b;
    ASSERT_TRUE(enc.read().valid);
  }
}

TEST_F(Amt22Spidev, a_word_jumping_faster_than_the_part_can_turn_is_rejected_until_time_allows_it) {
  Amt22Encoder enc(section());
  // 170° between two reads needs ≥ 7.1 ms at 4000 rpm; retried if this machine stalled that long.
  bool rejected = false;
  for (int attempt = 0; attempt < 20 && !rejected; ++attempt) {
    const std::int64_t t0 = runtime::monotonic_ns();
    ASSERT_TRUE(enc.read().valid);
    body_ = body_ + 170.0 * units::kRadPerDeg;
    const bool valid = enc.read().valid;
    if (runtime::monotonic_ns() - t0 < 6'000'000) {
      EXPECT_FALSE(valid);
      rejected = !valid;
    }
    if (valid) continue;
    EXPECT_GE(enc.counters().implausible, 1U);
    const std::int64_t t1 = runtime::monotonic_ns();
    while (runtime::monotonic_ns() - t1 < 8'000'000) sleep_ms(1);
    const runtime::EncoderReading r = enc.read();  // now the part could have turned that far
    ASSERT_TRUE(r.valid);
    EXPECT_DOUBLE_EQ(r.body_rad, quantised(body_.load(), 14));
  }
  EXPECT_TRUE(rejected);
}

TEST_F(Amt22Spidev, ioctl_errors_are_counted_and_the_next_good_read_is_used) {
  Amt22Encoder enc(section());
  ASSERT_TRUE(enc.read().valid);
  pair_->node(0).fail_messages(EIO, 3);
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(enc.read().valid);
  EXPECT_TRUE(enc.read().valid);
  const runtime::EncoderCounters c = enc.counters();
  EXPECT_EQ(c.failures, 3U);
  EXPECT_EQ(c.lost, 0U);  // EIO is a bus error, not a vanished node
  EXPECT_EQ(pair_->node(0).stats().failed, 3U);
}

TEST_F(Amt22Spidev, a_vanished_node_is_closed_reopened_when_back_and_reconfigured) {
  EncoderSection s = section();
  s.reopen_s = 0.02;
  Amt22Encoder enc(s);
  ASSERT_TRUE(enc.read().valid);
  pair_->vanish(1);
  EXPECT_NE(::access(Amt22SpidevPair::devnode(1).c_str(), F_OK), 0);  // the node is gone
  EXPECT_FALSE(enc.read().valid);                                     // ESHUTDOWN on the open file
  runtime::EncoderCounters c = enc.counters();
  EXPECT_EQ(c.lost, 1U);
  EXPECT_EQ(pair_->node(1).stats().stale, 1U);
  for (int i = 0; i < 10; ++i) {
    sleep_ms(5);
    EXPECT_FALSE(enc.read().valid);  // reopen attempts fail (ENOENT) while it is away
  }
  disk_ = disk_ + 1.0;  // it moved while away (less than half a turn)
  pair_->reappear(1);
  EXPECT_EQ(pair_->node(1).settings().max_speed_hz, 10'000'000U);  // a fresh device has the DT default
  runtime::EncoderReading r;
  for (int i = 0; i < 20 && !r.valid; ++i) {
    sleep_ms(5);
    r = enc.read();
  }
  ASSERT_TRUE(r.valid);
  EXPECT_DOUBLE_EQ(r.disk_rad, quantised(disk_.load(), 14));
  EXPECT_EQ(pair_->node(1).settings().max_speed_hz, 1'000'000U);  // set again after reopening
  c = enc.counters();
  EXPECT_EQ(c.reopened, 1U);
  EXPECT_GE(c.failures, 11U);
  expect_no_violations(1);
}

// Another program (here: this test) breaking the rules gets garbage, as from the real part.
TEST_F(Amt22Spidev, transfers_that_break_the_timing_get_garbage) {
  const int fd = ::open(Amt22SpidevPair::devnode(0).c_str(), O_RDWR);
  ASSERT_GE(fd, 0) << std::strerror(errno);
  std::uint8_t mode = SPI_MODE_0;
  ASSERT_EQ(::ioctl(fd, SPI_IOC_WR_MODE, &mode), 0);
  std::uint32_t hz = 4'000'000;
  ASSERT_EQ(::ioctl(fd, SPI_IOC_WR_MAX_SPEED_HZ, &hz), 0);
  std::uint32_t rd = 0;
  ASSERT_EQ(::ioctl(fd, SPI_IOC_RD_MAX_SPEED_HZ, &rd), 0);
  EXPECT_EQ(rd, 4'000'000U);
  // One plain two-byte transfer at the device speed (4 MHz), no delays: several rules broken.
  std::uint8_t tx[2] = {0, 0}, rx[2] = {0, 0};
  spi_ioc_transfer x{};
  x.tx_buf = reinterpret_cast<std::uintptr_t>(tx);
  x.rx_buf = reinterpret_cast<std::uintptr_t>(rx);
  x.len = 2;
  int garbage_passing_check = 0;
  for (int i = 0; i < 40; ++i) {
    ASSERT_EQ(::ioctl(fd, SPI_IOC_MESSAGE(1), &x), 2);
    if (hp::amt22_check(hp::amt22_word(rx[0], rx[1]))) ++garbage_passing_check;
  }
  // Half duplex read(): the same single transfer.
  ASSERT_EQ(::read(fd, rx, 2), 2);
  // Unknown ioctls are refused like the kernel does.
  EXPECT_EQ(::ioctl(fd, _IOR('k', 9, std::uint8_t), &mode), -1);
  EXPECT_EQ(errno, ENOTTY);
  hz = 0;
  EXPECT_EQ(::ioctl(fd, SPI_IOC_WR_MAX_SPEED_HZ, &hz), -1);
  EXPECT_EQ(errno, EINVAL);
  ::close(fd);
  const auto log = pair_->chip(0).log();
  ASSERT_EQ(log.size(), 41U);
  for (const Amt22Message& m : log) {
    EXPECT_NE(m.violations & kViolationSpeed, 0U);
    EXPECT_NE(m.violations & kViolationByteGap, 0U);
    EXPECT_NE(m.violations & kViolationCsSetup, 0U);
  }
  EXPECT_LT(garbage_passing_check, 25);  // about a quarter by chance
}

TEST_F(Amt22Spidev, zero_set_makes_the_part_restart_and_the_reader_sees_all_ones_meanwhile) {
  Amt22Encoder enc(section());
  ASSERT_TRUE(enc.read().valid);
  // Zero set through a well-formed message with 0x70 as the second byte.
  const int fd = ::open(Amt22SpidevPair::devnode(0).c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  std::uint8_t tx[2] = {hp::kAmt22Nop, hp::kAmt22SetZero}, rx[2] = {0, 0};
  spi_ioc_transfer x[3]{};
  x[0].delay_usecs = 3;
  for (int i = 1; i < 3; ++i) {
    x[i].tx_buf = reinterpret_cast<std::uintptr_t>(&tx[i - 1]);
    x[i].rx_buf = reinterpret_cast<std::uintptr_t>(&rx[i - 1]);
    x[i].len = 1;
    x[i].delay_usecs = 3;
  }
  for (auto& t : x) t.speed_hz = 1'000'000;
  sleep_ms(1);
  ASSERT_EQ(::ioctl(fd, SPI_IOC_MESSAGE(3), x), 2);
  ::close(fd);
  EXPECT_EQ(pair_->chip(0).log().back().violations, 0U);
  const runtime::EncoderReading busy = enc.read();
  EXPECT_FALSE(busy.valid);
  EXPECT_EQ(enc.counters().all_ones, 1U);
  sleep_ms(210);
  const runtime::EncoderReading r = enc.read();
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.body_rad, 0.0, kRes14);  // the body's position is now the zero
}

// Not a benchmark: what one read (two chip selects) costs through umockdev, for docs/daemon.md.
TEST_F(Amt22Spidev, read_cost_under_emulation) {
  Amt22Encoder enc(section());
  std::vector<double> us;
  for (int i = 0; i < 400; ++i) {
    sleep_ms(1);
    const std::int64_t t0 = runtime::monotonic_ns();
    ASSERT_TRUE(enc.read().valid);
    us.push_back(static_cast<double>(runtime::monotonic_ns() - t0) / 1e3);
  }
  std::sort(us.begin(), us.end());
  std::printf("Amt22Encoder::read() (body + disk) under umockdev: p50 %.1f us, p99 %.1f us (n = %zu)\n",
              us[us.size() / 2], us[us.size() * 99 / 100], us.size());
  expect_no_violations(0);
  expect_no_violations(1);
}

}  // namespace
}  // namespace horizon::test
