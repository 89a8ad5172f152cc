// src/cli/sim.cpp — `horizon sim`: run the simulated world against the estimator (+ PD).
//
// Defaults → --config TOML → flags; writes an optional per-tick CSV (--log) and a
// JSON summary (--json), prints a human-readable summary on stdout and progress
// on stderr for runs that take more than a couple of seconds of wall time.
// --events-out FILE (estimation-only scenarios) instead writes the simulated
// camera's packets, as the host would receive them, to a horizon capture (DAVIS
// wire bytes + virtual arrival times, zstd) for `horizon replay` and the bench.
#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>

#include "c_file.hpp"
#include "command.hpp"
#include "experiment_common.hpp"
#include "flag_values.hpp"
#include "guarded.hpp"
#include "horizon/io/capture.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "horizon/runtime/sim_loop.hpp"
#include "horizon/runtime/sim_scenario.hpp"
#include "json_out.hpp"
#include "sim_config.hpp"

namespace horizon::cli {
namespace {

/// The settings' options (sim_config.hpp) and what only the command does with a run.
struct SimFlags : SimOptions {
  std::string log_path, json_path, events_out;
  bool quiet = false;
  bool print_config = false;
};

/// --events-out: the camera + transport of the estimation-only loop (same seeds
/// as SimLoop, so the file holds the packets `horizon sim` would deliver),
/// encoded as DAVIS wire transfers with their virtual arrival times.
int write_events(const SimFlags& fl, const SimSettings& st) {
  const runtime::SimLoopConfig& c = st.loop;
  if (c.loop != runtime::SimLoopKind::kEstimate)
    throw UsageError("--events-out needs an estimation-only run (--loop estimate)");
  const auto wall0 = std::chrono::steady_clock::now();
  const sim::MotionProfile profile = c.recorded_profile ? *c.recorded_profile : sim::MotionProfile(c.profile);
  sim::CameraConfig cam = c.camera;
  cam.seed = cam.seed * 0x9E3779B97F4A7C15ULL + c.seed;  // as SimLoop seeds it
  sim::EventCamera camera(cam, profile.at(0.0).angle_rad);
  sim::TransportConfig tc = c.transport;
  tc.extra_delay_us += c.extra_delay_us;
  sim::TransportModel transport(tc);
  io::CaptureHeader h;
  h.camera_model = "DAVIS240C (horizon sim)";
  h.config.emplace_back("scenario", std::string(runtime::scenario_name(st.scenario.scenario)));
  h.config.emplace_back("seed", std::to_string(c.seed));
  h.config.emplace_back("duration_s", std::to_string(c.duration_s));
  std::uint64_t events = 0, transfers = 0;
  io::OutputFile out(fl.events_out, command_inputs(), true);  // the old file until the new one is complete
  io::CaptureWriter writer(out.temp_path(), h, {true, 3, std::size_t{1} << 20});
  protocol::DavisWireEncoder enc;
  std::vector<std::byte> bytes;
  std::vector<events::Event> buf;
  buf.reserve(1 << 14);
  const auto ticks = static_cast<std::int64_t>(std::llround(c.duration_s * c.tick_hz));
  const double tick_s = 1.0 / c.tick_hz;
  for (std::int64_t k = 1; k <= ticks; ++k) {
    const double t = static_cast<double>(k) * tick_s;
    const sim::MotionSample m = profile.at(t);
    camera.advance(t, m.angle_rad, m.rate_rad_s, buf);
    transport.push(buf);
    buf.clear();
    const auto t_us = static_cast<std::int64_t>(std::llround(t * 1e6));
    transport.advance(t_us);
    events::EventPacket pkt;
    while (transport.pop_ready(t_us * 1000, pkt)) {
      std::span<const events::Event> rest = pkt.events;
      // Worst case per event: Y word + X word + timestamp words.
      bytes.resize(rest.size() * 2 * protocol::DavisWireEncoder::kMaxFixedWordsPerEvent + 64);
      while (!rest.empty()) {
        const auto r = enc.encode(rest, std::span<std::byte>(bytes));
        if (r.items_consumed == 0) throw RuntimeFailure("wire encoder made no progress");
        writer.write_transfer(pkt.arrival_ns, std::span<const std::byte>(bytes.data(), r.bytes_written));
        ++transfers;
        rest = rest.subspan(r.items_consumed);
      }
      events += pkt.size();
    }
    if (!fl.quiet && k % 2000 == 0) {
      std::fprintf(stderr, "\rhorizon sim: %.1f / %.1f s written", t, c.duration_s);
      std::fflush(stderr);
    }
  }
  writer.close();
  out.commit();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (!fl.quiet) std::fprintf(stderr, "\n");
  std::printf(
      "horizon sim: wrote %s: %llu events (%.2f Mev/s simulated) in %llu transfers, %.2f s simulated in %.2f s wall\n",
      fl.events_out.c_str(), static_cast<unsigned long long>(events), static_cast<double>(events) / c.duration_s * 1e-6,
      static_cast<unsigned long long>(transfers), c.duration_s, wall);
  return 0;
}

void write_csv_header(std::FILE* f) {
  std::fputs(
      "t_us,est_angle_deg,est_rate_dps,meas_valid,locked,votes,window_size,true_angle_deg,true_rate_dps,error_deg,"
      "ref_angle_deg,torque_nm,duty0,duty1,encoder_angle_deg,ambiguous,line_switch,line_switches\n",
      f);
}

void write_csv_row(std::FILE* f, const runtime::TickRecord& r) {
  std::fprintf(f, "%lld,%.5f,%.4f,%d,%d,%d,%zu,%.5f,%.4f,%.5f,%.5f,%.6f,%.5f,%.5f,%.5f,%d,%d,%llu\n",
               static_cast<long long>(r.t_us), r.est_angle_deg, r.est_rate_dps, r.meas_valid ? 1 : 0, r.locked ? 1 : 0,
               r.votes, r.window_size, r.true_angle_deg, r.true_rate_dps, r.error_deg, r.angle_des_deg, r.torque_nm,
               r.duty0, r.duty1, r.encoder_angle_deg, r.ambiguous ? 1 : 0, r.line_switch ? 1 : 0,
               static_cast<unsigned long long>(r.line_switches));
}

/// --log: the tick CSV.
class TickLogFile {
 public:
  explicit TickLogFile(const std::string& path) : f_(path, "--log") {
    if (!f_) return;
    std::setvbuf(f_.get(), nullptr, _IOFBF, 1 << 20);
    write_csv_header(f_.get());
  }
  void write(const runtime::TickRecord& r) {
    if (f_) write_csv_row(f_.get(), r);
  }
  void close() { f_.close(); }

