// src/cli/experiment_common.cpp — tick-log reader, plot runner, log analyses.
#include "experiment_common.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "horizon/error.hpp"
#include "horizon/units.hpp"
#include "json_out.hpp"

extern char** environ;

namespace horizon::cli::exp {
namespace fs = std::filesystem;

namespace {

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t\r\"");
  const auto e = s.find_last_not_of(" \t\r\"");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

}  // namespace

bool next_csv_row(std::istream& in, std::string& line, std::size_t& line_no) {
  while (std::getline(in, line)) {
    ++line_no;
    if (!trim(line).empty() && trim(line)[0] != '#') return true;
  }
  return false;
}

std::vector<std::string> split_csv_row(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::ifstream open_input(const fs::path& path, const char* what) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw InputError(path.string() + ": no such " + what);
  if (fs::is_directory(st)) throw InputError(path.string() + ": is a directory, expected a " + what);
  // A FIFO or device would block the open or never end: only regular files are read.
  if (!fs::is_regular_file(st)) throw InputError(path.string() + ": is not a regular file, expected a " + what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open " + what + " for reading");
  return in;
}

std::string read_text(const fs::path& path) {
  std::ifstream in = open_input(path, "file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const fs::path& path, const std::string& text) {
  std::error_code ec;
  if (path.has_parent_path() && !fs::create_directories(path.parent_path(), ec) && ec)
    throw UsageError(path.parent_path().string() + ": cannot create the folder: " + ec.message());
  io::OutputFile out(path, command_inputs(), true);  // never an input; the old file until complete
  {
    std::ofstream f(out.temp_path(), std::ios::binary | std::ios::trunc);
    if (!f) throw RuntimeFailure(path.string() + ": cannot open for writing");
    f << text;
    f.flush();
    if (!f) throw RuntimeFailure(path.string() + ": write failed");
  }
  out.commit();
}

namespace {

/// Where the tick-log columns are (header row at `line_no`).
struct LogColumns {
  std::optional<std::size_t> t_us, t_s, est, rate, valid, truth, true_rate, ref;

  LogColumns(const std::vector<std::string>& header, const std::string& file, std::size_t line_no) {
    std::map<std::string, std::size_t> col;
    for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
    auto find = [&](std::initializer_list<const char*> names) -> std::optional<std::size_t> {
      for (const char* n : names) {
        if (auto it = col.find(n); it != col.end()) return it->second;
      }
      return std::nullopt;
    };
    t_us = find({"t_us"});
    t_s = find({"t_s"});
    est = find({"est_angle_deg"});
    if (!t_us && !t_s) throw InputError(file + ":" + std::to_string(line_no) + ": header has no t_us or t_s column");
    if (!est) throw InputError(file + ":" + std::to_string(line_no) + ": header has no est_angle_deg column");
    rate = find({"est_rate_dps"});
    valid = find({"meas_valid"});
    truth = find({"true_angle_deg"});
    true_rate = find({"true_rate_dps"});
    ref = find({"ref_angle_deg", "angle_des_deg", "target_angle_deg"});
  }
};

/// Cell `c` of a row as a number; NaN for an empty cell if `allow_empty`.
double cell_number(const std::vector<std::string>& cells, std::size_t c, const char* name, bool allow_empty,
                   const std::string& file, std::size_t line_no) {
  if (c >= cells.size() || cells[c].empty()) {
    if (allow_empty) return std::numeric_limits<double>::quiet_NaN();
    throw InputError(file + ":" + std::to_string(line_no) + ": column '" + name + "' is empty");
  }
  char* end = nullptr;
  const double v = std::strtod(cells[c].c_str(), &end);
  if (end == cells[c].c_str() || *end != '\0')
    throw InputError(file + ":" + std::to_string(line_no) + ": column '" + name + "': '" + cells[c] +
                     "' is not a number");
  return v;
}

/// No truth at all: no truth columns. Truth without a rate: the rate by central differences.
void finish_truth(TickLog& log, std::size_t truth_cells) {
  if (truth_cells == 0) {
    log.true_angle_rad.clear();
    log.true_rate_rad_s.clear();
  } else if (log.true_rate_rad_s.empty()) {
    const std::size_t n = log.size();
    log.true_rate_rad_s.assign(n, std::numeric_limits<double>::quiet_NaN());
    for (std::size_t i = 1; i + 1 < n; ++i) {
      log.true_rate_rad_s[i] =
          (log.true_angle_rad[i + 1] - log.true_angle_rad[i - 1]) / (log.t_s[i + 1] - log.t_s[i - 1]);
    }
  }
}

}  // namespace

TickLog read_tick_log(const fs::path& path) {
  std::ifstream in = open_input(path, "tick log");
  TickLog log;
  log.source = path.string();
  const std::string& file = log.source;
  std::string line;
  std::size_t line_no = 0;
  if (!next_csv_row(in, line, line_no)) throw InputError(file + ": empty file, expected a CSV header row");
  const LogColumns c(split_csv_row(line), file, line_no);
  std::size_t truth_cells = 0;
  while (next_csv_row(in, line, line_no)) {
    const auto cells = split_csv_row(line);
    auto num = [&](std::size_t col, const char* name, bool allow_empty) {
      return cell_number(cells, col, name, allow_empty, file, line_no);
    };
    log.t_s.push_back(c.t_us ? num(*c.t_us, "t_us", false) * 1e-6 : num(*c.t_s, "t_s", false));
    log.est_angle_rad.push_back(num(*c.est, "est_angle_deg", false) * units::kRadPerDeg);
    if (c.rate) log.est_rate_rad_s.push_back(num(*c.rate, "est_rate_dps", true) * units::kRadPerDeg);
    if (c.valid) log.meas_valid.push_back(num(*c.valid, "meas_valid", true) > 0.5 ? 1 : 0);
    if (c.truth) {
      const double v = num(*c.truth, "true_angle_deg", true);
      if (std::isfinite(v)) ++truth_cells;
      log.true_angle_rad.push_back(v * units::kRadPerDeg);
    }
    if (c.true_rate) log.true_rate_rad_s.push_back(num(*c.true_rate, "true_rate_dps", true) * units::kRadPerDeg);
    if (c.ref) log.ref_angle_rad.push_back(num(*c.ref, "ref_angle_deg", true) * units::kRadPerDeg);
    if (log.t_s.size() > 1 && !(log.t_s.back() > log.t_s[log.t_s.size() - 2]))
      throw InputError(file + ":" + std::to_string(line_no) + ": time does not increase");
  }
  if (log.t_s.empty()) throw InputError(file + ": no data rows after the header");
  finish_truth(log, truth_cells);
  return log;
}

bool emit_json(const OutputFlags& f, const nlohmann::json& j) {
  write_json(f.json, j.dump(2));
  return json_to_stdout(f.json);
}

void add_output_flags(CLI::App* sub, OutputFlags& f) {
  add_json_option(sub, f.json, "the result");
  sub->add_option("--plot", f.plot_dir, "write PNG plots and the JSON data behind them into DIR (default: none)")
      ->check(output_folder());
}

#ifndef HORIZON_DATA_RELDIR
#define HORIZON_DATA_RELDIR "../share/horizon"  // set by cmake/HorizonInstall.cmake
#endif

namespace {

// Where the plot scripts may be, in order: the installed layout beside the
// executable (<bin>/../share/horizon/plot), then the build tree's staged copy
// (<build>/share/horizon/plot next to <build>/horizon).
std::vector<fs::path> plot_dir_candidates() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const fs::path dir = exe.parent_path();
  return {(dir / HORIZON_DATA_RELDIR / "plot").lexically_normal(), dir / "share" / "horizon" / "plot"};
}

}  // namespace

fs::path find_tools_dir() {
  if (const char* env = std::getenv("HORIZON_TOOLS_DIR"); env && *env) return fs::path(env);
  std::error_code ec;
  for (const fs::path& p : plot_dir_candidates())
    if (fs::exists(p / "plot_common.py", ec)) return p;
  return {};
}

namespace {

int spawn_python(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  // Keep our stdout clean for --json: the child's stdout goes to stderr.
  posix_spawn_file_actions_adddup2(&fa, STDERR_FILENO, STDOUT_FILENO);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, "/usr/bin/python3", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

bool plotting_available() {
  static const bool ok =
      fs::exists("/usr/bin/python3") && spawn_python({"/usr/bin/python3", "-c", "import matplotlib"}) == 0;
  return ok;
}

void make_plot(const std::string& script, const fs::path& dir, const std::string& stem, const nlohmann::json& data) {
  fs::create_directories(dir);
  const fs::path json_path = dir / (stem + ".json");
  write_text(json_path, data.dump(1) + "\n");
  const fs::path tools = find_tools_dir();
  if (tools.empty()) {
    std::string where;
    for (const fs::path& p : plot_dir_candidates()) where += (where.empty() ? "" : ", ") + p.string();
    throw RuntimeFailure("plot scripts (plot_common.py) not found in " + where +
                         " (set HORIZON_TOOLS_DIR to their directory)");
  }
  if (!plotting_available())
    throw RuntimeFailure("/usr/bin/python3 with matplotlib is not available (run tools/setup)");
  const fs::path png = dir / (stem + ".png");
  const int rc = spawn_python({"/usr/bin/python3", (tools / script).string(), json_path.string(), png.string()});
  if (rc == kPlotLayoutExit)
    throw LayoutFailure(script + ": " + png.string() +
                        " failed its layout check (docs/figures.md; the problems are printed above)");
  if (rc != 0) throw RuntimeFailure(script + " failed (exit " + std::to_string(rc) + ")");
  if (!fs::exists(png) || fs::file_size(png) == 0) throw RuntimeFailure(script + " produced no " + png.string());
}

bool plot_or_warn(const std::string& command, const std::string& script, const fs::path& dir, const std::string& stem,
                  const nlohmann::json& data) {
  try {
    make_plot(script, dir, stem, data);
    return true;
  } catch (const LayoutFailure&) {
    throw;
  } catch (const Error& e) {
    std::fprintf(stderr, "horizon %s: plot %s skipped: %s\n", command.c_str(), stem.c_str(), e.what());
    return false;
  }
}

std::vector<double> angle_errors(const TickLog& log, double skip_s, bool wrap_180, std::vector<double>* rates) {
  if (!log.has_truth()) throw InputError(log.source + ": no ground-truth (true_angle_deg) values");
  std::vector<double> e;
  if (rates) rates->clear();
  const double t0 = log.t_s.front();
  // Remove a constant multiple of 180° (360° in refined mode) between estimate and
  // truth picked from the first valid row: the estimator's angle is unwrapped from
  // wherever it locked.
  const double period = wrap_180 ? units::kPi : 2 * units::kPi;
  double turns = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < log.size(); ++i) {
    if (log.t_s[i] - t0 < skip_s) continue;
    const double tr = log.true_angle_rad[i];
    const double rt = log.true_rate_rad_s.empty() ? std::numeric_limits<double>::quiet_NaN() : log.true_rate_rad_s[i];
    if (!std::isfinite(tr) || !std::isfinite(rt)) continue;
    const double d = log.est_angle_rad[i] - tr;
    if (!std::isfinite(turns)) turns = std::round(d / period);
    double err = d - turns * period;
    if (std::abs(err) > period / 2) err = analysis::wrap_difference(err, period);
    e.push_back(err);
    if (rates) rates->push_back(rt);
  }
  return e;
}

RmseSpeedResult rmse_speed_from_logs(const std::vector<TickLog>& logs, const RmseSpeedOptions& o) {
  std::vector<double> err, rate;
  std::size_t valid = 0, total = 0;
  for (const auto& log : logs) {
    std::vector<double> r;
    const auto e = angle_errors(log, o.skip_s, o.wrap_180, &r);
    err.insert(err.end(), e.begin(), e.end());
    rate.insert(rate.end(), r.begin(), r.end());
    for (auto v : log.meas_valid) valid += v;
    total += log.meas_valid.size();
  }
  RmseSpeedResult res;
  res.samples = err.size();
  res.valid_fraction = total ? static_cast<double>(valid) / static_cast<double>(total) : 0.0;
  // Errors times sign(rate): a lag gives a negative mean whichever way the disk turns.
  std::vector<double> signed_err(err.size());
  for (std::size_t i = 0; i < err.size(); ++i) signed_err[i] = rate[i] < 0 ? -err[i] : err[i];
  const auto bins = analysis::rmse_per_speed_bin(signed_err, rate, o.bin_dps * units::kRadPerDeg, 1);
  for (const auto& b : bins) {
    if (b.n < o.min_samples) {
      res.too_few.push_back({b.speed_lo / units::kRadPerDeg, b.speed_hi / units::kRadPerDeg, b.n});
      continue;
    }
    res.points.push_back({b.speed_rms, b.rmse, b.n});
    res.point_n.push_back(b.n);
    res.point_bias.push_back(b.bias);
  }
  const analysis::DelayFitOptions lin = paper_method_options(o.floor_ratio, o.min_speed_dps);
  res.linear = analysis::fit_delay_from_rmse(res.points, lin);
  analysis::DelayFitOptions quad;
  quad.floor_ratio = o.floor_ratio;
  quad.min_speed = lin.min_speed;
  quad.model = analysis::DelayModel::kQuadrature;
  res.quadrature = analysis::fit_delay_from_rmse(res.points, quad);
  fit_bias(res);
  return res;
}

void fit_bias(RmseSpeedResult& r) {
  std::vector<double> x, y;
  for (std::size_t i = 0; i < r.points.size() && i < r.point_bias.size(); ++i) {
    x.push_back(r.points[i].speed);
    y.push_back(-r.point_bias[i]);
  }
  r.bias_ok = false;
  try {
    r.bias_fit = analysis::fit_line(x, y);
    r.bias_ok = true;
  } catch (const std::invalid_argument&) {
  }
}

analysis::DelayFitOptions paper_method_options(double floor_ratio, double min_speed_dps) {
  analysis::DelayFitOptions o;
  o.floor_ratio = floor_ratio;
  o.min_speed = min_speed_dps * units::kRadPerDeg;
  o.min_points = kMinFitPoints;
  o.require_rising = true;
  return o;
}

std::string fit_verdict(const analysis::DelayFit& f) {
  switch (f.status) {
    case analysis::DelayFitStatus::kOk: return "ok";
    case analysis::DelayFitStatus::kTooFewPoints:
      return "too few points (" + std::to_string(f.n_used) + " above the floor, < " + std::to_string(kMinFitPoints) +
             ")";
    case analysis::DelayFitStatus::kNoSpread: return "no spread in speed";
    case analysis::DelayFitStatus::kFallsWithSpeed:
      return "RMSE falls with speed (slope " + fmt(f.delay_s * 1e3, 2) + " ms over " + std::to_string(f.n_used) +
             " points): no delay by this method";
  }
  return "not fitted";
}

namespace {
nlohmann::json fit_json(const analysis::DelayFit& f) {
  return {{"ok", f.ok},
          {"status", fit_verdict(f)},
          {"floor_deg", f.floor / units::kRadPerDeg},
          {"intercept_deg", f.intercept / units::kRadPerDeg},
          {"delay_ms", f.delay_s * 1e3},
          {"delay_stderr_ms", f.delay_stderr_s * 1e3},
          {"r2", f.r2},
          {"points_used", f.n_used}};
}
}  // namespace

nlohmann::json to_json(const RmseSpeedResult& r) {
  nlohmann::json pts = nlohmann::json::array();
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    pts.push_back({{"speed_dps", r.points[i].speed / units::kRadPerDeg},
                   {"rmse_deg", r.points[i].rmse / units::kRadPerDeg},
                   {"samples", r.points[i].n},
                   {"used", i < r.linear.used.size() && r.linear.used[i]}});
  }
  for (std::size_t i = 0; i < r.points.size() && i < r.point_bias.size(); ++i)
    pts[i]["bias_deg"] = r.point_bias[i] / units::kRadPerDeg;
  nlohmann::json bias = {{"ok", r.bias_ok}};
  if (r.bias_ok) {
    bias["delay_ms"] = r.bias_fit.b * 1e3;
    bias["delay_stderr_ms"] = r.bias_fit.se_b * 1e3;
    bias["intercept_deg"] = r.bias_fit.a / units::kRadPerDeg;
    bias["r2"] = r.bias_fit.r2;
  }
  nlohmann::json j = {{"points", pts},
                      {"bias", bias},
                      {"linear", fit_json(r.linear)},
                      {"quadrature", fit_json(r.quadrature)},
                      {"samples", r.samples},
                      {"valid_fraction", r.valid_fraction},
                      {"paper",
                       {{"floor_deg", Paper::floor_deg},
                        {"delay_ms", Paper::rmse_delay_ms},
                        {"delay_pm_ms", Paper::rmse_delay_pm_ms}}}};
  for (const auto& b : r.too_few)  // bins too thin to report (logs only)
    j["too_few_bins"].push_back(
        {{"speed_lo_dps", b.speed_lo_dps}, {"speed_hi_dps", b.speed_hi_dps}, {"samples", b.samples}});
  return j;
}

nlohmann::json to_json(const analysis::StepMetrics& m) {
  return {{"rose", m.rose},
          {"rise_time_s", m.rise_time_s},
          {"overshoot_pct", m.overshoot_pct},
          {"peak_time_s", m.peak_time_s},
          {"settled", m.settled},
          {"settling_time_s", m.settling_time_s},
          {"steady_error_deg", m.steady_error / units::kRadPerDeg},
          {"steady_fluct_rms_deg", m.steady_fluct_rms / units::kRadPerDeg},
          {"steady_fluct_pp_deg", m.steady_fluct_pp / units::kRadPerDeg}};
}

nlohmann::json to_json(const analysis::ThirdOrderDelay& m) {
  return {{"K", m.gain},       {"wn_rad_s", m.wn_rad_s}, {"zeta", m.zeta},
          {"T_s", m.t_pole_s}, {"Td_s", m.delay_s},      {"tz_s", m.zero_s}};
}

nlohmann::json to_json(const analysis::BodeFit& f) {
  return {{"model", to_json(f.model)},
          {"cost", f.cost},
          {"mean_abs_gain_db", f.mean_abs_gain_db},
          {"mean_abs_phase_deg", f.mean_abs_phase_deg},
          {"evals", f.evals}};
}

std::string fmt(double v, int prec) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

}  // namespace horizon::cli::exp
