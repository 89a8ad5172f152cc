// src/cli/record.cpp — `horizon record --out FILE [--config F] [--duration-s S]`.
//
// Runs the daemon with its configured camera (DAVIS over libusb, or the simulated
// camera, which produces the same wire bytes) and writes every raw bulk transfer,
// with its host arrival time, into a horizon capture (docs/capture-format.md). The
// header names camera, serial, sensor size, device configuration (biases, early
// packet, transfers) and the host clocks. The file is created when the first
// transfer lands (so a DAVIS header carries the serial it was recorded from), or at
// the end if none ever did; chunks are flushed every second so a crash loses at most
// that much; SIGINT/SIGTERM stop cleanly and write the index.
#include <fmt/format.h>
#include <unistd.h>

#include <boost/asio/steady_timer.hpp>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>
#include <optional>

#include "command.hpp"
#include "flag_values.hpp"
#include "guarded.hpp"
#include "horizon/io/capture.hpp"
#include "horizon/runtime/clock.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/runtime/daemon.hpp"
#include "horizon/runtime/devices.hpp"
#include "horizon/runtime/reactor.hpp"

namespace horizon::cli {
namespace {

struct RecordOptions {
  std::string out;
  std::string config;
  std::optional<double> duration_s;
  bool zstd = false;
  bool no_rt = false;
  bool quiet = false;
  bool force = false;
};

std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string host_name() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof(buf) - 1) != 0) return {};
  return buf;
}

io::CaptureHeader make_header(const runtime::DaemonConfig& cfg, runtime::CameraSource& camera) {
  using namespace runtime;
  io::CaptureHeader h;
  h.monotonic_start_ns = monotonic_ns();
  h.realtime_start_ns = realtime_ns();
  h.host = host_name();
  h.config.emplace_back("recorder", "horizon record");
  h.config.emplace_back("camera.kind", std::string(to_string(cfg.camera)));
  if (std::optional<CameraDescription> d = camera.device_description()) {
    h.camera_model = d->model;
    h.serial = d->serial;
    h.width = d->width;
    h.height = d->height;
    for (auto& kv : d->config) h.config.push_back(std::move(kv));
  } else {
    h.camera_model = "DAVIS240C (simulated)";
    h.width = 240;
    h.height = 180;
    const SimCameraSection& s = cfg.sim_camera;
    h.config.emplace_back("sim.seed", std::to_string(s.seed));
    h.config.emplace_back("sim.contrast", fmt::format("{}", s.contrast));
    h.config.emplace_back("sim.noise_rate_hz", fmt::format("{}", s.noise_rate_hz));
    h.config.emplace_back("early_packet_slices", std::to_string(s.early_packet_slices));
    h.config.emplace_back("transfer_bytes", std::to_string(s.transfer_bytes));
    h.config.emplace_back("scene.profile", cfg.scene.profile);
    h.config.emplace_back("scene.rate_dps", fmt::format("{}", cfg.scene.rate_dps));
  }
  return h;
}

runtime::DaemonConfig record_config(const RecordOptions& o) {
  using namespace horizon::runtime;
  DaemonConfig cfg = o.config.empty() ? parse_config("", "") : load_config(o.config);
  if (o.duration_s) cfg.daemon.duration_s = *o.duration_s;
  if (o.no_rt) cfg.rt.enabled = false;
  validate_config(cfg);
  return cfg;
}

/// The capture being written. Its calls run in the camera's completion handler
/// and the flush timer, where nothing may throw: a write failure is kept in
/// `error` and stops the daemon.
class Recorder {
 public:
  Recorder(const RecordOptions& o, const runtime::DaemonConfig& cfg, runtime::Daemon& daemon)
      : o_(o), cfg_(cfg), daemon_(daemon) {}

  /// Buffered copy; a 1 MiB chunk write now and then.
  void on_transfer(events::HostTimeNs arrival_ns, std::span<const std::byte> b) noexcept {
    if (!error_.empty()) return;
    try {
      open();
      writer_->write_transfer(arrival_ns, b);
      bytes_ += b.size();
    } catch (const std::exception& e) {
      fail(e.what());
    }
  }
  void flush() noexcept {
    if (!writer_ || !error_.empty()) return;
    try {
      writer_->flush();
    } catch (const std::exception& e) {
      fail(e.what());
    }
  }
  /// Writes the index (creating the file if no transfer ever came); throws RuntimeFailure on any write failure.
  void close() {
    try {
      open();
      writer_->close();
    } catch (const std::exception& e) {
      if (error_.empty()) error_ = e.what();
    }
    if (!error_.empty()) throw RuntimeFailure(error_);
  }
  [[nodiscard]] std::uint64_t transfers() const { return writer_ ? writer_->transfers() : 0; }
  [[nodiscard]] std::uint64_t bytes() const { return bytes_; }

