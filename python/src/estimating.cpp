// python/src/estimating.cpp — horizon.Estimator: the HorizonEstimator on NumPy events.
//
// The configuration is the `[estimator]` section of a daemon config: the keyword
// arguments are written as that TOML section and parsed by runtime::parse_config, so
// the keys, ranges and messages are the config file's. run() is the tick loop of
// `horizon replay` on an array: ticks on the whole tick periods at/after the first
// event, the events up to and including a tick time fed before that tick, one more
// tick after the last event; so its outputs are those of `horizon replay --log`.
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <mutex>

#include "common.hpp"
#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/estimate/hough_accumulator.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/units.hpp"

namespace horizon::python {

using namespace pybind11::literals;  // "name"_a
namespace {

using estimate::Estimate;
using units::kDegPerRad;

/// One tick as run() returns it (the fields of horizon.TICK_DTYPE).
struct TickRow {
  std::int64_t t = 0;
  double angle_deg = 0, rate_dps = 0, meas_angle_deg = 0;
  std::int32_t votes = 0, inliers = 0;
  std::uint8_t valid = 0, locked = 0, gated = 0, from_line_memory = 0, rate_bounded = 0;
  std::uint8_t ambiguous = 0, line_switch = 0;
  std::uint64_t window_size = 0, line_memory_size = 0, line_switches = 0;
  double fit_residual_px = 0, side_evidence = 0, polarity_offset_px = 0, meas_rate_dps = 0;
  double var_angle = 0, cov_angle_rate = 0, var_rate = 0;  ///< Kalman P [rad², rad²/s, rad²/s²]
};

py::dtype tick_dtype() {
  static auto* dt = new py::dtype(record_dtype({{"t", "<i8", offsetof(TickRow, t)},
                                                {"angle_deg", "<f8", offsetof(TickRow, angle_deg)},
                                                {"rate_dps", "<f8", offsetof(TickRow, rate_dps)},
                                                {"valid", "?", offsetof(TickRow, valid)},
                                                {"locked", "?", offsetof(TickRow, locked)},
                                                {"votes", "<i4", offsetof(TickRow, votes)},
                                                {"window_size", "<u8", offsetof(TickRow, window_size)},
                                                {"meas_angle_deg", "<f8", offsetof(TickRow, meas_angle_deg)},
                                                {"inliers", "<i4", offsetof(TickRow, inliers)},
                                                {"fit_residual_px", "<f8", offsetof(TickRow, fit_residual_px)},
                                                {"side_evidence", "<f8", offsetof(TickRow, side_evidence)},
                                                {"polarity_offset_px", "<f8", offsetof(TickRow, polarity_offset_px)},
                                                {"gated", "?", offsetof(TickRow, gated)},
                                                {"from_line_memory", "?", offsetof(TickRow, from_line_memory)},
                                                {"rate_bounded", "?", offsetof(TickRow, rate_bounded)},
                                                {"meas_rate_dps", "<f8", offsetof(TickRow, meas_rate_dps)},
                                                {"line_memory_size", "<u8", offsetof(TickRow, line_memory_size)},
                                                {"var_angle", "<f8", offsetof(TickRow, var_angle)},
                                                {"cov_angle_rate", "<f8", offsetof(TickRow, cov_angle_rate)},
                                                {"var_rate", "<f8", offsetof(TickRow, var_rate)},
                                                {"ambiguous", "?", offsetof(TickRow, ambiguous)},
                                                {"line_switch", "?", offsetof(TickRow, line_switch)},
                                                {"line_switches", "<u8", offsetof(TickRow, line_switches)}},
                                               sizeof(TickRow)));
  return *dt;
}

TickRow make_row(const Estimate& e, const std::array<double, 4>& p) {
  TickRow r;
  r.t = e.t_us;
  r.angle_deg = e.angle_rad * kDegPerRad;  // the expressions `horizon replay --log` prints
  r.rate_dps = e.rate_rad_s * kDegPerRad;
  r.valid = e.meas_valid;
  r.locked = e.locked;
  r.votes = e.votes;
  r.window_size = e.window_size;
  r.meas_angle_deg = e.meas_angle_rad * kDegPerRad;
  r.inliers = e.inliers;
  r.fit_residual_px = e.fit_residual_px;
  r.side_evidence = e.side_evidence;
  r.polarity_offset_px = e.polarity_offset_px;
  r.gated = e.gated;
  r.from_line_memory = e.from_line_memory;
  r.rate_bounded = e.rate_bounded;
  r.meas_rate_dps = e.meas_rate_rad_s * kDegPerRad;
  r.line_memory_size = e.line_memory_size;
  r.var_angle = p[0];
  r.cov_angle_rate = p[1];
  r.var_rate = p[3];
  r.ambiguous = e.ambiguous;
  r.line_switch = e.line_switch;
  r.line_switches = e.line_switches;
  return r;
}

/// The estimate of one tick(), as a Python object with attributes.
struct TickResult {
  Estimate est;
  std::array<double, 4> cov{};
};

/// A Python value as a TOML value (for the [estimator] section text).
std::string toml_value(const std::string& key, const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) {
    try {
      return std::to_string(v.cast<long long>());
    } catch (const py::cast_error&) {
      throw py::value_error("config key '" + key + "': integer out of range");
    }
  }
  if (py::isinstance<py::float_>(v)) {
    const double d = v.cast<double>();
    if (std::isnan(d)) return "nan";
    if (std::isinf(d)) return d > 0 ? "inf" : "-inf";
    std::string s = fmt::format("{:.17g}", d);
    if (s.find_first_of(".e") == std::string::npos) s += ".0";
    return s;
  }
  if (py::isinstance<py::str>(v)) {
    std::string out = "\"";
    for (const char c : v.cast<std::string>()) {
      if (c == '"' || c == '\\')
        out += std::string("\\") + c;
      else if (static_cast<unsigned char>(c) < 0x20)
        out += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
      else
        out += c;
    }
    return out + "\"";
  }
  throw py::type_error("config key '" + key + "': expected a bool, int, float or str, got " +
                       py::str(py::type::handle_of(v)).cast<std::string>());
}

class Estimator {
 public:
  Estimator(const std::string& mode, int width, int height, const py::dict& config) {
    std::string toml = "[estimator]\nmode = " + toml_value("mode", py::str(mode)) + "\n";
    for (const auto& [k, v] : config) {
      const std::string key = py::str(k).cast<std::string>();
      if (key == "mode") throw py::type_error("mode: given twice");
      toml += key + " = " + toml_value(key, v) + "\n";
    }
    if (width < 1 || width > 32767 || height < 1 || height > 32767)
      throw py::value_error("width, height: expected 1 … 32767 pixels, got " + std::to_string(width) + " x " +
                            std::to_string(height));
    try {
      estimate::EstimatorConfig cfg = runtime::parse_config(toml, "horizon.Estimator").estimator;
      cfg.geometry = {static_cast<std::uint16_t>(width), static_cast<std::uint16_t>(height)};
      est_ = std::make_unique<estimate::HorizonEstimator>(cfg);
    } catch (...) {
      rethrow_as_python(PyExc_ValueError);
    }
  }

