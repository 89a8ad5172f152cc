// python/src/simulating.cpp — horizon.simulate(): `horizon sim` returning arrays.
//
// The settings are built by `horizon sim`'s own cli::sim_settings (defaults → preset →
// config TOML → options, finalised and checked, with the flags' messages), then
// runtime::SimLoop runs with the GIL released; the summary is cli::sim_summary_json's. Returned: the events the
// estimator received (and the packets they came in), every TickRecord as the per-tick log (the columns of `horizon sim
// --log`), the truth columns, and the summary of `horizon sim --json`.
#include <chrono>
#include <optional>

#include "common.hpp"
#include "flag_values.hpp"
#include "horizon/runtime/sim_loop.hpp"
#include "horizon/runtime/sim_scenario.hpp"
#include "sim_config.hpp"

namespace horizon::python {

using namespace pybind11::literals;  // "name"_a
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

// A JSON value as the Python object json.loads would give, NaN and infinities kept as floats.
py::object to_python(const nlohmann::json& j) {
  using V = nlohmann::json::value_t;
  switch (j.type()) {
    case V::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = to_python(v);
      return d;
    }
    case V::array: {
      py::list l;
      for (const auto& v : j) l.append(to_python(v));
      return l;
    }
    case V::string: return py::str(j.get<std::string>());
    case V::boolean: return py::bool_(j.get<bool>());
    case V::number_integer: return py::int_(j.get<std::int64_t>());
    case V::number_unsigned: return py::int_(j.get<std::uint64_t>());
    case V::number_float: return py::float_(j.get<double>());
    default: return py::none();
  }
}

py::dict simulate(const cli::SimOptions& o, bool keep_events) {
  std::vector<LogRow> log;
  std::vector<events::Event> evs;
  std::vector<PacketRow> packets;
  runtime::SimSummary sum;
  cli::SimSettings st;
  try {
    py::gil_scoped_release nogil;
    st = cli::sim_settings(o);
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
  r["summary"] = to_python(cli::sim_summary_json(sum, st));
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
        cli::SimOptions o;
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
        if (config) o.config_path = *config;
        return simulate(o, events);
      },
      py::arg("scenario"), py::arg("mode"), py::arg("loop"), py::arg("feedback"), py::arg("fc"), py::arg("transport"),
      py::arg("max_rate_dps"), py::arg("amplitude_deg"), py::arg("freq_hz"), py::arg("duration_s"), py::arg("seed"),
      py::arg("extra_delay_us"), py::arg("speed_bin_dps"), py::arg("config"), py::arg("events"));
}

}  // namespace horizon::python
