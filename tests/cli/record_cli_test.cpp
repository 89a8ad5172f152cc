// `horizon record` end to end on the simulated camera, and `horizon run` with the
// DAVIS driver and no camera attached (runs the built executable).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "cli_test_util.hpp"
#include "horizon/io/capture.hpp"
#include "horizon/protocol/davis_wire.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;

using horizon::test::cli::slurp;
fs::path tmp(const std::string& name) { return horizon::test::cli::scratch_dir("record_cli") / name; }
int run(const std::string& args, const fs::path& out = {}, const fs::path& err = {}) {
  return horizon::test::cli::horizon_to(args, out, err);
}
nlohmann::json info_json(const fs::path& file, int expect_rc = 0) {
  return horizon::test::cli::info_json(file, tmp("info.json"), expect_rc);
}

// Decodes every transfer of a capture; returns events and checks arrival order.
std::uint64_t decode_capture(const fs::path& file, std::int64_t& first_arrival, std::int64_t& last_arrival) {
  horizon::io::CaptureReader r(file);
  horizon::protocol::DavisWireDecoder dec(r.header().width, r.header().height);
  horizon::io::Transfer t;
  std::vector<horizon::events::Event> ev(1 << 16);
  std::uint64_t n = 0;
  first_arrival = 0;
  last_arrival = 0;
  while (r.next_transfer(t)) {
    EXPECT_GE(t.arrival_ns, last_arrival);
    if (first_arrival == 0) first_arrival = t.arrival_ns;
    last_arrival = t.arrival_ns;
    if (ev.size() < t.bytes.size()) ev.resize(t.bytes.size());
    n += dec.decode(std::span<const std::byte>(t.bytes), std::span<horizon::events::Event>(ev)).events;
  }
  EXPECT_TRUE(r.errors().empty());
  return n;
}

