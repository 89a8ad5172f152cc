// src/view/frame.cpp — encoding the view's binary frames (server thread).
#include "horizon/view/frame.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

#include "horizon/units.hpp"

namespace horizon::view {
namespace {

template <typename T>
void put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}
void put_f32(std::string& out, double v) { put<float>(out, static_cast<float>(v)); }
void put_u16(std::string& out, long v) {
  put<std::uint16_t>(out, static_cast<std::uint16_t>(std::clamp<long>(v, 0, 65535)));
}

}  // namespace

double latency_quantile_ns(const std::uint32_t* bins, double q) noexcept {
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < LatencyBins::kCount; ++i) n += bins[i];
  if (n == 0) return 0.0;
  const auto rank = static_cast<std::uint64_t>(q * static_cast<double>(n - 1)) + 1;
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < LatencyBins::kCount; ++i) {
    seen += bins[i];
    if (seen >= rank) return LatencyBins::upper_ns(i);
  }
  return LatencyBins::upper_ns(LatencyBins::kCount - 1);
}

AccumulatorPeak find_peak(const Snapshot& s, const HoughShape& h) noexcept {
  const int nt = h.theta_columns, nr = h.rho_bins;
  AccumulatorPeak p;
  if (nt <= 0 || nr <= 0) return p;
  const bool gated = s.gate.active && 2 * s.gate.half_width + 1 < nt;
  const int ncol = gated ? 2 * s.gate.half_width + 1 : nt;
  int best = -1;
  std::size_t best_f = 0;
  for (int j = 0; j < ncol; ++j) {
    const int k = gated ? ((s.gate.center_column - s.gate.half_width + j) % nt + nt) % nt : j;
    const std::size_t base = static_cast<std::size_t>(k) * static_cast<std::size_t>(nr);
    for (std::size_t f = base; f < base + static_cast<std::size_t>(nr); ++f) {
      if (s.counts[f] > best || (s.counts[f] == best && f < best_f)) {
        best = s.counts[f];
        best_f = f;
      }
    }
  }
  p.votes = std::max(best, 0);
  p.theta = static_cast<int>(best_f / static_cast<std::size_t>(nr));
  p.rho = static_cast<int>(best_f % static_cast<std::size_t>(nr));
  p.accepted = p.votes >= h.min_votes;
  return p;
}

FrameBuilder::FrameBuilder(Channel& channel, int latency_every)
    : ch_(channel), latency_every_(std::max(1, latency_every)), events_(channel.config().max_events) {
  ticks_.reserve(16384);
}

std::string FrameBuilder::hello_json() const {
  nlohmann::json j;
  j["type"] = "hello";
  j["version"] = kFrameVersion;
  j["source"] = ch_.source() == Source::kReplay ? "replay" : "daemon";
  j["camera"] = ch_.camera_kind();
  j["width"] = ch_.geometry().width;
  j["height"] = ch_.geometry().height;
  j["rate_hz"] = ch_.config().rate_hz;
  j["events_window_ms"] = static_cast<double>(ch_.config().events_window_us) * 1e-3;
  j["max_events"] = ch_.config().max_events;
  const HoughShape& s = ch_.shape();
  j["theta_columns"] = s.theta_columns;
  j["rho_bins"] = s.rho_bins;
  j["theta_step_deg"] = s.theta_step_rad * units::kDegPerRad;
  j["rho_step_px"] = s.rho_step_px;
  j["rho0_px"] = s.rho0_px;
  j["min_votes"] = s.min_votes;
  nlohmann::json stages = nlohmann::json::array();
  for (std::size_t i = 0; i < runtime::kStageCount; ++i)
    stages.push_back(std::string(runtime::stage_name(static_cast<runtime::Stage>(i))));
  stages.push_back("usb_to_command");
  j["latency_rows"] = stages;
  j["latency_bins_per_octave"] = 4;
  j["latency_first_edge_ns"] = 64;
  return j.dump();
}

