// python/src/analysis.cpp — horizon.load_trace() and the experiment fits on arrays.
//
// load_trace: runtime::read_chrome_trace + compute_budget, the numbers of
// `horizon trace --json` (µs) as a dict of arrays, plus the spans themselves.
// The fits are the analysis layer's: fit_bode, fit_pd_loop, fit_phase_delay,
// fit_delay_from_rmse, inertia_from_pd, inertia_from_third_order; each returns a dict.
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <utility>

#include "common.hpp"
#include "flag_values.hpp"
#include "horizon/analysis/bode_fit.hpp"
#include "horizon/analysis/delay_regression.hpp"
#include "horizon/analysis/inertia.hpp"
#include "horizon/runtime/trace_export.hpp"

namespace horizon::python {

using namespace pybind11::literals;  // "name"_a
namespace {

using DArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::span<const double> span_of(const DArray& a, const char* what) {
  if (a.ndim() != 1) throw py::value_error(std::string(what) + ": expected a 1-D array");
  return {a.data(), static_cast<std::size_t>(a.size())};
}

py::dict stats_dict(const std::vector<runtime::LatencyStats>& v) {
  const auto n = static_cast<py::ssize_t>(v.size());
  py::list names;
  py::array_t<std::uint64_t> count(n);
  py::array_t<double> p50(n), p90(n), p99(n), p999(n), mx(n), mean(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto& s = v[static_cast<std::size_t>(i)];
    names.append(s.name);
    count.mutable_at(i) = s.count;
    p50.mutable_at(i) = s.p50_ns / 1e3;  // the µs of budget_json()
    p90.mutable_at(i) = s.p90_ns / 1e3;
    p99.mutable_at(i) = s.p99_ns / 1e3;
    p999.mutable_at(i) = s.p999_ns / 1e3;
    mx.mutable_at(i) = s.max_ns / 1e3;
    mean.mutable_at(i) = s.mean_ns / 1e3;
  }
  py::dict d("name"_a = py::array(names), "count"_a = count, "p50_us"_a = p50, "p90_us"_a = p90, "p99_us"_a = p99,
             "p999_us"_a = p999, "max_us"_a = mx, "mean_us"_a = mean);
  return d;
}

py::dict load_trace(const std::string& path) {
  runtime::TraceMeta meta;
  std::vector<runtime::Span> spans;
  runtime::LatencyBudget b;
  try {
    py::gil_scoped_release nogil;
    spans = runtime::read_chrome_trace(path, &meta);
    b = runtime::compute_budget(spans);
  } catch (const std::runtime_error& e) {
    std::error_code ec;
    PyErr_SetString(std::filesystem::exists(path, ec) ? PyExc_ValueError : PyExc_FileNotFoundError, e.what());
    throw py::error_already_set();
  } catch (...) {
    rethrow_as_python(PyExc_ValueError);
  }
  py::dict d("stages"_a = stats_dict(b.stages), "end_to_end"_a = stats_dict(b.end_to_end), "packets"_a = b.packets,
             "commands"_a = b.commands, "mapping_valid"_a = b.mapping_valid, "drift_ppm"_a = b.drift_ppm);
  py::dict m;
  m["backend"] = meta.backend;
  m["trigger"] = meta.trigger;
  m["camera"] = meta.camera;
  m["overwritten"] = meta.overwritten;
  d["meta"] = m;
  // The spans, one column each.
  const auto n = static_cast<py::ssize_t>(spans.size());
  py::array_t<std::int64_t> begin(n), payload(n);
  py::array_t<std::uint32_t> dur(n);
  py::array_t<std::uint8_t> kind(n), id(n);
  py::array_t<std::uint64_t> packet(n);
  py::list stage;
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto& s = spans[static_cast<std::size_t>(i)];
    begin.mutable_at(i) = s.begin_ns;
    dur.mutable_at(i) = s.duration_ns;
    kind.mutable_at(i) = s.kind;
    id.mutable_at(i) = s.id;
    packet.mutable_at(i) = s.packet_id;
    payload.mutable_at(i) = s.payload;
    stage.append(s.kind == 0 && s.id < static_cast<std::uint8_t>(runtime::Stage::kCount)
                     ? std::string(runtime::stage_name(static_cast<runtime::Stage>(s.id)))
                     : std::string());
  }
  py::dict sp;
  sp["begin_ns"] = begin;
  sp["duration_ns"] = dur;
  sp["kind"] = kind;
  sp["id"] = id;
  sp["stage"] = py::array(stage);
  sp["packet_id"] = packet;
  sp["payload"] = payload;
  d["spans"] = sp;
  return d;
}

std::vector<analysis::BodePoint> bode_points(const DArray& omega, const DArray& gain_db, const DArray& phase_deg,
                                             const std::optional<DArray>& weight) {
  const auto w = span_of(omega, "omega_rad_s"), g = span_of(gain_db, "gain_db"), p = span_of(phase_deg, "phase_deg");
  if (g.size() != w.size() || p.size() != w.size())
    throw py::value_error("omega_rad_s, gain_db, phase_deg: expected arrays of one length, got " +
                          std::to_string(w.size()) + ", " + std::to_string(g.size()) + ", " + std::to_string(p.size()));
  std::span<const double> wt;
  if (weight) {
    wt = span_of(*weight, "weight");
    if (wt.size() != w.size()) throw py::value_error("weight: expected one weight per point");
  }
  std::vector<analysis::BodePoint> pts(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) pts[i] = {w[i], g[i], p[i], wt.empty() ? 1.0 : wt[i]};
  return pts;
}

py::dict model_dict(const analysis::ThirdOrderDelay& m) {
  py::dict d("gain"_a = m.gain, "wn_rad_s"_a = m.wn_rad_s, "zeta"_a = m.zeta, "t_pole_s"_a = m.t_pole_s,
             "delay_s"_a = m.delay_s, "zero_s"_a = m.zero_s);
  return d;
}

analysis::BodeFitOptions fit_options(double phase_weight, std::optional<double> fixed_gain, bool fit_pole,
                                     double zero_s, int starts, std::uint64_t seed) {
  analysis::BodeFitOptions o;
  o.phase_weight = phase_weight;
  o.fit_gain = !fixed_gain.has_value();
  o.fixed_gain = fixed_gain.value_or(1.0);
  o.fit_pole = fit_pole;
  o.zero_s = zero_s;
  o.starts = starts;
  o.seed = seed;
  return o;
}

template <class F>
auto guarded(F&& f) {
  try {
    py::gil_scoped_release nogil;
    return f();
  } catch (...) {
    rethrow_as_python(PyExc_ValueError);
  }
}

}  // namespace

