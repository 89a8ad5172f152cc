// src/cli/io_replay.hpp — the replay loop shared by `horizon replay` and bench/bench_io.cpp.
//
// Streams a recording through the HorizonEstimator with 1 kHz ticks in
// recording (camera) time: events up to and including a tick time are fed
// before that tick. Optional per-tick callback for logging; optional pacing
// to wall-clock time. Header-only so the benchmark runs exactly this loop.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <thread>

#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/io/event_reader.hpp"

namespace horizon::cli {

struct ReplayTick {
  estimate::Estimate est;
  const io::ImuSample* imu = nullptr;  ///< newest IMU sample at or before the tick (null if none yet)
};

/// Optional observer of the loop (the live view): each packet after the estimator took it and
/// each tick after its estimate, with the host time [CLOCK_MONOTONIC ns] the estimator call began
/// and ended. Called on the loop's thread; must return at once.
class ReplayObserver {
 public:
  virtual ~ReplayObserver() = default;
  virtual void on_packet(const events::EventPacket& p, std::int64_t begin_ns, std::int64_t end_ns) noexcept = 0;
  virtual void on_tick(const ReplayTick& t, const estimate::HorizonEstimator& est, std::int64_t begin_ns,
                       std::int64_t end_ns) noexcept = 0;
};

struct ReplayStats {
  std::uint64_t events = 0;
  std::uint64_t ticks = 0;
  std::uint64_t valid_ticks = 0;
  std::uint64_t imu_samples = 0;
  double wall_s = 0.0;
  bool complete = true;
  std::uint64_t gaps = 0;            ///< forward timestamp jumps longer than max_gap_us, skipped without ticks
  std::int64_t gap_skipped_us = 0;   ///< recording time skipped in them
  std::int64_t first_gap_at_us = 0;  ///< time of the last event before the first gap
  std::int64_t first_gap_us = 0;     ///< length of the first gap
};

/// Default bound on the recording time ticked through without an event (`horizon replay --max-gap-s`).
inline constexpr std::int64_t kDefaultMaxGapUs = 1'000'000;

/// Runs the estimator over `reader`. tick_us: tick period in camera time;
/// realtime: sleep so ticks follow the recording's timing. A forward jump of the
/// timestamps by more than max_gap_us is not ticked through: one tick closes the
/// period before it, the next tick is the first one at or after the event
/// (counted in ReplayStats::gaps), so the work stays bounded by the data.
inline ReplayStats run_replay(io::EventReader& reader, estimate::HorizonEstimator& est, std::int64_t tick_us,
                              bool realtime, const std::function<void(const ReplayTick&)>& on_tick = {},
                              std::int64_t max_gap_us = kDefaultMaxGapUs, ReplayObserver* observer = nullptr) {
  using Clock = std::chrono::steady_clock;
  ReplayStats s;
  io::BatchView b;
  std::int64_t next_tick = INT64_MIN;
  std::int64_t first_tick = 0;
  io::ImuSample last_imu;
  bool have_imu = false;
  std::uint64_t packet_id = 0;
  const auto wall0 = Clock::now();
  const auto now_ns = [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
  };
  auto tick = [&](std::int64_t t) {
    if (realtime) std::this_thread::sleep_until(wall0 + std::chrono::microseconds(t - first_tick - s.gap_skipped_us));
    ReplayTick rt;
    const std::int64_t b0 = observer ? now_ns() : 0;
    rt.est = est.on_tick(t);
    const std::int64_t b1 = observer ? now_ns() : 0;
    rt.imu = have_imu ? &last_imu : nullptr;
    ++s.ticks;
    if (rt.est.meas_valid) ++s.valid_ticks;
    if (on_tick) on_tick(rt);
    if (observer) observer->on_tick(rt, est, b0, b1);
  };
  for (;;) {
    const auto st = reader.next_view(b);
    if (st == io::ReadStatus::kEnd) break;
    if (st == io::ReadStatus::kError) {
      s.complete = false;
      break;
    }
    s.imu_samples += b.imu.size();
    std::size_t imu_i = 0;
    const auto& ev = b.events;
    if (ev.empty()) {
      if (!b.imu.empty()) {
        last_imu = b.imu.back();
        have_imu = true;
      }
      continue;
    }
    if (next_tick == INT64_MIN) {
      // First tick on the first whole tick period at/after the first event.
      next_tick = (ev.front().t_us / tick_us) * tick_us;
      if (next_tick < ev.front().t_us) next_tick += tick_us;
      first_tick = next_tick;
    }
    std::size_t i = 0;
    while (i < ev.size()) {
      std::size_t j = i;
      while (j < ev.size() && ev[j].t_us <= next_tick) ++j;
      if (j > i) {
        const events::EventPacket pk{std::span<const events::Event>(ev.data() + i, j - i), b.arrival_ns, packet_id++};
        const std::int64_t b0 = observer ? now_ns() : 0;
        est.on_packet(pk);
        if (observer) observer->on_packet(pk, b0, now_ns());
        s.events += j - i;
      }
      if (j == ev.size()) break;
      // ev[j] is after the tick: run every tick up to it.
      while (imu_i < b.imu.size() && b.imu[imu_i].t_us <= next_tick) {
        last_imu = b.imu[imu_i++];
        have_imu = true;
      }
      if (ev[j].t_us - next_tick > max_gap_us) {  // a jump in the timestamps: close this period, skip the rest
        tick(next_tick);
        const std::int64_t resume = (ev[j].t_us / tick_us) * tick_us + (ev[j].t_us % tick_us != 0 ? tick_us : 0);
        if (s.gaps++ == 0) {
          s.first_gap_at_us = j > 0 ? ev[j - 1].t_us : next_tick;
          s.first_gap_us = ev[j].t_us - s.first_gap_at_us;
        }
        s.gap_skipped_us += resume - next_tick - tick_us;
        next_tick = resume;
      }
      while (ev[j].t_us > next_tick) {
        tick(next_tick);
        next_tick += tick_us;
      }
      i = j;
    }
    for (; imu_i < b.imu.size(); ++imu_i) {
      last_imu = b.imu[imu_i];
      have_imu = true;
    }
  }
  if (next_tick != INT64_MIN) tick(next_tick);  // the last, partial period
  s.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  return s;
}

}  // namespace horizon::cli
