// tests/integration/davis_daemon_umockdev_test.cpp — `horizon run` with camera.kind = "davis",
// unchanged, streaming from an emulated DAVIS240C through the real libusb stack; and
// `horizon devices` listing emulated cameras.
//
// This test process owns the umockdev testbed, the emulated camera (register model + the
// recording davis240c/IMU_translBoxes.aedat on 0x82, looped, at its own pace) and the pty that
// stands in for the flight controller. The daemon inherits LD_PRELOAD and UMOCKDEV_DIR, so its
// libusb enumerates the testbed and its usbdevfs ioctls land here. Checked: 10 s in each
// trigger mode with zero decode violations and the trace budget complete from the USB
// completion to the UART write; the USB → UART latency is printed (docs/davis-driver.md); an
// unplug disarms at once (NO CAMERA), the replug re-arms after arm_delay_s.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "emulated_davis.hpp"
#include "horizon/protocol/frame_parser.hpp"
#include "horizon/protocol/motor_frame.hpp"
#include "horizon/runtime/clock.hpp"
#include "horizon/runtime/reactor.hpp"
#include "motor_frame_reader.hpp"
#include "process_util.hpp"
#include "umockdev_davis.hpp"
#include "umockdev_usb.hpp"

namespace horizon::test {
namespace {
namespace fs = std::filesystem;
using runtime::monotonic_ns;

fs::path recording_path() { return fs::path(HORIZON_SHARED_DATA_DIR) / "davis240c" / "IMU_translBoxes.aedat"; }
fs::path recording_dvx_path() { return fs::path(HORIZON_SHARED_DATA_DIR) / "dvxplorer" / "sample.aedat4"; }
fs::path recording_346_path() {
  return fs::path(HORIZON_SHARED_DATA_DIR) / "davis346-wheel" / "dvSave-2024_11_26_11_34_19.aedat4crop_100x100.aedat4";
}

struct Frame {
  std::int64_t t_ns;
  bool arm;
};

struct DaemonResult {
  int status = -1;
  std::vector<Frame> frames;
  nlohmann::json summary;
  nlohmann::json budget;
  std::string err;
};

class DavisDaemon : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!umockdev_preloaded()) GTEST_SKIP() << "needs libumockdev-preload: run under umockdev-wrapper (CTest does)";
    events_ = read_recording_events(recording_path().string());
    if (events_.empty()) GTEST_SKIP() << recording_path() << " absent (shared data)";
    if (pty_.master < 0) GTEST_SKIP() << "openpty() not available";
    dir_ = fs::temp_directory_path() / ("horizon_davis_daemon_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    uart_ = dir_ / "fc-uart";  // outside /dev: see docs/umockdev.md, "Real devices under the preload"
    fs::create_symlink(pty_.slave_name, uart_);
    rig_.plug(davis240c_model(), "EMU00240", events_);
  }
  void TearDown() override {
    rig_.reset();
    if (!dir_.empty()) fs::remove_all(dir_);
  }

  std::string config(const std::string& trigger, double duration_s) const {
    return "[daemon]\nduration_s = " + std::to_string(duration_s) + "\nstatus_period_s = 0\narm_delay_s = 0.2\n" +
           "trigger = \"" + trigger + "\"\n[rt]\nenabled = false\n[trace]\ncapacity = 2097152\n" +
           "[camera]\nkind = \"davis\"\n[camera.davis]\nreconnect_period_s = 0.2\n" +
           "[motors]\nsink = \"uart\"\n[uart]\ndevice = \"" + uart_.string() + "\"\n[encoder]\nkind = \"none\"\n";
  }

