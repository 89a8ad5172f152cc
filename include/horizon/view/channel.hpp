// horizon/view/channel.hpp — what the reactor hands the live view, without waiting.
//
// One writer (the reactor thread: the daemon's observer or the replay loop) and
// one reader (the view server's thread) share a Channel allocated once before
// the run. Nothing in it takes a lock, allocates or makes a system call:
//
//  * SnapshotBuffer: a triple buffer of Snapshot (status, estimate, the Hough
//    accumulator). The writer fills its own slot and swaps it in with one
//    atomic exchange, at most Channel::Config::rate_hz times a second; the
//    reader takes the newest one with another. Neither ever waits for the
//    other; a snapshot the reader did not take in time is replaced and counted.
//  * EventRing, TickRing: overwrite rings of the newest events and per-tick
//    samples. Every entry is a relaxed atomic. The writer first claims the
//    entries it is about to write (a release fence after the claim), then
//    writes them and publishes the head with release; the reader copies what it
//    wants, then (acquire fence) reads the claim and discards every entry whose
//    slot the writer may have reused meanwhile — a seqlock per ring.
//  * LatencyTable: cumulative per-stage log-binned histograms, counters the
//    writer increments (plain loads and stores; single writer) and the reader
//    samples whenever it likes.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/events/event_packet.hpp"
#include "horizon/events/sensor_geometry.hpp"
#include "horizon/protocol/motor_command.hpp"
#include "horizon/runtime/daemon_observer.hpp"
#include "horizon/runtime/devices.hpp"
#include "horizon/runtime/trace.hpp"

