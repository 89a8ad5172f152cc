// tests/integration/replay_daemon_test.cpp — `horizon run --replay` of a real recording to a pty.
//
// The daemon replays ../shared/data/davis240c/IMU_translBoxes.aedat (real
// DAVIS240C data) in real time with its UART on a pseudo-terminal the test
// reads, ends by itself when the replay finishes, and writes a trace whose
// `horizon trace --json` budget has every stage from USB transfer to UART
// completion. A second run replays the same recording converted to a horizon
// capture (`horizon convert --to capture`), at 4× speed, in tick mode. A third replays a DAVIS346
// recording of a spinning wheel: the estimator at 346 × 260, and its lock.
// Behaviour checks only (counts, order, exit status): no timing assertions.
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
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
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

constexpr std::uint64_t kRecordingEvents = 162'771;  // shared/data README: IMU_translBoxes.aedat

fs::path recording() { return fs::path(HORIZON_SHARED_DATA_DIR) / "davis240c" / "IMU_translBoxes.aedat"; }
/// A DAVIS346 recording of a spinning wheel (346 × 260, the events within x 123-222, y 80-179).
fs::path wheel_recording() {
  return fs::path(HORIZON_SHARED_DATA_DIR) / "davis346-wheel" / "dvSave-2024_11_26_11_34_19.aedat4crop_100x100.aedat4";
}
constexpr std::uint64_t kWheelEvents = 137'177;  // shared/data README

/// Runs to completion (timeout → kill + failure); returns the wait status.
int run_to_end(pid_t pid, int master, double timeout_s, std::vector<horizon::protocol::MotorFrame>* frames,
               horizon::protocol::FrameParser<horizon::protocol::MotorFrameCodec>* parser) {
  const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  std::uint8_t buf[4096];
  while (Clock::now() < until) {
    if (master >= 0) {
      pollfd p{master, POLLIN, 0};
      ::poll(&p, 1, 5);
      ssize_t n = 0;
      while ((n = ::read(master, buf, sizeof buf)) > 0)
        if (parser != nullptr)
          parser->feed(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)),
                       [&](const horizon::protocol::MotorFrame& f) { frames->push_back(f); });
    } else {
      ::usleep(5000);
    }
    if (::waitpid(pid, &status, WNOHANG) == pid) return status;
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  ADD_FAILURE() << "process did not exit within " << timeout_s << " s";
  return status;
}

class ReplayDaemon : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(recording())) GTEST_SKIP() << recording() << " absent (shared data)";
    if (pty_.master < 0) GTEST_SKIP() << "openpty() not available";
    dir_ = fs::temp_directory_path() / ("horizon_replay_daemon_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }

  /// `horizon run --replay FILE` to the pty; returns the summary JSON and the trace budget JSON.
  void run_replay(const fs::path& file, const std::string& trigger, double speed, nlohmann::json& summary,
                  nlohmann::json& budget, std::vector<horizon::protocol::MotorFrame>& frames,
                  horizon::protocol::FrameParser<horizon::protocol::MotorFrameCodec>& parser) {
    const fs::path cfg = dir_ / "replay.toml";
    std::ofstream(cfg) << "[daemon]\nstatus_period_s = 0\narm_delay_s = 0.05\ntrigger = \"" << trigger
                       << "\"\n[rt]\nenabled = false\n[camera]\nkind = \"replay\"\n[camera.replay]\nfile = \""
                       << file.string() << "\"\nspeed = " << speed << "\n[motors]\nsink = \"uart\"\n[uart]\ndevice = \""
                       << pty_.slave_name << "\"\n[encoder]\nkind = \"none\"\n";
    const fs::path trace = dir_ / ("trace_" + trigger + ".json");
    // --no-shed: every event must arrive even when the loaded test machine hands a transfer over
    // late (shedding has its own test, overload_daemon_test.cpp).
    const pid_t pid = spawn({HORIZON_EXE, "run", "--config", cfg.string(), "--trace", trace.string(), "--json",
                             (dir_ / "summary.json").string(), "--no-shed"},
                            dir_ / "out.txt", dir_ / "err.txt");
    ASSERT_GT(pid, 0);
    const int status = run_to_end(pid, pty_.master, 60.0, &frames, &parser);
    ASSERT_TRUE(WIFEXITED(status)) << slurp(dir_ / "err.txt");
    ASSERT_EQ(WEXITSTATUS(status), 0) << slurp(dir_ / "err.txt");
    summary = nlohmann::json::parse(slurp(dir_ / "summary.json"));
    const pid_t tp =
        spawn({HORIZON_EXE, "trace", trace.string(), "--json", "-"}, dir_ / "budget.json", dir_ / "terr.txt");
    ASSERT_GT(tp, 0);
    const int ts = run_to_end(tp, -1, 60.0, nullptr, nullptr);
    ASSERT_TRUE(WIFEXITED(ts) && WEXITSTATUS(ts) == 0) << slurp(dir_ / "terr.txt");
    budget = nlohmann::json::parse(slurp(dir_ / "budget.json"));
  }

  static std::map<std::string, std::uint64_t> stage_counts(const nlohmann::json& budget) {
    std::map<std::string, std::uint64_t> m;
    for (const auto& s : budget["stages"]) m[s["name"].get<std::string>()] = s["count"].get<std::uint64_t>();
    for (const auto& s : budget["end_to_end"]) m[s["name"].get<std::string>()] = s["count"].get<std::uint64_t>();
    return m;
  }

  Pty pty_;
  fs::path dir_;
};