  void feed(const py::array& events) {
    const auto ev = event_span(events, "events");
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lock(mu_);
    if (!ev.empty()) est_->on_packet(events::EventPacket{ev, events::kUnknownHostTime, packet_id_++});
  }

  TickResult tick(std::int64_t t_us, double input_accel_rad_s2) {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lock(mu_);
    TickResult r;
    r.est = est_->on_tick(t_us, input_accel_rad_s2);
    r.cov = est_->covariance();
    return r;
  }

  /// The replay tick loop over `events`; with final=False the tick phase carries on into the next call.
  py::array run(const py::array& events, double tick_hz, bool final) {
    const auto ev = event_span(events, "events");
    const std::int64_t tick_us = tick_period_us(tick_hz);
    std::vector<TickRow> rows;
    {
      py::gil_scoped_release nogil;
      std::lock_guard<std::mutex> lock(mu_);
      begin_run(tick_us);
      if (!ev.empty())
        rows.reserve(
            static_cast<std::size_t>(std::max<std::int64_t>(0, (ev.back().t_us - ev.front().t_us) / tick_us + 2)));
      run_span(ev, rows);
      if (final) finish_run(rows);
    }
    return owning_array(std::move(rows), tick_dtype());
  }

  /// The same loop over every batch left in a horizon.Reader, streamed in C++ (no
  /// Python call per batch, the GIL released throughout); ends with the final tick.
  /// A fault of the file raises ValueError with the reader's message.
  py::array run_reader(const py::object& reader, double tick_hz) {
    Reader* r = as_reader(reader);
    if (r == nullptr) throw py::type_error("run_reader: expected a horizon.Reader");
    const std::int64_t tick_us = tick_period_us(tick_hz);
    std::vector<TickRow> rows;
    std::string fault;
    try {
      py::gil_scoped_release nogil;
      std::lock_guard<std::mutex> lock(mu_);
      begin_run(tick_us);
      fault = drain_reader(*r, [&](std::span<const events::Event> ev) { run_span(ev, rows); });
      if (fault.empty()) finish_run(rows);
    } catch (...) {
      rethrow_as_python(PyExc_ValueError);
    }
    if (!fault.empty()) throw py::value_error(fault);
    return owning_array(std::move(rows), tick_dtype());
  }

