// src/runtime/daemon_summary.cpp — the run's summary: counters gathered at the stop, as text and JSON.
#include <fmt/format.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "horizon/runtime/clock.hpp"
#include "horizon/runtime/daemon.hpp"
#include "horizon/runtime/daemon_devices.hpp"
#include "horizon/runtime/uart_motor_sink.hpp"
#include "horizon/units.hpp"

namespace horizon::runtime {
namespace {
long rss_kb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  return 0;
}
}  // namespace

void Daemon::fill_summary() {
  DaemonSummary& s = summary_;
  s.wall_s = static_cast<double>(monotonic_ns() - start_ns_) * 1e-9;
  s.ticks = ticks_;
  s.missed_ticks = tick_.missed();
  const CameraCounters cc = camera_->counters();
  s.packets = cc.packets;
  s.events = cc.events;
  s.decode_violations = cc.decode_violations;
  s.device_drops = cc.device_drops;
  s.shed_transfers = cc.shed_transfers;
  s.shed_bytes = cc.shed_bytes;
  s.shed_events = cc.shed_events;
  s.commands = commands_;
  s.armed_commands = armed_commands_;
  s.sink_drops = uart_sink_ ? uart_sink_->counters().dropped : 0;
  s.estimator_drops = pipeline_.estimator().dropped_events();
  if (encoder_) s.encoder = encoder_->counters();
  s.encoder_failures = s.encoder.invalid_reads;
  s.encoder_losses = encoder_guard_.losses();
  s.latency_p50_us = total_latency_.quantile_ns(0.5) / 1e3;
  s.latency_p99_us = total_latency_.quantile_ns(0.99) / 1e3;
  s.latency_max_us = static_cast<double>(total_latency_.max_ns()) / 1e3;
  s.latency_samples = total_latency_.count();
  s.locked_fraction = ticks_ > 0 ? static_cast<double>(locked_ticks_) / static_cast<double>(ticks_) : 0.0;
  s.est_rmse_deg = est_n_ > 0 ? std::sqrt(est_sq_ / static_cast<double>(est_n_)) : -1.0;
  s.track_rmse_deg = track_n_ > 0 ? std::sqrt(track_sq_ / static_cast<double>(track_n_)) : -1.0;
  s.final_angle_deg = last_.estimate.angle_rad * units::kDegPerRad;
  s.side_flips = pipeline_.estimator().side_flips();
  s.line_switches = pipeline_.estimator().line_switches();
  s.trace_file = config_.trace.file;
  s.rss_kb = rss_kb();
}

std::string Daemon::summary_text() const {
  const DaemonSummary& s = summary_;
  std::string o = fmt::format(
      "horizon run: stopped ({}) after {:.2f} s\n"
      "  {}\n"
      "  backend {}, trigger {}, camera {}, motors {}\n"
      "  ticks {} (missed {}), packets {}, events {}, commands {} ({} armed)\n"
      "  USB arrival -> command: p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us ({} packets commanded)\n"
      "  estimator locked {:.1f}% of ticks; estimate vs encoder RMS {}; side flips {}, line switches {}\n"
      "  drops: uart {}, estimator {}, device {}, decode violations {}, encoder failures {}\n"
      "  shed (stale, not decoded{}): {} transfers, {} bytes, ~{} events\n"
      "  RSS {} kB",
      s.stop_reason, s.wall_s, describe_preset(config_), Reactor::backend_name(), to_string(config_.daemon.trigger),
      camera_->kind(), to_string(config_.motors), s.ticks, s.missed_ticks, s.packets, s.events, s.commands,
      s.armed_commands, s.latency_p50_us, s.latency_p99_us, s.latency_max_us, s.latency_samples,
      100.0 * s.locked_fraction, s.est_rmse_deg >= 0 ? fmt::format("{:.2f}°", s.est_rmse_deg) : std::string("n/a"),
      s.side_flips, s.line_switches, s.sink_drops, s.estimator_drops, s.device_drops, s.decode_violations,
      s.encoder_failures, shedding_ ? "" : "; shedding off", s.shed_transfers, s.shed_bytes, s.shed_events, s.rss_kb);
  if (s.track_rmse_deg >= 0)
    o += fmt::format("\n  simulated tracking error (relative roll vs target) RMS {:.2f}°", s.track_rmse_deg);
  if (!s.trace_file.empty()) o += fmt::format("\n  trace: {}", s.trace_file);
  return o + "\n";
}

std::string Daemon::summary_json() const {
  const DaemonSummary& s = summary_;
  nlohmann::json j{{"wall_s", s.wall_s},
                   {"stop_reason", s.stop_reason},
                   {"backend", Reactor::backend_name()},
                   {"trigger", to_string(config_.daemon.trigger)},
                   {"preset", to_string(config_.preset)},
                   {"estimator_mode", config_.estimator.mode == estimate::Mode::kPaper ? "paper" : "refined"},
                   {"camera", camera_->kind()},
                   {"motors", to_string(config_.motors)},
                   {"ticks", s.ticks},
                   {"missed_ticks", s.missed_ticks},
                   {"packets", s.packets},
                   {"events", s.events},
                   {"commands", s.commands},
                   {"armed_commands", s.armed_commands},
                   {"latency_p50_us", s.latency_p50_us},
                   {"latency_p99_us", s.latency_p99_us},
                   {"latency_max_us", s.latency_max_us},
                   {"latency_samples", s.latency_samples},
                   {"tick_path_p50_us", tick_path_.quantile_ns(0.5) / 1e3},
                   {"tick_path_p99_us", tick_path_.quantile_ns(0.99) / 1e3},
                   {"tick_path_max_us", static_cast<double>(tick_path_.max_ns()) / 1e3},
                   {"locked_fraction", s.locked_fraction},
                   {"est_rmse_deg", s.est_rmse_deg},
                   {"track_rmse_deg", s.track_rmse_deg},
                   {"side_flips", s.side_flips},
                   {"line_switches", s.line_switches},
                   {"sink_drops", s.sink_drops},
                   {"estimator_drops", s.estimator_drops},
                   {"estimator_out_of_sensor", pipeline_.estimator().dropped_out_of_sensor()},
                   {"estimator_width", pipeline_.estimator().config().geometry.width},
                   {"estimator_height", pipeline_.estimator().config().geometry.height},
                   {"device_drops", s.device_drops},
                   {"decode_violations", s.decode_violations},
                   {"encoder_failures", s.encoder_failures},
                   {"encoder",
                    {{"reads", s.encoder.reads},
                     {"invalid_reads", s.encoder.invalid_reads},
                     {"failures", s.encoder.failures},
                     {"bad_check_bits", s.encoder.bad_check_bits},
                     {"all_ones", s.encoder.all_ones},
                     {"all_zeros", s.encoder.all_zeros},
                     {"implausible", s.encoder.implausible},
                     {"stuck", s.encoder.stuck},
                     {"lost", s.encoder.lost},
                     {"reopened", s.encoder.reopened},
                     {"losses", s.encoder_losses}}},
                   {"shedding", shedding_},
                   {"shed_transfers", s.shed_transfers},
                   {"shed_bytes", s.shed_bytes},
                   {"shed_events", s.shed_events},
                   {"rss_kb", s.rss_kb},
                   {"trace_file", s.trace_file}};
  return j.dump(2);
}

}  // namespace horizon::runtime
