// tests/runtime/trace_test.cpp — trace ring, Chrome JSON round trip, budget.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "horizon/error.hpp"
#include "horizon/runtime/trace.hpp"
#include "horizon/runtime/trace_export.hpp"

namespace horizon::runtime {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("horizon_trace_test_" + std::to_string(::getpid()) + "_" + name);
}

TEST(TraceRing, keeps_newest_spans_and_counts_overwrites) {
  TraceRing ring(16);
  ASSERT_EQ(ring.capacity(), 16U);
  for (int i = 0; i < 20; ++i) ring.record(Stage::kDecode, static_cast<std::uint64_t>(i), i * 100, i * 100 + 50, i);
  EXPECT_EQ(ring.total(), 20U);
  EXPECT_EQ(ring.overwritten(), 4U);
  std::vector<Span> spans;
  ring.snapshot(spans);
  ASSERT_EQ(spans.size(), 16U);
  EXPECT_EQ(spans.front().packet_id, 4U);
  EXPECT_EQ(spans.back().packet_id, 19U);
  EXPECT_EQ(spans.back().duration_ns, 50U);
}

TEST(TraceRing, rounds_capacity_to_power_of_two_and_disables) {
  TraceRing ring(1000);
  EXPECT_EQ(ring.capacity(), 1024U);
  ring.set_enabled(false);
  ring.record(Stage::kDecode, 1, 0, 1);
  EXPECT_EQ(ring.total(), 0U);
}

TEST(TraceRing, negative_duration_saturates_to_zero) {
  TraceRing ring(16);
  ring.record(Stage::kDecode, 1, 100, 50);
  std::vector<Span> spans;
  ring.snapshot(spans);
  EXPECT_EQ(spans[0].duration_ns, 0U);
}

TEST(StageNames, round_trip) {
  for (std::size_t i = 0; i < kStageCount; ++i) {
    const auto s = static_cast<Stage>(i);
    EXPECT_EQ(stage_from_name(stage_name(s)), s);
  }
  EXPECT_EQ(stage_name(Stage::kUsbComplete), "usb_complete");
  EXPECT_EQ(stage_name(Stage::kTelemetryRx), "telemetry_rx");
  EXPECT_FALSE(stage_from_name("nope").has_value());
}

// A synthetic pipeline: packet p arrives at 1 ms·p, camera time 1000·p µs with a
// transport delay of 200 µs + (p % 3)·10 µs, submitted 20 µs after arrival.
std::vector<Span> synthetic_spans(int packets) {
  TraceRing ring(4096);
  const std::int64_t base = 5'000'000'000;
  for (int p = 1; p <= packets; ++p) {
    const std::int64_t t_us = 1000LL * p;
    const std::int64_t arrival = base + t_us * 1000 + 200'000 + (p % 3) * 10'000;
    ring.record(Stage::kUsbComplete, static_cast<std::uint64_t>(p), arrival, arrival + 3000, t_us);
    ring.record(Stage::kDecode, static_cast<std::uint64_t>(p), arrival + 100, arrival + 1100, 50);
    ring.record(Stage::kUartSubmit, static_cast<std::uint64_t>(p), arrival + 19'000, arrival + 20'000, 0);
    ring.record(Stage::kUartComplete, static_cast<std::uint64_t>(p), arrival + 19'000, arrival + 120'000, 0);
    ring.counter(Counter::kQueueDepth, arrival, p % 2);
  }
  std::vector<Span> spans;
  ring.snapshot(spans);
  return spans;
}