TEST_F(ReplayDaemon, real_recording_through_the_reactor_to_a_pty_traces_every_stage_and_ends_by_itself) {
  nlohmann::json summary, budget;
  std::vector<horizon::protocol::MotorFrame> frames;
  horizon::protocol::FrameParser<horizon::protocol::MotorFrameCodec> parser;
  run_replay(recording(), "packet", 1.0, summary, budget, frames, parser);
  EXPECT_EQ(summary["stop_reason"], "replay finished") << summary.dump(2);
  EXPECT_EQ(summary["camera"], "replay");
  EXPECT_EQ(summary["events"].get<std::uint64_t>(), kRecordingEvents);
  EXPECT_EQ(summary["decode_violations"].get<std::uint64_t>(), 0U);
  const auto counts = stage_counts(budget);
  for (const char* s :
       {"usb_complete", "decode", "window_hough", "tick_wake", "peak_kalman", "pd_alloc", "frame_encode", "uart_submit",
        "uart_complete", "usb_arrival->uart_submit", "usb_arrival->uart_complete"}) {
    ASSERT_TRUE(counts.count(s)) << s;
    EXPECT_GT(counts.at(s), 0U) << s << "\n" << budget.dump(2);
  }
  EXPECT_EQ(counts.at("usb_complete"), counts.at("decode"));
  // The pty saw valid frames, the last one the disarmed zero frame of the stop sequence.
  ASSERT_GT(frames.size(), 100U) << slurp(dir_ / "err.txt");
  EXPECT_EQ(parser.counters().rejected_frames(), 0U);
  EXPECT_FALSE(frames.back().arm);
  EXPECT_TRUE(horizon::protocol::is_zero_throttle(frames.back()));
}

TEST_F(ReplayDaemon, converted_capture_replays_transfers_at_speed_in_tick_mode) {
  const fs::path cap = dir_ / "boxes.hcap";
  const pid_t cp = spawn({HORIZON_EXE, "convert", recording().string(), cap.string(), "--to", "capture"},
                         dir_ / "cout.txt", dir_ / "cerr.txt");
  ASSERT_GT(cp, 0);
  const int cs = run_to_end(cp, -1, 60.0, nullptr, nullptr);
  ASSERT_TRUE(WIFEXITED(cs) && WEXITSTATUS(cs) == 0) << slurp(dir_ / "cerr.txt");
  nlohmann::json summary, budget;
  std::vector<horizon::protocol::MotorFrame> frames;
  horizon::protocol::FrameParser<horizon::protocol::MotorFrameCodec> parser;
  run_replay(cap, "tick", 4.0, summary, budget, frames, parser);
  EXPECT_EQ(summary["stop_reason"], "replay finished") << summary.dump(2);
  EXPECT_EQ(summary["events"].get<std::uint64_t>(), kRecordingEvents);
  const auto counts = stage_counts(budget);
  EXPECT_GT(counts.at("decode"), 0U);
  EXPECT_GT(counts.at("tick_wake"), 0U);
  EXPECT_GT(counts.at("uart_submit"), 0U);
  EXPECT_GT(frames.size(), 50U);
  EXPECT_EQ(parser.counters().rejected_frames(), 0U);
}

// The estimator on a real DAVIS346 stream at its own geometry, and it locks: the wheel starts
// turning about 0.8 s into the 3.45 s recording and stops at about 2 s. `horizon replay` of the
// file is valid on 38 % of its ticks; the daemon (its 1 kHz reactor) locked 0.72-0.85 of the
// ticks run in packet and tick mode here, also beside two busy loops (the filter holds once
// locked).
TEST_F(ReplayDaemon, a_davis346_recording_runs_the_estimator_at_346x260_and_it_locks_on_the_wheel) {
  if (!fs::exists(wheel_recording())) GTEST_SKIP() << wheel_recording() << " absent (shared data)";
  for (const char* trigger : {"packet", "tick"}) {
    nlohmann::json summary, budget;
    std::vector<horizon::protocol::MotorFrame> frames;
    horizon::protocol::FrameParser<horizon::protocol::MotorFrameCodec> parser;
    run_replay(wheel_recording(), trigger, 1.0, summary, budget, frames, parser);
    EXPECT_EQ(summary["stop_reason"], "replay finished") << summary.dump(2);
    EXPECT_EQ(summary["events"].get<std::uint64_t>(), kWheelEvents) << trigger;
    EXPECT_EQ(summary["estimator_width"].get<int>(), 346) << trigger;
    EXPECT_EQ(summary["estimator_height"].get<int>(), 260) << trigger;
    EXPECT_EQ(summary["estimator_out_of_sensor"].get<std::uint64_t>(), 0U) << trigger;
    EXPECT_GE(summary["locked_fraction"].get<double>(), 0.5) << trigger << "\n" << summary.dump(2);
    std::printf("[ wheel, trigger %s ] locked %.3f of %llu ticks (%llu missed)\n", trigger,
                summary["locked_fraction"].get<double>(),
                static_cast<unsigned long long>(summary["ticks"].get<std::uint64_t>()),
                static_cast<unsigned long long>(summary["missed_ticks"].get<std::uint64_t>()));
  }
}

}  // namespace
