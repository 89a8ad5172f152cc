// src/runtime/daemon.cpp — wiring, triggers, status, stop sequence.
#include "horizon/runtime/daemon.hpp"

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <vector>

#include "horizon/runtime/clock.hpp"
#include "horizon/runtime/daemon_devices.hpp"
#include "horizon/runtime/simulated_world.hpp"
#include "horizon/runtime/trace_export.hpp"
#include "horizon/runtime/uart_motor_sink.hpp"
#include "horizon/units.hpp"

namespace horizon::runtime {
namespace {
std::shared_ptr<spdlog::logger> logger() {
  auto l = spdlog::get("daemon");
  if (!l) l = spdlog::stderr_color_mt("daemon");
  return l;
}

}  // namespace

std::string_view to_string(StopReason r) noexcept {
  switch (r) {
    case StopReason::kNone: return "";
    case StopReason::kDuration: return "duration reached";
    case StopReason::kSigint: return "SIGINT";
    case StopReason::kSigterm: return "SIGTERM";
    case StopReason::kReplayFinished: return "replay finished";
    case StopReason::kRequested: return "requested";
  }
  return "?";
}

std::string_view to_string(TraceDump d) noexcept { return d == TraceDump::kExit ? "exit" : "SIGUSR1"; }

Daemon::Daemon(DaemonConfig config, Reactor& reactor)
    : config_(std::move(config)),
      reactor_(reactor),
      trace_(config_.trace.capacity),
      pipeline_(config_, trace_),
      tick_(reactor.io(), static_cast<std::int64_t>(std::llround(1e9 / config_.daemon.tick_hz))),
      status_timer_(reactor.io()),
      stop_timer_(reactor.io()),
      duration_timer_(reactor.io()),
      watchdog_timer_(reactor.io()),
      overload_timer_(reactor.io()),
      signals_(reactor.io()) {
  trace_.set_enabled(config_.trace.enabled);
  if (!config_.trace.file.empty()) {  // before any work, not at exit
    std::vector<std::filesystem::path> inputs;
    if (config_.camera == CameraKind::kReplay) inputs.emplace_back(config_.replay.file);
    check_trace_output(config_.trace.file, inputs);
  }
  min_cmd_interval_ns_ = static_cast<std::int64_t>(std::llround(1e9 / config_.daemon.packet_max_rate_hz));
  build_devices();
}

Daemon::~Daemon() {
  if (dump_thread_.joinable()) dump_thread_.join();
}

void Daemon::build_devices() {
  DeviceSet d = make_devices(config_, reactor_.io(), trace_);
  world_ = std::move(d.world);
  camera_ = std::move(d.camera);
  sim_sink_ = std::move(d.sim_sink);
  uart_sink_ = std::move(d.uart_sink);
  encoder_ = std::move(d.encoder);
  if (uart_sink_) {
    uart_sink_->on_link([this](bool up, std::error_code ec) {
      if (up) {
        logger()->info("uart {}: link up ({} baud); sending disarmed frames for {:.0f} ms before arming",
                       config_.uart.device, config_.uart.baud, config_.daemon.arm_delay_s * 1e3);
        arm_after_ns_ =
            std::max(arm_after_ns_, monotonic_ns() + static_cast<std::int64_t>(config_.daemon.arm_delay_s * 1e9));
      } else {
        logger()->warn("uart {}: link down ({}); the flight controller fails safe on its own; reopening with back-off",
                       config_.uart.device, ec ? ec.message() : "closed");
      }
    });
  }
}

void Daemon::set_shedding(const ShedConfig& c) {
  camera_->set_shedding(c);
  shedding_ = c.enabled;
}

bool Daemon::armed_now(std::int64_t now_ns) const noexcept {
  return config_.daemon.arm && !stopping_ && camera_connected_ && now_ns >= arm_after_ns_ &&
         !encoder_guard_.blocks_arming();
}

void Daemon::on_camera_state(bool connected, const std::string& message) {
  const bool was = camera_connected_;
  camera_connected_ = connected;
  if (connected) {
    logger()->info("camera {}: {}", camera_->kind(), message);
    if (!was) {
      // The estimator works on the camera's own pixel array (a DAVIS346 is 346 × 260).
      if (const auto g = camera_->geometry(); g && g->width > 0 && g->height > 0 && pipeline_.set_geometry(*g))
        logger()->info("estimator: sized for the camera's {}x{} pixel array", g->width, g->height);
      pipeline_.reset();
      mapping_.reset();
      have_events_ = false;
      arm_after_ns_ =
          std::max(arm_after_ns_, monotonic_ns() + static_cast<std::int64_t>(config_.daemon.arm_delay_s * 1e9));
    }
  } else {
    logger()->warn("camera {}: {} — motors disarmed until it is back", camera_->kind(), message);
    send_safe();
  }
}

void Daemon::send_safe() {
  protocol::MotorCommand zero;  // disarmed, zero duty
  if (sim_sink_) sim_sink_->send(zero, newest_packet_);
  if (uart_sink_) uart_sink_->send(zero, newest_packet_);
}

void Daemon::on_packet(const events::EventPacket& packet) {
  const std::int64_t arrival = packet.arrival_ns;
  newest_packet_ = packet.id;
  newest_arrival_ns_ = arrival;
  if (!packet.empty()) {
    newest_t_us_ = packet.last_t_us();
    have_events_ = true;
    mapping_.add(newest_t_us_, arrival);
  }
  period_events_ += packet.size();
  pipeline_.on_packet(packet);
  if (config_.daemon.trigger == Trigger::kPacket && !stopping_) {
    const std::int64_t now = monotonic_ns();
    if (now - last_cmd_ns_ >= min_cmd_interval_ns_) control_and_send(newest_t_us_, now);
  }
  if (uart_sink_) uart_sink_->check_completion();
  trace_.record(Stage::kUsbComplete, packet.id, arrival, monotonic_ns(),
                packet.empty() ? events::kUnknownHostTime : packet.last_t_us());
  if (observer_) observer_->on_packet(packet);
  if (camera_->finished() && !stopping_) request_stop(StopReason::kReplayFinished);
}

void Daemon::control_and_send(std::int64_t t_us, std::int64_t now_ns) {
  const bool armed = armed_now(now_ns);
  std::optional<double> enc_rel;
  if (last_encoder_.valid) enc_rel = last_encoder_.body_rad - last_encoder_.disk_rad;
  last_ = pipeline_.step(t_us, newest_packet_, armed, enc_rel);
  // The command leaves the loop: one `command` span over the hand-off to every sink (none too),
  // ending at the instant the run's own latency is measured to, so trace and summary agree.
  const std::int64_t handoff_ns = monotonic_ns();
  if (sim_sink_) sim_sink_->send(last_.command, newest_packet_);
  if (uart_sink_) uart_sink_->send(last_.command, newest_packet_);
  const std::int64_t sent_ns = monotonic_ns();
  trace_.record(Stage::kCommand, newest_packet_, handoff_ns, sent_ns,
                (sim_sink_ ? kCommandToSim : std::int64_t{0}) | (uart_sink_ ? kCommandToUart : std::int64_t{0}));
  last_cmd_ns_ = now_ns;
  commanded_since_tick_ = true;
  ++commands_;
  if (armed) ++armed_commands_;
  if (newest_packet_ != commanded_packet_ && newest_packet_ != 0) {
    commanded_packet_ = newest_packet_;
    const std::int64_t lat = sent_ns - newest_arrival_ns_;
    period_latency_.add(lat);
    total_latency_.add(lat);
    if (observer_) observer_->on_command(lat);
  }
}

void Daemon::read_encoder(std::int64_t wake_ns) noexcept {
  ScopedSpan span(trace_, Stage::kEncoderRead, 0);
  encoder_->set_motors_armed(last_.command.armed);
  const EncoderReading r = encoder_->read();
  span.set_payload(r.valid ? std::llround((r.body_rad - r.disk_rad) * 1e9) : kEncoderInvalidPayload);
  last_encoder_ = encoder_guard_.update(r, wake_ns);  // an invalid read is never used as truth
  if (encoder_guard_.regained() && encoder_guard_.drives_control())
    arm_after_ns_ = std::max(arm_after_ns_, wake_ns + static_cast<std::int64_t>(config_.daemon.arm_delay_s * 1e9));
}

void Daemon::on_tick(std::int64_t deadline_ns, std::int64_t wake_ns, std::uint64_t expirations) {
  if (tick_probe_) tick_probe_(true);
  trace_.record(Stage::kTickWake, newest_packet_, deadline_ns, wake_ns, static_cast<std::int64_t>(expirations));
  ++ticks_;
  // The encoder-driven controller needs this tick's reading before its command; as ground truth
  // only, the reading is taken after the command has left (docs/daemon.md, encoders).
  if (encoder_ && encoder_guard_.drives_control()) read_encoder(wake_ns);
  if (!stopping_) {
    const bool run_control = config_.daemon.trigger == Trigger::kTick || !commanded_since_tick_;
    if (run_control) {
      std::int64_t t_us = newest_t_us_;
      if (mapping_.valid()) t_us = std::max(t_us, mapping_.to_camera_us(wake_ns));
      if (have_events_ || last_encoder_.valid) {
        control_and_send(t_us, wake_ns);
      } else {
        send_safe();  // nothing to estimate from yet: keep the FC fed with disarmed frames
      }
    }
    commanded_since_tick_ = false;
    if (encoder_ && !encoder_guard_.drives_control()) read_encoder(wake_ns);
    // Scoring (no formatting here): estimate vs encoder, truth in simulation.
    const double now_s = static_cast<double>(wake_ns - start_ns_) * 1e-9;
    if (last_.estimate.locked) ++locked_ticks_;
    if (now_s > 1.0) {
      const double period = config_.estimator.mode == estimate::Mode::kPaper ? 180.0 : 360.0;
      if (last_encoder_.valid && last_.estimate.locked) {
        const double e = units::wrap(
            (last_.estimate.angle_rad - (last_encoder_.body_rad - last_encoder_.disk_rad)) * units::kDegPerRad, period);
        est_sq_ += e * e;
        ++est_n_;
      }
      if (world_) {
        const double a =
            units::wrap(world_->truth().relative_rad() * units::kDegPerRad - config_.control.angle_des_deg, 360.0);
        track_sq_ += a * a;
        ++track_n_;
      }
    }
  }
  if (uart_sink_) uart_sink_->check_completion();
  if (observer_) notify_tick(wake_ns);
  if (camera_->finished() && !stopping_) request_stop(StopReason::kReplayFinished);
  if (tick_probe_) tick_probe_(false);
  tick_path_.add(monotonic_ns() - wake_ns);
}

void Daemon::notify_tick(std::int64_t wake_ns) noexcept {
  DaemonTickInfo t;
  t.wake_ns = wake_ns;
  t.start_ns = start_ns_;
  t.output = &last_;
  t.encoder = &last_encoder_;
  t.estimator = &pipeline_.estimator();
  t.trace = &trace_;
  if (world_) {
    t.has_truth = true;
    t.truth_rel_rad = world_->truth().relative_rad();
  }
  DaemonStatus& st = t.status;
  st.armed = last_.command.armed;
  st.camera_connected = camera_connected_;
  st.has_uart = uart_sink_ != nullptr;
  st.uart_up = uart_sink_ && uart_sink_->link_up();
  st.stopping = stopping_;
  st.camera = camera_->counters();
  st.ticks = ticks_;
  st.missed_ticks = tick_.missed();
  st.estimator_drops = pipeline_.estimator().dropped_events();
  st.sink_drops = uart_sink_ ? uart_sink_->counters().dropped : 0;
  st.commands = commands_;
  observer_->on_tick(t);
}

void Daemon::on_status() {
  const std::int64_t now = monotonic_ns();
  const double dt = static_cast<double>(now - period_start_ns_) * 1e-9;
  const double rate = dt > 0 ? static_cast<double>(period_events_) / dt : 0.0;
  std::uint64_t drops = pipeline_.estimator().dropped_events();
  if (uart_sink_) drops += uart_sink_->counters().dropped;
  drops += camera_->counters().device_drops;
  trace_.counter(Counter::kEventRate, now, static_cast<std::int64_t>(rate));
  trace_.counter(Counter::kDrops, now, static_cast<std::int64_t>(drops));
  trace_.counter(Counter::kMissedTicks, now, static_cast<std::int64_t>(tick_.missed()));
  trace_.counter(Counter::kQueueDepth, now, uart_sink_ && uart_sink_->sink().write_in_flight() ? 1 : 0);
  const CameraCounters cc = camera_->counters();
  if (status_output_) {
    std::string err = "n/a";
    if (last_encoder_.valid && last_.estimate.locked) {
      const double period = config_.estimator.mode == estimate::Mode::kPaper ? 180.0 : 360.0;
      err = fmt::format("{:+6.2f}°",
                        units::wrap((last_.estimate.angle_rad - (last_encoder_.body_rad - last_encoder_.disk_rad)) *
                                        units::kDegPerRad,
                                    period));
    }
    fmt::print(
        "[{:7.1f} s] {} {}/{} angle {:+8.2f}° rate {:+8.1f}°/s err vs enc {} events {:7.1f}k/s lat p50 {:6.1f} µs p99 "
        "{:6.1f} µs drops {} missed {}{} {}{}{}\n",
        static_cast<double>(now - start_ns_) * 1e-9, to_string(config_.preset),
        config_.estimator.mode == estimate::Mode::kPaper ? "paper" : "refined", to_string(config_.daemon.trigger),
        last_.estimate.angle_rad * units::kDegPerRad, last_.estimate.rate_rad_s * units::kDegPerRad, err, rate / 1e3,
        period_latency_.quantile_ns(0.5) / 1e3, period_latency_.quantile_ns(0.99) / 1e3, drops, tick_.missed(),
        cc.shed_transfers > 0 ? fmt::format(" SHED {} transfers (~{} events)", cc.shed_transfers, cc.shed_events)
                              : std::string(),
        camera_connected_ ? (last_.command.armed ? "armed" : "disarmed") : "NO CAMERA",
        encoder_guard_.lost() && encoder_ ? " ENCODER LOST" : "",
        uart_sink_ ? (uart_sink_->link_up() ? " uart up" : " UART DOWN") : "");
    std::fflush(stdout);
  }
  period_latency_.clear();
  period_events_ = 0;
  period_start_ns_ = now;
  if (config_.daemon.status_period_s > 0 && !stopping_) {
    status_timer_.expires_after(
        std::chrono::nanoseconds(static_cast<std::int64_t>(config_.daemon.status_period_s * 1e9)));
    status_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) on_status();
    });
  }
}

