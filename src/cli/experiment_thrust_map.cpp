// src/cli/experiment_thrust_map.cpp — `horizon experiment thrust-map`: fit load-cell data.
//
// Reads a CSV of (duty, thrust) samples (columns `duty`, `thrust_n` or
// `thrust_g`, optional `rotor` 0/1), fits the per-rotor quadratic and prints
// (or writes) the `[thrust_map]` section of the daemon config.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "experiment_common.hpp"
#include "guarded.hpp"
#include "horizon/analysis/thrust_map_fit.hpp"
#include "horizon/control/thrust_map.hpp"

namespace horizon::cli::exp {
namespace {

struct ThrustData {
  std::map<int, std::vector<analysis::ThrustSample>> by_rotor;  ///< -1 = no rotor column
};

/// The columns of the header row.
struct ThrustColumns {
  int duty = -1, thrust = -1, rotor = -1;
  double thrust_scale = 1.0;  ///< to newtons (thrust_g: grams-force)
};

ThrustColumns thrust_columns(const std::vector<std::string>& header, const std::string& file, std::size_t line_no) {
  ThrustColumns c;
  for (std::size_t i = 0; i < header.size(); ++i) {
    const auto& h = header[i];
    if (h == "duty") c.duty = static_cast<int>(i);
    if (h == "thrust_n") c.thrust = static_cast<int>(i);
    if (h == "thrust_g") {
      c.thrust = static_cast<int>(i);
      c.thrust_scale = 9.80665e-3;
    }
    if (h == "rotor") c.rotor = static_cast<int>(i);
  }
  if (c.duty < 0 || c.thrust < 0) {
    throw InputError(file + ":" + std::to_string(line_no) +
                     ": header must name columns 'duty' and 'thrust_n' (or 'thrust_g')");
  }
  return c;
}

/// One data row: (rotor, sample); rotor −1 without a rotor column.
std::pair<int, analysis::ThrustSample> thrust_row(const std::vector<std::string>& cells, const ThrustColumns& c,
                                                  const std::string& file, std::size_t line_no) {
  const std::string where = file + ":" + std::to_string(line_no) + ": ";
  auto num = [&](int col, const char* name) {
    if (col >= static_cast<int>(cells.size()) || cells[static_cast<std::size_t>(col)].empty())
      throw InputError(where + "column '" + name + "' is missing");
    const std::string& s = cells[static_cast<std::size_t>(col)];
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0' || !std::isfinite(v))
      throw InputError(where + "column '" + name + "': '" + s + "' is not a number");
    return v;
  };
  const double duty = num(c.duty, "duty");
  if (duty < 0.0 || duty > 1.0)
    throw InputError(where + "duty " + cells[static_cast<std::size_t>(c.duty)] + " is outside [0, 1]");
  const double thrust = num(c.thrust, "thrust") * c.thrust_scale;
  int rotor = -1;
  if (c.rotor >= 0) {
    const double r = num(c.rotor, "rotor");
    if (r != 0.0 && r != 1.0) throw InputError(where + "rotor must be 0 or 1");
    rotor = static_cast<int>(r);
  }
  return {rotor, {duty, thrust}};
}

ThrustData read_thrust_csv(const std::filesystem::path& path) {
  std::ifstream in = open_input(path, "thrust data file");
  std::string line;
  std::size_t line_no = 0;
  std::vector<std::string> header;
  if (next_csv_row(in, line, line_no)) header = split_csv_row(line);
  const ThrustColumns c = thrust_columns(header, path.string(), line_no);
  ThrustData d;
  while (next_csv_row(in, line, line_no)) {
    const auto [rotor, sample] = thrust_row(split_csv_row(line), c, path.string(), line_no);
    d.by_rotor[rotor].push_back(sample);
  }
  if (d.by_rotor.empty()) throw InputError(path.string() + ": no data rows");
  return d;
}

std::string quad_toml(const analysis::QuadraticThrustFit& f) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "[%.6g, %.6g, %.6g]", f.a2, f.a1, f.a0);
  return buf;
}