bool FrameBuilder::next(const ServerStats& stats, double bytes_per_s, std::string& out) {
  if (!ch_.snapshots.take()) return false;
  ++taken_;
  const Snapshot& s = ch_.snapshots.front();
  const double now_s = static_cast<double>(s.input.host_ns - s.input.start_ns) * 1e-9;
  // Event rate over the last second of snapshots; the snapshot rate likewise.
  rate_hist_.push_back({now_s, static_cast<double>(s.input.status.camera.events)});
  while (rate_hist_.size() > 2 && now_s - rate_hist_[1].t_s >= 1.0) rate_hist_.pop_front();
  if (rate_hist_.size() >= 2 && now_s > rate_hist_.front().t_s)
    event_rate_ = (rate_hist_.back().events - rate_hist_.front().events) / (now_s - rate_hist_.front().t_s);
  snap_times_.push_back(now_s);
  while (snap_times_.size() > 2 && now_s - snap_times_.front() > 1.0) snap_times_.pop_front();
  snapshot_rate_ = snap_times_.size() >= 2 && now_s > snap_times_.front()
                       ? static_cast<double>(snap_times_.size() - 1) / (now_s - snap_times_.front())
                       : 0.0;

  const bool with_latency = (taken_ - 1) % static_cast<std::uint64_t>(latency_every_) == 0;
  out.clear();
  put<std::uint32_t>(out, kFrameMagic);
  put<std::uint16_t>(out, kFrameVersion);
  put<std::uint16_t>(out, static_cast<std::uint16_t>(kSectionEvents | kSectionHough | kSectionTicks |
                                                     (with_latency ? kSectionLatency : 0)));
  // --- header and status
  std::uint32_t flags = 0;
  const AccumulatorPeak peak = find_peak(s, ch_.shape());
  const bool bits[] = {ch_.source() == Source::kReplay,
                       s.input.status.armed,
                       s.input.status.camera_connected,
                       s.input.status.has_uart,
                       s.input.status.uart_up,
                       s.input.status.stopping,
                       s.input.estimate.locked,
                       s.input.estimate.meas_valid,
                       s.input.reference != Reference::kNone,
                       s.input.reference == Reference::kTruth,
                       s.gate.active,
                       peak.accepted,
                       s.input.has_command};  // in StatusBit order
  static_assert(std::size(bits) == static_cast<std::size_t>(StatusBit::kMotors) + 1);
  for (std::size_t b = 0; b < std::size(bits); ++b)
    if (bits[b]) flags |= status_flag(static_cast<StatusBit>(b));
  put<std::uint32_t>(out, static_cast<std::uint32_t>(s.seq));
  put<double>(out, now_s);
  put<std::int64_t>(out, s.tick.t_us);
  put<std::uint32_t>(out, flags);
  const double est_deg = s.input.estimate.angle_rad * units::kDegPerRad;
  const double ref_deg = s.input.ref_rad * units::kDegPerRad;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  put_f32(out, est_deg);
  put_f32(out, s.input.estimate.rate_rad_s * units::kDegPerRad);
  put_f32(out, s.input.estimate.meas_valid ? s.input.estimate.meas_angle_rad * units::kDegPerRad : nan);
  put_f32(out, s.input.reference != Reference::kNone ? ref_deg : nan);
  put_f32(out, s.input.reference != Reference::kNone && s.input.estimate.locked ? units::wrap(est_deg - ref_deg, 360.0)
                                                                                : nan);
  put_f32(out, s.tick.duty[0]);
  put_f32(out, s.tick.duty[1]);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(s.input.estimate.votes));
  put<std::uint32_t>(out, static_cast<std::uint32_t>(s.input.estimate.window_size));
  for (const std::uint64_t c :
       {s.input.status.camera.packets, s.input.status.camera.events, s.input.status.camera.device_drops,
        s.input.status.camera.decode_violations, s.input.status.camera.shed_transfers,
        s.input.status.camera.shed_events, s.input.status.camera.disconnects, s.input.status.ticks,
        s.input.status.missed_ticks, s.input.status.estimator_drops, s.input.status.sink_drops, s.input.status.commands,
        ch_.snapshots.published(), ch_.snapshots.replaced(), stats.frames_sent, stats.frames_dropped, stats.bytes_sent,
        stats.clients_refused})
    put<double>(out, static_cast<double>(c));
  put_f32(out, event_rate_);
  put_f32(out, snapshot_rate_);
  put_f32(out, bytes_per_s);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(std::max(0, ch_.viewers.load(std::memory_order_relaxed))));

  // --- events: pixel indices y·width + x of the newest ON, then OFF events
  const events::SensorGeometry& geo = ch_.geometry();
  const std::size_t n = ch_.events.copy_newest(ch_.config().events_window_us, events_);
  const bool wide = static_cast<std::size_t>(geo.width) * geo.height > 65536;
  std::uint32_t n_on = 0, n_off = 0;
  for (std::size_t i = 0; i < n; ++i) (PackedEvent::polarity(events_[i]) ? n_on : n_off) += 1;
  const double span_ms =
      n > 0 ? static_cast<double>(PackedEvent::t_us(events_[n - 1]) - PackedEvent::t_us(events_[0])) * 1e-3 : 0.0;
  put<std::uint16_t>(out, geo.width);
  put<std::uint16_t>(out, geo.height);
  put_f32(out, span_ms);
  put<std::uint32_t>(out, n_on);
  put<std::uint32_t>(out, n_off);
  put<std::uint8_t>(out, static_cast<std::uint8_t>(wide ? 4 : 2));
  put<std::uint8_t>(out, 0);
  for (int pol = 1; pol >= 0; --pol) {
    for (std::size_t i = 0; i < n; ++i) {
      if (PackedEvent::polarity(events_[i]) != pol) continue;
      const int x = PackedEvent::x(events_[i]), y = PackedEvent::y(events_[i]);
      const std::uint32_t idx =
          geo.contains(x, y) ? static_cast<std::uint32_t>(y) * geo.width + static_cast<std::uint32_t>(x) : 0;
      if (wide)
        put<std::uint32_t>(out, idx);
      else
        put<std::uint16_t>(out, static_cast<std::uint16_t>(idx));
    }
  }

  // --- Hough accumulator, 8-bit scaled to its maximum
  const HoughShape& h = ch_.shape();
  const std::size_t bins = static_cast<std::size_t>(h.theta_columns) * static_cast<std::size_t>(h.rho_bins);
  int maxc = 0;
  for (std::size_t f = 0; f < bins; ++f) maxc = std::max<int>(maxc, s.counts[f]);
  put_u16(out, h.theta_columns);
  put_u16(out, h.rho_bins);
  put_u16(out, maxc);
  put_u16(out, h.min_votes);
  put_u16(out, peak.theta);
  put_u16(out, peak.rho);
  put_u16(out, peak.votes);
  put_u16(out, s.gate.center_column);
  put_u16(out, s.gate.half_width);
  put_u16(out, 0);
  for (std::size_t f = 0; f < bins; ++f)
    put<std::uint8_t>(out, static_cast<std::uint8_t>(maxc > 0 ? (s.counts[f] * 255 + maxc / 2) / maxc : 0));

  // --- ticks since the previous frame (the newest 2000 at most)
  ch_.ticks.copy_after(last_tick_, ticks_);
  std::size_t first = ticks_.size() > 2000 ? ticks_.size() - 2000 : 0;
  put<std::uint32_t>(out, static_cast<std::uint32_t>(ticks_.size() - first));
  for (std::size_t i = first; i < ticks_.size(); ++i) {
    const TickSample& t = ticks_[i];
    put<std::uint32_t>(out, static_cast<std::uint32_t>(t.index));
    put<double>(out, static_cast<double>(t.t_us) * 1e-6);
    put_f32(out, static_cast<double>(t.host_ns - s.input.start_ns) * 1e-9);
    put<float>(out, t.est_deg);
    put<float>(out, t.rate_dps);
    put<float>(out, (t.flags & kRefValid) != 0 ? t.ref_deg : std::numeric_limits<float>::quiet_NaN());
    put<float>(out, t.duty[0]);
    put<float>(out, t.duty[1]);
    put<std::uint8_t>(out, t.flags);
  }
  if (!ticks_.empty()) last_tick_ = ticks_.back().index;

  if (with_latency) put_latency(out, now_s);
  return true;
}