  /// (counts[θ column, ρ bin], θ of each column [deg], ρ of each bin [px]).
  py::tuple hough() {
    std::lock_guard<std::mutex> lock(mu_);
    const estimate::HoughAccumulator& acc = est_->accumulator();
    const int nt = acc.theta_columns(), nr = acc.rho_bins();
    py::array_t<std::uint16_t> counts({static_cast<py::ssize_t>(nt), static_cast<py::ssize_t>(nr)});
    auto c = counts.mutable_unchecked<2>();
    {
      py::gil_scoped_release nogil;
      for (int k = 0; k < nt; ++k)
        for (int r = 0; r < nr; ++r) c(k, r) = static_cast<std::uint16_t>(acc.count(k, r));
    }
    py::array_t<double> theta(nt), rho(nr);
    for (int k = 0; k < nt; ++k) theta.mutable_at(k) = acc.theta_rad(k) * kDegPerRad;
    for (int r = 0; r < nr; ++r) rho.mutable_at(r) = acc.rho_px(r);
    return py::make_tuple(counts, theta, rho);
  }

  void reset() {
    std::lock_guard<std::mutex> lock(mu_);
    est_->reset();
    next_tick_ = kNoTick;
  }

  py::dict config() const {
    const estimate::EstimatorConfig& c = est_->config();
    const bool on_darker = c.polarity_convention == estimate::PolarityConvention::kOnDarker;
    return py::dict("mode"_a = c.mode == estimate::Mode::kPaper ? "paper" : "refined",
                    "window_events"_a = c.window_events, "window_us"_a = c.window_us, "rho_bin_px"_a = c.rho_bin_px,
                    "theta_bin_deg"_a = c.theta_bin_deg, "min_votes"_a = c.min_votes, "q_angle"_a = c.q_angle,
                    "q_rate"_a = c.q_rate, "r_meas"_a = c.r_meas, "gate_deg"_a = c.gate_deg,
                    "latency_compensation_us"_a = c.latency_compensation_us,
                    "polarity_disambiguation"_a = c.polarity_disambiguation,
                    "polarity_convention"_a = on_darker ? "on_darker" : "on_brighter", "hold_line"_a = c.hold_line,
                    "width"_a = c.geometry.width, "height"_a = c.geometry.height);
  }
  [[nodiscard]] const estimate::HorizonEstimator& est() const { return *est_; }

 private:
  static std::int64_t tick_period_us(double tick_hz) {
    if (!(tick_hz > 0 && tick_hz <= 1e6)) throw py::value_error("--rate-hz: expected 0 < rate ≤ 1e6");
    return static_cast<std::int64_t>(std::llround(1e6 / tick_hz));
  }

  // The tick loop, in pieces (under mu_, without the GIL).
  void begin_run(std::int64_t tick_us) {
    if (next_tick_ != kNoTick && tick_us != tick_us_)
      throw py::value_error("tick_hz changed in the middle of a run (finish it with final=True first)");
    tick_us_ = tick_us;
  }
  void tick_into(std::int64_t t, std::vector<TickRow>& rows) {
    const Estimate e = est_->on_tick(t);  // before covariance(): the P of this tick
    rows.push_back(make_row(e, est_->covariance()));
  }
  /// Feeds `ev`, each tick period's events as one packet, ticking at every period it passes.
  void run_span(std::span<const events::Event> ev, std::vector<TickRow>& rows) {
    std::size_t i = 0;
    if (!ev.empty() && next_tick_ == kNoTick) {
      next_tick_ = (ev.front().t_us / tick_us_) * tick_us_;
      if (next_tick_ < ev.front().t_us) next_tick_ += tick_us_;
    }
    while (i < ev.size()) {
      std::size_t j = i;
      while (j < ev.size() && ev[j].t_us <= next_tick_) ++j;
      if (j > i) est_->on_packet(events::EventPacket{ev.subspan(i, j - i), events::kUnknownHostTime, packet_id_++});
      if (j == ev.size()) break;
      while (ev[j].t_us > next_tick_) {
        tick_into(next_tick_, rows);
        next_tick_ += tick_us_;
      }
      i = j;
    }
  }
  void finish_run(std::vector<TickRow>& rows) {
    if (next_tick_ == kNoTick) return;
    tick_into(next_tick_, rows);  // the last, partial period
    next_tick_ = kNoTick;
  }

  static constexpr std::int64_t kNoTick = std::numeric_limits<std::int64_t>::min();
  std::mutex mu_;
  std::unique_ptr<estimate::HorizonEstimator> est_;
  std::uint64_t packet_id_ = 0;
  std::int64_t next_tick_ = kNoTick, tick_us_ = 0;
};

}  // namespace

