// tests/runtime/amt22_no_allocation_umockdev_test.cpp — Amt22Encoder::read() allocates nothing,
// also while it rejects words, logs faults, loses and reopens a node (the tick path).
//
// test_runtime_umockdev's operator new counts (tests/support/allocation_counter.hpp), armed
// per thread: umockdev's worker thread (the emulated parts) allocates freely, the reading
// thread must not.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "allocation_counter.hpp"
#include "horizon/runtime/amt22_spi.hpp"
#include "horizon/runtime/clock.hpp"
#include "umockdev_amt22.hpp"

namespace horizon::test {
namespace {

TEST(Amt22NoAllocation, reads_faults_logs_and_reopening_allocate_nothing) {
  if (!umockdev_preloaded()) GTEST_SKIP() << "needs libumockdev-preload: run under umockdev-wrapper (CTest does)";
  if (Amt22SpidevPair::real_device_exists()) GTEST_SKIP() << "this machine has a real /dev/spidev0.x";
  UmockdevTestbed tb;
  std::atomic<double> body{0.1}, disk{0.2};
  Amt22Emulation e;
  e.power_on_ns = runtime::monotonic_ns() - 1'000'000'000;
  Amt22SpidevPair pair(tb, {[&](std::int64_t) { return body.load(); }, [&](std::int64_t) { return disk.load(); }}, e);
  runtime::EncoderSection s;
  s.kind = runtime::EncoderKind::kAmt22;
  s.body_device = Amt22SpidevPair::devnode(0);
  s.disk_device = Amt22SpidevPair::devnode(1);
  s.stuck_reads = 3;
  s.reopen_s = 0.01;
  runtime::Amt22Encoder enc(s);
  enc.set_motors_armed(true);
  std::uint64_t valid = 0;
  bool measure = false;
  // Every path of read(): good words, each rejection and its log (first and summed up),
  // EIO, the node vanishing (ESHUTDOWN, closed, failed reopen attempts) and coming back.
  const auto cycle = [&] {
    const auto reads = [&](int n) {
      for (int i = 0; i < n; ++i) {
        body = body + 0.001;
        allocations::count_this_thread(measure);  // only read() itself, not the test's fault switching
        const bool ok = enc.read().valid;
        allocations::count_this_thread(false);
        if (ok) ++valid;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    };
    reads(5);
    for (const Amt22Fault f :
         {Amt22Fault::kBadCheckBits, Amt22Fault::kAllOnes, Amt22Fault::kAllZeros, Amt22Fault::kStuck}) {
      pair.chip(0).set_fault(f);
      reads(6);
      pair.chip(0).set_fault(Amt22Fault::kNone);
      reads(3);
    }
    pair.node(1).fail_messages(EIO, 4);
    reads(6);
    pair.vanish(1);
    reads(30);
    pair.reappear(1);
    reads(30);
  };
  cycle();  // first use of each path (spdlog and fmt set themselves up once)
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // the summing-up logs are due again
  const std::uint64_t before = enc.counters().reopened;
  measure = true;
  cycle();
  EXPECT_EQ(allocations::counted(), 0U);
  EXPECT_GT(valid, 50U);
  EXPECT_EQ(enc.counters().reopened, before + 1);
  EXPECT_GT(enc.counters().stuck, 0U);
  EXPECT_GT(enc.counters().bad_check_bits, 0U);
}

}  // namespace
}  // namespace horizon::test
