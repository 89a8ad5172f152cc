// src/view/publisher.cpp — the reactor's side of the live view (no allocation, no lock, no syscall).
#include "horizon/view/publisher.hpp"

#include <algorithm>

#include "horizon/estimate/hough_accumulator.hpp"
#include "horizon/units.hpp"

namespace horizon::view {

HoughShape hough_shape(const estimate::HorizonEstimator& est) {
  const estimate::HoughAccumulator& acc = est.accumulator();
  HoughShape s;
  s.theta_columns = acc.theta_columns();
  s.rho_bins = acc.rho_bins();
  s.theta_step_rad = acc.theta_step_rad();
  s.rho_step_px = acc.rho_step_px();
  s.rho0_px = acc.rho_px(0);
  s.min_votes = acc.config().min_votes;
  s.buffer_size = acc.counts_buffer_size();
  return s;
}

void Publisher::on_tick(const TickInput& t, const estimate::HorizonEstimator& est) noexcept {
  using units::kDegPerRad;
  TickSample s;
  s.index = ++tick_index_;
  s.t_us = t.estimate.t_us;
  s.host_ns = t.host_ns;
  s.est_deg = static_cast<float>(t.estimate.angle_rad * kDegPerRad);
  s.rate_dps = static_cast<float>(t.estimate.rate_rad_s * kDegPerRad);
  s.ref_deg = static_cast<float>(t.ref_rad * kDegPerRad);
  s.flags = static_cast<std::uint8_t>((t.estimate.meas_valid ? kMeasValid : 0) | (t.estimate.locked ? kLocked : 0) |
                                      (t.reference != Reference::kNone ? kRefValid : 0) |
                                      (t.status.armed ? kArmed : 0) | (t.has_command ? kHasDuty : 0));
  if (t.has_command) {
    s.duty[0] = t.command.duty[0];
    s.duty[1] = t.command.duty[1];
  }
  ch_.ticks.push(s);

  const auto period_ns = static_cast<std::int64_t>(1e9 / ch_.config().rate_hz);
  if (last_publish_ns_ != INT64_MIN && t.host_ns - last_publish_ns_ < period_ns) return;
  last_publish_ns_ = t.host_ns;

  Snapshot& o = ch_.snapshots.back();
  o.seq = ch_.snapshots.published() + 1;
  o.tick_index = s.index;
  o.tick = s;
  o.input = t;
  // The accumulator as the tick's peak search left it (no deferred work: a plain copy of its
  // bins); the server finds the peak in the copy (frame.cpp), off the tick path.
  est.accumulator().copy_counts(o.counts.data());
  o.gate = est.last_gate();
  ch_.snapshots.publish();
}

void Publisher::scan_trace(const runtime::TraceRing& trace) noexcept {
  const std::uint64_t total = trace.total();
  if (total < trace_seen_) trace_seen_ = 0;  // the ring was cleared
  std::uint64_t i = std::max<std::uint64_t>(trace_seen_, total > trace.capacity() ? total - trace.capacity() : 0);
  for (; i < total; ++i) {
    const runtime::Span& s = trace.at(i);
    if (s.kind == 0 && s.id < runtime::kStageCount)
      on_stage(static_cast<runtime::Stage>(s.id), static_cast<std::int64_t>(s.duration_ns));
  }
  trace_seen_ = total;
}

void DaemonFeed::on_tick(const runtime::DaemonTickInfo& d) noexcept {
  TickInput t;
  t.host_ns = d.wake_ns;
  t.start_ns = d.start_ns;
  t.estimate = d.output->estimate;
  if (d.encoder != nullptr && d.encoder->valid) {
    t.reference = Reference::kEncoder;
    t.ref_rad = d.encoder->body_rad - d.encoder->disk_rad;
  } else if (d.has_truth) {
    t.reference = Reference::kTruth;
    t.ref_rad = d.truth_rel_rad;
  }
  t.has_command = true;
  t.command = d.output->command;
  t.status = d.status;
  pub_.scan_trace(*d.trace);
  pub_.on_tick(t, *d.estimator);
}

}  // namespace horizon::view