namespace horizon::view {

/// Which program feeds the channel.
enum class Source : std::uint8_t { kDaemon = 0, kReplay = 1 };

/// The reference line drawn next to the estimate.
enum class Reference : std::uint8_t { kNone = 0, kEncoder = 1, kTruth = 2 };

/// One tick of the strip charts.
struct TickSample {
  std::uint64_t index = 0;   ///< tick number since the start (1 = first)
  std::int64_t t_us = 0;     ///< tick time [µs, camera clock]
  std::int64_t host_ns = 0;  ///< host time of the tick (CLOCK_MONOTONIC) [ns]
  float est_deg = 0.0F;      ///< estimated relative roll [deg]
  float rate_dps = 0.0F;     ///< estimated rate [deg/s]
  float ref_deg = 0.0F;      ///< encoder or truth [deg] (valid only with kRefValid)
  float duty[2] = {0.0F, 0.0F};
  std::uint8_t flags = 0;  ///< TickFlag bits
};

enum TickFlag : std::uint8_t {
  kMeasValid = 1U << 0,  ///< a line was accepted this tick
  kLocked = 1U << 1,     ///< the filter is initialised
  kRefValid = 1U << 2,   ///< ref_deg holds a reading
  kArmed = 1U << 3,      ///< the tick's command was armed
  kHasDuty = 1U << 4,    ///< duty[] holds a command (the daemon; not the replay)
};

/// The accumulator's shape, fixed for a run.
struct HoughShape {
  int theta_columns = 0;
  int rho_bins = 0;
  double theta_step_rad = 0.0;
  double rho_step_px = 0.0;
  double rho0_px = 0.0;  ///< ρ of bin 0 [px]
  int min_votes = 0;
  std::size_t buffer_size = 0;  ///< HoughAccumulator::counts_buffer_size()
};

/// One tick as either source reports it.
struct TickInput {
  std::int64_t host_ns = 0;
  std::int64_t start_ns = 0;
  estimate::Estimate estimate;
  Reference reference = Reference::kNone;
  double ref_rad = 0.0;
  bool has_command = false;  ///< command holds the tick's motor command (the daemon; not the replay)
  protocol::MotorCommand command;
  runtime::DaemonStatus status;
};

/// Status, estimate and accumulator at one tick (written by the reactor, read by the server).
struct Snapshot {
  std::uint64_t seq = 0;         ///< 1, 2, ... in publication order
  std::uint64_t tick_index = 0;  ///< the TickSample index of this tick
  TickSample tick;
  TickInput input;                    ///< what the source reported for the tick
  estimate::HoughGate gate;           ///< the θ columns the tick's peak search looked at
  std::vector<std::uint16_t> counts;  ///< HoughShape::buffer_size entries, sized once (never resized)
};

/// Wait-free single-producer / single-consumer triple buffer of Snapshot.
class SnapshotBuffer {
 public:
  /// Allocates the three slots (counts sized for `shape`).
  explicit SnapshotBuffer(const HoughShape& shape);
  /// The writer's slot: fill it, then publish().
  [[nodiscard]] Snapshot& back() noexcept { return slots_[back_]; }
  /// Makes back() the newest snapshot; the writer gets another slot. Never waits.
  void publish() noexcept;
  /// Reader: takes the newest snapshot if one was published since the last take.
  bool take() noexcept;
  /// Reader: the snapshot of the last successful take() (valid until the next one).
  [[nodiscard]] const Snapshot& front() const noexcept { return slots_[front_]; }
  [[nodiscard]] std::uint64_t published() const noexcept { return published_.load(std::memory_order_relaxed); }
  /// Snapshots replaced before the reader took them.
  [[nodiscard]] std::uint64_t replaced() const noexcept { return replaced_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint8_t kFresh = 4;  ///< bit in middle_: published and not yet taken
  std::array<Snapshot, 3> slots_;
  std::atomic<std::uint8_t> middle_{0};
  std::uint8_t back_ = 1;   // writer only
  std::uint8_t front_ = 2;  // reader only
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> replaced_{0};
};

/// One event as the ring keeps it: t_us (42 bits) | polarity (1) | y (10) | x (11).
struct PackedEvent {
  static constexpr int kXBits = 11, kYBits = 10;
  [[nodiscard]] static std::uint64_t pack(const events::Event& e) noexcept {
    return (static_cast<std::uint64_t>(e.t_us) << 22) | (static_cast<std::uint64_t>(e.polarity & 1U) << 21) |
           (static_cast<std::uint64_t>(static_cast<std::uint16_t>(e.y) & 0x3FFU) << 11) |
           (static_cast<std::uint64_t>(static_cast<std::uint16_t>(e.x) & 0x7FFU));
  }
  [[nodiscard]] static int x(std::uint64_t w) noexcept { return static_cast<int>(w & 0x7FFU); }
  [[nodiscard]] static int y(std::uint64_t w) noexcept { return static_cast<int>((w >> 11) & 0x3FFU); }
  [[nodiscard]] static int polarity(std::uint64_t w) noexcept { return static_cast<int>((w >> 21) & 1U); }
  [[nodiscard]] static std::int64_t t_us(std::uint64_t w) noexcept { return static_cast<std::int64_t>(w >> 22); }
};

/// Overwrite ring of the newest events (single writer, single reader).
class EventRing {
 public:
  explicit EventRing(std::size_t capacity);  ///< rounded up to a power of two
  /// Writer: appends the packet's events (sensors up to 2048 × 1024 px).
  void push(const events::EventPacket& p) noexcept;
  /// Reader: the newest events with t_us > newest − window_us, at most out.size(), oldest
  /// first, into out; returns how many. Entries overwritten during the copy are left out.
  std::size_t copy_newest(std::int64_t window_us, std::vector<std::uint64_t>& out) const noexcept;
  [[nodiscard]] std::uint64_t pushed() const noexcept { return head_.load(std::memory_order_acquire); }
  [[nodiscard]] std::size_t capacity() const noexcept { return words_.size(); }