TEST(RecordCli, simulated_camera_for_one_second_gives_a_complete_capture_with_events) {
  const auto file = tmp("sim.hcap");
  ASSERT_EQ(run("record --out '" + file.string() + "' --duration-s 1 --no-rt -q"), 0);
  horizon::io::CaptureReader r(file);
  EXPECT_TRUE(r.indexed());
  EXPECT_EQ(r.header().camera_model, "DAVIS240C (simulated)");
  EXPECT_EQ(r.header().width, 240);
  EXPECT_EQ(r.header().height, 180);
  EXPECT_GT(r.header().monotonic_start_ns, 0);
  EXPECT_GT(r.header().realtime_start_ns, 0);
  bool kind = false;
  for (const auto& [k, v] : r.header().config) kind = kind || (k == "camera.kind" && v == "sim");
  EXPECT_TRUE(kind);
  std::int64_t a0 = 0, a1 = 0;
  const std::uint64_t events = decode_capture(file, a0, a1);
  EXPECT_GT(events, 1000U);
  EXPECT_GE(a0, r.header().monotonic_start_ns - 1'000'000'000);
  EXPECT_LT(a1 - a0, 2'000'000'000);  // arrivals are host CLOCK_MONOTONIC of this ~1 s run
  const auto j = info_json(file);
  EXPECT_EQ(j["format"], "capture");
  EXPECT_EQ(j["events"].get<std::uint64_t>(), events);
  EXPECT_EQ(j["complete"], true);
  EXPECT_EQ(j["attributes"]["indexed"], "yes");
}

pid_t spawn_record(const fs::path& file, const std::string& extra) {
  const std::string exe = HORIZON_EXE;
  std::vector<std::string> args{exe, "record", "--out", file.string(), "--no-rt", "-q"};
  std::istringstream more(extra);
  for (std::string a; more >> a;) args.push_back(a);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

// Waits (bounded) until the recorder has written past its header.
bool wait_for_data(const fs::path& file, std::uintmax_t min_bytes) {
  for (int i = 0; i < 300; ++i) {
    std::error_code ec;
    if (fs::exists(file, ec) && fs::file_size(file, ec) >= min_bytes) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

TEST(RecordCli, sigint_mid_record_stops_cleanly_and_leaves_an_indexed_readable_file) {
  const auto file = tmp("sigint.hcap");
  const pid_t pid = spawn_record(file, "--duration-s 60");
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_data(file, 4096));  // the periodic flush has written chunks
  ::kill(pid, SIGINT);
  int st = 0;
  ASSERT_EQ(::waitpid(pid, &st, 0), pid);
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 0);
  horizon::io::CaptureReader r(file);
  EXPECT_TRUE(r.indexed());
  std::int64_t a0 = 0, a1 = 0;
  EXPECT_GT(decode_capture(file, a0, a1), 100U);
}

TEST(RecordCli, killed_recorder_leaves_a_tail_truncated_file_readable_up_to_its_last_chunk) {
  const auto file = tmp("killed.hcap");
  const pid_t pid = spawn_record(file, "--duration-s 60");
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_data(file, 4096));
  // The size is seen growing while the first chunk is being written (one write of ~400 kB); the
  // next comes about a second later, so a kill 200 ms on lands between two chunk writes.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ::kill(pid, SIGKILL);
  int st = 0;
  ASSERT_EQ(::waitpid(pid, &st, 0), pid);
  horizon::io::CaptureReader r(file);
  EXPECT_FALSE(r.indexed());  // no trailer: sequential scan (docs/capture-format.md rule 3)
  horizon::io::Transfer t;
  std::uint64_t transfers = 0;
  while (r.next_transfer(t)) ++transfers;
  EXPECT_GT(transfers, 0U);
}

TEST(RecordCli, bad_output_path_and_bad_config_fail_with_a_message) {
  const auto err = tmp("err.txt");
  EXPECT_EQ(run("record --out /nonexistent-dir/x.hcap --duration-s 1 --no-rt -q", {}, err), 1);
  EXPECT_NE(slurp(err).find("/nonexistent-dir/x.hcap"), std::string::npos) << slurp(err);
  EXPECT_EQ(run("record --out '" + tmp("y.hcap").string() + "' --config /nonexistent.toml", {}, err), 2);
  EXPECT_NE(slurp(err).find("/nonexistent.toml"), std::string::npos) << slurp(err);
  EXPECT_NE(run("record --duration-s 1", {}, err), 0);  // --out is required
}

// The robot config with motors / encoder that exist here: the DAVIS driver waits for its
// camera until the duration ends and exits 0 (a missing camera is a state, not an error).
TEST(DavisRunCli, robot_config_without_a_camera_reports_it_and_exits_0_after_the_duration) {
  const fs::path robot = fs::path(HORIZON_SOURCE_DIR) / "tools/horizon-robot.toml";
  if (!fs::exists(robot)) GTEST_SKIP() << robot;
  std::string text = slurp(robot);
  auto replace = [&](const std::string& from, const std::string& to) {
    const auto p = text.find(from);
    ASSERT_NE(p, std::string::npos) << from;
    text.replace(p, from.size(), to);
  };
  replace("sink = \"uart\"", "sink = \"none\"");
  replace("kind = \"amt22\"", "kind = \"none\"");
  const auto cfg = tmp("robot-here.toml");
  std::ofstream(cfg) << text;
  const auto out = tmp("run.out"), err = tmp("run.err");
  EXPECT_EQ(run("run --config '" + cfg.string() + "' --duration-s 1 --no-rt", out, err), 0) << slurp(err);
  const std::string e = slurp(err);
  EXPECT_NE(e.find("152a:841b"), std::string::npos) << e;
  EXPECT_NE(e.find("152a:841a"), std::string::npos) << e;
  EXPECT_NE(e.find("motors disarmed"), std::string::npos) << e;
  const std::string o = slurp(out);
  EXPECT_NE(o.find("stopped (duration reached)"), std::string::npos) << o;
  EXPECT_NE(o.find("camera davis"), std::string::npos) << o;
}

}  // namespace