 private:
  CFile f_;
};

/// Runs the loop, with a progress line on stderr every 2 s of wall time (unless quiet).
runtime::SimSummary run_loop(const SimSettings& st, TickLogFile& log, bool quiet) {
  runtime::SimLoop loop(st.loop);
  const auto wall0 = std::chrono::steady_clock::now();
  auto last_report = wall0;
  bool reported = false;
  runtime::SimSummary sum =
      loop.run([&log](const runtime::TickRecord& r) { log.write(r); },
               [&](double t, double total) {
                 if (quiet) return;
                 const auto now = std::chrono::steady_clock::now();
                 if (now - last_report > std::chrono::seconds(2)) {
                   std::fprintf(stderr, "\rhorizon sim: %.1f / %.1f s simulated (%.0f%%)", t, total, 100.0 * t / total);
                   std::fflush(stderr);
                   last_report = now;
                   reported = true;
                 }
               });
  if (reported) std::fprintf(stderr, "\n");
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return sum;
}

void print_summary(const runtime::SimSummary& sum, const SimSettings& st) {
  const bool closed = st.loop.loop == runtime::SimLoopKind::kClosed;
  std::printf(
      "horizon sim: scenario %s, %s loop%s, preset %s: %s estimator, tick trigger (%.0f Hz), %.2f s simulated in "
      "%.2f s wall (%.1fx real time)\n",
      std::string(runtime::scenario_name(st.scenario.scenario)).c_str(), closed ? "closed" : "estimation-only",
      closed ? (st.loop.feedback == runtime::SimFeedback::kVision ? " (vision feedback)" : " (encoder feedback)") : "",
      st.preset ? std::string(runtime::to_string(*st.preset)).c_str() : "none",
      st.loop.estimator.mode == estimate::Mode::kPaper ? "paper" : "refined", st.loop.tick_hz, st.loop.duration_s,
      sum.wall_s, sum.wall_s > 0 ? st.loop.duration_s / sum.wall_s : 0.0);
  std::printf("  events %llu (%.2f Mev/s), packets %llu\n", static_cast<unsigned long long>(sum.events),
              static_cast<double>(sum.events) / st.loop.duration_s * 1e-6,
              static_cast<unsigned long long>(sum.packets));
  std::printf("  ticks %zu scored, valid %.1f%%, locked %.1f%%\n", sum.ticks, 100.0 * sum.valid_fraction,
              100.0 * sum.locked_fraction);
  std::printf("  estimate error: RMSE %.3f deg, max |error| %.3f deg\n", sum.rmse_deg, sum.max_abs_error_deg);
  if (st.loop.estimator.mode == estimate::Mode::kRefined) {
    std::printf("  line switches %llu, side flips %llu\n", static_cast<unsigned long long>(sum.line_switches),
                static_cast<unsigned long long>(sum.side_flips));
  }
  if (sum.rmse_by_speed.size() > 1) {
    std::printf("  RMSE by speed:");
    std::string too_few;
    for (const auto& b : sum.rmse_by_speed) {
      if (b.ticks < exp::kMinBinTicks)
        too_few += " " + exp::fmt(b.speed_dps, 0) + " (" + std::to_string(b.ticks) + ")";
      else
        std::printf(" %.0f:%.2f", b.speed_dps, b.rmse_deg);
    }
    std::printf("  (deg/s centre: deg)\n");
    if (!too_few.empty())
      std::printf("  too few ticks (< %zu) to report, bin centre (ticks):%s\n", exp::kMinBinTicks, too_few.c_str());
  }
  if (!closed) return;
  std::printf("  tracking: RMS(alpha - alpha_des) %.3f deg, final error %.3f deg", sum.tracking_rmse_deg,
              sum.final_error_deg);
  if (st.loop.reference.kind == sim::ProfileKind::kStep) {
    if (sum.settling_time_s >= 0)
      std::printf(", settled within %.1f deg after %.3f s", st.loop.settle_band_deg, sum.settling_time_s);
    else
      std::printf(", did not settle within %.1f deg", st.loop.settle_band_deg);
  }
  std::printf("\n");
}

int run_sim(const SimFlags& fl) {
  const SimSettings st = sim_settings(fl);
  if (fl.print_config) {
    std::fputs(sim_settings_toml(st).c_str(), stdout);
    return 0;
  }
  if (!fl.events_out.empty()) return write_events(fl, st);
  TickLogFile log(fl.log_path);
  // The JSON target was checked when the flags were parsed (json_out.hpp), before the run.
  const runtime::SimSummary sum = run_loop(st, log, fl.quiet);
  log.close();
  write_json(fl.json_path, sim_summary_json(sum, st).dump(2));
  if (!json_to_stdout(fl.json_path)) print_summary(sum, st);
  return 0;
}

void setup_sim(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<SimFlags>();
  CLI::App* cmd =
      app.add_subcommand("sim",
                         "Simulate the disk, dualcopter, DAVIS240C and USB path in virtual time and run the estimator "
                         "(and, closed loop, the PD controller) against it. hold/step/sine default to --loop closed, "
                         "spin/ramp to --loop estimate.");
  cmd->add_option("--scenario", flags->scenario,
                  "hold | step | spin | ramp | sine (default: the config's sim.scenario, else step)");
  cmd->add_option("--preset", flags->preset,
                  "best (default: refined estimator, low-latency driver, horizon's UART chain) | paper (the paper's "
                  "estimator, paper-era driver and UART chain); applied before --config and the flags");
  cmd->add_option("--mode", flags->mode, "estimator: paper | refined (default: the preset's, refined)");
  cmd->add_option("--loop", flags->loop,
                  "estimate (body follows the profile) | closed (PD tracks the disk) (default: hold/step/sine closed, "
                  "spin/ramp estimate)");
  cmd->add_option("--feedback", flags->feedback, "closed loop feedback: vision (default) | encoder");
  cmd->add_option("--max-rate-dps", flags->max_rate_dps,
                  "spin rate / ramp final rate [deg/s] (default: spin 360, ramp 1600)")
      ->check(number(kSimRate));
  cmd->add_option("--amplitude-deg", flags->amplitude_deg,
                  "step height / sine amplitude [deg] (default: step 90, sine 30)")
      ->check(number({"degrees", 0.0, 3600.0, false, "ten turns"}));
  cmd->add_option("--freq-hz", flags->freq_hz, "sine frequency [Hz] (default 1)")
      ->check(number({"Hz", 0.0, kMaxFreqHz, false, kMaxFreqWhy}));
  cmd->add_option("--duration-s", flags->duration_s,
                  "simulated time [s] (default: hold 2, step 2.5, spin 3, ramp/sine 5)")
      ->check(number(kSimSeconds));
  cmd->add_option("--seed", flags->seed, "random seed (default 1)")->check(integer("", 0));
  cmd->add_option("--fc", flags->fc,
                  "flight-controller model: delayed (default) | firmware (firmware/core in the loop)");
  cmd->add_option("--transport", flags->transport,
                  "USB/driver: low-latency | paper-era (default: the preset's, low-latency)");
  cmd->add_option("--extra-delay-us", flags->extra_delay_us, "extra injected camera->host delay [us] (default 0)")
      ->check(number({"microseconds", 0.0, 1e6, false, "a second of delay; the estimator's window is 3 ms"}));
  cmd->add_option("--speed-bin-dps", flags->speed_bin_dps, "width of the RMSE-by-speed bins [deg/s] (default 100)")
      ->check(number({"deg/s", 0.0, kMaxRateDps, true}));
  cmd->add_option("--log", flags->log_path, "write one CSV row per tick to FILE (default: none)")
      ->each(output_path("--log"));
  add_json_option(cmd, flags->json_path, "the summary");
  cmd->add_option("--config", flags->config_path,
                  "TOML config (see tools/sim-default.toml; default: none); flags override it")
      ->each(input_path);
  cmd->add_option("--events-out", flags->events_out,
                  "write the simulated camera packets to FILE (horizon capture) instead of running the estimator; "
                  "estimation-only scenarios (default: none)")
      ->each(output_path("--events-out"));
  cmd->add_flag("--print-config", flags->print_config, "print the effective settings (preset first) as TOML and exit");
  cmd->add_option("--scene", flags->scene,
                  "what the camera sees: disk (default) | spokes2 | spokes4 | spokes8 | sectors4 | sectors8 | "
                  "offcentre | partial | texture | distractor | lens | flicker50 | flicker100 | hot | noisy | "
                  "lowcontrast (default: the config's scene.scene, else disk; docs/simulator.md)");
  cmd->add_flag("--distractor", flags->distractor, "add a static dark bar of the disk's contrast to the scene");
  cmd->add_option(
      "--lens-calib", flags->lens_calib,
      "lens distortion from a calibration file: fx fy cx cy k1 k2 p1 p2 k3 (with --scene lens or any; default: none)");
  cmd->add_flag("--camera-on-darker", flags->camera_on_darker,
                "simulate a camera of the other polarity convention (polarity 1 = darker)");
  cmd->add_option("--polarity-convention", flags->polarity_convention,
                  "what the estimator takes polarity 1 for: on_brighter | on_darker (default: on_brighter)");
  cmd->add_flag("--no-hold-line", flags->no_hold_line,
                "refined estimator: the gated Hough peak instead of holding the tracked line");
  cmd->add_flag("--quiet", flags->quiet, "no progress output on stderr");
  on_run(cmd, exit_code, [flags] { return run_sim(*flags); });
}

}  // namespace

HORIZON_REGISTER_COMMAND(setup_sim);

}  // namespace horizon::cli