TEST(ChromeTrace, writes_valid_json_with_tracks_and_counters_and_reads_back) {
  const auto spans = synthetic_spans(50);
  const auto path = temp_path("rt.json");
  std::string err;
  TraceMeta meta{"epoll", "packet", "sim", 0};
  ASSERT_FALSE(write_chrome_trace(path, spans, meta, err)) << err;

  std::ifstream in(path);
  const auto j = nlohmann::json::parse(in);  // throws on invalid JSON
  ASSERT_TRUE(j["traceEvents"].is_array());
  int thread_names = 0, counters = 0, complete = 0;
  for (const auto& e : j["traceEvents"]) {
    if (e["ph"] == "M" && e["name"] == "thread_name") ++thread_names;
    if (e["ph"] == "C") ++counters;
    if (e["ph"] == "X") ++complete;
  }
  EXPECT_EQ(thread_names, static_cast<int>(kStageCount));
  EXPECT_EQ(counters, 50);
  EXPECT_EQ(complete, 200);

  TraceMeta back_meta;
  const auto back = read_chrome_trace(path, &back_meta);
  ASSERT_EQ(back.size(), spans.size());
  EXPECT_EQ(back_meta.trigger, "packet");
  // Exact ns round trip.
  std::vector<Span> sorted = spans;
  std::stable_sort(sorted.begin(), sorted.end(), [](const Span& a, const Span& b) { return a.begin_ns < b.begin_ns; });
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].begin_ns, sorted[i].begin_ns);
    EXPECT_EQ(back[i].duration_ns, sorted[i].duration_ns);
    EXPECT_EQ(back[i].payload, sorted[i].payload);
  }
  std::filesystem::remove(path);
}

