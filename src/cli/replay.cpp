// src/cli/replay.cpp — `horizon replay FILE [--mode paper|refined] [--pace max|realtime]
//                       [--log FILE.csv] [--json FILE]`.
//
// Runs the HorizonEstimator on a recording with 1 kHz ticks in recording time
// (io_replay.hpp). --log writes the `horizon sim` tick columns
// (t_us,est_angle_deg,est_rate_dps,meas_valid,votes,true_angle_deg,true_rate_dps;
// true_* empty without ground truth); with IMU data it appends gyro_z_dps and
// gyro_z_angle_deg (rate about the IMU z axis ≈ the optical axis, integrated
// per tick; raw IMU sign). --json writes events, ticks, valid_fraction and the
// throughput twice: the replay loop's own (wall_s / events_per_s = loop_*: reading,
// decoding and estimating, after the file is open) and the whole process's
// (process_*: wall time from static initialisation, so start-up and file open
// count; CPU time since exec, dynamic loader included; peak RSS). Ground truth:
// ECD groundtruth.txt poses → rotation about the camera z axis, relative to the
// first pose, with the roll sign of docs/conventions.md (α = −θz).
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>

#include "c_file.hpp"
#include "command.hpp"
#include "flag_values.hpp"
#include "guarded.hpp"
#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/units.hpp"
#include "horizon/view/publisher.hpp"
#include "horizon/view/server.hpp"
#include "io_common.hpp"
#include "io_replay.hpp"
#include "json_out.hpp"
#include "view_flags.hpp"

namespace {
using horizon::RuntimeFailure;
using horizon::UsageError;

const auto g_process_t0 = std::chrono::steady_clock::now();

double process_cpu_s() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct ReplayOptions {
  std::string file, preset = "best", mode, pace = "max", log, json, format, polarity_convention = "on_brighter";
  double rate_hz = 1000.0;
  double max_gap_s = 1.0;
  bool keep_going = false;
  bool print_config = false;
  horizon::cli::ViewFlags view;
  double view_wait_s = 0.0;
};

/// The estimator mode in force: --mode, else the preset's (best: refined, paper: paper).
std::string effective_mode(const ReplayOptions& o) {
  return o.mode.empty() ? (o.preset == "paper" ? "paper" : "refined") : o.mode;
}

// Ground-truth roll [deg] about the camera z axis at t, relative to the first pose.
class TruthTrack {
 public:
  explicit TruthTrack(const std::vector<horizon::io::PoseSample>& p) : p_(p) {}
  [[nodiscard]] bool empty() const { return p_.empty(); }
  bool at(std::int64_t t, double& angle_deg, double& rate_dps) {
    if (p_.size() < 2 || t < p_.front().t_us || t > p_.back().t_us) return false;
    while (k_ + 1 < p_.size() && p_[k_ + 1].t_us < t) ++k_;
    const double a0 = roll(k_), a1 = roll(k_ + 1);
    const double dt = static_cast<double>(p_[k_ + 1].t_us - p_[k_].t_us) * 1e-6;
    const double f = dt > 0 ? static_cast<double>(t - p_[k_].t_us) * 1e-6 / dt : 0.0;
    angle_deg = a0 + f * (a1 - a0);
    rate_dps = dt > 0 ? (a1 - a0) / dt : 0.0;
    return true;
  }

