// tests/support/allocation_counter.hpp — the counting allocator of the no-allocation tests.
//
// Replaces the global operator new and delete (every form) with malloc/free-based ones that
// count each allocation while counting is on: for the calling thread only (a test whose
// helpers, such as umockdev's emulation thread, allocate freely on other threads) or for
// every thread. Replacement allocation functions exist once per program, so include this
// header in exactly one source file of a test executable (a second one fails to link).
// With HORIZON_ALLOC_BACKTRACE=1 in the environment, each counted allocation also writes its
// call stack to stderr (the frames are named with the executable's symbols; see addr2line).
#pragma once

#include <execinfo.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace horizon::test::allocations {

inline std::atomic<bool> g_every_thread{false};
inline thread_local bool t_this_thread = false;
inline std::atomic<std::uint64_t> g_counted{0};

/// Counts (or stops counting) the allocations of the calling thread.
inline void count_this_thread(bool on) noexcept { t_this_thread = on; }
/// Counts (or stops counting) the allocations of every thread.
inline void count_every_thread(bool on) noexcept { g_every_thread.store(on, std::memory_order_relaxed); }
/// Allocations counted since the program started or the last reset().
inline std::uint64_t counted() noexcept { return g_counted.load(std::memory_order_relaxed); }
inline void reset() noexcept { g_counted.store(0, std::memory_order_relaxed); }

/// Whether HORIZON_ALLOC_BACKTRACE asks for the stacks (read once; backtrace() is loaded then,
/// so that its own first-call allocation is not counted).
inline bool backtraces() noexcept {
  static const bool on = [] {
    const char* v = std::getenv("HORIZON_ALLOC_BACKTRACE");
    void* frame[1];
    if (v && *v == '1') ::backtrace(frame, 1);
    return v && *v == '1';
  }();
  return on;
}

inline void note() noexcept {
  if (!(t_this_thread || g_every_thread.load(std::memory_order_relaxed))) return;
  g_counted.fetch_add(1, std::memory_order_relaxed);
  if (backtraces()) {
    void* frames[48];
    const int n = ::backtrace(frames, 48);
    static const char head[] = "allocation counted at:\n";
    (void)!::write(2, head, sizeof head - 1);
    ::backtrace_symbols_fd(frames, n, 2);
  }
}

}  // namespace horizon::test::allocations

// GCC pairs the inlined malloc/free below with new/delete and warns; the pairing is correct
// (every replaced new uses malloc or aligned_alloc, every replaced delete free). noinline
// keeps it from pairing them at all.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

__attribute__((noinline)) void* operator new(std::size_t n) {
  horizon::test::allocations::note();
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
__attribute__((noinline)) void* operator new[](std::size_t n) { return operator new(n); }
// The nothrow forms too (std::stable_sort's temporary buffer uses them): every allocation
// form must pair with the replaced deletes, or ASan reports a mismatch.
__attribute__((noinline)) void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  horizon::test::allocations::note();
  return std::malloc(n == 0 ? 1 : n);
}
__attribute__((noinline)) void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept {
  return operator new(n, t);
}
__attribute__((noinline)) void* operator new(std::size_t n, std::align_val_t a) {
  horizon::test::allocations::note();
  const auto al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
__attribute__((noinline)) void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
__attribute__((noinline)) void operator delete(void* p) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete[](void* p) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete(void* p, std::size_t) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