void bind_analysis(py::module_& m) {
  m.def("_load_trace", &load_trace, py::arg("path"));
  m.def(
      "_fit_bode",
      [](const DArray& omega, const DArray& gain_db, const DArray& phase_deg, const std::optional<DArray>& weight,
         double phase_weight, std::optional<double> fixed_gain, bool fit_pole, double zero_s, int starts,
         std::uint64_t seed) {
        const auto pts = bode_points(omega, gain_db, phase_deg, weight);
        const auto o = fit_options(phase_weight, fixed_gain, fit_pole, zero_s, starts, seed);
        const analysis::BodeFit f = guarded([&] { return analysis::fit_bode(pts, o); });
        py::dict d = model_dict(f.model);
        d["cost"] = f.cost;
        d["mean_abs_gain_db"] = f.mean_abs_gain_db;
        d["mean_abs_phase_deg"] = f.mean_abs_phase_deg;
        d["evals"] = f.evals;
        return d;
      },
      py::arg("omega_rad_s"), py::arg("gain_db"), py::arg("phase_deg"), py::arg("weight"), py::arg("phase_weight"),
      py::arg("fixed_gain"), py::arg("fit_pole"), py::arg("zero_s"), py::arg("starts"), py::arg("seed"));
  m.def(
      "_fit_pd_loop",
      [](const DArray& omega, const DArray& gain_db, const DArray& phase_deg, const std::optional<DArray>& weight,
         double kp, double kd, bool rate_feedforward, double phase_weight, int starts, std::uint64_t seed) {
        const auto pts = bode_points(omega, gain_db, phase_deg, weight);
        const auto o = fit_options(phase_weight, std::nullopt, true, 0.0, starts, seed);
        const analysis::PdLoopFit f = guarded([&] { return analysis::fit_pd_loop(pts, kp, kd, o, rate_feedforward); });
        py::dict d("kp"_a = f.model.kp, "kd"_a = f.model.kd, "inertia_kg_m2"_a = f.model.inertia_kg_m2,
                   "motor_tau_s"_a = f.model.motor_tau_s, "delay_s"_a = f.model.delay_s,
                   "rate_feedforward"_a = f.model.rate_feedforward, "cost"_a = f.cost,
                   "mean_abs_gain_db"_a = f.mean_abs_gain_db, "mean_abs_phase_deg"_a = f.mean_abs_phase_deg,
                   "evals"_a = f.evals);
        return d;
      },
      py::arg("omega_rad_s"), py::arg("gain_db"), py::arg("phase_deg"), py::arg("weight"), py::arg("kp"), py::arg("kd"),
      py::arg("rate_feedforward"), py::arg("phase_weight"), py::arg("starts"), py::arg("seed"));
  m.def(
      "unwrap_phase_deg",
      [](const DArray& phase_deg) {
        const auto p = span_of(phase_deg, "phase_deg");
        std::vector<double> u = analysis::unwrap_phase_deg(p);
        return py::array_t<double>(static_cast<py::ssize_t>(u.size()), u.data());
      },
      py::arg("phase_deg"),
      "Unwraps a phase sequence [deg] ordered by frequency (steps < 180°; the first point in (−180, 180]).");
  m.def(
      "_fit_phase_delay",
      [](const DArray& omega, const DArray& phase_deg, const DArray& sigma) {
        const auto w = span_of(omega, "omega_rad_s"), p = span_of(phase_deg, "phase_deg"),
                   s = span_of(sigma, "phase_sigma_deg");
        const analysis::PhaseDelayFit f = guarded([&] { return analysis::fit_phase_delay(w, p, s); });
        py::dict d("delay_s"_a = f.delay_s, "delay_stderr_s"_a = f.delay_stderr_s, "chi2_per_dof"_a = f.chi2_per_dof,
                   "n"_a = f.n);
        return d;
      },
      py::arg("omega_rad_s"), py::arg("phase_deg"), py::arg("phase_sigma_deg"));
  m.def(
      "_fit_delay_from_rmse",
      [](const DArray& speed, const DArray& rmse, const std::string& axis, const std::string& model, double floor_ratio,
         double min_speed) {
        const auto v = span_of(speed, "speed"), r = span_of(rmse, "rmse");
        if (v.size() != r.size()) throw py::value_error("speed, rmse: expected arrays of one length");
        analysis::DelayFitOptions o;
        guarded([&] {  // the CLI's choices and messages
          o.axis = cli::choose<analysis::SpeedAxis>("axis", axis,
                                                    {{"constant", analysis::SpeedAxis::kConstantOrRms},
                                                     {"mean_abs_sine", analysis::SpeedAxis::kMeanAbsSinusoid}});
          o.model = cli::choose<analysis::DelayModel>(
              "model", model,
              {{"linear", analysis::DelayModel::kLinear}, {"quadrature", analysis::DelayModel::kQuadrature}});
          return 0;
        });
        o.floor_ratio = floor_ratio;
        o.min_speed = min_speed;
        std::vector<analysis::SpeedRmsePoint> pts(v.size());
        for (std::size_t i = 0; i < v.size(); ++i) pts[i] = {v[i], r[i], 0};
        const analysis::DelayFit f = guarded([&] { return analysis::fit_delay_from_rmse(pts, o); });
        py::dict d("ok"_a = f.ok, "floor"_a = f.floor, "intercept"_a = f.intercept, "delay_s"_a = f.delay_s,
                   "delay_stderr_s"_a = f.delay_stderr_s, "r2"_a = f.r2, "n_used"_a = f.n_used);
        py::array_t<bool> used(static_cast<py::ssize_t>(f.used.size()));
        for (std::size_t i = 0; i < f.used.size(); ++i) used.mutable_at(static_cast<py::ssize_t>(i)) = f.used[i];
        d["used"] = used;
        return d;
      },
      py::arg("speed"), py::arg("rmse"), py::arg("axis"), py::arg("model"), py::arg("floor_ratio"),
      py::arg("min_speed"));
  m.def(
      "inertia_from_pd",
      [](double kp, double kd, double wn_rad_s) {
        const analysis::PdInertia r = guarded([&] { return analysis::inertia_from_pd(kp, kd, wn_rad_s); });
        py::dict d("wn_rad_s"_a = r.wn_rad_s, "tau_s"_a = r.tau_s, "inertia_kg_m2"_a = r.inertia_kg_m2,
                   "zeta_implied"_a = r.zeta_implied);
        return d;
      },
      py::arg("kp"), py::arg("kd"), py::arg("wn_rad_s"),
      "Inertia of a PD loop on a pure inertia from its natural frequency: J = kp/ωn², τ = 1/ωn, ζ = kd·ωn/(2·kp).\n"
      "Raises ValueError if kp ≤ 0 or ωn ≤ 0.");
  m.def(
      "inertia_from_third_order",
      [](double kp, double wn_rad_s, double zeta, double t_pole_s) {
        const analysis::ThirdOrderInertia r =
            guarded([&] { return analysis::inertia_from_third_order(kp, wn_rad_s, zeta, t_pole_s); });
        py::dict d("inertia_kg_m2"_a = r.inertia_kg_m2, "motor_tau_s"_a = r.motor_tau_s, "kd_implied"_a = r.kd_implied);
        return d;
      },
      py::arg("kp"), py::arg("wn_rad_s"), py::arg("zeta"), py::arg("t_pole_s"),
      "J, the motor lag τm and the implied kd from a third-order Bode fit (ωn, ζ, T) of a PD loop without rate\n"
      "feed-forward: J = kp·(1 + 2ζωn·T)/ωn², τm = T/(1 + 2ζωn·T), kd = kp·(2ζ/ωn + T). Raises ValueError if\n"
      "kp ≤ 0, ωn ≤ 0, ζ < 0 or T < 0.");
}

}  // namespace horizon::python