 private:
  double roll(std::size_t i) {
    while (unwrapped_.size() <= i) {
      const auto& q0 = p_.front().quat_xyzw;
      const auto& q = p_[unwrapped_.size()].quat_xyzw;
      // q_rel = conj(q0) * q; its twist about z gives θz.
      const double w0 = q0[3], x0 = -q0[0], y0 = -q0[1], z0 = -q0[2];
      const double w = w0 * q[3] - x0 * q[0] - y0 * q[1] - z0 * q[2];
      const double z = w0 * q[2] + x0 * q[1] - y0 * q[0] + z0 * q[3];
      double a = -2.0 * std::atan2(z, w) * horizon::units::kDegPerRad;
      if (!unwrapped_.empty()) {
        while (a - unwrapped_.back() > 180.0) a -= 360.0;
        while (a - unwrapped_.back() < -180.0) a += 360.0;
      }
      unwrapped_.push_back(a);
    }
    return unwrapped_[i];
  }
  const std::vector<horizon::io::PoseSample>& p_;
  std::vector<double> unwrapped_;
  std::size_t k_ = 0;
};

/// The estimator the flags ask for; throws UsageError on a bad flag.
horizon::estimate::EstimatorConfig estimator_config(const ReplayOptions& o) {
  using namespace horizon;
  estimate::EstimatorConfig cfg;
  (void)cli::choose<bool>("--preset", o.preset, {{"best", true}, {"paper", false}});
  cfg.mode = cli::choose<estimate::Mode>("--mode", effective_mode(o),
                                         {{"paper", estimate::Mode::kPaper}, {"refined", estimate::Mode::kRefined}});
  (void)cli::choose<bool>("--pace", o.pace, {{"max", false}, {"realtime", true}});
  cfg.polarity_convention =
      horizon::cli::choose<estimate::PolarityConvention>("--polarity-convention", o.polarity_convention,
                                                         {{"on_brighter", estimate::PolarityConvention::kOnBrighter},
                                                          {"on_darker", estimate::PolarityConvention::kOnDarker}});
  return cfg;
}

/// --log: one CSV row per tick; the IMU columns appear when the first tick
/// already has IMU data (IMU streams start with the events).
class TickCsv {
 public:
  TickCsv(const std::string& path, const std::vector<horizon::io::PoseSample>& truth)
      : f_(path, "--log"), truth_(truth) {}

  void write(const horizon::cli::ReplayTick& t) {
    using horizon::units::kDegPerRad;
    if (!f_) return;
    std::FILE* f = f_.get();
    if (!header_done_) {
      imu_cols_ = t.imu != nullptr;
      std::fprintf(f, "t_us,est_angle_deg,est_rate_dps,meas_valid,votes,true_angle_deg,true_rate_dps%s%s\n",
                   imu_cols_ ? ",gyro_z_dps,gyro_z_angle_deg" : "", ",ambiguous,line_switch,line_switches");
      header_done_ = true;
    }
    std::fprintf(f, "%lld,%.6f,%.6f,%d,%d,", static_cast<long long>(t.est.t_us), t.est.angle_rad * kDegPerRad,
                 t.est.rate_rad_s * kDegPerRad, t.est.meas_valid ? 1 : 0, t.est.votes);
    double ta = 0, tr = 0;
    if (!truth_.empty() && truth_.at(t.est.t_us, ta, tr))
      std::fprintf(f, "%.6f,%.6f", ta, tr);
    else
      std::fputc(',', f);
    if (imu_cols_) {
      const double g = t.imu ? t.imu->gyro_dps[2] : 0.0;
      if (last_tick_ != INT64_MIN) gyro_angle_ += g * static_cast<double>(t.est.t_us - last_tick_) * 1e-6;
      std::fprintf(f, ",%.6f,%.6f", g, gyro_angle_);
    }
    last_tick_ = t.est.t_us;
    std::fprintf(f, ",%d,%d,%llu\n", t.est.ambiguous ? 1 : 0, t.est.line_switch ? 1 : 0,
                 static_cast<unsigned long long>(t.est.line_switches));
  }
  /// Throws RuntimeFailure if the file could not be written completely.
  void close() { f_.close(); }