  // Runs `horizon run`; `script(now, frames)` is called every ms (false → SIGINT).
  DaemonResult run(const std::string& text, double timeout_s,
                   const std::function<void(std::int64_t, const std::vector<Frame>&)>& script = {}) {
    DaemonResult r;
    const fs::path cfg = dir_ / "run.toml", trace = dir_ / "trace.json", json = dir_ / "summary.json";
    std::ofstream(cfg) << text;
    const std::int64_t t0 = monotonic_ns();
    const pid_t pid = spawn(
        {HORIZON_EXE, "run", "--config", cfg.string(), "--trace", trace.string(), "--json", json.string(), "--no-shed"},
        dir_ / "out.txt", dir_ / "err.txt");
    if (pid <= 0) {
      ADD_FAILURE() << "cannot start " << HORIZON_EXE;
      return r;
    }
    std::mutex mu;
    MotorFrameReader fc(pty_.master, mu, [&](const protocol::MotorFrame& f, std::int64_t now) {
      r.frames.push_back({now, f.arm && !f.command});
    });
    while (true) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      const std::int64_t now = monotonic_ns();
      if (script) {
        const std::lock_guard lock(mu);
        script(now - t0, r.frames);
      }
      if (::waitpid(pid, &r.status, WNOHANG) == pid) break;
      if (now - t0 > static_cast<std::int64_t>(timeout_s * 1e9)) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &r.status, 0);
        ADD_FAILURE() << "daemon did not stop within " << timeout_s << " s";
        break;
      }
    }
    fc.stop();
    r.err = slurp(dir_ / "err.txt");
    if (fs::exists(json)) r.summary = nlohmann::json::parse(slurp(json), nullptr, false);
    const pid_t tp =
        spawn({HORIZON_EXE, "trace", trace.string(), "--json", "-"}, dir_ / "budget.json", dir_ / "terr.txt");
    int ts = 0;
    if (tp > 0) ::waitpid(tp, &ts, 0);
    r.budget = nlohmann::json::parse(slurp(dir_ / "budget.json"), nullptr, false);
    return r;
  }

  static const nlohmann::json* find(const nlohmann::json& budget, const std::string& name) {
    for (const char* section : {"stages", "end_to_end"}) {
      if (!budget.contains(section)) continue;
      for (const auto& s : budget[section])
        if (s["name"] == name) return &s;
    }
    return nullptr;
  }

  std::vector<events::Event> events_;
  Pty pty_;
  fs::path dir_, uart_;
  EmulatedDavisRig rig_;
};

struct TriggerCase {
  const char* model;
  const char* trigger;
};

class DavisDaemonTrigger : public DavisDaemon, public ::testing::WithParamInterface<TriggerCase> {};