void Daemon::arm_overload_watch() {
  overload_timer_.expires_after(std::chrono::seconds(1));
  overload_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec && !stopping_) on_overload_watch();
  });
}

void Daemon::on_overload_watch() {
  // At most one warning per second while the camera sheds stale transfers (never silent).
  const CameraCounters cc = camera_->counters();
  const std::int64_t now = monotonic_ns();
  trace_.counter(Counter::kShedEvents, now, static_cast<std::int64_t>(cc.shed_events));
  if (cc.shed_transfers > overload_last_.shed_transfers) {
    const std::uint64_t t = cc.shed_transfers - overload_last_.shed_transfers;
    const std::uint64_t in = t + (cc.packets - overload_last_.packets);
    logger()->warn(
        "overload: shed {} of {} camera transfers in the last second ({:.1f} MB, ~{:.2f} M events) unread: "
        "the host fell more than the estimator's {} ms window behind; {} shed in total, missed ticks {}",
        t, in, static_cast<double>(cc.shed_bytes - overload_last_.shed_bytes) / 1e6,
        static_cast<double>(cc.shed_events - overload_last_.shed_events) / 1e6,
        static_cast<double>(config_.estimator.window_us) / 1e3, cc.shed_transfers, tick_.missed());
  }
  overload_last_ = cc;
  arm_overload_watch();
}

