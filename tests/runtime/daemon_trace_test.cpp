// tests/runtime/daemon_trace_test.cpp — the trace carries the whole path for every motor sink.
//
// For each motor sink (sim, none, uart to a pty, both) the daemon runs with a
// trace; `horizon trace`'s budget (compute_budget on the file) must give the
// same command count and the same USB arrival → command latency as the run's
// own summary: the count of commanded packets exactly, the p50 within 10 % (the
// summary's histogram rounds up to its 0.25 µs bin).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>

#include "horizon/runtime/config.hpp"
#include "horizon/runtime/daemon.hpp"
#include "horizon/runtime/reactor.hpp"
#include "horizon/runtime/trace_export.hpp"
#include "pty.hpp"

namespace horizon::runtime {
namespace {

using horizon::test::DrainedPty;

struct SinkCase {
  const char* name;
  SinkKind sink;
  bool pty;
};

class TraceEverySink : public ::testing::TestWithParam<SinkCase> {};

TEST_P(TraceEverySink, budget_agrees_with_the_run_summary) {
  const SinkCase& p = GetParam();
  std::unique_ptr<DrainedPty> pty;
  if (p.pty) {
    pty = std::make_unique<DrainedPty>();
    if (pty->name().empty()) GTEST_SKIP() << "no pty";
  }
  DaemonConfig c = parse_config("", "");
  c.daemon.duration_s = 1.0;
  c.daemon.status_period_s = 0;
  c.rt.enabled = false;
  c.motors = p.sink;
  if (pty) c.uart.device = pty->name();
  const auto path = std::filesystem::temp_directory_path() /
                    ("horizon_trace_sink_" + std::string(p.name) + "_" + std::to_string(::getpid()) + ".json");
  c.trace.file = path.string();
  Reactor r;
  Daemon d(c, r);
  d.set_status_output(false);
  ASSERT_EQ(d.run(), 0);
  const DaemonSummary& s = d.summary();
  const LatencyBudget b = compute_budget(read_chrome_trace(path));
  std::filesystem::remove(path);

  ASSERT_GT(s.commands, 100U);
  ASSERT_GT(s.latency_samples, 50U);
  EXPECT_EQ(b.command_spans, s.commands) << "one command span per command the run counted";
  EXPECT_EQ(b.commands, s.commands);
  const LatencyStats* row = nullptr;
  for (const auto& e : b.end_to_end)
    if (e.name == "usb_arrival->command") row = &e;
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->count, s.latency_samples);
  EXPECT_NEAR(row->p50_ns / 1e3, s.latency_p50_us, 0.1 * s.latency_p50_us)
      << "trace p50 " << row->p50_ns / 1e3 << " us, summary p50 " << s.latency_p50_us << " us";
  EXPECT_LE(row->max_ns / 1e3, s.latency_max_us + 0.001);
  // The UART rows exist exactly when a UART sink does.
  const bool uart = p.sink == SinkKind::kUart || p.sink == SinkKind::kBoth;
  EXPECT_EQ(b.uart_submits > 0, uart);
  EXPECT_EQ(b.end_to_end[0].count > 0, uart) << b.end_to_end[0].name;
}

INSTANTIATE_TEST_SUITE_P(Sinks, TraceEverySink,
                         ::testing::Values(SinkCase{"sim", SinkKind::kSim, false},
                                           SinkCase{"none", SinkKind::kNone, false},
                                           SinkCase{"uart", SinkKind::kUart, true},
                                           SinkCase{"both", SinkKind::kBoth, true}),
                         [](const auto& tp) { return std::string(tp.param.name); });

}  // namespace
}  // namespace horizon::runtime
