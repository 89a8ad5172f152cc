// tests/runtime/amt22_no_allocation_umockdev_test.cpp — Amt22Encoder::read() allocates nothing,
// also while it rejects words, logs faults, loses and reopens a node (the tick path).
//
// Replaces the global operator new of test_runtime_umockdev with a counting one, armed per
// thread: umockdev's worker thread (the emulated parts) allocates freely, the reading thread
// must not.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <thread>

#include "horizon/runtime/amt22_spi.hpp"
#include "horizon/runtime/clock.hpp"
#include "umockdev_amt22.hpp"

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

namespace {
thread_local bool t_armed = false;
std::atomic<long> g_allocations{0};
void count() {
  if (t_armed) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

void* operator new(std::size_t n) {
  count();
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  count();
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void* operator new(std::size_t n, std::align_val_t a) {
  count();
  const auto al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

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
        t_armed = measure;  // only read() itself is counted, not the test's fault switching
        const bool ok = enc.read().valid;
        t_armed = false;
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
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(valid, 50U);
  EXPECT_EQ(enc.counters().reopened, before + 1);
  EXPECT_GT(enc.counters().stuck, 0U);
  EXPECT_GT(enc.counters().bad_check_bits, 0U);
}

}  // namespace
}  // namespace horizon::test
