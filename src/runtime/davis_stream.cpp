// src/runtime/davis_stream.cpp — DAVIS transfers in, stamped packets out; stale ones shed.
#include "horizon/runtime/davis_stream.hpp"

#include <algorithm>
#include <array>

#include "horizon/protocol/davis_wire_scan.hpp"
#include "horizon/runtime/clock.hpp"

namespace horizon::runtime {

DavisStream::DavisStream(TraceRing& trace, std::size_t max_transfer_bytes)
    : trace_(trace), max_transfer_bytes_(max_transfer_bytes) {
  decoded_.resize(max_transfer_bytes / 2 + 2);
  imu_.resize(max_transfer_bytes / 34 + 2);
}

void DavisStream::reset(std::uint16_t width, std::uint16_t height, protocol::WireFormat format) {
  earlier_violations_ += decoder_.counters().total_violations();
  decoder_ = protocol::DavisWireDecoder(width, height, protocol::OddBytePolicy::kCarry, format);
  if (format == protocol::WireFormat::kDvxplorer && decoded_.size() < max_transfer_bytes_ / 2 * 8 + 8)
    decoded_.resize(max_transfer_bytes_ / 2 * 8 + 8);
  mapping_.reset();
  behind_ = false;
}

void DavisStream::reserve(std::size_t max_transfer_bytes) {
  max_transfer_bytes_ = std::max(max_transfer_bytes_, max_transfer_bytes);
  if (decoded_.size() < max_transfer_bytes / 2 + 2) decoded_.resize(max_transfer_bytes / 2 + 2);
  if (imu_.size() < max_transfer_bytes / 34 + 2) imu_.resize(max_transfer_bytes / 34 + 2);
}

bool DavisStream::stale(std::span<const std::byte> bytes, std::int64_t arrival_ns, std::int64_t due_ns,
                        bool newer_waiting) const noexcept {
  if (!shed_config_.enabled) return false;
  bool old = false;
  if (due_ns != kDueUnknown) {
    old = arrival_ns - due_ns > shed_config_.stale_ns;
  } else if (behind_ && mapping_.valid()) {
    // Live camera known to be lagging: this transfer's newest timestamp, mapped to host time
    // (a wrap or reset inside, rare: no estimate, decoded, which keeps this simple).
    const protocol::WireSkip k = protocol::scan_wire_state(bytes, decoder_.width(), decoder_.height());
    if (const auto t = protocol::newest_time_us(k, decoder_.current_time_us()))
      old = arrival_ns - mapping_.to_host_ns(*t + offset_us_) > shed_config_.stale_ns;
  }
  // Never starve the estimator: the newest stale data is decoded once per tick period, and
  // something at least every max_gap_ns while the backlog lasts.
  const std::int64_t since_decode = arrival_ns - last_decode_arrival_ns_;
  return old && since_decode < (newer_waiting ? shed_config_.max_gap_ns : shed_config_.min_decode_period_ns);
}

DavisStream::Verdict DavisStream::on_transfer(DavisTransferStatus status, std::span<const std::byte> bytes,
                                              std::int64_t arrival_ns, std::int64_t due_ns,
                                              bool newer_waiting) noexcept {
  ++transfers_;
  if (!bytes.empty()) {
    const std::uint64_t id = next_id_++;
    if (tap_) tap_(arrival_ns, bytes);  // a recording keeps everything, shed or not
    counters_.bytes += bytes.size();
    if (stale(bytes, arrival_ns, due_ns, newer_waiting)) {
      skip(bytes, id);
    } else {
      last_decode_arrival_ns_ = arrival_ns;
      decode(bytes, arrival_ns, id);
    }
    counters_.decode_violations = earlier_violations_ + decoder_.counters().total_violations();
  } else {
    ++empty_transfers_;
  }
  switch (status) {
    case DavisTransferStatus::kCompleted:
    case DavisTransferStatus::kTimedOut: return Verdict::kResubmit;
    case DavisTransferStatus::kCancelled: return Verdict::kRetire;
    default: ++failed_transfers_; return Verdict::kLost;
  }
}

protocol::DecodeResult DavisStream::decode_some(std::span<const std::byte>& rest) noexcept {
  // IMU samples are written out only when someone takes them (else the decoder counts them).
  const std::span<protocol::WireImuSample> imu_out =
      on_imu_ ? std::span<protocol::WireImuSample>(imu_.data(), imu_.size()) : std::span<protocol::WireImuSample>{};
  const protocol::DecodeResult r =
      decoder_.decode(rest, std::span<events::Event>(decoded_.data(), decoded_.size()), imu_out);
  rest = rest.subspan(r.bytes_consumed);
  if (offset_us_ != 0) {
    for (std::size_t i = 0; i < r.events; ++i) decoded_[i].t_us += offset_us_;
    for (std::size_t i = 0; i < r.imu_samples; ++i) imu_[i].t_us += offset_us_;
  }
  counters_.packets += 1;
  return r;
}

void DavisStream::hand_imu(const protocol::DecodeResult& r, std::int64_t arrival_ns) const noexcept {
  if (r.imu_samples > 0 && on_imu_)
    on_imu_(std::span<const protocol::WireImuSample>(imu_.data(), r.imu_samples), arrival_ns);
}

void DavisStream::decode(std::span<const std::byte> bytes, std::int64_t arrival_ns, std::uint64_t id) noexcept {
  // One word carries at most one event, so one pass normally fits; loop in case it does not.
  // The events are counted once the packets have been handed on.
  std::span<const std::byte> rest = bytes;
  std::size_t n = 0;
  protocol::DecodeResult first;
  {
    ScopedSpan span(trace_, Stage::kDecode, id);
    first = decode_some(rest);
    n = first.events;
    span.set_payload(static_cast<std::int64_t>(n));
  }
  if (n > 0) {
    const events::EventPacket p{std::span<const events::Event>(decoded_.data(), n), arrival_ns, id};
    mapping_.add(p.last_t_us(), arrival_ns);
    // Did this transfer land later than the window after its newest event (the clock
    // mapping's lower envelope is the on-time arrival)? Then the live stream is lagging.
    if (shed_config_.enabled && mapping_.valid())
      behind_ = arrival_ns - mapping_.to_host_ns(p.last_t_us()) > shed_config_.stale_ns;
    if (on_packet_) on_packet_(p);
  }
  hand_imu(first, arrival_ns);
  std::size_t total = n;
  while (!rest.empty()) {  // output filled (not reachable with the sizing above): further packets
    const std::uint64_t more = next_id_++;
    const protocol::DecodeResult r = decode_some(rest);
    total += r.events;
    if (r.events > 0 && on_packet_)
      on_packet_(events::EventPacket{std::span<const events::Event>(decoded_.data(), r.events), arrival_ns, more});
    hand_imu(r, arrival_ns);
    if (r.bytes_consumed == 0 && r.events == 0 && r.imu_samples == 0) break;
  }
  counters_.events += total;
}

void DavisStream::skip(std::span<const std::byte> bytes, std::uint64_t id) noexcept {
  const std::int64_t begin = monotonic_ns();
  if (decoder_.format() == protocol::WireFormat::kDvxplorer) {
    // The state-word scan knows the DAVIS rows and columns only: a DVXplorer transfer is decoded
    // (its column and groups carry on exactly) and its events are not handed on.
    for (std::span<const std::byte> rest = bytes; !rest.empty();) {
      const protocol::DecodeResult r =
          decoder_.decode(rest, std::span<events::Event>(decoded_.data(), decoded_.size()));
      if (r.bytes_consumed == 0) break;
      rest = rest.subspan(r.bytes_consumed);
    }
    count_shed(bytes.size());
    trace_.record(Stage::kShed, id, begin, monotonic_ns(), static_cast<std::int64_t>(bytes.size()));
    return;
  }
  std::span<const std::byte> rest = bytes;
  events::Event scratch[2];
  const std::span<events::Event> out(scratch, 2);
  // A byte pending from the previous transfer completes its word with our first byte.
  if (decoder_.has_pending_byte()) {
    (void)decoder_.decode(rest.subspan(0, 1), out);
    rest = rest.subspan(1);
  }
  const std::size_t even = rest.size() & ~std::size_t{1};
  // Replay the state-changing words only (protocol::state_words()).
  const protocol::WireSkip k = protocol::scan_wire_state(rest.subspan(0, even), decoder_.width(), decoder_.height());
  std::array<std::byte, protocol::kMaxStateBytes> synth{};
  const std::size_t n = protocol::state_words(k, synth);
  (void)decoder_.decode(std::span<const std::byte>(synth.data(), n), out);
  if (even < rest.size()) (void)decoder_.decode(rest.subspan(even), out);  // odd last byte stays pending
  count_shed(bytes.size());
  trace_.record(Stage::kShed, id, begin, monotonic_ns(), static_cast<std::int64_t>(bytes.size()));
}

void DavisStream::count_shed(std::size_t bytes) noexcept {
  // Estimated events: this stream's decoded events per byte (a DVS event is 2–4 bytes; 4 before any decode).
  const std::uint64_t decoded_bytes = counters_.bytes - shed_.bytes - bytes;
  const std::uint64_t est =
      counters_.events > 0 && decoded_bytes > 0
          ? static_cast<std::uint64_t>(static_cast<double>(bytes) * static_cast<double>(counters_.events) /
                                       static_cast<double>(decoded_bytes))
          : bytes / 4;
  ++shed_.transfers;
  shed_.bytes += bytes;
  shed_.events_estimate += est;
  counters_.shed_transfers = shed_.transfers;
  counters_.shed_bytes = shed_.bytes;
  counters_.shed_events = shed_.events_estimate;
}

}  // namespace horizon::runtime
