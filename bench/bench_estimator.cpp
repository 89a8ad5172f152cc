// bench/bench_estimator.cpp — cost of the estimate layer (issue 2, issue 7).
//
// Per-event Hough add + remove, window push/evict, peak search, Kalman step,
// and the full 1 kHz tick (packet in, window eviction, peak, angle, Kalman) at
// N = 80..640 and 5° / 2.5° / 1° bins, fed by a synthetic rotating horizon
// (~1 event per pixel crossing on 240 × 180: ~86 new events per tick at
// 360 °/s, ~380 at 1600 °/s). The naive baseline rebuilds the accumulator from
// the window every tick with the same kernels (one bins call per window, the
// AVX-512 plane count and maximum where the accumulator uses them) and the
// same bulk window update, so ratios are honest.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <numbers>
#include <random>
#include <span>
#include <vector>

#include "horizon/estimate/angles.hpp"
#include "horizon/estimate/event_window.hpp"
#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/estimate/hough_accumulator.hpp"
#include "horizon/estimate/kalman_filter.hpp"
#include "horizon/units.hpp"
#include "spin_stream.hpp"

namespace {

using namespace horizon;
using namespace horizon::estimate;

using bench::SpinStream;

/// One second of a horizon spinning at rate_dps (scene seed 42), cut at the ticks.
const SpinStream& stream_for(int rate_dps) { return bench::spin_stream(rate_dps, 42); }

std::vector<std::pair<float, float>> random_points(std::size_t n) {
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<int> xs(0, 239), ys(0, 179);
  std::vector<std::pair<float, float>> p(n);
  for (auto& q : p) q = {static_cast<float>(xs(rng)) - 119.5F, 89.5F - static_cast<float>(ys(rng))};
  return p;
}

HoughConfig hough(double theta_bin_deg) {
  HoughConfig c;
  c.theta_bin_deg = theta_bin_deg;
  c.max_rho_px = std::hypot(119.5, 89.5) + 1.0;
  return c;
}

// --- per-event costs --------------------------------------------------------

void BM_HoughAddRemove(benchmark::State& state) {
  const double bin = static_cast<double>(state.range(0)) / 10.0;
  const std::size_t slots = 80;
  HoughAccumulator acc(hough(bin), slots);
  const auto pts = random_points(4096);
  for (std::size_t s = 0; s < slots; ++s) acc.add(s, pts[s].first, pts[s].second);
  std::size_t i = slots;
  std::size_t slot = 0;
  for (auto _ : state) {
    acc.remove(slot);
    const auto& p = pts[i & 4095];
    acc.add(slot, p.first, p.second);
    slot = slot + 1 == slots ? 0 : slot + 1;
    ++i;
  }
  benchmark::DoNotOptimize(acc.peak());
  state.SetItemsProcessed(state.iterations());
  state.counters["theta_columns"] = acc.theta_columns();
}
BENCHMARK(BM_HoughAddRemove)->Arg(50)->Arg(25)->Arg(10)->ArgName("theta_bin_x10");

void BM_WindowPushEvict(benchmark::State& state) {
  EventWindow w(80, 3000);
  WindowEvent e;
  std::int64_t t = 0;
  std::size_t evicted = 0;
  for (auto _ : state) {
    e.t_us = ++t;
    benchmark::DoNotOptimize(w.push(e, [&](std::size_t, const WindowEvent&) { ++evicted; }));
  }
  benchmark::DoNotOptimize(evicted);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_WindowPushEvict);

void BM_PeakSearchAfterRemoval(benchmark::State& state) {
  // Worst case: a removal hit the maximum, so the peak needs a full rescan.
  const double bin = static_cast<double>(state.range(0)) / 10.0;
  HoughAccumulator acc(hough(bin), 81);
  for (std::size_t s = 0; s < 80; ++s) acc.add(s, -100.0F + 2.5F * static_cast<float>(s), 0.3F);
  for (auto _ : state) {
    acc.remove(0);
    acc.add(0, -100.0F, 0.3F);
    acc.remove(0);  // leaves the tracked maximum stale
    benchmark::DoNotOptimize(acc.peak());
    acc.add(0, -100.0F, 0.3F);
  }
  state.counters["bins"] = acc.theta_columns() * acc.rho_bins();
}
BENCHMARK(BM_PeakSearchAfterRemoval)->Arg(50)->Arg(25)->Arg(10)->ArgName("theta_bin_x10");

void BM_KalmanPredictUpdate(benchmark::State& state) {
  KalmanFilter kf(1.0, 10000.0, 10.0);
  kf.initialize(0.0, 0.0, 10.0, 10000.0);
  double z = 0.0;
  for (auto _ : state) {
    kf.predict(0.001, 0.0);
    z += 0.001;
    benchmark::DoNotOptimize(kf.update(z));
  }
}
BENCHMARK(BM_KalmanPredictUpdate);

// --- the full tick ----------------------------------------------------------

// Args: window N, θ bin ×10, rotation rate [°/s], mode (0 paper, 1 refined,
// 2 refined without line holding: the gated Hough peak of before issue 13),
// packets per tick (the DAVIS flushes USB packets every 125 µs: 8 per tick).
void BM_Tick(benchmark::State& state) {
  EstimatorConfig cfg;
  cfg.window_events = static_cast<std::size_t>(state.range(0));
  cfg.theta_bin_deg = static_cast<double>(state.range(1)) / 10.0;
  cfg.mode = state.range(3) != 0 ? Mode::kRefined : Mode::kPaper;
  cfg.hold_line = state.range(3) != 2;
  const SpinStream& s = stream_for(static_cast<int>(state.range(2)));
  HorizonEstimator est(cfg);
  const std::size_t packets = static_cast<std::size_t>(state.range(4));
  std::size_t k = 1;
  std::int64_t valid = 0;
  for (auto _ : state) {
    bench::wrap_tick(state, s, k, [&] { est.reset(); });
    const std::size_t b = s.tick_end[k - 1];
    const std::size_t n = s.tick_end[k] - b;
    for (std::size_t q = 0; q < packets; ++q) {
      events::EventPacket p;
      const std::size_t lo = b + n * q / packets;
      const std::size_t hi = b + n * (q + 1) / packets;
      p.events = std::span<const events::Event>(s.events.data() + lo, hi - lo);
      est.on_packet(p);
    }
    const Estimate e = est.on_tick(static_cast<std::int64_t>(k) * 1000);
    valid += e.meas_valid ? 1 : 0;
    benchmark::DoNotOptimize(e);
    ++k;
  }
  state.counters["new_events_per_tick"] = s.events_per_tick();
  state.counters["valid_fraction"] = static_cast<double>(valid) / static_cast<double>(state.iterations());
}

void tick_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"N", "theta_bin_x10", "rate_dps", "refined", "packets"});
  for (int mode : {0, 1}) {
    for (int rate : {360, 1600}) b->Args({80, 50, rate, mode, 1});
    for (int n : {160, 320, 640}) b->Args({n, 50, 360, mode, 1});
    for (int bin : {25, 10}) b->Args({80, bin, 360, mode, 1});
  }
  b->Args({640, 10, 360, 0, 1});
  for (int rate : {360, 1600}) b->Args({80, 50, rate, 2, 1});
  // Incremental vs rebuild: new events per tick (30/100/360/1600 °/s ≈ 8/27/91/388) against N.
  for (int rate : {30, 100}) b->Args({80, 50, rate, 0, 1});
  for (int rate : {30, 100, 1600}) b->Args({640, 50, rate, 0, 1});
  b->Args({80, 50, 360, 0, 8});
  b->Args({80, 50, 1600, 0, 8});
}
BENCHMARK(BM_Tick)->Apply(tick_args);