 private:
  horizon::cli::CFile f_;
  TruthTrack truth_;
  bool header_done_ = false, imu_cols_ = false;
  double gyro_angle_ = 0.0;
  std::int64_t last_tick_ = INT64_MIN;
};

/// `--view`: the replay loop publishes into the live view's channel (docs/view.md): events,
/// ticks with the ground truth when the recording has it, and the estimator's two stages.
class ReplayView final : public horizon::cli::ReplayObserver {
 public:
  ReplayView(horizon::view::Channel& ch, const std::vector<horizon::io::PoseSample>& truth)
      : pub_(ch), truth_(truth), start_ns_(now_ns()) {}
  void on_packet(const horizon::events::EventPacket& p, std::int64_t begin_ns, std::int64_t end_ns) noexcept override {
    ++packets_;
    events_ += p.size();
    pub_.on_packet(p);
    pub_.on_stage(horizon::runtime::Stage::kWindowHough, end_ns - begin_ns);
  }
  void on_tick(const horizon::cli::ReplayTick& t, const horizon::estimate::HorizonEstimator& est, std::int64_t begin_ns,
               std::int64_t end_ns) noexcept override {
    using namespace horizon;
    pub_.on_stage(runtime::Stage::kPeakKalman, end_ns - begin_ns);
    view::TickInput in;
    in.host_ns = end_ns;
    in.start_ns = start_ns_;
    in.estimate = t.est;
    double a = 0, r = 0;
    if (!truth_.empty() && truth_.at(t.est.t_us, a, r)) {
      in.reference = view::Reference::kTruth;
      in.ref_rad = a * units::kRadPerDeg;
    }
    in.status.camera_connected = true;  // the recording
    in.status.camera.packets = packets_;
    in.status.camera.events = events_;
    in.status.ticks = ++ticks_;
    in.status.estimator_drops = est.dropped_events();
    pub_.on_tick(in, est);
  }

