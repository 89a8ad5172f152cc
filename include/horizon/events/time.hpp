// horizon/events/time.hpp — the two clocks of the system.
//
// Camera time is the DAVIS timestamp counter in microseconds (int64, after wrap
// expansion); host time is CLOCK_MONOTONIC in nanoseconds. The core only ever
// sees camera time; the runtime keeps a drift-corrected mapping between them.
// Pure, header-only, no clock reads.
#pragma once

#include <cstdint>
#include <limits>

namespace horizon::events {

/// Camera timestamp [µs], 64-bit after wrap expansion.
using CameraTimeUs = std::int64_t;
/// Host CLOCK_MONOTONIC time [ns].
using HostTimeNs = std::int64_t;

/// Marker for "host arrival time not known" (e.g. a file without USB timing).
inline constexpr HostTimeNs kUnknownHostTime = std::numeric_limits<HostTimeNs>::min();

}  // namespace horizon::events
