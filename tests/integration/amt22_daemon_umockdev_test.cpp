// tests/integration/amt22_daemon_umockdev_test.cpp — `horizon run` flying the encoder-driven
// controller on two emulated AMT22s (/dev/spidev0.0 body, /dev/spidev0.1 disk) in real time.
//
// This test process is the rig: it owns the umockdev testbed with the two emulated parts, the
// pty master standing in for the flight controller, and the simulated plant and disk
// (EncoderRig) that the motor frames drive and the encoders read. The daemon is the unchanged
// `horizon` binary; it inherits LD_PRELOAD (libumockdev-preload, from umockdev-wrapper) and
// UMOCKDEV_DIR from this process, so its open()/ioctl() on the spidev nodes land here.
//
// Checked: the reads arrive at the tick rate and keep every timing rule of the part; each
// valid reading the daemon used equals the simulated truth within one count (trace payload vs
// the emulator's log); the loop tracks as it does with the simulated encoder; and each fault —
// bad check bits, a frozen word, all-ones, all-zeros, EIO, the node vanishing and coming back —
// is counted, logged, never used, disarms the motors after encoder.max_missed_reads and re-arms
// after daemon.arm_delay_s once the reads are good again. The encoder_read cost is printed.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "horizon/protocol/dshot.hpp"
#include "horizon/protocol/frame_parser.hpp"
#include "horizon/protocol/motor_frame.hpp"
#include "horizon/runtime/clock.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/runtime/encoder_guard.hpp"
#include "horizon/runtime/trace.hpp"
#include "horizon/runtime/trace_export.hpp"
#include "horizon/units.hpp"
#include "motor_frame_reader.hpp"
#include "process_util.hpp"
#include "umockdev_amt22.hpp"

namespace horizon::test {
namespace {
namespace fs = std::filesystem;
using runtime::monotonic_ns;

constexpr double kCount = 2.0 * units::kPi / 16384.0;
constexpr std::int64_t kMs = 1'000'000;

double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * units::kPi);
  return a <= -units::kPi ? a + 2.0 * units::kPi : a;
}

struct Frame {
  std::int64_t t_ns;
  bool arm;
};

struct DaemonRun {
  int status = -1;
  std::vector<Frame> frames;
  nlohmann::json summary;
  std::string err, out;
  std::vector<runtime::Span> reads;    // encoder_read spans
  std::vector<runtime::Span> wakes;    // tick_wake spans
  std::vector<runtime::Span> submits;  // uart_submit spans
  std::vector<runtime::Span> steps;    // pd_alloc spans (the control step)
  std::int64_t spawn_ns = 0;
};

// Per tick (between two tick wakes): did the encoder read start before the control step?
// And how long from the tick's deadline to the command's submission.
struct Order {
  std::size_t read_first = 0, step_first = 0;
  std::vector<double> deadline_to_submit_us;
};
Order tick_order(const DaemonRun& r) {
  Order o;
  std::size_t i = 0, j = 0, q = 0;
  const auto first_in = [](const std::vector<runtime::Span>& v, std::size_t& at, std::int64_t a, std::int64_t b) {
    while (at < v.size() && v[at].begin_ns < a) ++at;
    return at < v.size() && v[at].begin_ns < b ? &v[at] : nullptr;
  };
  for (std::size_t k = 0; k + 1 < r.wakes.size(); ++k) {
    // tick_wake spans run from the deadline to the wake: a tick's work lies between two wakes
    const std::int64_t a = r.wakes[k].begin_ns + r.wakes[k].duration_ns;
    const std::int64_t b = r.wakes[k + 1].begin_ns + r.wakes[k + 1].duration_ns;
    const runtime::Span* read = first_in(r.reads, i, a, b);
    const runtime::Span* step = first_in(r.steps, j, a, b);
    const runtime::Span* submit = first_in(r.submits, q, a, b);
    if (read == nullptr || step == nullptr) continue;
    if (read->begin_ns < step->begin_ns) {
      ++o.read_first;
    } else {
      ++o.step_first;
    }
    if (submit != nullptr && submit->begin_ns > step->begin_ns)
      o.deadline_to_submit_us.push_back(static_cast<double>(submit->begin_ns - r.wakes[k].begin_ns) / 1e3);
  }
  return o;
}