void Daemon::arm_signals() {
  signals_.async_wait([this](const boost::system::error_code& ec, int sig) {
    if (ec) return;
    if (sig == SIGUSR1) {
      dump_trace(TraceDump::kSigusr1);
      arm_signals();
      return;
    }
    request_stop(sig == SIGINT ? StopReason::kSigint : StopReason::kSigterm);
  });
}

void Daemon::request_stop(StopReason reason) { stop_with(reason, std::string(to_string(reason))); }

void Daemon::request_stop(std::string_view why) { stop_with(StopReason::kRequested, std::string(why)); }

void Daemon::stop_with(StopReason reason, std::string text) {
  if (stopping_) return;
  summary_.stop = reason;
  summary_.stop_reason = std::move(text);
  const std::string& what = summary_.stop_reason;
  // Motors to zero first: a disarmed frame now, before anything else is torn down.
  send_safe();
  stopping_ = true;
  logger()->info("stopping ({}): motors commanded to zero", what);
  notifier_.stopping();
  // Give the zero frame time to leave the UART (and the sim FC to apply it).
  stop_timer_.expires_after(std::chrono::milliseconds(uart_sink_ ? 20 : 1));
  stop_timer_.async_wait([this](const boost::system::error_code&) { finish_stop(); });
}

void Daemon::finish_stop() {
  send_safe();
  fill_summary();
  tick_.stop();
  camera_->stop();
  if (uart_sink_) uart_sink_->stop();
  if (sim_sink_) sim_sink_->stop();
  status_timer_.cancel();
  duration_timer_.cancel();
  watchdog_timer_.cancel();
  overload_timer_.cancel();
  signals_.cancel();
  reactor_.stop();
}

