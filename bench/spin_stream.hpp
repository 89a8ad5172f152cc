// bench/spin_stream.hpp — the input the estimator benchmarks replay: one second of a synthetic
// horizon (tests/support/synthetic_horizon.hpp: 240 × 180, 20 µs jitter, 5 kHz of noise)
// spinning from 10° at a constant rate, cut at the 1 kHz ticks, and the loop step that starts
// the stream over outside the timing when a benchmark runs past its end.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "horizon/events/event.hpp"
#include "horizon/units.hpp"
#include "synthetic_horizon.hpp"

namespace horizon::bench {

struct SpinStream {
  int rate_dps = 0;
  std::uint64_t seed = 0;
  std::vector<events::Event> events;
  std::vector<std::size_t> tick_end;  ///< events[tick_end[k-1], tick_end[k]) arrive before tick k

  [[nodiscard]] std::size_t ticks() const noexcept { return tick_end.size() - 1; }
  [[nodiscard]] double events_per_tick() const noexcept {
    return static_cast<double>(events.size()) / static_cast<double>(ticks());
  }
  /// The true line angle β at tick k [rad].
  [[nodiscard]] double beta_at(std::size_t k) const noexcept {
    return (10.0 + rate_dps * static_cast<double>(k) * 1e-3) * units::kRadPerDeg;
  }
};

/// The stream of `rate_dps` made with scene seed `seed`, built once per process.
inline const SpinStream& spin_stream(int rate_dps, std::uint64_t seed) {
  static std::vector<std::unique_ptr<SpinStream>> cache;
  for (const auto& s : cache)
    if (s->rate_dps == rate_dps && s->seed == seed) return *s;
  auto s = std::make_unique<SpinStream>();
  s->rate_dps = rate_dps;
  s->seed = seed;
  estimate::testing::SyntheticHorizon scene;
  scene.jitter_us = 20.0;
  scene.noise_rate_hz = 5000.0;
  scene.seed = seed;
  const double rate = rate_dps;
  const std::int64_t dur_us = 1000000;
  s->events = estimate::testing::generate_horizon(
      scene, [rate](double t) { return (10.0 + rate * t) * units::kRadPerDeg; }, 0, dur_us);
  std::size_t i = 0;
  s->tick_end.push_back(0);
  for (std::int64_t t = 1000; t <= dur_us; t += 1000) {
    while (i < s->events.size() && s->events[i].t_us <= t) ++i;
    s->tick_end.push_back(i);
  }
  cache.push_back(std::move(s));
  return *cache.back();
}

/// Past the stream's last tick, `restart()` (the consumer's reset) runs outside the timing and
/// tick k starts again at 1.
template <typename Restart>
void wrap_tick(benchmark::State& state, const SpinStream& s, std::size_t& k, Restart restart) {
  if (k <= s.ticks()) return;
  state.PauseTiming();
  restart();
  k = 1;
  state.ResumeTiming();
}

}  // namespace horizon::bench
