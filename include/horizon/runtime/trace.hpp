// horizon/runtime/trace.hpp — per-stage latency spans in a preallocated ring.
//
// Every pipeline stage records a fixed-size Span {stage, packet id, begin/end
// CLOCK_MONOTONIC ns, payload} into a TraceRing allocated once at start-up.
// Recording is a handful of stores (no allocation, no locks, no syscalls beyond
// the vDSO clock read); when the ring is full the oldest spans are overwritten
// and counted. Counters (event rate, queue depth, drops) go into the same ring.
// Single-writer: only the reactor thread records. Dumps (trace_export.hpp) run
// off the hot path.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "horizon/runtime/clock.hpp"

namespace horizon::runtime {

/// Pipeline stages, in data-flow order (one Perfetto track each; kShed and kCommand came later and
/// stay last so that the numbering of older traces holds).
enum class Stage : std::uint8_t {
  kUsbComplete = 0,  ///< USB transfer completion callback (payload: bytes)
  kDecode,           ///< wire decode of one transfer (payload: events)
  kWindowHough,      ///< estimator on_packet: window + incremental Hough
  kTickWake,         ///< timerfd wake (payload: expirations read)
  kPeakKalman,       ///< estimator on_tick: peak search + Kalman
  kPdAlloc,          ///< PD law + thrust allocation + duty map
  kFrameEncode,      ///< motor frame encoding
  kUartSubmit,       ///< motor frame handed to the sink (async write started)
  kUartComplete,     ///< async write completion
  kTelemetryRx,      ///< telemetry frame received from the FC
  kEncoderRead,      ///< encoder (SPI / sim) read (payload: body − disk read [nrad]; INT64_MIN when invalid)
  kShed,             ///< a stale transfer not decoded (host overloaded; payload: bytes)
  kCommand,          ///< one control command handed to every motor sink, whatever they are (payload: kCommandTo* bits)
  kCount
};

/// Payload bits of a kCommand span: which sinks the command was handed to (0: motors none,
/// the command is computed and dropped; its span still marks the moment it left the loop).
inline constexpr std::int64_t kCommandToSim = 1;
inline constexpr std::int64_t kCommandToUart = 2;

/// Counters sampled into the trace (Perfetto counter tracks).
enum class Counter : std::uint8_t {
  kEventRate = 0,  ///< events per second over the last status period
  kQueueDepth,     ///< motor frames waiting in the sink queue
  kDrops,          ///< cumulative drops (sink + device + estimator)
  kMissedTicks,    ///< cumulative missed timer ticks
  kShedEvents,     ///< cumulative events (estimated) in transfers shed unread
  kCount
};

inline constexpr std::size_t kStageCount = static_cast<std::size_t>(Stage::kCount);
inline constexpr std::size_t kCounterCount = static_cast<std::size_t>(Counter::kCount);

/// Stable names used in the JSON dump and by `horizon trace`.
std::string_view stage_name(Stage s) noexcept;
std::string_view counter_name(Counter c) noexcept;
std::optional<Stage> stage_from_name(std::string_view name) noexcept;
std::optional<Counter> counter_from_name(std::string_view name) noexcept;

/// One record (32 bytes). kind 0 = span of `stage`, 1 = counter sample.
struct Span {
  std::int64_t begin_ns = 0;      ///< CLOCK_MONOTONIC [ns]
  std::uint32_t duration_ns = 0;  ///< end - begin [ns], saturated
  std::uint8_t kind = 0;          ///< 0 span, 1 counter
  std::uint8_t id = 0;            ///< Stage or Counter value
  std::uint16_t reserved = 0;
  std::uint64_t packet_id = 0;  ///< event packet this span belongs to (0 = none)
  std::int64_t payload = 0;     ///< stage-specific (bytes, events, camera t_us, value)
};
static_assert(sizeof(Span) == 32);

class TraceRing {
 public:
  /// Allocates `capacity` spans (rounded up to a power of two, ≥ 16) and touches
  /// them so the pages are resident before the hot path starts.
  explicit TraceRing(std::size_t capacity);

  /// Records one span; never allocates or blocks. No-op when disabled.
  void record(Stage stage, std::uint64_t packet_id, std::int64_t begin_ns, std::int64_t end_ns,
              std::int64_t payload = 0) noexcept {
    if (!enabled_) return;
    Span& s = spans_[head_ & mask_];
    s.begin_ns = begin_ns;
    const std::int64_t d = end_ns - begin_ns;
    s.duration_ns = d <= 0 ? 0U : (d >= 0xFFFFFFFFLL ? 0xFFFFFFFFU : static_cast<std::uint32_t>(d));
    s.kind = 0;
    s.id = static_cast<std::uint8_t>(stage);
    s.packet_id = packet_id;
    s.payload = payload;
    ++head_;
  }

  /// Records a counter sample at `t_ns`.
  void counter(Counter c, std::int64_t t_ns, std::int64_t value) noexcept {
    if (!enabled_) return;
    Span& s = spans_[head_ & mask_];
    s.begin_ns = t_ns;
    s.duration_ns = 0;
    s.kind = 1;
    s.id = static_cast<std::uint8_t>(c);
    s.packet_id = 0;
    s.payload = value;
    ++head_;
  }

  void set_enabled(bool on) noexcept { enabled_ = on; }
  [[nodiscard]] bool enabled() const noexcept { return enabled_; }
  [[nodiscard]] std::size_t capacity() const noexcept { return spans_.size(); }
  /// Spans recorded since construction (including overwritten ones).
  [[nodiscard]] std::uint64_t total() const noexcept { return head_; }
  /// Spans lost to overwrite.
  [[nodiscard]] std::uint64_t overwritten() const noexcept { return head_ > spans_.size() ? head_ - spans_.size() : 0; }
  /// Record number `seq` (0 = the first ever recorded); valid while it is retained:
  /// total() − capacity() ≤ seq < total(). Reactor thread only (the ring has one writer and no lock).
  [[nodiscard]] const Span& at(std::uint64_t seq) const noexcept { return spans_[seq & mask_]; }
  /// Copies the retained spans, oldest first, into `out` (resized; call off the hot path).
  void snapshot(std::vector<Span>& out) const;
  void clear() noexcept { head_ = 0; }

 private:
  std::vector<Span> spans_;
  std::uint64_t mask_ = 0;
  std::uint64_t head_ = 0;
  bool enabled_ = true;
};

/// RAII span: stamps begin at construction, records at destruction.
class ScopedSpan {
 public:
  ScopedSpan(TraceRing& ring, Stage stage, std::uint64_t packet_id, std::int64_t payload = 0) noexcept
      : ring_(ring), stage_(stage), packet_id_(packet_id), payload_(payload), begin_ns_(monotonic_ns()) {}
  ~ScopedSpan() { ring_.record(stage_, packet_id_, begin_ns_, monotonic_ns(), payload_); }
  ScopedSpan(const ScopedSpan&) = delete;
  ScopedSpan& operator=(const ScopedSpan&) = delete;
  void set_payload(std::int64_t p) noexcept { payload_ = p; }
  void set_packet(std::uint64_t id) noexcept { packet_id_ = id; }
  [[nodiscard]] std::int64_t begin_ns() const noexcept { return begin_ns_; }

 private:
  TraceRing& ring_;
  Stage stage_;
  std::uint64_t packet_id_;
  std::int64_t payload_;
  std::int64_t begin_ns_;
};

}  // namespace horizon::runtime