int Daemon::run() {
  if (config_.rt.enabled) {
    const RtReport rt = setup_realtime(config_.rt.priority, config_.rt.cpu, config_.rt.mlockall);
    for (const auto& w : rt.warnings) logger()->warn("real-time: {}", w);
    if (rt.fifo) logger()->info("real-time: SCHED_FIFO priority {}", config_.rt.priority);
  }
  signals_.add(SIGINT);
  signals_.add(SIGTERM);
  signals_.add(SIGUSR1);
  arm_signals();

  start_ns_ = monotonic_ns();
  period_start_ns_ = start_ns_;
  arm_after_ns_ = start_ns_ + static_cast<std::int64_t>(config_.daemon.arm_delay_s * 1e9);
  if (world_) world_->start(start_ns_);
  if (sim_sink_) sim_sink_->start();
  if (uart_sink_) uart_sink_->start();
  camera_->start([this](const events::EventPacket& p) { on_packet(p); },
                 [this](bool up, const std::string& msg) { on_camera_state(up, msg); });
  const std::int64_t period = tick_.period_ns();
  tick_.start([this](std::int64_t d, std::int64_t w, std::uint64_t n) { on_tick(d, w, n); },
              (start_ns_ / period + 1) * period);
  if (config_.daemon.status_period_s > 0) {
    status_timer_.expires_after(
        std::chrono::nanoseconds(static_cast<std::int64_t>(config_.daemon.status_period_s * 1e9)));
    status_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) on_status();
    });
  }
  if (config_.daemon.duration_s > 0) {
    duration_timer_.expires_after(std::chrono::nanoseconds(static_cast<std::int64_t>(config_.daemon.duration_s * 1e9)));
    duration_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) request_stop(StopReason::kDuration);
    });
  }
  arm_overload_watch();
  if (notifier_.watchdog_usec() > 0) {
    watchdog_period_ = std::chrono::microseconds(notifier_.watchdog_usec() / 2);
    arm_watchdog();
  }
  notifier_.ready(fmt::format("horizon: camera {}, motors {}, trigger {}, backend {}", camera_->kind(),
                              to_string(config_.motors), to_string(config_.daemon.trigger), Reactor::backend_name()));
  logger()->info("running: {}; camera {}, motors {}, encoder {}, backend {}{}", describe_preset(config_),
                 camera_->kind(), to_string(config_.motors), encoder_ ? encoder_->kind() : "none",
                 Reactor::backend_name(),
                 config_.daemon.duration_s > 0 ? fmt::format(", for {} s", config_.daemon.duration_s) : std::string());
  reactor_.run();
  if (!stopping_) fill_summary();
  if (!config_.trace.file.empty()) {
    if (dump_thread_.joinable()) dump_thread_.join();
    if (!dump_trace(TraceDump::kExit)) exit_code_ = 1;
    if (dump_thread_.joinable()) dump_thread_.join();
  }
  return exit_code_;
}