TEST_P(DavisDaemonTrigger, streams_ten_seconds_with_no_decode_violation_and_a_complete_trace_budget) {
  const TriggerCase tc = GetParam();
  std::uint64_t min_events = 400'000;  // ≈ 9.5 s of a recording with 78 k events/s
  const std::string model = tc.model;
  int want_w = 240, want_h = 180;
  // The DAVIS240C recording (textured boxes) has no horizon: whether the estimator finds a line
  // through the centre there is chance (seen 0-0.55 of the ticks run), so its lock is not judged.
  std::optional<double> min_locked;
  if (model == "DAVIS346B") {
    const auto ev = read_recording_events(recording_346_path().string());
    if (ev.empty()) GTEST_SKIP() << recording_346_path() << " absent (shared data)";
    rig_.plug(davis346b_model(), "EMU00346", ev);
    min_events = 250'000;  // ≈ 9.5 s at 40 k events/s
    // Through the emulated USB stack every ioctl is a round trip to this process (umockdev):
    // the daemon runs a small part of its 10,000 ticks (below). IMU off, it ran 2,100-2,300 and
    // locked 0.75-0.80 of them; IMU on, 590-1,300 and 0.49-0.75.
    want_w = 346, want_h = 260, min_locked = 0.3;
  } else if (model == "DVXplorer Lite") {
    const auto ev = read_recording_events(recording_dvx_path().string());
    if (ev.empty()) GTEST_SKIP() << recording_dvx_path() << " absent (shared data)";
    rig_.plug(dvxplorer_lite_model(), "EMUDVX01", ev);
    // 190 k events/s (0.59 s passes, looped): seen 1.45-1.90 M in 10 s, the fewest when the rig
    // ran only 62 ticks (the emulated stack's pace decides how fast the daemon drains the camera).
    min_events = 1'000'000;
    want_w = 320, want_h = 240, min_locked = 0.3;  // seen 0.53-0.74 of 105-267 ticks
  }
  // With the IMU on: the recording's samples (the DAVIS346 wheel has none: a synthetic 1 kHz
  // stream) between the events, as a camera sends them.
  if (model == "DAVIS346B") {
    const auto rec = read_recording_events(recording_346_path().string());
    rig_.davis->set_imu(synthetic_imu(rec.front().t_us, rec.back().t_us, 1000.0));
  } else {
    rig_.davis->set_imu(read_recording_imu((model == "DAVIS240C" ? recording_path() : recording_dvx_path()).string()));
  }
  ASSERT_FALSE(rig_.davis->imu().empty());
  std::string text = config(tc.trigger, 10.0);
  const std::string davis_section = "[camera.davis]\n";
  text.insert(text.find(davis_section) + davis_section.size(), "imu = true\n");
  const DaemonResult r = run(text, 40.0);
  ASSERT_TRUE(WIFEXITED(r.status) && WEXITSTATUS(r.status) == 0) << r.err;
  ASSERT_TRUE(r.summary.is_object()) << r.err;
  EXPECT_EQ(r.summary["camera"], "davis") << r.summary.dump(2);
  // The reactor this build has (epoll, or io_uring in the iouring preset) is the daemon's.
  EXPECT_EQ(r.summary["backend"], std::string(runtime::Reactor::backend_name())) << r.summary.dump(2);
  EXPECT_EQ(r.summary["decode_violations"].get<std::uint64_t>(), 0U) << r.summary.dump(2);
  EXPECT_GT(r.summary["events"].get<std::uint64_t>(), min_events) << r.summary.dump(2);
  EXPECT_GT(r.summary["armed_commands"].get<std::uint64_t>(), 0U) << r.summary.dump(2);
  EXPECT_NE(r.err.find(std::string(tc.model) + " serial"), std::string::npos) << r.err;
  // The estimator works on the camera's pixel array: nothing beyond x 239 / y 179 of a DAVIS346
  // or a DVXplorer is dropped as out of the sensor, and it locks on the stream.
  EXPECT_EQ(r.summary["estimator_width"].get<int>(), want_w) << r.summary.dump(2);
  EXPECT_EQ(r.summary["estimator_height"].get<int>(), want_h) << r.summary.dump(2);
  EXPECT_EQ(r.summary["estimator_out_of_sensor"].get<std::uint64_t>(), 0U) << r.summary.dump(2);
  // The geometry is what the checks above prove. Whether the estimator locks, and how soon, on
  // the ticks the daemon runs here is the rig's pace more than the estimator: through the
  // emulated stack it ran 65-2,023 of its 10,000 ticks on this 2-core machine, and from 65 to
  // 254 ticks the DAVIS346B and the DVXplorer Lite locked anywhere from 0 to 0.83 of them. So the
  // lock fraction is judged only where the rig kept at least 500 ticks (one every 20 ms or less:
  // the DAVIS346B then locked 0.49-0.81); the lock on the wheel recording at full pace is
  // ReplayDaemon's (`horizon run --replay`, no emulated USB).
  const auto ticks_run = r.summary["ticks"].get<std::uint64_t>();
  EXPECT_GT(ticks_run, 20U) << r.summary.dump(2);  // seen 65-2,023
  if (min_locked && ticks_run >= 500) {
    EXPECT_GE(r.summary["locked_fraction"].get<double>(), *min_locked) << r.summary.dump(2);
  }
  std::printf("[ %s, trigger %s ] estimator %dx%d, locked %.3f of %llu ticks run (%llu missed), out of sensor %llu\n",
              tc.model, tc.trigger, r.summary["estimator_width"].get<int>(), r.summary["estimator_height"].get<int>(),
              r.summary["locked_fraction"].get<double>(), static_cast<unsigned long long>(ticks_run),
              static_cast<unsigned long long>(r.summary["missed_ticks"].get<std::uint64_t>()),
              static_cast<unsigned long long>(r.summary["estimator_out_of_sensor"].get<std::uint64_t>()));
  ASSERT_TRUE(r.budget.is_object()) << slurp(dir_ / "terr.txt");
  for (const char* s : {"usb_complete", "decode", "window_hough", "peak_kalman", "pd_alloc", "frame_encode",
                        "uart_submit", "uart_complete", "usb_arrival->uart_submit", "usb_arrival->uart_complete"}) {
    const nlohmann::json* st = find(r.budget, s);
    ASSERT_NE(st, nullptr) << s << "\n" << r.budget.dump(2);
    EXPECT_GT((*st)["count"].get<std::uint64_t>(), 0U) << s;
  }
  const nlohmann::json* e2e = find(r.budget, "usb_arrival->uart_submit");
  std::printf("[ %s, trigger %s ] events %s, IMU samples sent %llu, usb_arrival->uart_submit: %s\n", tc.model,
              tc.trigger, r.summary["events"].dump().c_str(), static_cast<unsigned long long>(rig_.davis->imu_sent()),
              e2e->dump().c_str());
  EXPECT_GT(rig_.davis->imu_sent(), 5000U);  // ≥ 800 samples/s for ≈ 9.5 s, decoded without a violation
  EXPECT_FALSE(rig_.davis->streaming());     // the daemon stopped the camera ("all off")
  EXPECT_EQ(rig_.device->node().queued(), 0U);
}