// The rig's world: the disk spins at 90°/s, the body starts at 0 (the daemon's simulated camera
// gets `scene`: it only feeds the estimator, which the encoder-driven controller does not use).
// Its own scene is a still disk, so that its camera model (150 k events/s on a spinning disk)
// does not compete with the emulation for this machine's two cores.
constexpr const char* kRigScene = "[scene]\nprofile = \"spin\"\nrate_dps = 90\n";
constexpr const char* kDaemonScene = "[scene]\nprofile = \"static\"\n";

std::string config_text(const std::string& uart, double duration_s, const std::string& extra_encoder = "",
                        const std::string& scene = kRigScene) {
  return "[daemon]\nduration_s = " + std::to_string(duration_s) +
         "\nstatus_period_s = 1\narm_delay_s = 0.2\ntrigger = \"tick\"\n"
         "[rt]\nenabled = false\n[trace]\ncapacity = 1048576\n"
         "[camera]\nkind = \"sim\"\n" +
         scene +
         "[control]\nfeedback = \"encoder\"\n[motors]\nsink = \"uart\"\n"
         "[uart]\ndevice = \"" +
         uart +
         "\"\n[encoder]\nkind = \"amt22\"\nbody_device = \"/dev/spidev0.0\"\ndisk_device = \"/dev/spidev0.1\"\n"
         "speed_hz = 1000000\nmax_missed_reads = 5\n" +
         extra_encoder;
}

