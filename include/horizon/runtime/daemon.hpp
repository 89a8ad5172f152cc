// horizon/runtime/daemon.hpp — `horizon run`: devices + control pipeline on one reactor.
//
// The Daemon builds the devices its config names (camera: sim / davis /
// replay; motors: sim / uart / both / none; encoder: sim / amt22 / none),
// then runs everything on the Reactor's single thread: camera packets feed
// the estimator as they land; the 1 kHz timerfd (tick trigger) or each packet
// (packet trigger, rate-limited) runs estimate + PD and sends the motor
// command. Every stage is traced. SIGINT/SIGTERM: motors to zero first, then
// trace flush and exit; SIGUSR1: trace dump without stopping. A missing or
// unplugged camera disarms the motors and waits for it. Once-per-second
// status line and a final summary on stdout; logs on stderr. Overload: the
// cameras shed stale transfers (DavisStream); the daemon counts them in the
// status line, the summary and the trace (shed_events counter) and warns at
// most once per second while it happens.
#pragma once

#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

#include "horizon/runtime/clock_mapping.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/runtime/control_pipeline.hpp"
#include "horizon/runtime/daemon_observer.hpp"
#include "horizon/runtime/devices.hpp"
#include "horizon/runtime/encoder_guard.hpp"
#include "horizon/runtime/latency_histogram.hpp"
#include "horizon/runtime/lifecycle.hpp"
#include "horizon/runtime/reactor.hpp"
#include "horizon/runtime/tick_timer.hpp"
#include "horizon/runtime/trace.hpp"

namespace horizon::runtime {

class SimulatedWorld;
class UartMotorSink;

/// Why the daemon stopped. The summary's stop_reason is to_string() of it, or the caller's
/// text for kRequested.
enum class StopReason : std::uint8_t {
  kNone,            ///< not stopped (yet)
  kDuration,        ///< daemon.duration_s elapsed ("duration reached")
  kSigint,          ///< "SIGINT"
  kSigterm,         ///< "SIGTERM"
  kReplayFinished,  ///< the replay camera delivered everything ("replay finished")
  kRequested,       ///< request_stop(text) from the program (e.g. a capture write failed)
};
std::string_view to_string(StopReason r) noexcept;

/// When a trace dump is asked for: on SIGUSR1 (written on a helper thread while the loop runs)
/// or at exit (the caller waits for the file).
enum class TraceDump : std::uint8_t { kSigusr1, kExit };
std::string_view to_string(TraceDump d) noexcept;

struct DaemonSummary {
  double wall_s = 0.0;
  std::uint64_t ticks = 0;
  std::uint64_t missed_ticks = 0;
  std::uint64_t packets = 0;
  std::uint64_t events = 0;
  std::uint64_t commands = 0;
  std::uint64_t armed_commands = 0;
  std::uint64_t sink_drops = 0;
  std::uint64_t estimator_drops = 0;
  std::uint64_t decode_violations = 0;
  std::uint64_t device_drops = 0;
  std::uint64_t encoder_failures = 0;  ///< encoder reads not used (EncoderCounters::invalid_reads)
  EncoderCounters encoder;             ///< the encoder's counters by kind
  std::uint64_t encoder_losses = 0;    ///< times more than encoder.max_missed_reads reads in a row were invalid
  std::uint64_t shed_transfers = 0;    ///< camera transfers shed unread (stale: host overloaded)
  std::uint64_t shed_bytes = 0;
  std::uint64_t shed_events = 0;  ///< estimated events in them
  double latency_p50_us = 0.0;    ///< USB arrival → command handed to every motor sink
  double latency_p99_us = 0.0;
  double latency_max_us = 0.0;
  std::uint64_t latency_samples = 0;  ///< packets whose first command was measured (one latency each)
  double locked_fraction = 0.0;
  double est_rmse_deg = 0.0;    ///< estimate vs encoder relative roll (wrapped), after 1 s
  double track_rmse_deg = 0.0;  ///< simulated truth: |α − α_des| RMS after 1 s (sim only, else -1)
  double final_angle_deg = 0.0;
  std::uint64_t side_flips = 0;     ///< the estimator turned its dark side by 180° (refined mode; estimator.md)
  std::uint64_t line_switches = 0;  ///< the estimator's track moved to another line (refined, hold_line)
  StopReason stop = StopReason::kNone;
  std::string stop_reason;  ///< to_string(stop), or the text given to request_stop
  std::string trace_file;
  long rss_kb = 0;
};

class Daemon {
 public:
  /// Builds devices and pipeline; throws ConfigError / std::runtime_error
  /// naming the key or device on bad config.
  Daemon(DaemonConfig config, Reactor& reactor);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// Runs until the duration elapses, a signal arrives or a replay ends.
  /// Returns the process exit code (0 = clean stop).
  int run();
  /// Stops cleanly from inside the loop (motors to zero first). The first request wins.
  void request_stop(StopReason reason);
  /// request_stop(StopReason::kRequested) with the reason the summary states.
  void request_stop(std::string_view why);

