// tests/integration/daemon_pty_test.cpp — `horizon run` against a pseudo-terminal FC.
//
// The test owns the pty master and plays the flight controller: it parses the
// motor frames the daemon writes to the slave, checks sequence numbers, the
// arming sequence (disarmed zero frames before armed ones) and the frame rate
// (loose bounds: a behaviour check, not a timing benchmark), then either hangs
// up (daemon must keep running, report the link down and exit cleanly) or
// sends SIGINT (last frames must be disarmed zero, trace file valid).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "horizon/protocol/frame_parser.hpp"
#include "horizon/protocol/motor_frame.hpp"
#include "process_util.hpp"

namespace {

using namespace horizon::test;  // Pty, slurp, spawn (process_util.hpp)

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

fs::path temp_dir() {
  fs::path d = fs::temp_directory_path() / ("horizon_daemon_pty_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

struct Received {
  std::vector<horizon::protocol::MotorFrame> frames;
  std::vector<double> t_s;  // receive time since start
};

// Reads frames from the master until `until` or the child exits.
void read_frames(int master, pid_t pid, Clock::time_point start, Clock::time_point until, Received& r,
                 horizon::protocol::FrameParser<horizon::protocol::MotorFrameCodec>& parser, int* status) {
  std::uint8_t buf[4096];
  while (Clock::now() < until) {
    pollfd p{master, POLLIN, 0};
    ::poll(&p, 1, 5);
    const ssize_t n = ::read(master, buf, sizeof buf);
    if (n > 0) {
      const double t = std::chrono::duration<double>(Clock::now() - start).count();
      parser.feed(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)),
                  [&](const horizon::protocol::MotorFrame& f) {
                    r.frames.push_back(f);
                    r.t_s.push_back(t);
                  });
    }
    if (status != nullptr && ::waitpid(pid, status, WNOHANG) == pid) {
      *status = *status;
      return;
    }
  }
}

std::string config_text(const std::string& uart, const std::string& trigger) {
  return "[daemon]\nduration_s = 30\nstatus_period_s = 0\narm_delay_s = 0.1\ntrigger = \"" + trigger +
         "\"\n[rt]\nenabled = false\n[motors]\nsink = \"both\"\n[uart]\ndevice = \"" + uart +
         "\"\nreopen_min_s = 0.02\nreopen_max_s = 0.1\n";
}

class DaemonPty : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_dir();
    if (pty_.master < 0) GTEST_SKIP() << "openpty() not available";
  }
  void TearDown() override { fs::remove_all(dir_); }
  pid_t start(const std::string& trigger, const std::vector<std::string>& extra = {}) {
    const fs::path cfg = dir_ / "pty.toml";
    std::ofstream(cfg) << config_text(pty_.slave_name, trigger);
    std::vector<std::string> args{HORIZON_EXE,  "run",    "--config",
                                  cfg.string(), "--json", (dir_ / "summary.json").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return spawn(args, dir_ / "out.txt", dir_ / "err.txt");
  }
  int wait_exit(pid_t pid, double timeout_s) {
    const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
    int status = 0;
    while (Clock::now() < until) {
      if (::waitpid(pid, &status, WNOHANG) == pid) return status;
      std::uint8_t sink[4096];
      while (::read(pty_.master, sink, sizeof sink) > 0) {
      }
      ::usleep(2000);
    }
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    ADD_FAILURE() << "daemon did not exit within " << timeout_s << " s\n" << slurp(dir_ / "err.txt");
    return status;
  }
  // Reads frames in steps of 200 ms, from `first` after start_t, until more than n have come
  // (start-up under ASan on a loaded machine can be slow), at most until start_t + cap.
  Received frames_until(pid_t pid, Clock::time_point start_t, std::size_t n, std::chrono::milliseconds first,
                        std::chrono::seconds cap) {
    horizon::protocol::FrameParser<horizon::protocol::MotorFrameCodec> parser;
    Received r;
    for (auto until = start_t + first; r.frames.size() <= n && until < start_t + cap;
         until += std::chrono::milliseconds(200))
      read_frames(pty_.master, pid, start_t, until, r, parser, nullptr);
    return r;
  }
  Pty pty_;
  fs::path dir_;
};

