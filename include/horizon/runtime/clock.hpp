// horizon/runtime/clock.hpp — the host clock (CLOCK_MONOTONIC, ns).
//
// The only place the runtime reads the host clock. clock_gettime on
// CLOCK_MONOTONIC goes through the vDSO (~20 ns, no syscall, no allocation), so
// it is cheap enough to stamp every trace span. Thread-safe.
#pragma once

#include <ctime>

#include "horizon/events/time.hpp"

namespace horizon::runtime {

/// Current CLOCK_MONOTONIC time [ns].
inline events::HostTimeNs monotonic_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<events::HostTimeNs>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace horizon::runtime