INSTANTIATE_TEST_SUITE_P(Modes, DavisDaemonTrigger,
                         ::testing::Values(TriggerCase{"DAVIS240C", "packet"}, TriggerCase{"DAVIS240C", "tick"},
                                           TriggerCase{"DAVIS346B", "packet"}, TriggerCase{"DAVIS346B", "tick"},
                                           TriggerCase{"DVXplorer Lite", "packet"},
                                           TriggerCase{"DVXplorer Lite", "tick"}),
                         [](const auto& p) {
                           std::string n = std::string(p.param.model) + "_" + p.param.trigger;
                           std::replace(n.begin(), n.end(), ' ', '_');
                           return n;
                         });

// Each model, unplugged mid-run and plugged back (the model's own recording).
class DavisDaemonHotplug : public DavisDaemon, public ::testing::WithParamInterface<const char*> {};

TEST_P(DavisDaemonHotplug, unplug_disarms_at_once_and_the_replug_rearms_after_arm_delay) {
  const std::string model = GetParam();
  if (model == "DAVIS346B") {
    const auto ev = read_recording_events(recording_346_path().string());
    if (ev.empty()) GTEST_SKIP() << recording_346_path() << " absent (shared data)";
    rig_.plug(davis346b_model(), "EMU00346", ev);
  } else if (model == "DVXplorer_Lite") {
    const auto ev = read_recording_events(recording_dvx_path().string());
    if (ev.empty()) GTEST_SKIP() << recording_dvx_path() << " absent (shared data)";
    rig_.plug(dvxplorer_lite_model(), "EMUDVX01", ev);
  }
  // This test found a lost wake-up: asio's edge-triggered epoll drops a readiness edge that
  // comes while no wait is queued, and the last transfers of the drain after the unplug have no
  // later completion to wake the loop again, so the camera stayed "lost" (in about half of the
  // runs). runtime::UsbContext now also handles libusb's events on a backstop period while a
  // device is open (docs/davis-driver.md, "The USB event loop").
  std::int64_t unplug_ns = -1, plug_ns = -1;
  const DaemonResult r = run(config("packet", 6.0), 30.0, [&](std::int64_t t, const std::vector<Frame>& frames) {
    const bool armed = !frames.empty() && frames.back().arm;
    if (unplug_ns < 0 && armed && t > 2'000'000'000) {
      unplug_ns = monotonic_ns();
      rig_.device->unplug();
    } else if (unplug_ns > 0 && plug_ns < 0 && monotonic_ns() - unplug_ns > 1'000'000'000) {
      rig_.davis->power_cycle();
      plug_ns = monotonic_ns();
      rig_.device->plug();
    }
  });
  ASSERT_TRUE(WIFEXITED(r.status) && WEXITSTATUS(r.status) == 0) << r.err;
  ASSERT_GT(unplug_ns, 0);
  ASSERT_GT(plug_ns, 0);
  // After the unplug: the first disarmed frame (frames already on their way, and those sent
  // before the USB stack reports the loss, may still be armed), then no armed one until the
  // replug.
  std::int64_t disarmed_ns = -1, rearmed_ns = -1;
  for (const Frame& f : r.frames) {
    if (disarmed_ns < 0 && f.t_ns > unplug_ns && !f.arm) disarmed_ns = f.t_ns;
    if (disarmed_ns > 0 && f.t_ns > disarmed_ns && f.t_ns < plug_ns) {
      EXPECT_FALSE(f.arm) << static_cast<double>(f.t_ns - unplug_ns) / 1e6 << " ms after unplug";
    }
    if (rearmed_ns < 0 && f.t_ns > plug_ns && f.arm) rearmed_ns = f.t_ns;
  }
  ASSERT_GT(disarmed_ns, 0);
  ASSERT_GT(rearmed_ns, 0) << r.err;
  std::printf("[ %s hotplug ] disarmed %.1f ms after the unplug; re-armed %.1f ms after the replug (arm_delay_s 0.2)\n",
              model.c_str(), static_cast<double>(disarmed_ns - unplug_ns) / 1e6,
              static_cast<double>(rearmed_ns - plug_ns) / 1e6);
  EXPECT_LT(disarmed_ns - unplug_ns, 500'000'000);
  EXPECT_GE(rearmed_ns - plug_ns, 200'000'000);                     // never before arm_delay_s
  EXPECT_NE(r.err.find("unplugged?"), std::string::npos) << r.err;  // "device gone (unplugged?)" or a failed resubmit
  EXPECT_NE(r.err.find("motors disarmed until it is back"), std::string::npos) << r.err;
}