class Amt22Daemon : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!umockdev_preloaded()) GTEST_SKIP() << "needs libumockdev-preload: run under umockdev-wrapper (CTest does)";
    if (Amt22SpidevPair::real_device_exists()) GTEST_SKIP() << "this machine has a real /dev/spidev0.x";
    if (pty_.master < 0) GTEST_SKIP() << "openpty() not available";
    dir_ = fs::temp_directory_path() / ("horizon_amt22_daemon_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    // The daemon reaches the pty through a path outside /dev: umockdev 0.17's preload routes
    // every /dev node a program opens to the testbed, whose default handler refuses the
    // node's ioctls (termios on a pty); paths elsewhere are left alone (docs/umockdev.md).
    uart_ = dir_ / "fc-uart";
    fs::create_symlink(pty_.slave_name, uart_);
  }
  void TearDown() override {
    pair_.reset();
    tb_.reset();
    if (!dir_.empty()) fs::remove_all(dir_);
  }

  // The rig for a config: plant + disk from the same text the daemon reads, encoders on it.
  void make_rig(const std::string& text) {
    const runtime::DaemonConfig c = runtime::parse_config(text, "test");
    rig_ = std::make_unique<EncoderRig>(c);
    tb_ = std::make_unique<UmockdevTestbed>();
    Amt22Emulation e;
    e.power_on_ns = monotonic_ns() - 1'000'000'000;
    pair_ = std::make_unique<Amt22SpidevPair>(
        *tb_,
        std::array<std::function<double(std::int64_t)>, 2>{[this](std::int64_t t) { return rig_->body_rad(t); },
                                                           [this](std::int64_t t) { return rig_->disk_rad(t); }},
        e);
  }

  // Runs the daemon on `text` until it stops. A thread plays the flight controller: it blocks
  // on the pty and hands each frame to the rig the moment it arrives. `script` is called every
  // millisecond with the frames so far; when it returns false the daemon gets SIGINT.
  using Script = std::function<bool(std::int64_t now_ns, const std::vector<Frame>& frames)>;
  DaemonRun run(const std::string& text, double timeout_s, Script script = {}) {
    DaemonRun r;
    const fs::path cfg = dir_ / "run.toml", trace = dir_ / "trace.json", json = dir_ / "summary.json";
    std::ofstream(cfg) << text;
    r.spawn_ns = monotonic_ns();
    const pid_t pid =
        spawn({HORIZON_EXE, "run", "--config", cfg.string(), "--trace", trace.string(), "--json", json.string()},
              dir_ / "out.txt", dir_ / "err.txt");
    if (pid <= 0) {
      ADD_FAILURE() << "cannot start " << HORIZON_EXE;
      return r;
    }
    std::mutex mu;
    MotorFrameReader fc(pty_.master, mu, [&](const protocol::MotorFrame& f, std::int64_t now) {
      protocol::MotorCommand cmd;
      cmd.armed = f.arm && !f.command;
      cmd.duty[0] = protocol::dshot_duty_from_value(f.value[0]);
      cmd.duty[1] = protocol::dshot_duty_from_value(f.value[1]);
      if (rig_) rig_->command(cmd, now);
      r.frames.push_back({now, cmd.armed});
    });
    bool scripted = static_cast<bool>(script);
    const std::int64_t deadline = r.spawn_ns + static_cast<std::int64_t>(timeout_s * 1e9);
    while (true) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      const std::int64_t now = monotonic_ns();
      if (scripted) {
        std::lock_guard<std::mutex> lock(mu);
        if (!script(now, r.frames)) {
          scripted = false;
          ::kill(pid, SIGINT);
        }
      }
      if (::waitpid(pid, &r.status, WNOHANG) == pid) break;
      if (now > deadline) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &r.status, 0);
        ADD_FAILURE() << "daemon did not stop within " << timeout_s << " s";
        break;
      }
    }
    fc.stop();
    r.err = slurp(dir_ / "err.txt");
    r.out = slurp(dir_ / "out.txt");
    if (fs::exists(json)) r.summary = nlohmann::json::parse(slurp(json));
    if (fs::exists(trace)) {
      for (const runtime::Span& s : runtime::read_chrome_trace(trace))
        if (s.kind == 0 && s.id == static_cast<std::uint8_t>(runtime::Stage::kEncoderRead))
          r.reads.push_back(s);
        else if (s.kind == 0 && s.id == static_cast<std::uint8_t>(runtime::Stage::kTickWake))
          r.wakes.push_back(s);
        else if (s.kind == 0 && s.id == static_cast<std::uint8_t>(runtime::Stage::kUartSubmit))
          r.submits.push_back(s);
        else if (s.kind == 0 && s.id == static_cast<std::uint8_t>(runtime::Stage::kPdAlloc))
          r.steps.push_back(s);
    }
    return r;
  }

  Pty pty_;
  fs::path dir_, uart_;
  std::unique_ptr<EncoderRig> rig_;
  std::unique_ptr<UmockdevTestbed> tb_;
  std::unique_ptr<Amt22SpidevPair> pair_;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

// For each encoder_read span, the body and disk messages the emulator served inside it.
struct Matched {
  const runtime::Span* span;
  const Amt22Message* body;
  const Amt22Message* disk;
};
std::vector<Matched> match(const std::vector<runtime::Span>& spans, const std::vector<Amt22Message>& body,
                           const std::vector<Amt22Message>& disk) {
  std::vector<Matched> out;
  std::size_t i = 0, j = 0;
  for (const runtime::Span& s : spans) {
    const std::int64_t end = s.begin_ns + s.duration_ns;
    while (i < body.size() && body[i].t_ns < s.begin_ns) ++i;
    while (j < disk.size() && disk[j].t_ns < s.begin_ns) ++j;
    const Amt22Message* b = i < body.size() && body[i].t_ns <= end ? &body[i] : nullptr;
    const Amt22Message* d = j < disk.size() && disk[j].t_ns <= end ? &disk[j] : nullptr;
    out.push_back({&s, b, d});
  }
  return out;
}

