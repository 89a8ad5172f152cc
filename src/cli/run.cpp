// src/cli/run.cpp — `horizon run`: the daemon (simulated devices unless a config says otherwise).
#include <fmt/format.h>

#include <cstdio>
#include <fstream>

#include "command.hpp"
#include "flag_values.hpp"
#include "guarded.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/runtime/daemon.hpp"
#include "horizon/runtime/davis_camera.hpp"
#include "horizon/runtime/reactor.hpp"

namespace horizon::cli {
namespace {

struct RunOptions {
  std::string config;
  double duration_s = -1.0;
  std::string trace;
  std::string trigger;
  std::string json;
  std::string uart;
  std::string motors;
  std::string replay;
  bool replay_loop = false;
  bool print_config = false;
  bool no_rt = false;
  bool no_shed = false;
  bool quiet = false;
};

/// Defaults (or --config), then the flags; validated.
runtime::DaemonConfig daemon_config(const RunOptions& o) {
  using namespace horizon::runtime;
  DaemonConfig cfg = o.config.empty() ? parse_config("", "") : load_config(o.config);
  if (o.duration_s >= 0) cfg.daemon.duration_s = o.duration_s;
  if (!o.trace.empty()) cfg.trace.file = o.trace;
  if (!o.trigger.empty())
    cfg.daemon.trigger =
        choose<Trigger>("--trigger", o.trigger, {{"tick", Trigger::kTick}, {"packet", Trigger::kPacket}});
  if (!o.uart.empty()) cfg.uart.device = o.uart;
  if (!o.motors.empty()) {
    cfg.motors = choose<SinkKind>(
        "--motors", o.motors,
        {{"sim", SinkKind::kSim}, {"uart", SinkKind::kUart}, {"both", SinkKind::kBoth}, {"none", SinkKind::kNone}});
  }
  if (!o.replay.empty()) {  // replay camera: no simulated world, so no sim plant or encoder
    cfg.camera = CameraKind::kReplay;
    cfg.replay.file = o.replay;
    if (o.motors.empty() && (cfg.motors == SinkKind::kSim || cfg.motors == SinkKind::kBoth))
      cfg.motors = cfg.motors == SinkKind::kBoth ? SinkKind::kUart : SinkKind::kNone;
    if (cfg.encoder.kind == EncoderKind::kSim) cfg.encoder.kind = EncoderKind::kNone;
  }
  if (o.replay_loop) cfg.replay.loop = true;
  if (o.no_rt) cfg.rt.enabled = false;
  validate_config(cfg);
  return cfg;
}

int run_daemon(const RunOptions& o) {
  using namespace horizon::runtime;
  const DaemonConfig cfg = daemon_config(o);
  if (o.print_config) {
    std::fputs(to_toml(cfg).c_str(), stdout);
    return 0;
  }
  Reactor reactor;
  Daemon daemon(cfg, reactor);
  daemon.set_status_output(!o.quiet);
  if (o.no_shed) {
    ShedConfig off;
    off.enabled = false;
    daemon.set_shedding(off);
  }
  const int rc = daemon.run();  // non-zero: the trace could not be written at exit
  std::fputs(daemon.summary_text().c_str(), stdout);
  if (!o.json.empty()) {
    std::ofstream out(o.json);
    out << daemon.summary_json() << "\n";
    if (!out) throw RuntimeFailure("cannot write summary '" + o.json + "'");
  }
  return rc == 0 ? 0 : static_cast<int>(ErrorKind::kRuntime);
}

void setup_run(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Run the daemon: camera -> estimator -> PD -> motors on one reactor (simulated devices by default)");
  cmd->add_option("-c,--config", opts->config,
                  "TOML config (default: the simulated closed loop, tools/horizon-sim.toml)");
  cmd->add_option("--duration-s", opts->duration_s, "Stop after this many seconds (0 = until SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--trace", opts->trace, "Write a Chrome Trace Event JSON file (Perfetto) at exit and on SIGUSR1");
  cmd->add_option("--trigger", opts->trigger, "Control trigger: tick (every 1 ms) or packet (per USB packet)");
  cmd->add_option("--motors", opts->motors, "Motor sink: sim, uart, both, none (overrides motors.sink)");
  cmd->add_option("--uart", opts->uart, "UART device (overrides uart.device)");
  cmd->add_option(
      "--replay", opts->replay,
      "Replay camera: play this recording (capture or any format) in real time; sim motors/encoder become none "
      "(use --motors uart for frames)");
  cmd->add_flag("--loop", opts->replay_loop, "Replay camera: loop the recording (camera.replay.loop)");
  cmd->add_option("--json", opts->json, "Write the final summary as JSON");
  cmd->add_flag("--print-config", opts->print_config, "Print the effective configuration as TOML and exit");
  cmd->add_flag("--no-rt", opts->no_rt, "Skip SCHED_FIFO / affinity / mlockall");
  cmd->add_flag("--no-shed", opts->no_shed,
                "Camera: decode every transfer however late (no shedding of data older than the estimator's window)");
  cmd->add_flag("-q,--quiet", opts->quiet, "No once-per-second status line");
  on_run(cmd, exit_code, [opts] { return run_daemon(*opts); });
}

}  // namespace

HORIZON_REGISTER_COMMAND(setup_run);

}  // namespace horizon::cli