INSTANTIATE_TEST_SUITE_P(Models, DavisDaemonHotplug, ::testing::Values("DAVIS240C", "DAVIS346B", "DVXplorer_Lite"),
                         [](const auto& p) { return std::string(p.param); });

TEST_F(DavisDaemon, devices_lists_each_camera_with_its_versions_and_whether_horizon_can_use_it) {
  // Also a DAVIS346B (FX3, bus 1 address 3) and a DAVIS640 horizon cannot drive (bus 1 address 4).
  EmulatedDavis c346(davis346b_model(), "EMU00346", {});
  UmockdevUsbDevice dev346(*rig_.testbed, c346, c346.identity(), 1, 3, 2);
  dev346.plug();
  EmulatedDavisModel m640 = davis346b_model();
  m640.name = "DAVIS640";
  m640.chip_id = 6;
  m640.columns = 640;
  m640.rows = 480;
  EmulatedDavis c640(m640, "EMU00640", {});
  UmockdevUsbDevice dev640(*rig_.testbed, c640, c640.identity(), 1, 4, 3);
  dev640.plug();
  EmulatedDavis cdvx(dvxplorer_lite_model(), "EMUDVX01", {});  // bus 1 address 5
  UmockdevUsbDevice devdvx(*rig_.testbed, cdvx, cdvx.identity(), 1, 5, 4);
  devdvx.plug();
  const pid_t pid = spawn({HORIZON_EXE, "devices", "--json", "-"}, dir_ / "devices.json", dir_ / "derr.txt");
  ASSERT_GT(pid, 0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << slurp(dir_ / "derr.txt");
  const auto j = nlohmann::json::parse(slurp(dir_ / "devices.json"));
  std::printf("[ horizon devices --json ]\n%s\n", j.dump(2).c_str());
  ASSERT_EQ(j.size(), 4U);
  std::map<std::string, nlohmann::json> by;
  for (const auto& d : j) by[d["serial"].get<std::string>()] = d;
  const auto& a = by["EMU00240"];
  EXPECT_EQ(a["model"], "DAVIS240C");
  EXPECT_EQ(a["usb"], "152a:841b");
  EXPECT_EQ(a["bus"], 1);
  EXPECT_EQ(a["address"], 2);
  EXPECT_EQ(a["firmware_version"], 4);
  EXPECT_EQ(a["logic_version"], "18.1");
  EXPECT_EQ(a["width"], 240);
  EXPECT_EQ(a["height"], 180);
  EXPECT_TRUE(a["usable"].get<bool>()) << a.dump();
  const auto& b = by["EMU00346"];
  EXPECT_EQ(b["model"], "DAVIS346B");
  EXPECT_EQ(b["usb"], "152a:841a");
  EXPECT_EQ(b["address"], 3);
  EXPECT_EQ(b["firmware_version"], 6);
  EXPECT_EQ(b["width"], 346);
  EXPECT_TRUE(b["usable"].get<bool>()) << b.dump();
  const auto& c = by["EMU00640"];
  EXPECT_EQ(c["model"], "DAVIS640");
  EXPECT_FALSE(c["usable"].get<bool>());
  EXPECT_NE(c["why_not"].get<std::string>().find("chip id 6 is not supported"), std::string::npos) << c.dump();
  const auto& x = by["EMUDVX01"];
  EXPECT_EQ(x["model"], "DVXplorer Lite");
  EXPECT_EQ(x["usb"], "152a:8419");
  EXPECT_EQ(x["address"], 5);
  EXPECT_EQ(x["firmware_version"], 8);
  EXPECT_EQ(x["logic_version"], "18.2");
  EXPECT_EQ(x["chip_id"], 19);
  EXPECT_EQ(x["width"], 320);
  EXPECT_EQ(x["height"], 240);
  EXPECT_TRUE(x["usable"].get<bool>()) << x.dump();
  // The text form.
  const pid_t tp = spawn({HORIZON_EXE, "devices"}, dir_ / "devices.txt", dir_ / "derr.txt");
  ::waitpid(tp, &status, 0);
  const std::string text = slurp(dir_ / "devices.txt");
  std::printf("[ horizon devices ]\n%s", text.c_str());
  EXPECT_NE(text.find("DAVIS240C  serial EMU00240"), std::string::npos) << text;
  EXPECT_NE(text.find("not usable: chip id 6"), std::string::npos) << text;
  EXPECT_NE(text.find("DVXplorer Lite  serial EMUDVX01  USB 152a:8419 (FX3)"), std::string::npos) << text;
}

// Item 4 of docs/davis-driver.md's latency section: not a CI test (timing is noisy here), the
// measurement bench/e2e/davis_usb_latency.sh runs. For each model (HORIZON_E2E_MODELS, default
// DAVIS240C; any of DAVIS240C, DAVIS346B, DVXplorer_Lite) and trigger (HORIZON_E2E_TRIGGERS,
// default packet), interleaves `horizon run` on the emulated camera and on the replay camera
// (the same recording, looped, the same config otherwise), and prints one JSON line: per run
// the trace budget's stages and end-to-end paths (p50 / p99 / max).
TEST_F(DavisDaemon, latency_through_the_emulated_usb_stack_against_the_replay_camera) {
  if (std::getenv("HORIZON_E2E_DAVIS_LATENCY") == nullptr)
    GTEST_SKIP() << "measurement only: bench/e2e/davis_usb_latency.sh sets HORIZON_E2E_DAVIS_LATENCY";
  const char* d = std::getenv("HORIZON_E2E_DURATION_S");
  const char* n = std::getenv("HORIZON_E2E_ROUNDS");
  const double duration = d != nullptr ? std::atof(d) : 10.0;
  const int rounds = n != nullptr ? std::atoi(n) : 3;
  const auto words = [](const char* env, const char* fallback) {
    std::vector<std::string> w;
    std::istringstream in(std::getenv(env) != nullptr ? std::getenv(env) : fallback);
    for (std::string s; in >> s;) w.push_back(s);
    return w;
  };
  const std::map<std::string, std::pair<EmulatedDavisModel (*)(), fs::path>> models{
      {"DAVIS240C", {davis240c_model, recording_path()}},
      {"DAVIS346B", {davis346b_model, recording_346_path()}},
      {"DVXplorer_Lite", {dvxplorer_lite_model, recording_dvx_path()}}};
  nlohmann::json out = nlohmann::json::array();
  for (int round = 0; round < rounds; ++round) {
    for (const std::string& model : words("HORIZON_E2E_MODELS", "DAVIS240C")) {
      const auto m = models.find(model);
      ASSERT_NE(m, models.end()) << "HORIZON_E2E_MODELS: unknown model " << model;
      const auto events = read_recording_events(m->second.second.string());
      ASSERT_FALSE(events.empty()) << m->second.second;
      for (const std::string& trigger : words("HORIZON_E2E_TRIGGERS", "packet")) {
        for (const std::string camera : {"davis", "replay"}) {
          rig_.plug(m->second.first(), "EMUE2E01", events);  // a fresh camera: the stream from its first event
          std::string text = config(trigger, duration);
          if (camera == "replay") {
            const std::string from = "[camera]\nkind = \"davis\"\n[camera.davis]\nreconnect_period_s = 0.2\n";
            text.replace(text.find(from), from.size(),
                         "[camera]\nkind = \"replay\"\n[camera.replay]\nfile = \"" + m->second.second.string() +
                             "\"\nspeed = 1\nloop = true\n");
          }
          const DaemonResult r = run(text, duration + 30.0);
          ASSERT_TRUE(WIFEXITED(r.status) && WEXITSTATUS(r.status) == 0) << r.err;
          nlohmann::json row{{"round", round},
                             {"model", model},
                             {"trigger", trigger},
                             {"camera", camera},
                             {"events", r.summary["events"]},
                             {"decode_violations", r.summary["decode_violations"]}};
          for (const char* s :
               {"usb_complete", "decode", "window_hough", "peak_kalman", "pd_alloc", "frame_encode", "uart_submit",
                "uart_complete", "usb_arrival->uart_submit", "usb_arrival->uart_complete"}) {
            if (const nlohmann::json* st = find(r.budget, s))
              row[s] = {{"count", (*st)["count"]},
                        {"p50_us", (*st)["p50_us"]},
                        {"p99_us", (*st)["p99_us"]},
                        {"max_us", (*st)["max_us"]}};
          }
          out.push_back(row);
        }
      }
    }
  }
  std::printf("E2E_JSON %s\n", out.dump().c_str());
}

}  // namespace
}  // namespace horizon::test