  [[nodiscard]] const DaemonSummary& summary() const noexcept { return summary_; }
  [[nodiscard]] std::string summary_text() const;
  [[nodiscard]] std::string summary_json() const;
  [[nodiscard]] TraceRing& trace() noexcept { return trace_; }
  [[nodiscard]] const DaemonConfig& config() const noexcept { return config_; }
  [[nodiscard]] CameraSource& camera() noexcept { return *camera_; }
  /// Writes the trace to config.trace.file (snapshot on the loop, write on a helper thread;
  /// at kExit it waits for the write). False when no file is configured or the write failed.
  bool dump_trace(TraceDump when);

  /// Test hook: called with true/false around every tick handler.
  void set_tick_probe(std::function<void(bool)> probe) { tick_probe_ = std::move(probe); }
  /// Status lines to stdout (default true).
  void set_status_output(bool on) noexcept { status_output_ = on; }
  /// Load shedding of the DAVIS / replay camera (default: on, stale after estimator.window_us).
  /// Off (`horizon run --no-shed`): every transfer is decoded however late it is handed over.
  void set_shedding(const ShedConfig& c);
  /// Observer called on the reactor thread after each packet's and tick's work
  /// (daemon_observer.hpp; the live view). nullptr = none. Set before run().
  void set_observer(DaemonObserver* observer) noexcept { observer_ = observer; }
  /// The estimator the daemon runs (read-only: its geometry and accumulator shape for the view).
  [[nodiscard]] const estimate::HorizonEstimator& estimator() const noexcept { return pipeline_.estimator(); }

 private:
  void build_devices();
  void on_packet(const events::EventPacket& packet);
  void on_camera_state(bool connected, const std::string& message);
  void on_tick(std::int64_t deadline_ns, std::int64_t wake_ns, std::uint64_t expirations);
  void control_and_send(std::int64_t t_us, std::int64_t now_ns);
  void read_encoder(std::int64_t wake_ns) noexcept;
  void notify_tick(std::int64_t wake_ns) noexcept;
  [[nodiscard]] bool armed_now(std::int64_t now_ns) const noexcept;
  void send_safe();
  void on_status();
  void arm_overload_watch();
  void on_overload_watch();
  void arm_signals();
  void arm_watchdog();
  void stop_with(StopReason reason, std::string text);
  void finish_stop();
  void fill_summary();

  DaemonConfig config_;
  Reactor& reactor_;
  TraceRing trace_;
  ControlPipeline pipeline_;
  std::unique_ptr<SimulatedWorld> world_;
  std::unique_ptr<CameraSource> camera_;
  std::unique_ptr<MotorSink> sim_sink_;
  std::unique_ptr<UartMotorSink> uart_sink_;
  std::unique_ptr<EncoderSource> encoder_;
  TickTimer tick_;
  boost::asio::steady_timer status_timer_;
  boost::asio::steady_timer stop_timer_;
  boost::asio::steady_timer duration_timer_;
  boost::asio::steady_timer watchdog_timer_;
  boost::asio::steady_timer overload_timer_;
  boost::asio::signal_set signals_;
  SystemdNotifier notifier_;
  ClockMapping mapping_;
  LatencyHistogram period_latency_;
  LatencyHistogram total_latency_;
  LatencyHistogram tick_path_;  ///< timer wake -> end of the tick handler (observer included)
  std::function<void(bool)> tick_probe_;
  DaemonObserver* observer_ = nullptr;
  std::thread dump_thread_;

  // loop state
  std::int64_t start_ns_ = 0;
  std::int64_t arm_after_ns_ = 0;
  std::int64_t last_cmd_ns_ = 0;
  std::int64_t min_cmd_interval_ns_ = 0;
  std::uint64_t newest_packet_ = 0;
  std::int64_t newest_arrival_ns_ = 0;
  std::int64_t newest_t_us_ = 0;
  std::uint64_t commanded_packet_ = 0;
  bool commanded_since_tick_ = false;
  bool have_events_ = false;
  bool stopping_ = false;
  bool camera_connected_ = false;
  bool status_output_ = true;
  bool shedding_ = true;
  int exit_code_ = 0;
  ControlOutput last_;
  EncoderReading last_encoder_;  // what the guard hands out: valid, held, or lost (invalid)
  EncoderGuard encoder_guard_{config_.encoder.max_missed_reads, config_.control.feedback == "encoder"};
  std::uint64_t period_events_ = 0;
  std::int64_t period_start_ns_ = 0;
  std::chrono::microseconds watchdog_period_{0};
  std::uint64_t watchdog_last_ticks_ = 0;
  CameraCounters overload_last_;  // camera counters at the last overload check (1 s)
  // accumulators
  std::uint64_t ticks_ = 0, commands_ = 0, armed_commands_ = 0, locked_ticks_ = 0;
  double est_sq_ = 0.0, track_sq_ = 0.0;
  std::uint64_t est_n_ = 0, track_n_ = 0;
  DaemonSummary summary_;
};

}  // namespace horizon::runtime