void Daemon::arm_watchdog() {
  watchdog_timer_.expires_after(watchdog_period_);
  watchdog_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec) return;                                            // cancelled at stop
    if (ticks_ != watchdog_last_ticks_) notifier_.watchdog();  // only while the tick is alive
    watchdog_last_ticks_ = ticks_;
    arm_watchdog();
  });
}

bool Daemon::dump_trace(TraceDump when) {
  const std::string_view why = to_string(when);
  if (config_.trace.file.empty()) {
    logger()->warn("trace dump ({}) requested but no trace file is configured (--trace FILE)", why);
    return false;
  }
  if (dump_thread_.joinable()) dump_thread_.join();
  // Snapshot on the loop (a memcpy of the ring), write on a helper thread.
  auto spans = std::make_shared<std::vector<Span>>();
  trace_.snapshot(*spans);
  TraceMeta meta{std::string(Reactor::backend_name()), std::string(to_string(config_.daemon.trigger)),
                 std::string(camera_->kind()), trace_.overwritten()};
  const std::string path = config_.trace.file;
  auto ok = std::make_shared<bool>(false);
  const int reactor_cpu = config_.rt.enabled ? config_.rt.cpu : -1;
  dump_thread_ = std::thread([spans, meta, path, why, ok, reactor_cpu] {
    leave_realtime(reactor_cpu);  // it would inherit the reactor's SCHED_FIFO and CPU
    std::string err;
    if (write_chrome_trace(path, *spans, meta, err)) {
      logger()->error("trace: {}", err);
    } else {
      *ok = true;
      logger()->info("trace ({}): {} spans written to {}", why, spans->size(), path);
    }
  });
  if (when == TraceDump::kExit) {
    dump_thread_.join();
    return *ok;
  }
  return true;
}

}  // namespace horizon::runtime