void FrameBuilder::put_latency(std::string& out, double now_s) {
  // Last second: the cumulative counts now minus those of ≥ 1 s ago.
  ch_.latency.copy(lat_now_);
  lat_hist_.push_back({now_s, lat_now_});
  while (lat_hist_.size() > 2 && now_s - lat_hist_[1].t_s >= 1.0) lat_hist_.pop_front();
  const LatencyMark& old = lat_hist_.front();
  const bool have_old = lat_hist_.size() >= 2;
  const double window_s = have_old ? now_s - old.t_s : now_s;
  put<std::uint8_t>(out, static_cast<std::uint8_t>(kLatencyRows));
  put<std::uint8_t>(out, 0);
  put<std::uint16_t>(out, static_cast<std::uint16_t>(WireLatency::kBins));
  put_f32(out, window_s);
  std::vector<std::uint32_t> win(LatencyBins::kCount);
  for (std::size_t r = 0; r < kLatencyRows; ++r) {
    std::uint64_t cnt = 0, total = 0;
    std::size_t top = 0;
    for (std::size_t b = 0; b < LatencyBins::kCount; ++b) {
      const std::size_t i = r * LatencyBins::kCount + b;
      win[b] = have_old ? lat_now_[i] - old.counts[i] : lat_now_[i];
      cnt += win[b];
      total += lat_now_[i];
      if (win[b] > 0) top = b;
    }
    put<std::uint32_t>(out, static_cast<std::uint32_t>(cnt));
    put<double>(out, static_cast<double>(total));
    put_f32(out, latency_quantile_ns(win.data(), 0.5));
    put_f32(out, latency_quantile_ns(win.data(), 0.99));
    put_f32(out, cnt > 0 ? LatencyBins::upper_ns(top) : 0.0);
    // 4 bins per octave on the wire: bin 0 (< 64 ns), 80 merged bins, overflow.
    put_u16(out, win[0]);
    for (std::size_t w = 0; w + 2 < WireLatency::kBins; ++w) {
      std::uint64_t sum = 0;
      for (int k = 0; k < WireLatency::kMerge; ++k)
        sum += win[1 + w * WireLatency::kMerge + static_cast<std::size_t>(k)];
      put_u16(out, static_cast<long>(std::min<std::uint64_t>(sum, 65535)));
    }
    put_u16(out, win[LatencyBins::kCount - 1]);
  }
}

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ServerStats, frames_built, frames_sent, frames_dropped, bytes_sent, clients_total,
                                   clients_refused, clients_closed_stalled, http_requests, http_errors, ws_errors)

std::string FrameBuilder::status_json(const ServerStats& stats, double bytes_per_s) const {
  nlohmann::json j = stats;
  j["source"] = ch_.source() == Source::kReplay ? "replay" : "daemon";
  j["camera"] = ch_.camera_kind();
  j["snapshots_published"] = ch_.snapshots.published();
  j["snapshots_replaced"] = ch_.snapshots.replaced();
  j["snapshots_taken"] = taken_;
  j["snapshot_rate_hz"] = snapshot_rate_;
  j["event_rate"] = event_rate_;
  j["viewers"] = ch_.viewers.load(std::memory_order_relaxed);
  j["bytes_per_s"] = bytes_per_s;
  if (taken_ > 0) {
    const Snapshot& s = ch_.snapshots.front();
    j["t_us"] = s.tick.t_us;
    j["est_angle_deg"] = s.input.estimate.angle_rad * units::kDegPerRad;
    j["ticks"] = s.input.status.ticks;
    j["missed_ticks"] = s.input.status.missed_ticks;
    j["events"] = s.input.status.camera.events;
  }
  return j.dump();
}

}  // namespace horizon::view
