// tests/runtime/daemon_test.cpp — the daemon in-process: sim closed loop, trace, no allocation per tick.
#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <nlohmann/json.hpp>
#include <thread>

#include "horizon/runtime/config.hpp"
#include "horizon/runtime/daemon.hpp"
#include "horizon/runtime/reactor.hpp"
#include "horizon/runtime/trace_export.hpp"

// operator new counts while counting is on (tests/support/allocation_counter.hpp).
#include "allocation_counter.hpp"
#include "pty.hpp"

namespace horizon::runtime {
namespace {

/// The trace file of one test, in the temporary directory; removed at the end of the test.
struct TraceFile {
  std::filesystem::path path;
  explicit TraceFile(const std::string& tag)
      : path(std::filesystem::temp_directory_path() /
             ("horizon_daemon_" + tag + "_" + std::to_string(::getpid()) + ".json")) {}
  ~TraceFile() { std::filesystem::remove(path); }
};

DaemonConfig sim_config(double duration_s) {
  DaemonConfig c = parse_config("", "");
  c.daemon.duration_s = duration_s;
  c.daemon.status_period_s = 0;
  c.rt.enabled = false;
  return c;
}

/// The simulated daemon writing its trace to `trace`.
DaemonConfig sim_config(double duration_s, const TraceFile& trace) {
  DaemonConfig c = sim_config(duration_s);
  c.trace.file = trace.path.string();
  return c;
}

/// A daemon on its own reactor, its status line off.
struct QuietDaemon {
  Reactor reactor;
  Daemon daemon;
  explicit QuietDaemon(const DaemonConfig& c) : daemon(c, reactor) { daemon.set_status_output(false); }
};

// A notify socket as systemd gives a Type=notify service with WatchdogSec: the daemon says
// READY=1, pings WATCHDOG=1 every half period while its tick runs, and STOPPING=1 at the end.
TEST(Daemon, systemd_watchdog_pings_at_half_the_period_while_running_and_ends_with_the_daemon) {
  const std::string path = ::testing::TempDir() + "horizon_notify_" + std::to_string(::getpid());
  ::unlink(path.c_str());
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  ASSERT_LT(path.size(), sizeof(addr.sun_path));
  std::memcpy(addr.sun_path, path.c_str(), path.size());
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)), 0) << path;
  // Read while the daemon runs: a datagram socket queues only a few messages
  // (net.unix.max_dgram_qlen, 10 by default) before the sender blocks.
  std::atomic<bool> done{false};
  int ready = 0, pings = 0, stopping = 0;
  std::thread reader([&] {
    char buf[512];
    for (bool last = false; !last;) {
      last = done.load();
      for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) {
        const std::string m(buf, static_cast<std::size_t>(n));
        ready += m.rfind("READY=1", 0) == 0 ? 1 : 0;
        pings += m == "WATCHDOG=1" ? 1 : 0;
        stopping += m == "STOPPING=1" ? 1 : 0;
      }
      if (!last) ::usleep(1000);
    }
  });
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "40000", 1);  // pings every 20 ms
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  int exit_code = -1;
  {
    QuietDaemon q(sim_config(0.6));
    exit_code = q.daemon.run();
  }
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  ::unsetenv("WATCHDOG_PID");
  done = true;
  reader.join();
  ::close(fd);
  ::unlink(path.c_str());
  EXPECT_EQ(exit_code, 0);
  EXPECT_EQ(ready, 1);
  EXPECT_EQ(stopping, 1);
  // 0.6 s at 20 ms is 30 pings; a loaded machine delays timers but not by half.
  EXPECT_GE(pings, 12);
  EXPECT_LE(pings, 31);
}

