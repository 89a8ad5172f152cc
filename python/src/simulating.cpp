// python/src/simulating.cpp — horizon.simulate(): `horizon sim` returning arrays.
//
// The settings are built as `horizon sim` builds them (defaults → config TOML →
// options, finalised by the same cli::load_sim_toml / finalize_sim_settings, with
// the flags' checks and messages), then runtime::SimLoop runs with the GIL
// released. Returned: the events the estimator received (and the packets they came
// in), every TickRecord as the per-tick log (the columns of `horizon sim --log`),
// the truth columns, and the summary of `horizon sim --json`.
#include <chrono>
#include <optional>

#include "common.hpp"
#include "flag_values.hpp"
#include "horizon/runtime/sim_loop.hpp"
#include "horizon/runtime/sim_scenario.hpp"
#include "sim_config.hpp"

namespace horizon::python {
namespace {

struct LogRow {
  std::int64_t t = 0;
  double est_angle_deg = 0, est_rate_dps = 0;
  std::uint8_t meas_valid = 0, locked = 0;
  std::int32_t votes = 0;
  std::uint64_t window_size = 0;
  double true_angle_deg = 0, true_rate_dps = 0, error_deg = 0, ref_angle_deg = 0, torque_nm = 0, duty0 = 0, duty1 = 0,
         encoder_angle_deg = 0, feedback_angle_deg = 0;
  std::uint64_t events = 0;
};

struct PacketRow {
  std::int64_t arrival_ns = 0;
  std::uint64_t first = 0, count = 0;
};

py::dtype record_dtype(std::initializer_list<std::tuple<const char*, const char*, std::size_t>> fields,
                       std::size_t itemsize) {
  py::list names, formats, offsets;
  for (const auto& [n, f, o] : fields) {
    names.append(n);
    formats.append(f);
    offsets.append(o);
  }
  py::dict d;
  d["names"] = names;
  d["formats"] = formats;
  d["offsets"] = offsets;
  d["itemsize"] = itemsize;
  return py::dtype::from_args(d);
}

py::dtype log_dtype() {
  static auto* dt = new py::dtype(record_dtype({{"t", "<i8", offsetof(LogRow, t)},
                                                {"est_angle_deg", "<f8", offsetof(LogRow, est_angle_deg)},
                                                {"est_rate_dps", "<f8", offsetof(LogRow, est_rate_dps)},
                                                {"meas_valid", "?", offsetof(LogRow, meas_valid)},
                                                {"locked", "?", offsetof(LogRow, locked)},
                                                {"votes", "<i4", offsetof(LogRow, votes)},
                                                {"window_size", "<u8", offsetof(LogRow, window_size)},
                                                {"true_angle_deg", "<f8", offsetof(LogRow, true_angle_deg)},
                                                {"true_rate_dps", "<f8", offsetof(LogRow, true_rate_dps)},
                                                {"error_deg", "<f8", offsetof(LogRow, error_deg)},
                                                {"ref_angle_deg", "<f8", offsetof(LogRow, ref_angle_deg)},
                                                {"torque_nm", "<f8", offsetof(LogRow, torque_nm)},
                                                {"duty0", "<f8", offsetof(LogRow, duty0)},
                                                {"duty1", "<f8", offsetof(LogRow, duty1)},
                                                {"encoder_angle_deg", "<f8", offsetof(LogRow, encoder_angle_deg)},
                                                {"feedback_angle_deg", "<f8", offsetof(LogRow, feedback_angle_deg)},
                                                {"events", "<u8", offsetof(LogRow, events)}},
                                               sizeof(LogRow)));
  return *dt;
}

py::dtype packet_dtype() {
  static auto* dt = new py::dtype(record_dtype({{"arrival_ns", "<i8", offsetof(PacketRow, arrival_ns)},
                                                {"first", "<u8", offsetof(PacketRow, first)},
                                                {"count", "<u8", offsetof(PacketRow, count)}},
                                               sizeof(PacketRow)));
  return *dt;
}

struct SimOptions {
  std::string scenario = "step";
  std::optional<std::string> mode, loop, feedback, transport, fc, config;
  std::optional<double> max_rate_dps, amplitude_deg, freq_hz, duration_s, extra_delay_us, speed_bin_dps;
  std::optional<std::uint64_t> seed;
};

/// `horizon sim`'s settings: defaults → config TOML → options, finalised (UsageError / InputError).
cli::SimSettings sim_settings(const SimOptions& fl) {
  using cli::at_least;
  using cli::choose;
  cli::SimSettings st;
  try {
    st.scenario.scenario = runtime::parse_scenario(fl.scenario);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--scenario: ") + e.what());
  }
  // As horizon sim without --preset: the best preset first (a config file's sim.preset replaces it), then the file.
  cli::apply_sim_preset(st, runtime::Preset::kBest);
  if (fl.config) cli::load_sim_toml(*fl.config, st);
  if (fl.mode)
    st.loop.estimator.mode = choose<estimate::Mode>(
        "--mode", *fl.mode, {{"paper", estimate::Mode::kPaper}, {"refined", estimate::Mode::kRefined}});
  if (fl.loop)
    st.scenario.loop = choose<runtime::SimLoopKind>(
        "--loop", *fl.loop, {{"estimate", runtime::SimLoopKind::kEstimate}, {"closed", runtime::SimLoopKind::kClosed}});
  if (fl.feedback)
    st.loop.feedback = choose<runtime::SimFeedback>(
        "--feedback", *fl.feedback,
        {{"vision", runtime::SimFeedback::kVision}, {"encoder", runtime::SimFeedback::kEncoder}});
  if (fl.fc) st.loop.firmware_in_loop = choose<bool>("--fc", *fl.fc, {{"delayed", false}, {"firmware", true}});
  if (fl.transport)
    st.loop.transport = choose<sim::TransportConfig>("--transport", *fl.transport,
                                                     {{"low-latency", sim::TransportConfig::low_latency()},
                                                      {"paper-era", sim::TransportConfig::paper_era()},
                                                      {"low_latency", sim::TransportConfig::low_latency()},
                                                      {"paper_era", sim::TransportConfig::paper_era()}});
  if (fl.max_rate_dps) st.scenario.max_rate_dps = at_least("--max-rate-dps", *fl.max_rate_dps, 0.0);
  if (fl.amplitude_deg) st.scenario.amplitude_deg = at_least("--amplitude-deg", *fl.amplitude_deg, 0.0);
  if (fl.freq_hz) st.scenario.freq_hz = at_least("--freq-hz", *fl.freq_hz, 0.0);
  if (fl.duration_s) st.scenario.duration_s = at_least("--duration-s", *fl.duration_s, 0.0, true);
  if (fl.extra_delay_us) st.loop.extra_delay_us = at_least("--extra-delay-us", *fl.extra_delay_us, 0.0);
  if (fl.speed_bin_dps) st.loop.speed_bin_dps = at_least("--speed-bin-dps", *fl.speed_bin_dps, 0.0, true);
  if (fl.seed) st.loop.seed = *fl.seed;
  cli::finalize_sim_settings(st);
  return st;
}

py::dict summary_dict(const runtime::SimSummary& s, const cli::SimSettings& cfg) {
  // As horizon sim: a bin of fewer than 20 ticks is not reported; it is listed as too few.
  constexpr std::size_t kMinBinTicks = 20;
  py::list bins, too_few;
  for (const auto& b : s.rmse_by_speed) {
    py::dict d;
    d["speed_dps"] = b.speed_dps;
    if (b.ticks < kMinBinTicks) {
      d["ticks"] = b.ticks;
      too_few.append(d);
      continue;
    }
    d["rmse_deg"] = b.rmse_deg;
    d["ticks"] = b.ticks;
    bins.append(d);
  }
  py::dict j;
  j["ticks"] = s.ticks;
  j["valid_fraction"] = s.valid_fraction;
  j["locked_fraction"] = s.locked_fraction;
  j["rmse_deg"] = s.rmse_deg;
  j["max_abs_error_deg"] = s.max_abs_error_deg;
  j["rmse_by_speed"] = bins;
  j["rmse_by_speed_too_few"] = too_few;
  j["events"] = s.events;
  j["packets"] = s.packets;
  j["wall_s"] = s.wall_s;
  j["scenario"] = std::string(runtime::scenario_name(cfg.scenario.scenario));
  j["mode"] = cfg.loop.estimator.mode == estimate::Mode::kPaper ? "paper" : "refined";
  j["preset"] = cfg.preset ? std::string(runtime::to_string(*cfg.preset)) : std::string("none");
  j["trigger"] = "tick";
  j["loop"] = cfg.loop.loop == runtime::SimLoopKind::kClosed ? "closed" : "estimate";
  j["feedback"] = cfg.loop.feedback == runtime::SimFeedback::kVision ? "vision" : "encoder";
  j["duration_s"] = cfg.loop.duration_s;
  j["seed"] = cfg.loop.seed;
  j["scene"] = cfg.scene.scene;
  j["distractor"] = cfg.scene.distractor;
  j["line_switches"] = s.line_switches;
  j["side_flips"] = s.side_flips;
  if (cfg.loop.loop == runtime::SimLoopKind::kClosed) {
    j["tracking_rmse_deg"] = s.tracking_rmse_deg;
    j["final_error_deg"] = s.final_error_deg;
    if (s.settling_time_s != -1.0 || cfg.loop.reference.kind == sim::ProfileKind::kStep)
      j["settling_time_s"] = s.settling_time_s;
  }
  return j;
}

py::dict simulate(const SimOptions& o, bool keep_events) {
  std::vector<LogRow> log;
  std::vector<events::Event> evs;
  std::vector<PacketRow> packets;
  runtime::SimSummary sum;
  cli::SimSettings st;
  try {
    py::gil_scoped_release nogil;
    st = sim_settings(o);
    runtime::SimLoop loop(st.loop);
    if (keep_events)
      loop.set_packet_observer([&](const events::EventPacket& p) {
        packets.push_back({p.arrival_ns, evs.size(), p.size()});
        evs.insert(evs.end(), p.events.begin(), p.events.end());
      });
    log.reserve(static_cast<std::size_t>(st.loop.duration_s * st.loop.tick_hz) + 2);
    const auto wall0 = std::chrono::steady_clock::now();
    sum = loop.run([&log](const runtime::TickRecord& r) {
      log.push_back({r.t_us, r.est_angle_deg, r.est_rate_dps, r.meas_valid, r.locked, r.votes, r.window_size,
                     r.true_angle_deg, r.true_rate_dps, r.error_deg, r.angle_des_deg, r.torque_nm, r.duty0, r.duty1,
                     r.encoder_angle_deg, r.feedback_angle_deg, r.events});
    });
    sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  } catch (...) {
    rethrow_as_python(PyExc_ValueError);
  }
  py::dict r;
  py::array logs = owning_array(std::move(log), log_dtype());
  r["log"] = logs;
  py::dict truth;
  truth["t"] = logs[py::str("t")];
  truth["angle_deg"] = logs[py::str("true_angle_deg")];
  truth["rate_dps"] = logs[py::str("true_rate_dps")];
  r["truth"] = truth;
  if (keep_events) {
    r["events"] = owning_array(std::move(evs), event_dtype());
    r["packets"] = owning_array(std::move(packets), packet_dtype());
  } else {
    r["events"] = py::none();
    r["packets"] = py::none();
  }
  r["summary"] = summary_dict(sum, st);
  return r;
}

}  // namespace

void bind_simulator(py::module_& m) {
  m.def(
      "_simulate",
      [](const std::string& scenario, std::optional<std::string> mode, std::optional<std::string> loop,
         std::optional<std::string> feedback, std::optional<std::string> fc, std::optional<std::string> transport,
         std::optional<double> max_rate_dps, std::optional<double> amplitude_deg, std::optional<double> freq_hz,
         std::optional<double> duration_s, std::optional<std::int64_t> seed, std::optional<double> extra_delay_us,
         std::optional<double> speed_bin_dps, std::optional<std::string> config, bool events) {
        SimOptions o;
        o.scenario = scenario;
        o.mode = std::move(mode);
        o.loop = std::move(loop);
        o.feedback = std::move(feedback);
        o.fc = std::move(fc);
        o.transport = std::move(transport);
        o.max_rate_dps = max_rate_dps;
        o.amplitude_deg = amplitude_deg;
        o.freq_hz = freq_hz;
        o.duration_s = duration_s;
        if (seed) {
          if (*seed < 0) throw py::value_error("--seed: expected an integer ≥ 0, got " + std::to_string(*seed));
          o.seed = static_cast<std::uint64_t>(*seed);
        }
        o.extra_delay_us = extra_delay_us;
        o.speed_bin_dps = speed_bin_dps;
        o.config = std::move(config);
        return simulate(o, events);
      },
      py::arg("scenario"), py::arg("mode"), py::arg("loop"), py::arg("feedback"), py::arg("fc"), py::arg("transport"),
      py::arg("max_rate_dps"), py::arg("amplitude_deg"), py::arg("freq_hz"), py::arg("duration_s"), py::arg("seed"),
      py::arg("extra_delay_us"), py::arg("speed_bin_dps"), py::arg("config"), py::arg("events"));
}

}  // namespace horizon::python