TEST_F(DaemonPty, writes_valid_frames_arms_after_zero_frames_and_stops_at_zero_on_sigint) {
  const fs::path trace = dir_ / "trace.json";
  const auto start_t = Clock::now();
  const pid_t pid = start("tick", {"--trace", trace.string()});
  ASSERT_GT(pid, 0);
  horizon::protocol::FrameParser<horizon::protocol::MotorFrameCodec> parser;
  Received r;
  // At least 1.5 s, and on until 400 frames arrived (start-up is slow under ASan), at most 10 s.
  for (auto until = start_t + std::chrono::milliseconds(1500);
       r.frames.size() < 400U && until < start_t + std::chrono::seconds(10); until += std::chrono::milliseconds(200))
    read_frames(pty_.master, pid, start_t, until, r, parser, nullptr);
  ::kill(pid, SIGINT);
  int status = 0;
  read_frames(pty_.master, pid, start_t, Clock::now() + std::chrono::seconds(10), r, parser, &status);
  if (!WIFEXITED(status)) status = wait_exit(pid, 10);
  ASSERT_TRUE(WIFEXITED(status)) << slurp(dir_ / "err.txt");
  EXPECT_EQ(WEXITSTATUS(status), 0) << slurp(dir_ / "err.txt");

  ASSERT_GT(r.frames.size(), 200U) << slurp(dir_ / "err.txt");
  EXPECT_EQ(parser.counters().rejected_frames(), 0U);
  // Sequence numbers count up by one (the queue may drop older frames: allow gaps, never repeats).
  std::size_t gaps = 0;
  for (std::size_t i = 1; i < r.frames.size(); ++i)
    if (static_cast<std::uint8_t>(r.frames[i - 1].seq + 1) != r.frames[i].seq) ++gaps;
  EXPECT_LT(gaps, r.frames.size() / 20);
  // Arming: the first frames are disarmed zero throttle, armed frames come later.
  EXPECT_FALSE(r.frames.front().arm);
  EXPECT_TRUE(horizon::protocol::is_zero_throttle(r.frames.front()));
  std::size_t first_armed = r.frames.size();
  for (std::size_t i = 0; i < r.frames.size(); ++i)
    if (r.frames[i].arm) {
      first_armed = i;
      break;
    }
  ASSERT_LT(first_armed, r.frames.size()) << "never armed";
  EXPECT_GE(first_armed, 20U);
  for (std::size_t i = first_armed; i < r.frames.size(); ++i)
    if (r.frames[i].arm) {
      EXPECT_GE(r.frames[i].value[0], 48) << i;
    }
  // Rate over the armed second: 1 kHz tick, loose bounds.
  const double span = r.t_s.back() - r.t_s[first_armed];
  const double rate = static_cast<double>(r.frames.size() - first_armed) / span;
  EXPECT_GT(rate, 300.0);
  EXPECT_LT(rate, 3000.0);
  // SIGINT: motors to zero first — the last frame is disarmed zero.
  EXPECT_FALSE(r.frames.back().arm);
  EXPECT_TRUE(horizon::protocol::is_zero_throttle(r.frames.back()));
  // Valid trace with the pipeline's stages.
  std::ifstream in(trace);
  ASSERT_TRUE(in.good()) << slurp(dir_ / "err.txt");
  const auto j = nlohmann::json::parse(in);
  std::set<std::string> names;
  for (const auto& e : j["traceEvents"])
    if (e["ph"] == "X") names.insert(e["name"].get<std::string>());
  for (const char* s :
       {"decode", "window_hough", "tick_wake", "peak_kalman", "pd_alloc", "frame_encode", "uart_submit"})
    EXPECT_TRUE(names.count(s)) << s;
  const auto summary = nlohmann::json::parse(slurp(dir_ / "summary.json"));
  EXPECT_EQ(summary["stop_reason"], "SIGINT");
}

TEST_F(DaemonPty, packet_trigger_rate_is_limited_and_above_tick_rate) {
  const auto start_t = Clock::now();
  const pid_t pid = start("packet");
  ASSERT_GT(pid, 0);
  // SIGTERM only after frames flow: sent before the daemon has installed its handlers, it
  // would just kill it.
  const Received r = frames_until(pid, start_t, 600, std::chrono::milliseconds(1500), std::chrono::seconds(10));
  ::kill(pid, SIGTERM);
  const int status = wait_exit(pid, 10);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0) << " after "
                                 << r.frames.size() << " frames\n"
                                 << slurp(dir_ / "err.txt");
  EXPECT_EQ(WEXITSTATUS(status), 0) << slurp(dir_ / "err.txt");
  ASSERT_GT(r.frames.size(), 600U);
  // Rate after the first 100 frames (start-up excluded).
  const double rate = static_cast<double>(r.frames.size() - 100) / (r.t_s.back() - r.t_s[100]);
  EXPECT_LT(rate, 4000.0 * 1.2);  // packet_max_rate_hz = 4000 by default
  EXPECT_GT(rate, 300.0);
}

TEST_F(DaemonPty, hang_up_reports_link_down_and_daemon_keeps_running_then_exits_cleanly) {
  const auto start_t = Clock::now();
  const pid_t pid = start("tick");
  ASSERT_GT(pid, 0);
  const Received r = frames_until(pid, start_t, 100, std::chrono::milliseconds(800), std::chrono::seconds(8));
  ASSERT_GT(r.frames.size(), 100U);
  ::close(pty_.master);  // the "flight controller" goes away: slave reads/writes now fail
  pty_.master = -1;
  ::usleep(500'000);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, WNOHANG), 0) << "daemon died when the UART went away\n" << slurp(dir_ / "err.txt");
  ::kill(pid, SIGINT);
  const auto until = Clock::now() + std::chrono::seconds(10);
  while (Clock::now() < until && ::waitpid(pid, &status, WNOHANG) != pid) ::usleep(5000);
  ASSERT_TRUE(WIFEXITED(status)) << slurp(dir_ / "err.txt");
  EXPECT_EQ(WEXITSTATUS(status), 0) << slurp(dir_ / "err.txt");
  const std::string err = slurp(dir_ / "err.txt");
  EXPECT_NE(err.find("link down"), std::string::npos) << err;
  const auto summary = nlohmann::json::parse(slurp(dir_ / "summary.json"));
  EXPECT_GE(summary["sink_drops"].get<std::uint64_t>(), 1U);
}

}  // namespace