/// One quadratic per rotor of the data (−1: all rotors), each usable as a control::ThrustMap.
std::map<int, analysis::QuadraticThrustFit> fit_rotors(const ThrustData& d, const std::string& file) {
  std::map<int, analysis::QuadraticThrustFit> fits;
  for (const auto& [rotor, samples] : d.by_rotor) {
    try {
      fits[rotor] = analysis::fit_thrust_quadratic(samples);
    } catch (const std::invalid_argument& e) {
      throw InputError(file + (rotor >= 0 ? " rotor " + std::to_string(rotor) : std::string()) + ": " + e.what());
    }
    // The control layer needs a strictly increasing map; reject the fit here rather than at daemon start.
    const auto& f = fits[rotor];
    try {
      (void)control::ThrustMap(control::QuadraticThrust{f.a2, f.a1, f.a0});
    } catch (const std::invalid_argument& e) {
      throw InputError(file + ": the fitted map is not usable: " + e.what());
    }
  }
  return fits;
}

nlohmann::json thrust_plot_json(const ThrustData& d, const std::map<int, analysis::QuadraticThrustFit>& fits) {
  nlohmann::json pj = {{"series", nlohmann::json::array()}};
  for (const auto& [rotor, samples] : d.by_rotor) {
    nlohmann::json s = {{"label", rotor < 0 ? std::string("all") : "rotor" + std::to_string(rotor)}};
    for (const auto& p : samples) {
      s["duty"].push_back(p.duty);
      s["thrust_n"].push_back(p.thrust_n);
    }
    const auto& f = fits.at(rotor);
    s["fit"] = {{"a", f.a2}, {"b", f.a1}, {"c", f.a0}, {"rms_residual_n", f.rms_residual_n}, {"points", f.n}};
    pj["series"].push_back(s);
  }
  return pj;
}

}  // namespace

void setup_thrust_map(CLI::App* parent, int& exit_code) {
  struct Opts {
    std::string data, out;
    OutputFlags output;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = parent->add_subcommand(
      "thrust-map",
      "fit thrust = a·d² + b·d + c per rotor to load-cell data and print the [thrust_map] config section");
  c->add_option("--data", o->data, "CSV with columns duty, thrust_n (or thrust_g), optional rotor (0/1)")
      ->required()
      ->each(input_path);
  c->add_option("--out", o->out, "also write the TOML section to this file (default: none)")
      ->each(output_path("--out"));
  add_output_flags(c, o->output);
  on_run(c, exit_code, [o] {
    const ThrustData d = read_thrust_csv(o->data);
    const auto fits = fit_rotors(d, o->data);
    auto fit_for = [&](int rotor) -> const analysis::QuadraticThrustFit& {
      if (fits.count(rotor)) return fits.at(rotor);
      if (fits.count(-1)) return fits.at(-1);
      throw InputError(o->data + ": no samples for rotor " + std::to_string(rotor));
    };
    std::string toml = "# fitted by `horizon experiment thrust-map --data " + o->data + "`\n[thrust_map]\n";
    toml += "rotor0 = " + quad_toml(fit_for(0)) + "  # thrust [N] = a·d² + b·d + c, rms residual " +
            fmt(fit_for(0).rms_residual_n, 4) + " N\n";
    toml += "rotor1 = " + quad_toml(fit_for(1)) + "  # rms residual " + fmt(fit_for(1).rms_residual_n, 4) + " N\n";
    if (!o->out.empty()) write_text(o->out, toml);
    nlohmann::json j;
    for (int r = 0; r < 2; ++r) {
      const auto& f = fit_for(r);
      j["rotor" + std::to_string(r)] = {{"a", f.a2},
                                        {"b", f.a1},
                                        {"c", f.a0},
                                        {"rms_residual_n", f.rms_residual_n},
                                        {"max_residual_n", f.max_residual_n},
                                        {"samples", f.n}};
    }
    j["toml"] = toml;
    if (!o->output.plot_dir.empty())
      plot_or_warn("experiment thrust-map", "plot_thrust_map.py", o->output.plot_dir, "thrust_map",
                   thrust_plot_json(d, fits));
    if (!emit_json(o->output, j)) std::cout << toml;
    return 0;
  });
}

}  // namespace horizon::cli::exp
