// horizon/view/frame.hpp — the view server's binary WebSocket frames (docs/view.md, "Wire format").
//
// FrameBuilder runs on the server thread: it takes the newest Snapshot, the
// tick and event rings and the latency table of a Channel and encodes one
// little-endian binary frame of a few kB: header and status, the event image
// (pixel indices of the newest ON and OFF events), the Hough accumulator
// (8-bit, scaled to its maximum), the ticks since the previous frame, and
// every `latency_every`-th frame the per-stage histograms of the last second
// with p50 / p99. hello_json() is the text message a client gets first.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "horizon/view/channel.hpp"

namespace horizon::view {

inline constexpr std::uint32_t kFrameMagic = 0x31565A48;  // "HZV1"
inline constexpr std::uint16_t kFrameVersion = 1;

enum FrameSection : std::uint16_t {
  kSectionEvents = 1U << 0,
  kSectionHough = 1U << 1,
  kSectionTicks = 1U << 2,
  kSectionLatency = 1U << 3,
};

/// The status flags of a frame: bit k of its `u32` flags is StatusBit k (docs/view.md).
enum class StatusBit : std::uint8_t {
  kReplay,  ///< the source is `horizon replay`
  kArmed,   ///< the tick's command was armed
  kCamera,  ///< the camera is connected
  kHasUart,
  kUartUp,
  kStopping,
  kLocked,     ///< the filter is initialised
  kMeasValid,  ///< a line was accepted this tick
  kRefValid,   ///< the reference (encoder or truth) is known
  kRefTruth,   ///< ... and it is the ground truth
  kGate,       ///< the peak search was gated
  kPeakAccepted,
  kMotors,  ///< the source commands motors (duties are meaningful)
};
[[nodiscard]] constexpr std::uint32_t status_flag(StatusBit b) noexcept { return 1U << static_cast<unsigned>(b); }

/// The latency histograms as frames carry them: 4 bins per octave (LatencyBins merged by 4).
struct WireLatency {
  static constexpr int kMerge = LatencyBins::kPerOctave / 4;
  static constexpr std::size_t kBins = 1 + static_cast<std::size_t>(4 * LatencyBins::kOctaves) + 1;
};

/// p-quantile [ns] of a histogram in LatencyBins (the upper edge of the bin holding the rank); 0 if empty.
[[nodiscard]] double latency_quantile_ns(const std::uint32_t* bins, double q) noexcept;

/// The peak of a snapshot's accumulator as the tick's search found it: the maximum over the
/// searched θ columns (the gate's, or all), the lowest bin index on ties.
struct AccumulatorPeak {
  int theta = 0;  ///< θ column
  int rho = 0;    ///< ρ bin
  int votes = 0;
  bool accepted = false;  ///< votes ≥ the vote threshold
};
[[nodiscard]] AccumulatorPeak find_peak(const Snapshot& s, const HoughShape& shape) noexcept;

/// Counters of the server, shown in the frames and printed at exit.
struct ServerStats {
  std::uint64_t frames_built = 0;
  std::uint64_t frames_sent = 0;     ///< frame × client deliveries completed
  std::uint64_t frames_dropped = 0;  ///< frame × client not sent: the client was still busy with older ones
  std::uint64_t bytes_sent = 0;      ///< WebSocket payload bytes completed
  std::uint64_t clients_total = 0;
  std::uint64_t clients_refused = 0;
  std::uint64_t clients_closed_stalled = 0;
  std::uint64_t http_requests = 0;
  std::uint64_t http_errors = 0;  ///< 4xx / 5xx answers and malformed requests
  std::uint64_t ws_errors = 0;    ///< WebSocket sessions ended by a protocol error
};

class FrameBuilder {
 public:
  explicit FrameBuilder(Channel& channel, int latency_every = 6);
  /// Takes the newest snapshot; false when none was published since the last call.
  bool next(const ServerStats& stats, double bytes_per_s, std::string& out);
  /// The first (text) message of a session: source, camera, geometry, shape, stage names.
  [[nodiscard]] std::string hello_json() const;
  /// Status as JSON (GET /status.json), from the newest snapshot taken.
  [[nodiscard]] std::string status_json(const ServerStats& stats, double bytes_per_s) const;
  [[nodiscard]] std::uint64_t snapshots_taken() const noexcept { return taken_; }

 private:
  void put_latency(std::string& out, double now_s);

  Channel& ch_;
  int latency_every_;
  std::uint64_t taken_ = 0;
  std::uint64_t last_tick_ = 0;
  std::vector<std::uint64_t> events_;
  std::vector<TickSample> ticks_;
  std::vector<std::uint32_t> lat_now_;
  struct LatencyMark {
    double t_s;
    std::vector<std::uint32_t> counts;
  };
  std::deque<LatencyMark> lat_hist_;
  struct RateMark {
    double t_s;
    double events;
  };
  std::deque<RateMark> rate_hist_;
  double event_rate_ = 0.0;
  double snapshot_rate_ = 0.0;
  std::deque<double> snap_times_;
};

}  // namespace horizon::view