TEST(Daemon, simulated_closed_loop_runs_locks_and_stops_cleanly) {
  QuietDaemon q(sim_config(1.5));
  Daemon& d = q.daemon;
  EXPECT_EQ(d.run(), 0);
  const auto& s = d.summary();
  EXPECT_EQ(s.stop, StopReason::kDuration);
  EXPECT_EQ(s.stop_reason, "duration reached");
  // Every 1 ms expiration is either handled or counted as missed (the timerfd
  // count), so the sum covers the 1.5 s run even when a loaded machine makes
  // the loop coalesce wakes; the handled ticks alone depend on the load.
  EXPECT_GE(s.ticks + s.missed_ticks, 1400U);
  EXPECT_GT(s.ticks, 200U);
  EXPECT_GT(s.packets, 100U);
  EXPECT_GT(s.events, 10'000U);
  EXPECT_GT(s.armed_commands, 100U);
  EXPECT_GT(s.locked_fraction, 0.5);
  EXPECT_GE(s.est_rmse_deg, 0.0);
  EXPECT_LT(s.est_rmse_deg, 10.0);
  EXPECT_NE(d.summary_text().find("horizon run: stopped (duration reached)"), std::string::npos);
  EXPECT_TRUE(nlohmann::json::accept(d.summary_json()));
  // The estimator's side flips and line switches reach the summary (a flip in a run that
  // holds the disk still is the estimator failing, docs/daemon.md).
  EXPECT_EQ(s.side_flips, d.estimator().side_flips());
  EXPECT_EQ(s.line_switches, d.estimator().line_switches());
  const auto j = nlohmann::json::parse(d.summary_json());
  EXPECT_EQ(j.at("side_flips").get<std::uint64_t>(), s.side_flips);
  EXPECT_EQ(j.at("line_switches").get<std::uint64_t>(), s.line_switches);
  EXPECT_NE(d.summary_text().find(fmt::format("side flips {}, line switches {}", s.side_flips, s.line_switches)),
            std::string::npos);
}

TEST(Daemon, trace_file_has_every_hot_path_stage_and_a_budget) {
  const TraceFile trace("trace");
  DaemonConfig c = sim_config(0.8, trace);
  c.daemon.trigger = Trigger::kPacket;
  QuietDaemon q(c);
  ASSERT_EQ(q.daemon.run(), 0);
  const auto spans = read_chrome_trace(trace.path);
  const LatencyBudget b = compute_budget(spans);
  for (Stage st : {Stage::kUsbComplete, Stage::kDecode, Stage::kWindowHough, Stage::kTickWake, Stage::kPeakKalman,
                   Stage::kPdAlloc, Stage::kEncoderRead})
    EXPECT_GT(b.stages[static_cast<std::size_t>(st)].count, 0U) << stage_name(st);
  EXPECT_GT(b.packets, 100U);
  EXPECT_TRUE(b.mapping_valid);
}

TEST(Daemon, sigint_mid_run_stops_cleanly_with_valid_trace) {
  const TraceFile trace("sigint");
  QuietDaemon q(sim_config(30.0, trace));
  std::thread killer([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    ::kill(::getpid(), SIGINT);
  });
  const int rc = q.daemon.run();
  killer.join();
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(q.daemon.summary().stop_reason, "SIGINT");
  EXPECT_LT(q.daemon.summary().wall_s, 10.0);
  std::ifstream in(trace.path);
  ASSERT_TRUE(in.good());
  const auto j = nlohmann::json::parse(in);
  EXPECT_GT(j["traceEvents"].size(), 100U);
}

TEST(Daemon, sigusr1_dumps_the_trace_without_stopping) {
  const TraceFile trace("usr1");
  QuietDaemon q(sim_config(1.2, trace));
  std::atomic<bool> existed_mid_run{false};
  std::thread poker([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    ::kill(::getpid(), SIGUSR1);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    existed_mid_run = std::filesystem::exists(trace.path);
  });
  EXPECT_EQ(q.daemon.run(), 0);
  poker.join();
  EXPECT_TRUE(existed_mid_run.load());
  EXPECT_EQ(q.daemon.summary().stop_reason, "duration reached");
}

TEST(Daemon, no_allocation_on_the_tick_path_after_start_up) {
  // Real-robot tick path: encoder read, estimator tick, PD, frame encode, UART submit (to a pty).
  const horizon::test::DrainedPty pty;
  if (pty.name().empty()) GTEST_SKIP() << "no pty";
  // Runs until 400 ticks after start-up have been counted, not for a fixed time, so a
  // slow (ASan, loaded) machine counts as many; the duration is only a cap.
  constexpr std::uint64_t kCounted = 400;
  DaemonConfig c = sim_config(30.0);
  c.motors = SinkKind::kUart;
  c.uart.device = pty.name();
  QuietDaemon q(c);
  Daemon& d = q.daemon;
  std::uint64_t ticks = 0, counted_ticks = 0;
  bool stop_asked = false;
  d.set_tick_probe([&](bool entering) {
    if (entering) {
      ++ticks;
      if (ticks > 300 &&
          counted_ticks < kCounted) {  // after start-up: filter locked, queues and asio handler memory warmed
        ++counted_ticks;
        horizon::test::allocations::count_every_thread(true);
      }
    } else {
      horizon::test::allocations::count_every_thread(false);
      if (counted_ticks == kCounted && !stop_asked) {
        stop_asked = true;
        d.request_stop("test: enough ticks counted");
      }
    }
  });
  EXPECT_EQ(d.run(), 0);
  horizon::test::allocations::count_every_thread(false);
  EXPECT_EQ(counted_ticks, kCounted) << "the 30 s cap ended the run first";
  EXPECT_TRUE(stop_asked);
  EXPECT_GT(d.summary().armed_commands, 200U);
  EXPECT_EQ(horizon::test::allocations::counted(), 0U) << "operator new called on the tick path";
}

TEST(Daemon, bad_replay_config_names_the_key) {
  try {
    (void)parse_config("[camera]\nkind = \"replay\"\n[motors]\nsink = \"none\"\n[encoder]\nkind = \"none\"\n",
                       "x.toml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "camera.replay.file");
  }
}

}  // namespace
}  // namespace horizon::runtime