void bind_estimator(py::module_& m) {
  m.attr("TICK_DTYPE") = tick_dtype();
  py::class_<TickResult>(m, "Estimate", "The estimate of one tick (Estimator.tick()).")
      .def_property_readonly("t_us", [](const TickResult& r) { return r.est.t_us; })
      .def_property_readonly("angle_deg", [](const TickResult& r) { return r.est.angle_rad * kDegPerRad; })
      .def_property_readonly("rate_dps", [](const TickResult& r) { return r.est.rate_rad_s * kDegPerRad; })
      .def_property_readonly("angle_rad", [](const TickResult& r) { return r.est.angle_rad; })
      .def_property_readonly("rate_rad_s", [](const TickResult& r) { return r.est.rate_rad_s; })
      .def_property_readonly("valid", [](const TickResult& r) { return r.est.meas_valid; })
      .def_property_readonly("locked", [](const TickResult& r) { return r.est.locked; })
      .def_property_readonly("votes", [](const TickResult& r) { return r.est.votes; })
      .def_property_readonly("window_size", [](const TickResult& r) { return r.est.window_size; })
      .def_property_readonly("meas_angle_deg", [](const TickResult& r) { return r.est.meas_angle_rad * kDegPerRad; })
      .def_property_readonly("inliers", [](const TickResult& r) { return r.est.inliers; })
      .def_property_readonly("fit_residual_px", [](const TickResult& r) { return r.est.fit_residual_px; })
      .def_property_readonly("side_evidence", [](const TickResult& r) { return r.est.side_evidence; })
      .def_property_readonly("polarity_offset_px", [](const TickResult& r) { return r.est.polarity_offset_px; })
      .def_property_readonly("gated", [](const TickResult& r) { return r.est.gated; })
      .def_property_readonly("from_line_memory", [](const TickResult& r) { return r.est.from_line_memory; })
      .def_property_readonly("rate_bounded", [](const TickResult& r) { return r.est.rate_bounded; })
      .def_property_readonly("meas_rate_dps", [](const TickResult& r) { return r.est.meas_rate_rad_s * kDegPerRad; })
      .def_property_readonly("line_memory_size", [](const TickResult& r) { return r.est.line_memory_size; })
      .def_property_readonly("ambiguous", [](const TickResult& r) { return r.est.ambiguous; })
      .def_property_readonly("line_switch", [](const TickResult& r) { return r.est.line_switch; })
      .def_property_readonly("line_switches", [](const TickResult& r) { return r.est.line_switches; })
      .def_property_readonly("covariance",
                             [](const TickResult& r) {
                               py::array_t<double> a({2, 2});
                               auto m2 = a.mutable_unchecked<2>();
                               m2(0, 0) = r.cov[0];
                               m2(0, 1) = r.cov[1];
                               m2(1, 0) = r.cov[2];
                               m2(1, 1) = r.cov[3];
                               return a;
                             })
      .def("__repr__", [](const TickResult& r) {
        return fmt::format("Estimate(t_us={}, angle_deg={:.4f}, rate_dps={:.3f}, valid={}, locked={}, votes={})",
                           r.est.t_us, r.est.angle_rad * kDegPerRad, r.est.rate_rad_s * kDegPerRad,
                           r.est.meas_valid ? "True" : "False", r.est.locked ? "True" : "False", r.est.votes);
      });
  py::class_<Estimator>(m, "_Estimator")
      .def(py::init<const std::string&, int, int, const py::dict&>(), py::arg("mode"), py::arg("width"),
           py::arg("height"), py::arg("config"))
      .def("feed", &Estimator::feed, py::arg("events"))
      .def("tick", &Estimator::tick, py::arg("t_us"), py::arg("input_accel_rad_s2") = 0.0)
      .def("run", &Estimator::run, py::arg("events"), py::arg("tick_hz"), py::arg("final"))
      .def("run_reader", &Estimator::run_reader, py::arg("reader"), py::arg("tick_hz"))
      .def("hough", &Estimator::hough)
      .def("reset", &Estimator::reset)
      .def_property_readonly("config", &Estimator::config)
      .def_property_readonly("dropped_out_of_sensor",
                             [](const Estimator& e) { return e.est().dropped_out_of_sensor(); })
      .def_property_readonly("dropped_out_of_order", [](const Estimator& e) { return e.est().dropped_out_of_order(); })
      .def_property_readonly("side_flips", [](const Estimator& e) { return e.est().side_flips(); })
      .def_property_readonly("line_switches", [](const Estimator& e) { return e.est().line_switches(); });
}

}  // namespace horizon::python