TEST(ChromeTrace, reading_garbage_names_the_file) {
  const auto path = temp_path("bad.json");
  { std::ofstream(path) << "{\"traceEvents\": [ {\"ph\":"; }
  try {
    (void)read_chrome_trace(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  EXPECT_THROW((void)read_chrome_trace(path), std::runtime_error);
}

TEST(Budget, follows_packet_ids_end_to_end) {
  const auto b = compute_budget(synthetic_spans(300));
  EXPECT_EQ(b.packets, 300U);
  EXPECT_EQ(b.commands, 300U);
  ASSERT_EQ(b.end_to_end.size(), 6U);
  EXPECT_EQ(b.end_to_end[0].count, 300U);
  EXPECT_DOUBLE_EQ(b.end_to_end[0].p50_ns, 20'000.0);   // arrival → submit end
  EXPECT_DOUBLE_EQ(b.end_to_end[1].max_ns, 120'000.0);  // arrival → complete end
  // camera → usb excess over the minimum transport delay: 0, 10 or 20 µs.
  EXPECT_TRUE(b.mapping_valid);
  EXPECT_NEAR(b.end_to_end[2].p50_ns, 10'000.0, 1000.0);
  EXPECT_NEAR(b.end_to_end[2].max_ns, 20'000.0, 1000.0);
  EXPECT_GE(b.end_to_end[2].p50_ns - 0.0, -1000.0);
  EXPECT_EQ(b.stages[static_cast<std::size_t>(Stage::kDecode)].count, 300U);
  EXPECT_DOUBLE_EQ(b.stages[static_cast<std::size_t>(Stage::kDecode)].p99_ns, 1000.0);
  EXPECT_NE(format_budget(b).find("usb_arrival->uart_submit"), std::string::npos);
  EXPECT_TRUE(nlohmann::json::accept(budget_json(b)));
}

TEST(Budget, old_traces_without_a_command_stage_count_uart_frames) {
  const auto b = compute_budget(synthetic_spans(300));
  EXPECT_EQ(b.command_spans, 0U);
  EXPECT_EQ(b.uart_submits, 300U);
  ASSERT_EQ(b.end_to_end.size(), 6U);
  EXPECT_EQ(b.end_to_end[4].name, "usb_arrival->command");
  EXPECT_EQ(b.end_to_end[4].count, 0U);
  EXPECT_NE(format_budget(b).find("no command stage"), std::string::npos);
}

// Whatever the motor sink: a command stage per control command, several commands per packet
// (tick trigger, 1 kHz) and commands before the first packet (packet id 0). usb→command takes
// the first command that carries each packet; every command span is counted.
TEST(Budget, command_stage_gives_usb_arrival_to_command_for_every_sink) {
  TraceRing ring(4096);
  const std::int64_t base = 7'000'000'000;
  ring.record(Stage::kCommand, 0, base - 500'000, base - 499'000, 0);  // before any packet: counted, no latency
  for (int p = 1; p <= 100; ++p) {
    const std::int64_t arrival = base + p * 2'000'000LL;  // a packet every 2 ms, a command every 1 ms
    ring.record(Stage::kUsbComplete, static_cast<std::uint64_t>(p), arrival, arrival + 5000, p * 2000LL);
    const std::int64_t lat = 40'000 + (p % 5) * 10'000;  // 40..80 µs: p50 60 µs
    ring.record(Stage::kCommand, static_cast<std::uint64_t>(p), arrival + lat - 2000, arrival + lat, kCommandToSim);
    ring.record(Stage::kCommand, static_cast<std::uint64_t>(p), arrival + 1'000'000, arrival + 1'001'000,
                kCommandToSim);  // the next tick's command repeats packet p: not a second latency
  }
  std::vector<Span> spans;
  ring.snapshot(spans);
  const auto b = compute_budget(spans);
  EXPECT_EQ(b.command_spans, 201U);
  EXPECT_EQ(b.commands, 201U);
  EXPECT_EQ(b.uart_submits, 0U);
  ASSERT_EQ(b.end_to_end.size(), 6U);
  const LatencyStats& row = b.end_to_end[4];
  EXPECT_EQ(row.name, "usb_arrival->command");
  EXPECT_EQ(row.count, 100U);
  EXPECT_DOUBLE_EQ(row.p50_ns, 60'000.0);
  EXPECT_DOUBLE_EQ(row.max_ns, 80'000.0);
  EXPECT_EQ(b.end_to_end[5].name, "camera->command (excess over min)");
  EXPECT_EQ(b.end_to_end[5].count, 100U);
  EXPECT_EQ(b.end_to_end[0].count, 0U);  // no UART: the uart rows stay empty
  const std::string text = format_budget(b);
  EXPECT_NE(text.find("motor commands 201,"), std::string::npos) << text;
  EXPECT_NE(text.find("usb_arrival->command"), std::string::npos);
  const auto j = nlohmann::json::parse(budget_json(b));
  EXPECT_EQ(j["commands"], 201);
  EXPECT_EQ(j["command_spans"], 201);

  // The stage survives the Chrome JSON round trip by name.
  const auto path = temp_path("command.json");
  std::string err;
  ASSERT_FALSE(write_chrome_trace(path, spans, TraceMeta{"epoll", "tick", "sim", 0}, err)) << err;
  const auto back = compute_budget(read_chrome_trace(path));
  EXPECT_EQ(back.command_spans, 201U);
  EXPECT_EQ(back.end_to_end[4].count, 100U);
  EXPECT_DOUBLE_EQ(back.end_to_end[4].p50_ns, 60'000.0);
  std::filesystem::remove(path);
}

TEST(ChromeTrace, reader_failures_are_input_errors) {
  const auto path = temp_path("not_json.json");
  { std::ofstream(path) << "nope"; }
  EXPECT_THROW((void)read_chrome_trace(path), horizon::InputError);
  std::filesystem::remove(path);
  EXPECT_THROW((void)read_chrome_trace(path), horizon::InputError);  // missing
}

TEST(Stats, percentiles_of_known_series) {
  std::vector<double> v;
  for (int i = 1000; i >= 1; --i) v.push_back(i);
  const auto s = make_stats("x", v);
  EXPECT_EQ(s.count, 1000U);
  EXPECT_NEAR(s.p50_ns, 500.5, 1e-9);
  EXPECT_NEAR(s.p99_ns, 990.01, 1e-9);
  EXPECT_DOUBLE_EQ(s.max_ns, 1000.0);
}

}  // namespace
}  // namespace horizon::runtime
