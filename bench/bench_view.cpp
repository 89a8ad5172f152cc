// bench/bench_view.cpp — what the live view adds to the reactor's work per tick (docs/view.md).
//
// The reactor's side of the view is the Publisher: per packet it copies the events into the
// event ring, per stage and command it adds to the latency histograms, per tick it records the
// tick and, at most rate_hz times a second, publishes a snapshot (the estimate, status and a
// copy of the Hough accumulator). These benchmarks time exactly those calls, on packets and
// ticks of a synthetic horizon scene (the estimator's own work is done outside the timing; the
// timing includes recording the tick's 19 trace spans, which the daemon does with the view off too,
// so the figures are an upper bound of the view's cost):
//   BM_ViewPerTick        the calls of one 1 ms tick at 30 snapshots/s (the daemon's setting);
//   BM_ViewPublishingTick the same, with a snapshot published on every tick (its worst case).
// A reader thread takes the snapshots as the server would, so the triple buffer is contended.
#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>
#include <vector>

#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/runtime/trace.hpp"
#include "horizon/view/publisher.hpp"
#include "synthetic_horizon.hpp"

namespace {

using namespace horizon;

/// 4 s of 1 ms ticks of a horizon turning at 460 °/s (about 100 events per ms), with the
/// estimator's output for each: built once, outside every timing.
struct Scene {
  static constexpr int kTicks = 4000;
  estimate::HorizonEstimator est{estimate::EstimatorConfig{}};
  std::vector<events::Event> evs;
  std::vector<events::EventPacket> packets;
  std::vector<view::TickInput> ticks;
  Scene() {
    estimate::testing::SyntheticHorizon s;
    s.seed = 3;
    evs = estimate::testing::generate_horizon(
        s, [](double t) { return 0.4 + 8.0 * t; }, 0, kTicks * 1000LL);
    std::size_t next = 0;
    for (int k = 1; k <= kTicks; ++k) {
      const std::int64_t t = k * 1000LL;
      std::size_t j = next;
      while (j < evs.size() && evs[j].t_us <= t) ++j;
      packets.push_back(
          {std::span<const events::Event>(evs.data() + next, j - next), 0, static_cast<std::uint64_t>(k)});
      next = j;
      est.on_packet(packets.back());
      view::TickInput ti;
      ti.start_ns = 0;
      ti.estimate = est.on_tick(t);
      ti.reference = view::Reference::kEncoder;
      ti.ref_rad = 0.4;
      ti.has_command = true;
      ticks.push_back(ti);
    }
  }
};

/// Times the publisher's calls of one tick; host time advances host_step_ns per tick.
void run(benchmark::State& state, std::int64_t host_step_ns) {
  static Scene scene;
  view::Channel ch{view::Channel::Config{}, view::Source::kDaemon, events::kDavis240, view::hough_shape(scene.est),
                   "bench"};
  view::Publisher pub{ch};
  runtime::TraceRing trace(1 << 16);
  std::atomic<bool> stop{false};
  std::thread reader([&] {  // the server's side: takes every snapshot it can
    while (!stop.load(std::memory_order_relaxed))
      if (!ch.snapshots.take()) std::this_thread::yield();
  });
  std::size_t i = 0;
  std::int64_t host = 1'000'000'000;
  std::uint64_t events = 0, n = 0;
  for (auto _ : state) {
    const auto& p = scene.packets[i];
    view::TickInput ti = scene.ticks[i];
    host += host_step_ns;
    ti.host_ns = host;
    // The spans of one tick as the daemon records them (4 transfers, then the tick's stages).
    for (int u = 0; u < 4; ++u)
      for (auto st : {runtime::Stage::kUsbComplete, runtime::Stage::kDecode, runtime::Stage::kWindowHough})
        trace.record(st, p.id, host - 900'000 + u * 250'000, host - 899'000 + u * 250'000, 20);
    for (auto st :
         {runtime::Stage::kTickWake, runtime::Stage::kPeakKalman, runtime::Stage::kPdAlloc, runtime::Stage::kCommand,
          runtime::Stage::kFrameEncode, runtime::Stage::kUartSubmit, runtime::Stage::kUartComplete})
      trace.record(st, p.id, host, host + 20'000, 1);
    pub.on_packet(p);
    pub.on_usb_to_command(80'000);
    pub.scan_trace(trace);  // the stage latencies, as DaemonFeed::on_tick does
    pub.on_tick(ti, scene.est);
    events += p.events.size();
    ++n;
    if (++i == scene.packets.size()) i = 0;
  }
  stop = true;
  reader.join();
  state.counters["events_per_tick"] = static_cast<double>(events) / static_cast<double>(n);
  state.counters["snapshots_per_tick"] = static_cast<double>(ch.snapshots.published()) / static_cast<double>(n);
}

void BM_ViewPerTick(benchmark::State& state) { run(state, 1'000'000); }
void BM_ViewPublishingTick(benchmark::State& state) { run(state, 40'000'000); }

BENCHMARK(BM_ViewPerTick);
BENCHMARK(BM_ViewPublishingTick);

}  // namespace

BENCHMARK_MAIN();
