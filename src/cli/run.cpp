// src/cli/run.cpp — `horizon run`: the daemon (simulated devices unless a config says otherwise).
#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>

#include "command.hpp"
#include "flag_values.hpp"
#include "guarded.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/runtime/daemon.hpp"
#include "horizon/runtime/davis_camera.hpp"
#include "horizon/runtime/reactor.hpp"
#include "horizon/view/publisher.hpp"
#include "horizon/view/server.hpp"
#include "json_out.hpp"
#include "view_flags.hpp"

namespace horizon::cli {
namespace {

constexpr std::initializer_list<std::pair<const char*, runtime::Preset>> kPresetNames{
    {"best", runtime::Preset::kBest}, {"paper", runtime::Preset::kPaper}};

struct RunOptions {
  std::string config;
  std::string preset;
  std::optional<double> duration_s;
  std::string trace;
  std::string trigger;
  std::string json;
  std::string uart;
  std::string motors;
  std::string replay;
  bool replay_loop = false;
  bool print_config = false;
  bool rt = false;
  bool no_rt = false;
  bool no_shed = false;
  bool quiet = false;
  ViewFlags view;
};

/// Defaults (or --config), then the flags; validated.
runtime::DaemonConfig daemon_config(const RunOptions& o) {
  using namespace horizon::runtime;
  std::optional<Preset> preset;
  if (!o.preset.empty()) preset = choose<Preset>("--preset", o.preset, kPresetNames);
  DaemonConfig cfg = o.config.empty() ? parse_config("", "", preset) : load_config(o.config, preset);
  if (o.duration_s) cfg.daemon.duration_s = *o.duration_s;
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
  if (o.rt) cfg.rt.enabled = true;
  if (o.no_rt) cfg.rt.enabled = false;
  validate_config(cfg);
  return cfg;
}

int run_daemon(const RunOptions& o) {
  using namespace horizon::runtime;
  const DaemonConfig cfg = daemon_config(o);
  if (cfg.camera == CameraKind::kReplay) {  // a recording a config file names is an input too
    add_command_input(cfg.replay.file);
    check_command_outputs();
  }
  if (o.print_config) {
    std::fputs(to_toml(cfg).c_str(), stdout);
    return 0;
  }
  view::Channel::Config view_channel;
  view::ServerConfig view_server;
  if (o.view.enabled() || o.view.allow_remote || o.view.rate_hz >= 0 || o.view.clients >= 0)
    view_server = view_server_config(o.view, ViewDefaults{}, view_channel);  // refused before anything runs
  Reactor reactor;
  Daemon daemon(cfg, reactor);
  // The live view: the daemon publishes into the channel, the server thread reads it (docs/view.md).
  std::unique_ptr<view::Channel> channel;
  std::unique_ptr<view::DaemonFeed> feed;
  std::unique_ptr<view::ViewServer> server;
  if (o.view.enabled()) {
    channel =
        std::make_unique<view::Channel>(view_channel, view::Source::kDaemon, daemon.estimator().config().geometry,
                                        view::hough_shape(daemon.estimator()), std::string(daemon.camera().kind()));
    feed = std::make_unique<view::DaemonFeed>(*channel);
    if (cfg.rt.enabled) view_server.reactor_cpu = cfg.rt.cpu;
    server = std::make_unique<view::ViewServer>(*channel, view_server);
    daemon.set_observer(feed.get());
    server->start();
    fmt::print(stderr, "horizon run: view: {} ({} viewers at most, {} frames/s)\n", server->url(),
               view_server.max_viewers, view_channel.rate_hz);
    std::fflush(stderr);
  }
  const auto run_t0 = std::chrono::steady_clock::now();
  daemon.set_status_output(!o.quiet);
  if (o.no_shed) {
    ShedConfig off;
    off.enabled = false;
    daemon.set_shedding(off);
  }
  const int rc = daemon.run();  // non-zero: the trace could not be written at exit
  if (server) {
    server->stop();
    fmt::print(stderr, "horizon run: {}\n",
               server->summary_line(std::chrono::duration<double>(std::chrono::steady_clock::now() - run_t0).count()));
  }
  if (!json_to_stdout(o.json)) std::fputs(daemon.summary_text().c_str(), stdout);
  write_json(o.json, daemon.summary_json());
  if (rc != 0) return static_cast<int>(ErrorKind::kRuntime);
  if (const auto fault = daemon.camera().input_fault()) {  // played up to the fault; the data was bad
    std::fprintf(stderr, "horizon run: error: %s\n", fault->c_str());
    return static_cast<int>(ErrorKind::kInput);
  }
  return 0;
}

void setup_run(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Run the daemon: camera -> estimator -> PD -> motors on one reactor (simulated devices by default)");
  cmd->add_option("-c,--config", opts->config,
                  "TOML config (default: none, the simulated closed loop of tools/horizon-sim.toml)")
      ->each(input_path);
  cmd->add_option("--preset", opts->preset,
                  "best (default: refined estimator, packet trigger, low-latency driver) | paper (the paper's "
                  "setup: paper estimator, 1 kHz tick trigger, paper-era DAVIS driver); applied before the config "
                  "file's keys and the flags (overrides its top-level preset key)");
  cmd->add_option("--duration-s", opts->duration_s,
                  "Stop after this many seconds (default: daemon.duration_s, 0 = until SIGINT/SIGTERM)")
      ->check(number(kDaemonDuration));
  cmd->add_option("--trace", opts->trace,
                  "Write a Chrome Trace Event JSON file (Perfetto) at exit and on SIGUSR1 (default: none)");
  cmd->add_option("--trigger", opts->trigger,
                  "Control trigger: tick (every 1 ms) or packet (per USB packet) (default: the preset's, packet)");
  cmd->add_option("--motors", opts->motors, "Motor sink: sim, uart, both, none (default: motors.sink, sim)");
  cmd->add_option("--uart", opts->uart, "UART device (default: uart.device, /dev/ttyACM0)");
  cmd->add_option(
         "--replay", opts->replay,
         "Replay camera: play this recording (capture or any format) in real time; sim motors/encoder become none "
         "(use --motors uart for frames; default: none, camera.kind)")
      ->each(input_path);
  cmd->add_flag("--loop", opts->replay_loop, "Replay camera: loop the recording (camera.replay.loop)");
  add_json_option(cmd, opts->json, "the final summary");
  cmd->add_flag("--print-config", opts->print_config,
                "Print the effective configuration as TOML (its preset first) and exit");
  auto* rt = cmd->add_flag("--rt", opts->rt,
                           "Take SCHED_FIFO priority rt.priority, pin to rt.cpu and mlockall (rt.enabled; default "
                           "off, on in tools/horizon-robot.toml)");
  cmd->add_flag("--no-rt", opts->no_rt, "No SCHED_FIFO / affinity / mlockall, whatever the config says")->excludes(rt);
  cmd->add_flag("--no-shed", opts->no_shed,
                "Camera: decode every transfer however late (no shedding of data older than the estimator's window)");
  cmd->add_flag("-q,--quiet", opts->quiet, "No once-per-second status line");
  add_view_flags(cmd, opts->view);
  on_run(cmd, exit_code, [opts] { return run_daemon(*opts); });
}

}  // namespace

HORIZON_REGISTER_COMMAND(setup_run);

}  // namespace horizon::cli