 private:
  void open() {
    if (!writer_)
      writer_ = std::make_unique<io::CaptureWriter>(o_.out, make_header(cfg_, daemon_.camera()),
                                                    io::CaptureWriterOptions{o_.zstd, 3, std::size_t{1} << 20});
  }
  void fail(const char* what) {
    error_ = what;
    daemon_.request_stop("capture write failed");
  }
  const RecordOptions& o_;
  const runtime::DaemonConfig& cfg_;
  runtime::Daemon& daemon_;
  std::unique_ptr<io::CaptureWriter> writer_;
  std::string error_;
  std::uint64_t bytes_ = 0;
};

int run_record(const RecordOptions& o) {
  using namespace horizon::runtime;
  const DaemonConfig cfg = record_config(o);
  if (cfg.camera == CameraKind::kReplay) add_command_input(cfg.replay.file);  // re-recording a recording
  // Fail before starting, not at the first transfer. The capture is written in place
  // (append-only, readable after SIGKILL: capture-format.md), so it is checked here
  // as io::OutputFile would: never an input, a directory, a FIFO or a device, and an
  // existing capture only with --force.
  try {
    io::check_output_target(o.out, command_inputs(), o.force);
  } catch (const UsageError& e) {
    throw UsageError(std::string("--out ") + e.what());
  }
  {
    std::ofstream probe(o.out, std::ios::binary | std::ios::trunc);
    if (!probe) throw UsageError("--out '" + o.out + "': cannot create the file");
  }
  Reactor reactor;
  Daemon daemon(cfg, reactor);
  daemon.set_status_output(!o.quiet);
  Recorder recorder(o, cfg, daemon);
  daemon.camera().set_raw_tap([&recorder](events::HostTimeNs arrival_ns, std::span<const std::byte> b) {
    recorder.on_transfer(arrival_ns, b);
  });
  boost::asio::steady_timer flush_timer(reactor.io());
  std::function<void()> arm_flush = [&] {
    flush_timer.expires_after(std::chrono::seconds(1));
    flush_timer.async_wait([&](const boost::system::error_code& ec) {
      if (ec) return;
      recorder.flush();
      arm_flush();
    });
  };
  arm_flush();
  const int rc = daemon.run();
  flush_timer.cancel();
  daemon.camera().set_raw_tap({});  // the recorder goes away before the daemon
  std::fputs(daemon.summary_text().c_str(), stdout);
  recorder.close();
  std::printf("horizon record: %llu transfers, %llu bytes -> %s\n",
              static_cast<unsigned long long>(recorder.transfers()), static_cast<unsigned long long>(recorder.bytes()),
              o.out.c_str());
  return rc == 0 ? 0 : static_cast<int>(ErrorKind::kRuntime);
}

void setup_record(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<RecordOptions>();
  CLI::App* cmd = app.add_subcommand(
      "record", "Run the daemon with its camera and write every raw USB transfer to a horizon capture (.hcap)");
  cmd->add_option("-o,--out", opts->out, "Capture file to write")->required();
  cmd->add_option("-c,--config", opts->config, "TOML config (default: none, the simulated closed loop)")
      ->each(input_path);
  cmd->add_option("--duration-s", opts->duration_s,
                  "Stop after this many seconds (default: daemon.duration_s, 0 = until SIGINT/SIGTERM)")
      ->check(number(kDaemonDuration));
  cmd->add_flag("--zstd", opts->zstd, "Compress chunks with zstd (costs CPU on the loop)");
  cmd->add_flag("--no-rt", opts->no_rt, "Skip SCHED_FIFO / affinity / mlockall");
  cmd->add_flag("-q,--quiet", opts->quiet, "No once-per-second status line");
  cmd->add_flag("--force", opts->force, "Replace an existing capture file");
  on_run(cmd, exit_code, [opts] { return run_record(*opts); });
}

}  // namespace

HORIZON_REGISTER_COMMAND(setup_record);

}  // namespace horizon::cli