 private:
  static std::int64_t now_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  horizon::view::Publisher pub_;
  TruthTrack truth_;
  std::int64_t start_ns_;
  std::uint64_t packets_ = 0, events_ = 0, ticks_ = 0;
};

/// The replay loop's own throughput and the whole process's (start-up and open included).
struct Throughput {
  double open_s = 0.0, loop_cpu_s = 0.0, process_wall_s = 0.0, process_cpu_s = 0.0;
  long peak_rss_kib = 0;
};

nlohmann::json summary_json(const ReplayOptions& o, const horizon::io::EventReader& reader,
                            const horizon::estimate::HorizonEstimator& est, const horizon::cli::ReplayStats& s,
                            const Throughput& t, double mean_rate_dps) {
  using namespace horizon;
  const auto per_s = [&s](double seconds) { return seconds > 0 ? static_cast<double>(s.events) / seconds : 0.0; };
  nlohmann::json j;
  j["file"] = reader.info().file;
  j["format"] = std::string(io::to_string(reader.info().format));
  j["preset"] = o.preset;
  j["mode"] = effective_mode(o);
  j["trigger"] = "tick";
  j["rate_hz"] = o.rate_hz;
  j["pace"] = o.pace;
  j["events"] = s.events;
  j["ticks"] = s.ticks;
  j["valid_ticks"] = s.valid_ticks;
  j["valid_fraction"] = s.ticks ? static_cast<double>(s.valid_ticks) / static_cast<double>(s.ticks) : 0.0;
  j["imu_samples"] = s.imu_samples;
  j["mean_est_rate_dps"] = mean_rate_dps;
  // The loop's own throughput (events / loop wall time; file open excluded).
  j["wall_s"] = s.wall_s;
  j["events_per_s"] = per_s(s.wall_s);
  j["loop_wall_s"] = s.wall_s;
  j["loop_events_per_s"] = per_s(s.wall_s);
  j["loop_ns_per_event"] = s.events ? s.wall_s * 1e9 / static_cast<double>(s.events) : 0.0;
  j["loop_cpu_s"] = t.loop_cpu_s;
  j["loop_cpu_events_per_s"] = per_s(t.loop_cpu_s);
  j["open_s"] = t.open_s;
  // The whole process: start-up (from static initialisation), open, loop.
  j["process_wall_s"] = t.process_wall_s;
  j["process_events_per_s"] = per_s(t.process_wall_s);
  j["process_cpu_s"] = t.process_cpu_s;
  j["process_cpu_events_per_s"] = per_s(t.process_cpu_s);
  j["peak_rss_kib"] = t.peak_rss_kib;
  j["dropped_events"] = est.dropped_events();
  j["gaps"] = s.gaps;
  j["gap_skipped_s"] = static_cast<double>(s.gap_skipped_us) * 1e-6;
  j["line_switches"] = est.line_switches();
  j["side_flips"] = est.side_flips();
  j["complete"] = s.complete;
  return j;
}

int run(const ReplayOptions& o) {
  using namespace horizon;
  estimate::EstimatorConfig cfg = estimator_config(o);
  if (o.print_config) {
    std::printf(
        "# effective `horizon replay` settings: preset %s: %s estimator, tick trigger\npreset = \"%s\"\nmode = "
        "\"%s\"\ntrigger = \"tick\"\nrate_hz = %g\npace = \"%s\"\nmax_gap_s = %g\nformat = \"%s\"\npolarity_convention "
        "= \"%s\"\n",
        o.preset.c_str(), effective_mode(o).c_str(), o.preset.c_str(), effective_mode(o).c_str(), o.rate_hz,
        o.pace.c_str(), o.max_gap_s, o.format.empty() ? "auto" : o.format.c_str(), o.polarity_convention.c_str());
    return 0;
  }
  view::Channel::Config view_channel;
  view::ServerConfig view_server;
  if (o.view.enabled() || o.view.allow_remote || o.view.rate_hz >= 0 || o.view.clients >= 0)
    view_server = cli::view_server_config(o.view, cli::ViewDefaults{}, view_channel);  // before the file is read
  if (!(o.view_wait_s >= 0 && o.view_wait_s <= 3600)) throw UsageError("--view-wait-s: expected 0 ≤ s ≤ 3600");
  if (o.view_wait_s > 0 && !o.view.enabled()) throw UsageError("--view-wait-s needs --view [ADDR:]PORT");
  Throughput tp;
  const auto open_t0 = std::chrono::steady_clock::now();
  auto reader = io::open_reader(o.file, cli::reader_options(o.format, o.keep_going));
  tp.open_s = since(open_t0);
  cfg.geometry = reader->info().geometry;
  estimate::HorizonEstimator est(cfg);
  TickCsv csv(o.log, reader->ground_truth());
  std::unique_ptr<view::Channel> channel;
  std::unique_ptr<ReplayView> feed;
  std::unique_ptr<view::ViewServer> server;
  if (o.view.enabled()) {
    channel = std::make_unique<view::Channel>(view_channel, view::Source::kReplay, cfg.geometry, view::hough_shape(est),
                                              std::string(io::to_string(reader->info().format)));
    feed = std::make_unique<ReplayView>(*channel, reader->ground_truth());
    server = std::make_unique<view::ViewServer>(*channel, view_server);
    server->start();
    std::fprintf(stderr, "horizon replay: view: %s (%d viewers at most, %g frames/s)\n", server->url().c_str(),
                 view_server.max_viewers, view_channel.rate_hz);
    if (o.pace != "realtime")
      std::fprintf(stderr, "horizon replay: note: --pace %s replays as fast as it can; --pace realtime to watch it\n",
                   o.pace.c_str());
    if (o.view_wait_s > 0) {
      std::fprintf(stderr, "horizon replay: waiting up to %g s for a viewer\n", o.view_wait_s);
      std::fflush(stderr);
      if (!server->wait_for_viewer(std::chrono::milliseconds(std::llround(o.view_wait_s * 1e3))))
        std::fprintf(stderr, "horizon replay: no viewer after %g s; replaying anyway\n", o.view_wait_s);
    }
    std::fflush(stderr);
  }
  double rate_sum = 0.0;
  std::uint64_t locked_ticks = 0;
  const auto tick_us = static_cast<std::int64_t>(std::llround(1e6 / o.rate_hz));
  const double cpu0 = process_cpu_s();
  const auto s = cli::run_replay(
      *reader, est, tick_us, o.pace == "realtime",
      [&](const cli::ReplayTick& t) {
        if (t.est.locked) {
          rate_sum += t.est.rate_rad_s * units::kDegPerRad;
          ++locked_ticks;
        }
        csv.write(t);
      },
      static_cast<std::int64_t>(std::llround(o.max_gap_s * 1e6)), feed.get());
  tp.loop_cpu_s = process_cpu_s() - cpu0;
  if (server) {
    server->stop();
    std::fprintf(stderr, "horizon replay: %s\n", server->summary_line(s.wall_s).c_str());
  }
  csv.close();
  // Whole process so far (the JSON write below is not counted).
  tp.process_wall_s = since(g_process_t0);
  tp.process_cpu_s = process_cpu_s();  // since exec, dynamic loader included
  rusage ru{};
  ::getrusage(RUSAGE_SELF, &ru);
  tp.peak_rss_kib = ru.ru_maxrss;
  const nlohmann::json j =
      summary_json(o, *reader, est, s, tp, locked_ticks ? rate_sum / static_cast<double>(locked_ticks) : 0.0);
  horizon::cli::write_json(o.json, j.dump(2));
  if (s.gaps > 0)
    std::fprintf(stderr,
                 "horizon replay: warning: the timestamps jump forward %llu times by more than --max-gap-s %g "
                 "(first: %.6f s after t = %lld us); %.3f s of recording time skipped without ticks\n",
                 static_cast<unsigned long long>(s.gaps), o.max_gap_s, static_cast<double>(s.first_gap_us) * 1e-6,
                 static_cast<long long>(s.first_gap_at_us), static_cast<double>(s.gap_skipped_us) * 1e-6);
  std::fprintf(stderr,
               "horizon replay: preset %s: %s estimator, tick trigger (%g Hz); %llu events, %llu ticks, valid %.1f "
               "%%, loop %.3f s wall, %.2f M events/s (%.2f M per CPU s); process %.3f s, %.2f M events/s\n",
               o.preset.c_str(), effective_mode(o).c_str(), o.rate_hz, static_cast<unsigned long long>(s.events),
               static_cast<unsigned long long>(s.ticks), 100.0 * j["valid_fraction"].get<double>(), s.wall_s,
               j["loop_events_per_s"].get<double>() * 1e-6, j["loop_cpu_events_per_s"].get<double>() * 1e-6,
               tp.process_wall_s, j["process_events_per_s"].get<double>() * 1e-6);
  for (const auto& e : reader->errors()) std::fprintf(stderr, "horizon replay: error: %s\n", e.message().c_str());
  return s.complete ? 0 : static_cast<int>(ErrorKind::kInput);
}

void setup_replay(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* c =
      app.add_subcommand("replay", "run the horizon estimator on a recording with 1 kHz ticks in recording time");
  c->add_option("file", o->file, "recording (any supported format)")->required()->each(horizon::cli::input_path);
  c->add_option("--preset", o->preset,
                "best (refined estimator) | paper (the paper's estimator); the estimate is sampled on the tick in "
                "both")
      ->capture_default_str();
  c->add_option("--mode", o->mode, "estimator: paper | refined (default: the preset's, refined)");
  c->add_option("--pace", o->pace, "max (as fast as possible) | realtime")->capture_default_str();
  c->add_option("--log", o->log, "per-tick CSV (columns of `horizon sim --log`; default: none)")
      ->each(horizon::cli::output_path("--log"));
  horizon::cli::add_json_option(c, o->json, "the summary (events, ticks, valid_fraction, loop and process throughput)");
  c->add_option("--rate-hz", o->rate_hz, "tick rate in recording time [Hz]")
      ->capture_default_str()
      ->check(horizon::cli::number({"Hz", 0.0, 1e6, true, "a tick per microsecond, the timestamps' resolution"}));
  c->add_option("--max-gap-s", o->max_gap_s,
                "a forward jump of the timestamps longer than this is skipped with a warning instead of ticked "
                "through [s]")
      ->capture_default_str()
      ->check(horizon::cli::number({"seconds", 0.0, 86400.0, true, "a day of recording time ticked through"}));
  c->add_flag("--print-config", o->print_config, "print the effective settings (preset first) and exit");
  c->add_option("--format", o->format, "override input format detection (default: detected)");
  c->add_option("--polarity-convention", o->polarity_convention,
                "what polarity 1 means in this recording: on_brighter | on_darker (refined mode's dark side)")
      ->capture_default_str();
  c->add_flag("--keep-going", o->keep_going, "resume after a corrupt record instead of stopping");
  horizon::cli::add_view_flags(c, o->view);
  c->add_option("--view-wait-s", o->view_wait_s,
                "with --view: start when the first viewer connects, waiting at most this long [s] (default 0: at "
                "once)")
      ->check(horizon::cli::number({"seconds", 0.0, 3600.0, false, "an hour is long enough to open a browser"}));
  horizon::cli::on_run(c, exit_code, [o] { return run(*o); });
}

HORIZON_REGISTER_COMMAND(setup_replay);

}  // namespace