 private:
  std::vector<std::atomic<std::uint64_t>> words_;
  std::uint64_t mask_;
  std::atomic<std::uint64_t> head_{0};     ///< entries below are written
  std::atomic<std::uint64_t> claimed_{0};  ///< entries below may be being written (head_ + the packet)
  std::uint64_t local_head_ = 0;           // writer only
};

/// Overwrite ring of per-tick samples (single writer, single reader).
class TickRing {
 public:
  explicit TickRing(std::size_t capacity);
  void push(const TickSample& s) noexcept;
  /// Reader: samples with index > after (at most the retained ones), oldest first,
  /// appended to out (cleared first; the caller reserves); overwritten ones left out.
  void copy_after(std::uint64_t after, std::vector<TickSample>& out) const;
  [[nodiscard]] std::uint64_t pushed() const noexcept { return head_.load(std::memory_order_acquire); }

 private:
  struct Entry {
    std::atomic<std::uint64_t> index{0};
    std::atomic<std::int64_t> t_us{0}, host_ns{0};
    std::atomic<float> est{0}, rate{0}, ref{0}, duty0{0}, duty1{0};
    std::atomic<std::uint8_t> flags{0};
  };
  std::unique_ptr<Entry[]> entries_;
  std::size_t capacity_;
  std::uint64_t mask_;
  std::atomic<std::uint64_t> head_{0};     ///< entries below are written
  std::atomic<std::uint64_t> claimed_{0};  ///< entries below may be being written (head_ + 1)
  std::uint64_t local_head_ = 0;
};

/// Log-binned latency: 16 bins per octave from 64 ns, bin 0 below 64 ns, the last one
/// above 2^26 ns (≈ 67 ms). A bin's value is its lower edge; relative width ≤ 4.4 %.
struct LatencyBins {
  static constexpr int kPerOctave = 16;
  static constexpr int kOctaves = 20;  // 2^6 .. 2^26 ns
  static constexpr std::size_t kCount = 1 + static_cast<std::size_t>(kPerOctave * kOctaves) + 1;
  [[nodiscard]] static std::size_t bin(std::int64_t ns) noexcept;
  [[nodiscard]] static double lower_ns(std::size_t bin) noexcept;
  [[nodiscard]] static double upper_ns(std::size_t bin) noexcept;
};

/// Rows of the latency table: one per trace stage, then USB arrival → motor command.
inline constexpr std::size_t kLatencyRows = runtime::kStageCount + 1;
inline constexpr std::size_t kUsbToCommandRow = runtime::kStageCount;

/// Cumulative counts per row and bin (single writer increments, any thread reads).
class LatencyTable {
 public:
  LatencyTable();
  void add(std::size_t row, std::int64_t ns) noexcept {
    std::atomic<std::uint32_t>& c = counts_[row * LatencyBins::kCount + LatencyBins::bin(ns)];
    c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  /// Reader: copies every row's cumulative counts (kLatencyRows × LatencyBins::kCount).
  void copy(std::vector<std::uint32_t>& out) const;

 private:
  std::unique_ptr<std::atomic<std::uint32_t>[]> counts_;
};

/// Everything the reactor shares with the view server; allocated once, before the run.
class Channel {
 public:
  struct Config {
    double rate_hz = 30.0;                   ///< snapshots per second at most (the frame rate)
    std::int64_t events_window_us = 10'000;  ///< the event image: events of the last … µs
    std::size_t max_events = 2048;           ///< … but at most this many (the newest)
  };
  Channel(const Config& config, Source source, const events::SensorGeometry& geometry, const HoughShape& shape,
          std::string camera_kind);

  [[nodiscard]] const Config& config() const noexcept { return config_; }
  [[nodiscard]] Source source() const noexcept { return source_; }
  [[nodiscard]] const events::SensorGeometry& geometry() const noexcept { return geometry_; }
  [[nodiscard]] const HoughShape& shape() const noexcept { return shape_; }
  [[nodiscard]] const std::string& camera_kind() const noexcept { return camera_kind_; }

  SnapshotBuffer snapshots;
  EventRing events;
  TickRing ticks;
  LatencyTable latency;
  /// The number of connected WebSocket viewers (written by the server).
  std::atomic<int> viewers{0};

 private:
  Config config_;
  Source source_;
  events::SensorGeometry geometry_;
  HoughShape shape_;
  std::string camera_kind_;
};

}  // namespace horizon::view