TEST_F(Amt22Daemon, flies_the_encoder_driven_controller_for_10_s_at_1_khz_with_exact_angles) {
  make_rig(config_text(uart_.string(), 10.0));
  const DaemonRun r = run(config_text(uart_.string(), 10.0, "", kDaemonScene), 40.0);
  ASSERT_TRUE(WIFEXITED(r.status)) << r.err;
  ASSERT_EQ(WEXITSTATUS(r.status), 0) << r.err;
  const auto body = pair_->chip(0).log(), disk = pair_->chip(1).log();
  // One read per tick run: seen 856 (a slow phase of this VM, the whole suite at half its speed)
  // to about 9,950; what depends on the pace is judged below only where the loop kept up.
  ASSERT_GT(body.size(), 100U) << r.err;

  // Timing: every message horizon sent kept every rule of the part.
  std::size_t violating = 0;
  for (const auto* log : {&body, &disk})
    for (const Amt22Message& m : *log)
      if (m.violations != 0) ++violating;
  EXPECT_EQ(violating, 0U);
  for (int cs = 0; cs < 2; ++cs) {
    const SpiSettings s = pair_->node(cs).settings();
    EXPECT_EQ(s.mode, 0U);
    EXPECT_EQ(s.bits_per_word, 8);
    EXPECT_EQ(s.max_speed_hz, 1'000'000U);
  }

  // Rate: one read of each encoder on every tick, the ticks on the 1 kHz grid. Ticks the
  // daemon could not run in time are counted as missed: ticks + missed = 10 s × 1 kHz. How many
  // are missed depends on this machine: an emulated read costs two umockdev round trips per
  // chip select (~0.1–1 ms, by load), the real bus ~25 µs (docs/encoders.md).
  const auto& sum = r.summary;
  ASSERT_TRUE(sum.contains("encoder")) << r.out;
  const std::uint64_t ticks = sum["ticks"].get<std::uint64_t>();
  const std::uint64_t missed = sum["missed_ticks"].get<std::uint64_t>();
  EXPECT_EQ(sum["encoder"]["reads"].get<std::uint64_t>(), ticks);
  EXPECT_EQ(body.size(), ticks);
  EXPECT_EQ(disk.size(), ticks);
  EXPECT_EQ(sum["encoder"]["invalid_reads"].get<std::uint64_t>(), 0U);
  EXPECT_NEAR(static_cast<double>(ticks + missed), 10'000.0, 100.0);
  std::vector<double> gaps;
  std::size_t on_grid = 0;
  for (std::size_t k = 1; k < body.size(); ++k) {
    const double g = static_cast<double>(body[k].t_ns - body[k - 1].t_ns) / 1e6;
    gaps.push_back(g);
    if (std::abs(g - std::round(g)) < 0.25) ++on_grid;
  }
  const double span_s = static_cast<double>(body.back().t_ns - body.front().t_ns) * 1e-9;
  const double rate = static_cast<double>(body.size() - 1) / span_s;
  std::printf(
      "reads: %zu per chip select in %.3f s = %.1f per s; interval p50 %.3f ms, p90 %.3f ms; missed ticks %llu\n",
      body.size(), span_s, rate, percentile(gaps, 0.5), percentile(gaps, 0.9), static_cast<unsigned long long>(missed));
  // The 1 kHz grid itself only where the machine kept up: an emulated read costs two umockdev
  // round trips per chip select, 0.1 ms on a quiet machine and 2 ms or more on a slow one (a
  // machine of this kind that had run for two hours: 314-491 reads per s, 5,100-6,900 missed
  // ticks, with the code that had passed on it earlier). The read's cost on the robot is a
  // benchmark's question (docs/encoders.md), not this test's.
  const bool kept_up = missed * 10 < ticks + missed;
  if (kept_up) {
    EXPECT_NEAR(percentile(gaps, 0.5), 1.0, 0.1);
    EXPECT_GT(on_grid, gaps.size() * 3 / 4);  // a whole number of periods apart (jitter < 0.25 ms)
    EXPECT_GT(body.size(), 4'000U);
  } else {
    std::printf("the 1 kHz grid is not checked: this machine missed %llu of %llu ticks\n",
                static_cast<unsigned long long>(missed), static_cast<unsigned long long>(ticks + missed));
  }

  // Angles: each reading the daemon used (trace payload: body − disk) is the truth at the
  // moment each part was read, within one count each; and each part sent the true word.
  for (const auto* log : {&body, &disk})
    for (const Amt22Message& m : *log) ASSERT_EQ(m.sent, m.truth);
  ASSERT_GT(r.reads.size(), 100U);  // as many as the ticks run (above)
  const auto matched = match(r.reads, body, disk);
  std::size_t compared = 0;
  double worst = 0.0;
  for (const Matched& m : matched) {
    if (m.body == nullptr || m.disk == nullptr) continue;
    ASSERT_NE(m.span->payload, runtime::kEncoderInvalidPayload);
    const double used = static_cast<double>(m.span->payload) * 1e-9;
    const double truth = m.body->angle_rad - m.disk->angle_rad;
    const double e = std::abs(wrap_pi(used - truth));
    worst = std::max(worst, e);
    ASSERT_LT(e, 1.0 * kCount) << "read at " << m.span->begin_ns;
    ++compared;
  }
  EXPECT_GT(compared, r.reads.size() * 9 / 10);
  std::printf("angles: %zu readings compared with the truth, worst |body − disk − truth| = %.3f counts\n", compared,
              worst / kCount);

  // The loop: armed after the arm delay and never disarmed again; tracking like the simulated encoder.
  std::size_t first_armed = r.frames.size();
  for (std::size_t k = 0; k < r.frames.size(); ++k)
    if (r.frames[k].arm) {
      first_armed = k;
      break;
    }
  ASSERT_LT(first_armed, r.frames.size()) << r.err << r.out;
  std::size_t disarmed_after = 0;
  for (std::size_t k = first_armed; k + 3 < r.frames.size(); ++k)  // the stop sequence ends disarmed
    if (!r.frames[k].arm) ++disarmed_after;
  EXPECT_EQ(disarmed_after, 0U);
  const std::int64_t t_start = body.front().t_ns;
  double sq = 0.0, sum_err = 0.0;
  std::size_t n = 0;
  for (const Amt22Message& b : body) {
    if (b.t_ns < t_start + 1'000 * kMs) continue;
    // relative roll truth at the body read (the disk read follows within microseconds)
    const auto it = std::lower_bound(disk.begin(), disk.end(), b.t_ns,
                                     [](const Amt22Message& m, std::int64_t t) { return m.t_ns < t; });
    if (it == disk.end()) break;
    const double rel_deg = wrap_pi(b.angle_rad - it->angle_rad) * units::kDegPerRad;
    sq += rel_deg * rel_deg;
    sum_err += rel_deg;
    ++n;
  }
  ASSERT_GT(n, 50U);  // the reads after the first second
  const double track_emulated = std::sqrt(sq / static_cast<double>(n));

  // Whatever this machine's speed: the encoder-driven controller reads before it commands, in
  // (nearly) every tick handler (this tick's reading, not the last one's).
  const Order order = tick_order(r);
  EXPECT_GT(order.read_first, (r.wakes.size() - 1) * 9 / 10);
  EXPECT_EQ(order.step_first, 0U);

  // Reference: the same loop on the daemon's own simulated encoder and plant.
  const std::string ref_text = config_text("/dev/null", 5.0);
  std::string ref = ref_text;
  ref.replace(ref.find("sink = \"uart\""), 13, "sink = \"sim\" ");
  ref.replace(ref.find("kind = \"amt22\""), 14, "kind = \"sim\"  ");
  const DaemonRun r2 = run(ref, 30.0);
  ASSERT_TRUE(WIFEXITED(r2.status)) << r2.err;
  ASSERT_EQ(WEXITSTATUS(r2.status), 0) << r2.err;
  const double track_sim = r2.summary["track_rmse_deg"].get<double>();
  const double mean_emulated = sum_err / static_cast<double>(n);
  std::printf(
      "tracking (relative roll vs 0°, after 1 s): emulated AMT22s RMS %.3f° (mean %+.3f°), simulated encoder RMS "
      "%.3f°\n",
      track_emulated, mean_emulated, track_sim);
  // Same loop, same law: it holds the body on the disk spinning at 90°/s without bias. The
  // emulated loop runs with missed ticks (the emulation's cost) and a flight controller that is
  // a thread of this busy test process, hence the margin.
  // Only where the machine kept up: a loop that misses most of its ticks is a slower loop.
  EXPECT_GT(track_sim, 0.0);
  if (kept_up) {
    EXPECT_LT(track_emulated, 3.0 * track_sim + 0.5);
    EXPECT_LT(std::abs(mean_emulated), 0.5);
  }

  // Cost on the tick path under the emulation (both reads), for docs/daemon.md.
  std::vector<double> us;
  for (const runtime::Span& s : r.reads) us.push_back(static_cast<double>(s.duration_ns) / 1e3);
  std::printf("encoder_read under umockdev (2 reads): p50 %.1f us, p99 %.1f us over %zu ticks\n", percentile(us, 0.5),
              percentile(us, 0.99), us.size());
}

// With vision feedback the encoders are ground truth only: they are read after the command left.
TEST_F(Amt22Daemon, with_vision_feedback_the_reads_come_after_the_command) {
  std::string text = config_text(uart_.string(), 3.0, "", kDaemonScene);
  text.replace(text.find("feedback = \"encoder\""), 20, "feedback = \"vision\" ");
  make_rig(config_text(uart_.string(), 3.0));
  const DaemonRun r = run(text, 30.0);
  ASSERT_TRUE(WIFEXITED(r.status)) << r.err;
  ASSERT_EQ(WEXITSTATUS(r.status), 0) << r.err;
  const Order order = tick_order(r);
  EXPECT_GT(order.step_first, 100U);
  EXPECT_GT(order.step_first, (r.wakes.size() - 1) * 9 / 10);  // in (nearly) every tick handler, whatever the speed
  EXPECT_EQ(order.read_first, 0U);
  std::vector<double> us;
  for (const runtime::Span& sp : r.reads) us.push_back(static_cast<double>(sp.duration_ns) / 1e3);
  std::printf(
      "vision feedback, tick trigger: tick deadline -> uart_submit p50 %.1f us, p99 %.1f us; encoder_read (after "
      "it) p50 %.1f us over %zu ticks\n",
      percentile(order.deadline_to_submit_us, 0.5), percentile(order.deadline_to_submit_us, 0.99), percentile(us, 0.5),
      order.deadline_to_submit_us.size());
  EXPECT_EQ(r.summary["encoder"]["invalid_reads"].get<std::uint64_t>(), 0U);
}

TEST_F(Amt22Daemon, every_fault_is_counted_logged_never_used_and_disarms_until_reads_are_good) {
  const std::string extra = "stuck_reads = 50\nreopen_s = 0.05\n";
  make_rig(config_text(uart_.string(), 120.0, extra));
  const std::string text = config_text(uart_.string(), 120.0, extra, kDaemonScene);
  // Each fault in turn, paced by the reads (this machine's tick rate varies with its load):
  // wait for 200 armed frames in a row, switch the fault on for detect_reads + 150 reads of
  // that chip select, switch it off, wait for armed frames again.
  struct Window {
    const char* what;
    int cs;
    std::function<void()> on, off;
    std::size_t detect_reads;  // reads after the onset by which the reading must count as lost
    std::int64_t on_ns = 0, off_ns = 0;
    std::size_t on_read = 0, on_tick = 0;
  };
  std::vector<Window> w = {
      {"bad check bits (body)", 0, [&] { pair_->chip(0).set_fault(Amt22Fault::kBadCheckBits); },
       [&] { pair_->chip(0).set_fault(Amt22Fault::kNone); }, 6},
      {"frozen word (body)", 0, [&] { pair_->chip(0).set_fault(Amt22Fault::kStuck); },
       [&] { pair_->chip(0).set_fault(Amt22Fault::kNone); }, 50 + 6},
      {"all ones (disk)", 1, [&] { pair_->chip(1).set_fault(Amt22Fault::kAllOnes); },
       [&] { pair_->chip(1).set_fault(Amt22Fault::kNone); }, 6},
      {"all zeros (body)", 0, [&] { pair_->chip(0).set_fault(Amt22Fault::kAllZeros); },
       [&] { pair_->chip(0).set_fault(Amt22Fault::kNone); }, 6},
      {"EIO (disk)", 1, [&] { pair_->node(1).fail_messages(EIO, -1); }, [&] { pair_->node(1).fail_messages(0, 0); }, 6},
      {"node vanished (body)", 0, [&] { pair_->vanish(0); }, [&] { pair_->reappear(0); }, 6},
  };
  std::size_t k = 0;
  int phase = 0;  // 0 wait armed, 1 fault on
  const Script script = [&](std::int64_t now, const std::vector<Frame>& frames) {
    if (phase == 0) {
      std::size_t armed_in_row = 0;
      for (auto it = frames.rbegin(); it != frames.rend() && it->arm && armed_in_row < 200; ++it) ++armed_in_row;
      if (armed_in_row < 200) return true;
      if (k == w.size()) return false;  // armed again after the last one: done
      Window& x = w[k];
      x.on_read = pair_->chip(x.cs).log_size();
      x.on_tick = pair_->chip(1 - x.cs).log_size();  // the other part is read on every tick
      x.on_ns = now;
      x.on();
      phase = 1;
      return true;
    }
    Window& x = w[k];
    if (pair_->chip(1 - x.cs).log_size() >= x.on_tick + x.detect_reads + 150) {
      x.off_ns = monotonic_ns();
      x.off();
      phase = 0;
      ++k;
    }
    return true;
  };
  const DaemonRun r = run(text, 110.0, script);
  ASSERT_TRUE(WIFEXITED(r.status)) << r.err;
  ASSERT_EQ(WEXITSTATUS(r.status), 0) << r.err;
  ASSERT_EQ(k, w.size()) << "the fault sequence did not finish\n" << r.err;
  const auto body = pair_->chip(0).log(), disk = pair_->chip(1).log();
  const auto& enc = r.summary["encoder"];
  std::printf("encoder counters: %s\n", enc.dump().c_str());

  // Counted: each kind as often as the part sent it (EIO: at least as often as the node failed).
  const auto count = [](const std::vector<Amt22Message>& log, Amt22Fault f) {
    return static_cast<std::uint64_t>(
        std::count_if(log.begin(), log.end(), [f](const Amt22Message& m) { return m.fault == f && !m.busy; }));
  };
  EXPECT_EQ(enc["bad_check_bits"].get<std::uint64_t>(), count(body, Amt22Fault::kBadCheckBits));
  EXPECT_EQ(enc["all_ones"].get<std::uint64_t>(), count(disk, Amt22Fault::kAllOnes));
  EXPECT_EQ(enc["all_zeros"].get<std::uint64_t>(), count(body, Amt22Fault::kAllZeros));
  const std::uint64_t frozen = count(body, Amt22Fault::kStuck);
  EXPECT_GT(enc["stuck"].get<std::uint64_t>(), 0U);
  EXPECT_LE(enc["stuck"].get<std::uint64_t>(), frozen);
  EXPECT_GE(enc["stuck"].get<std::uint64_t>() + 50, frozen);
  EXPECT_GT(pair_->node(1).stats().failed, 0U);
  EXPECT_GE(enc["failures"].get<std::uint64_t>(), pair_->node(1).stats().failed);
  EXPECT_EQ(enc["implausible"].get<std::uint64_t>(), 0U) << r.err;
  for (const auto* log : {&body, &disk})
    for (const Amt22Message& m : *log)
      ASSERT_EQ(m.violations, 0U) << amt22_violation_names(m.violations) << " at " << m.t_ns - r.spawn_ns << " ns";
  EXPECT_GE(enc["lost"].get<std::uint64_t>(), 1U);      // the vanished node (and EIO past 100 in a row)
  EXPECT_GE(enc["reopened"].get<std::uint64_t>(), 1U);  // and back
  EXPECT_EQ(enc["losses"].get<std::uint64_t>(), w.size());
  EXPECT_GT(pair_->node(0).stats().stale, 0U);  // ESHUTDOWN on the file opened before it vanished

  // Logged.
  for (const char* seen :
       {"bad check bits", "frozen word", "all-ones word (MISO floating)", "all-zeros word (MISO held low)",
        "Input/output error", "node closed", "back after", "reading lost", "valid again"})
    EXPECT_NE(r.err.find(seen), std::string::npos) << seen << "\n" << r.err;

  // Never used as truth: every valid reading in the trace is the truth of its moment (the
  // frozen word's first stuck_reads reads are indistinguishable from a still shaft: skipped).
  const auto matched = match(r.reads, body, disk);
  std::size_t checked = 0;
  const auto invalid =
      static_cast<std::size_t>(std::count_if(r.reads.begin(), r.reads.end(), [](const runtime::Span& sp) {
        return sp.payload == runtime::kEncoderInvalidPayload;
      }));
  for (const Matched& m : matched) {
    if (m.body == nullptr || m.disk == nullptr || m.span->payload == runtime::kEncoderInvalidPayload) continue;
    if (m.body->fault == Amt22Fault::kStuck) continue;
    const double used = static_cast<double>(m.span->payload) * 1e-9;
    ASSERT_LT(std::abs(wrap_pi(used - (m.body->angle_rad - m.disk->angle_rad))), kCount)
        << "a bad word was used at " << m.span->begin_ns - r.spawn_ns << " ns";
    ++checked;
  }
  EXPECT_GT(invalid, w.size() * 150);
  EXPECT_GT(checked, 1000U);

  // Frames as segments (for a failure's message).
  std::string segments;
  for (std::size_t a = 0; a < r.frames.size();) {
    std::size_t e = a;
    while (e + 1 < r.frames.size() && r.frames[e + 1].arm == r.frames[a].arm) ++e;
    segments += (r.frames[a].arm ? "armed " : "disarmed ") + std::to_string((r.frames[a].t_ns - r.spawn_ns) / kMs) +
                "–" + std::to_string((r.frames[e].t_ns - r.spawn_ns) / kMs) + " ms (" + std::to_string(e - a + 1) +
                " frames)\n";
    a = e + 1;
  }
  // Documented state per fault: disarmed frames from detect_reads reads after the onset until
  // it ends; not armed again before arm_delay_s (0.2 s) after the reads are good; armed after.
  const auto frames_in = [&](std::int64_t a, std::int64_t b, bool armed) {
    std::size_t n = 0;
    for (const Frame& f : r.frames)
      if (f.t_ns > a && f.t_ns <= b && f.arm == armed) ++n;
    return n;
  };
  for (const Window& x : w) {
    SCOPED_TRACE(std::string(x.what) + "\n" + segments);
    const auto& other = x.cs == 0 ? disk : body;  // one message per tick, whatever the faulted part does
    ASSERT_LT(x.on_tick + x.detect_reads, other.size());
    // + 50 ms: frames are stamped when this loop reads them, late when the machine is busy.
    const std::int64_t lost_by = other[x.on_tick + x.detect_reads].t_ns + 50 * kMs;
    EXPECT_EQ(frames_in(lost_by, x.off_ns, true), 0U) << "armed frames after the loss";
    EXPECT_GT(frames_in(lost_by, x.off_ns, false), 30U) << "no disarmed frames during the loss";
    EXPECT_EQ(frames_in(x.off_ns, x.off_ns + 150 * kMs, true), 0U) << "re-armed before arm_delay_s";
    EXPECT_GT(frames_in(x.off_ns, x.off_ns + 5'000 * kMs, true), 100U) << "not armed again";
  }
}

}  // namespace
}  // namespace horizon::test
