// tests/integration/overload_daemon_test.cpp — `horizon run` with a replay camera far past the host's speed.
//
// A short simulated spinning-disk capture (`horizon sim --events-out`) is replayed
// in a loop at 100× its speed, several hundred million events/s offered — more than
// this host can decode. The daemon must still stop at its duration with exit code 0
// (the per-wake bound lets the duration timer run), shed stale transfers instead of
// falling ever further behind, and say so: shed counts in the summary (text and
// JSON), a rate-limited warning on stderr and a "shed" stage in the trace budget.
// Behaviour checks only (counts, exit status, stop reason): no timing assertions;
// the cap on the run is generous.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "process_util.hpp"

namespace {

using horizon::test::slurp;
using horizon::test::spawn;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// Waits for the process (kill + failure after timeout_s); returns the wait status.
int wait_capped(pid_t pid, double timeout_s) {
  const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  while (Clock::now() < until) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  ADD_FAILURE() << "process did not exit within " << timeout_s << " s (hung)";
  return status;
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

class OverloadDaemon : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("horizon_overload_daemon_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    cap_ = dir_ / "spin.hcap";
    const pid_t pid = spawn({HORIZON_EXE, "sim", "--scenario", "spin", "--max-rate-dps", "1600", "--duration-s", "0.05",
                             "--events-out", cap_.string(), "--quiet"},
                            dir_ / "sim.out", dir_ / "sim.err");
    ASSERT_GT(pid, 0);
    const int st = wait_capped(pid, 120.0);
    ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << slurp(dir_ / "sim.err");
    ASSERT_TRUE(fs::exists(cap_));
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }

  fs::path dir_;
  fs::path cap_;
};

TEST_F(OverloadDaemon, replay_far_past_the_host_speed_stops_at_its_duration_and_reports_what_it_shed) {
  for (const std::string trigger : {"tick", "packet"}) {
    SCOPED_TRACE(trigger);
    const fs::path cfg = dir_ / ("overload_" + trigger + ".toml");
    std::ofstream(cfg) << "[daemon]\nduration_s = 1.5\nstatus_period_s = 0\ntrigger = \"" << trigger
                       << "\"\n[rt]\nenabled = false\n[camera]\nkind = \"replay\"\n[camera.replay]\nfile = \""
                       << cap_.string()
                       << "\"\nspeed = 100.0\nloop = true\n[motors]\nsink = \"none\"\n[encoder]\nkind = \"none\"\n";
    const fs::path trace = dir_ / ("trace_" + trigger + ".json");
    const fs::path summary_path = dir_ / ("summary_" + trigger + ".json");
    const fs::path out = dir_ / ("run_" + trigger + ".out");
    const fs::path err = dir_ / ("run_" + trigger + ".err");
    const pid_t pid = spawn({HORIZON_EXE, "run", "--config", cfg.string(), "--trace", trace.string(), "--json",
                             summary_path.string(), "-q"},
                            out, err);
    ASSERT_GT(pid, 0);
    const int status = wait_capped(pid, 60.0);
    ASSERT_TRUE(WIFEXITED(status)) << slurp(err);
    ASSERT_EQ(WEXITSTATUS(status), 0) << slurp(err);
    const auto summary = nlohmann::json::parse(slurp(summary_path));
    EXPECT_EQ(summary["stop_reason"], "duration reached") << summary.dump(2);
    EXPECT_GT(summary["ticks"].get<std::uint64_t>(), 0U);
    EXPECT_GT(summary["packets"].get<std::uint64_t>(), 0U);
    EXPECT_GT(summary["events"].get<std::uint64_t>(), 0U);
    EXPECT_GT(summary["shed_transfers"].get<std::uint64_t>(), 0U) << summary.dump(2);
    EXPECT_GT(summary["shed_bytes"].get<std::uint64_t>(), summary["shed_transfers"].get<std::uint64_t>());
    EXPECT_GT(summary["shed_events"].get<std::uint64_t>(), 0U);
    // The summary text says it; the warning came, at most about once per second.
    const std::string text = slurp(out);
    EXPECT_NE(text.find("shed (stale, not decoded): " + std::to_string(summary["shed_transfers"].get<std::uint64_t>()) +
                        " transfers"),
              std::string::npos)
        << text;
    const std::string log = slurp(err);
    const std::size_t warnings = count_of(log, "overload: shed");
    EXPECT_GE(warnings, 1U) << log;
    EXPECT_LE(warnings, 3U) << log;
    // The trace budget has the shed stage.
    const fs::path budget = dir_ / ("budget_" + trigger + ".json");
    const pid_t tp = spawn({HORIZON_EXE, "trace", trace.string(), "--json", "-"}, budget, dir_ / "trace.err");
    ASSERT_GT(tp, 0);
    const int ts = wait_capped(tp, 60.0);
    ASSERT_TRUE(WIFEXITED(ts) && WEXITSTATUS(ts) == 0) << slurp(dir_ / "trace.err");
    const auto b = nlohmann::json::parse(slurp(budget));
    std::uint64_t shed_spans = 0;
    for (const auto& s : b["stages"])
      if (s["name"] == "shed") shed_spans = s["count"].get<std::uint64_t>();
    EXPECT_GT(shed_spans, 0U) << b.dump(2);
  }
}

}  // namespace