// --- naive baseline: rebuild the accumulator from the window every tick -----

/// The same vote arithmetic and kernels as HoughAccumulator (one bins call for
/// the whole window; with AVX-512 and ≤ 64 ρ bins / ≤ 255 events the same
/// bit-sliced plane count and maximum as the accumulator's rebuild, otherwise
/// flat u16 bins, scalar increments and the vector maximum scan), without
/// per-slot bookkeeping: the rebuild as carefully as the estimator's own path.
class NaiveHough {
 public:
  NaiveHough(const HoughConfig& c, std::size_t max_events) {
    n_theta_ = static_cast<std::size_t>(std::lround(180.0 / c.theta_bin_deg));
    n_pad_ = (n_theta_ + kHoughColumnBlock - 1) / kHoughColumnBlock * kHoughColumnBlock;
    const int off = static_cast<int>(std::ceil(c.max_rho_px / c.rho_bin_px + 1e-3));
    n_rho_ = static_cast<std::size_t>(2 * off + 1);
    bias_ = static_cast<float>(off) + 0.5F;
    cos_.assign(n_pad_, 0.0F);
    sin_.assign(n_pad_, 0.0F);
    for (std::size_t k = 0; k < n_theta_; ++k) {
      const double th = static_cast<double>(k) * std::numbers::pi / static_cast<double>(n_theta_);
      cos_[k] = static_cast<float>(std::cos(th) / c.rho_bin_px);
      sin_[k] = static_cast<float>(std::sin(th) / c.rho_bin_px);
    }
    counts_.assign((n_theta_ * n_rho_ + kHoughScanBlock - 1) / kHoughScanBlock * kHoughScanBlock, 0);
    base_.assign(n_pad_, 0);
    for (std::size_t k = 0; k < n_theta_; ++k) base_[k] = static_cast<std::int32_t>(k * n_rho_);
    step_rad_ = std::numbers::pi / static_cast<double>(n_theta_);
    planes_ok_ = kernels_.planes_supported(n_rho_, max_events);
    if (planes_ok_) {
      rho8_.assign(max_events * n_pad_, 0);
      planes_.assign(hough_plane_words(n_theta_), 0);
    } else {
      bins_.assign(max_events * n_pad_, 0);
    }
  }
  /// Votes the window's events (runs of consecutive slots) and returns
  /// (votes, θ [rad]) of the maximum.
  std::pair<int, double> rebuild(const EventWindow& w) noexcept {
    const std::size_t n = w.size();
    if (n == 0) return {0, 0.0};
    const std::size_t first = w.slot_of(0);
    const std::size_t run = std::min(n, w.capacity() - first);
    const WindowEvent* ev = w.slots();
    bins(&ev[first].u_px, run, 0);
    bins(&ev[0].u_px, n - run, run);
    std::size_t at = 0;
    int m = 0;
    if (planes_ok_) {
      at = kernels_.planes_build_peak(rho8_.data(), n_pad_, nullptr, n, n_theta_, n_rho_, planes_.data(), m);
    } else {
      std::memset(counts_.data(), 0, counts_.size() * sizeof(std::uint16_t));
      std::uint16_t* counts = counts_.data();
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint16_t* row = bins_.data() + i * n_pad_;
        for (std::size_t k = 0; k < n_theta_; ++k) ++counts[row[k]];
      }
      std::uint16_t m16 = 0;
      at = kernels_.max_scan(counts_.data(), counts_.size(), m16);
      m = m16;
    }
    return {m, static_cast<double>(at / n_rho_) * step_rad_};
  }

 private:
  void bins(const float* uv, std::size_t n, std::size_t row0) noexcept {
    if (n == 0) return;
    kernels_.flat_bins_run(cos_.data(), sin_.data(), base_.data(), n_pad_, bias_, static_cast<int>(n_rho_) - 1, uv,
                           sizeof(WindowEvent), n, planes_ok_ ? nullptr : bins_.data() + row0 * n_pad_,
                           planes_ok_ ? rho8_.data() + row0 * n_pad_ : nullptr, n_pad_);
  }

  HoughKernels kernels_{hough_best_isa()};
  std::size_t n_theta_ = 0, n_pad_ = 0, n_rho_ = 0;
  float bias_ = 0.0F;
  double step_rad_ = 0.0;
  bool planes_ok_ = false;
  std::vector<float> cos_, sin_;
  std::vector<std::uint16_t> counts_;
  std::vector<std::uint16_t> bins_;
  std::vector<std::uint8_t> rho8_;
  std::vector<std::uint64_t> planes_;
  std::vector<std::int32_t> base_;
};

// Args: window N, θ bin ×10, rate [°/s]. Paper pipeline, accumulator rebuilt per tick.
void BM_NaiveTick(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  const SpinStream& s = stream_for(static_cast<int>(state.range(2)));
  NaiveHough acc(hough(static_cast<double>(state.range(1)) / 10.0), n);
  EventWindow w(n, 3000);
  KalmanFilter kf(1.0 * kRadPerDeg * kRadPerDeg, 10000.0 * kRadPerDeg * kRadPerDeg, 10.0 * kRadPerDeg * kRadPerDeg);
  auto none = [](std::size_t, const WindowEvent&) {};
  std::size_t k = 1;
  for (auto _ : state) {
    bench::wrap_tick(state, s, k, [&] {
      w.clear();
      kf.reset();
    });
    const std::int64_t t = static_cast<std::int64_t>(k) * 1000;
    // Only the newest N of the packet can survive: push just those (fair to the baseline).
    std::size_t b = s.tick_end[k - 1];
    const std::size_t e = s.tick_end[k];
    if (e - b > n) b = e - n;
    // Bulk window update, as the estimator does it: evict the overflow, append.
    const std::size_t room = n - w.size();
    if (e - b > room) w.evict_oldest(e - b - room, none);
    const events::Event* src = s.events.data() + b;
    w.append(e - b, [src](std::size_t i) {
      WindowEvent we;
      we.t_us = src[i].t_us;
      we.u_px = static_cast<float>(src[i].x) - 119.5F;
      we.v_px = 89.5F - static_cast<float>(src[i].y);
      we.polarity = src[i].polarity;
      return we;
    });
    w.evict_expired(t, none);
    const auto [votes, theta] = acc.rebuild(w);
    if (kf.initialized()) kf.predict(0.001, 0.0);
    if (votes >= 40) {
      const double meas = 0.5 * horizon::units::kPi - theta;
      if (kf.initialized()) {
        kf.update(unwrap_to(meas, kf.angle(), horizon::units::kPi));
      } else {
        kf.initialize(meas, 0.0, 1e-2, 1.0);
      }
    }
    benchmark::DoNotOptimize(kf.state());
    ++k;
  }
  state.counters["new_events_per_tick"] = s.events_per_tick();
}

void naive_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"N", "theta_bin_x10", "rate_dps"});
  for (int rate : {360, 1600}) b->Args({80, 50, rate});
  for (int n : {160, 320, 640}) b->Args({n, 50, 360});
  for (int bin : {25, 10}) b->Args({80, bin, 360});
  b->Args({640, 10, 360});
  for (int rate : {30, 100}) b->Args({80, 50, rate});
  for (int rate : {30, 100, 1600}) b->Args({640, 50, rate});
}
BENCHMARK(BM_NaiveTick)->Apply(naive_args);

}  // namespace

BENCHMARK_MAIN();
