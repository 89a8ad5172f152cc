// src/cli/experiment_accuracy.cpp — `horizon experiment accuracy`: the estimator
// on scenes beyond the ideal disk and on real recordings (docs/estimator.md,
// "Holding one line" and "Accuracy suite").
//
// Simulation: for every scene (horizon sim --scene), speed and seed, one
// estimation-only spin through the camera model; the same packets go to three
// estimators — paper, refined, refined without line holding (the gated Hough
// peak) — so the modes are compared on identical events. Per run and mode:
// orientation RMSE (modulo 180°, after removing the fixed offset of the line
// that was tracked, snapped to the scene's symmetry: a spoke's angle, never a
// fitted bias), 360° RMSE (the same modulo 360°), line switches the estimator
// reported, hops seen against the truth (entries of the offset-corrected error
// above 10°: a switch the estimator did not report would show here), side
// flips, valid and locked fractions.
//
// Real recordings (--data-dir, default $HORIZON_SHARED_DATA_DIR): every file
// that shows a rotation, paper and refined, against a reference of our own:
// the strongest line of each 2 ms slice by a fine Hough (0.5°, 1 px) refined by
// total least squares over its inliers, centred on a tick.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <numeric>
#include <string>
#include <vector>

#include "experiment_common.hpp"
#include "flag_values.hpp"
#include "guarded.hpp"
#include "horizon/estimate/angles.hpp"
#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/runtime/sim_loop.hpp"
#include "horizon/runtime/sim_scenario.hpp"
#include "horizon/units.hpp"

namespace horizon::cli::exp {
namespace {

using units::kDegPerRad;
using units::kRadPerDeg;

constexpr std::array<const char*, 3> kModes = {"paper", "refined", "refined-gated"};
constexpr double kHopDeg = 10.0;

/// One scene of the suite: a `horizon sim --scene` name, optionally with the distractor bar.
struct SceneSpec {
  std::string name;
  bool distractor = false;
  [[nodiscard]] std::string label() const { return distractor ? name + "+bar" : name; }
  /// Symmetry of the pattern: line orientations repeat every `sym180` degrees
  /// (mod 180°), the pattern itself every `sym360` degrees (mod 360°).
  [[nodiscard]] double sym180() const {
    if (name == "spokes4" || name == "sectors4") return 90.0;
    if (name == "spokes8" || name == "sectors8") return 45.0;
    return 180.0;
  }
  [[nodiscard]] double sym360() const {
    if (name == "spokes2") return 180.0;
    if (name == "spokes4" || name == "sectors4") return 90.0;
    if (name == "spokes8" || name == "sectors8") return 45.0;
    return 360.0;
  }
};

/// Per mode, over one or more runs.
struct ModeStats {
  double sum2_180 = 0.0, sum2_360 = 0.0, max_180 = 0.0;
  std::size_t n = 0, valid = 0, locked = 0;
  std::uint64_t switches = 0, hops = 0, flips = 0;
  void merge(const ModeStats& o) {
    sum2_180 += o.sum2_180;
    sum2_360 += o.sum2_360;
    max_180 = std::max(max_180, o.max_180);
    n += o.n;
    valid += o.valid;
    locked += o.locked;
    switches += o.switches;
    hops += o.hops;
    flips += o.flips;
  }
  [[nodiscard]] double rmse180() const { return n ? std::sqrt(sum2_180 / static_cast<double>(n)) : NAN; }
  [[nodiscard]] double rmse360() const { return n ? std::sqrt(sum2_360 / static_cast<double>(n)) : NAN; }
  [[nodiscard]] double valid_frac() const { return n ? static_cast<double>(valid) / static_cast<double>(n) : 0.0; }
  [[nodiscard]] double locked_frac() const { return n ? static_cast<double>(locked) / static_cast<double>(n) : 0.0; }
};

/// The fixed offset of a series of errors [deg] modulo `period`, snapped to a multiple of `step`.
double snapped_offset(const std::vector<double>& err_deg, double period, double step) {
  double s = 0.0, c = 0.0;
  for (double e : err_deg) {
    const double a = e * 2.0 * units::kPi / period;
    s += std::sin(a);
    c += std::cos(a);
  }
  const double mean = std::atan2(s, c) * period / (2.0 * units::kPi);
  return step * std::round(mean / step);
}

/// Scores one mode's ticks (errors est − true [deg], unwrapped).
ModeStats score(const std::vector<double>& raw_err_deg, const std::vector<std::uint8_t>& valid,
                const std::vector<std::uint8_t>& locked, const SceneSpec& scene, std::uint64_t switches,
                std::uint64_t flips) {
  ModeStats m;
  std::vector<double> e180(raw_err_deg.size()), e360(raw_err_deg.size());
  for (std::size_t i = 0; i < raw_err_deg.size(); ++i) {
    e180[i] = estimate::wrap_centered(raw_err_deg[i], 180.0);
    e360[i] = estimate::wrap_centered(raw_err_deg[i], 360.0);
  }
  const double off180 = snapped_offset(e180, 180.0, scene.sym180());
  const double off360 = snapped_offset(e360, 360.0, scene.sym360());
  bool out = false;
  for (std::size_t i = 0; i < raw_err_deg.size(); ++i) {
    const double a = estimate::wrap_centered(e180[i] - off180, 180.0);
    const double b = estimate::wrap_centered(e360[i] - off360, 360.0);
    m.sum2_180 += a * a;
    m.sum2_360 += b * b;
    m.max_180 = std::max(m.max_180, std::abs(a));
    const bool now_out = std::abs(a) > kHopDeg;
    if (now_out && !out) ++m.hops;
    out = now_out;
    ++m.n;
    m.valid += valid[i];
    m.locked += locked[i];
  }
  m.switches = switches;
  m.flips = flips;
  return m;
}

struct SimRunOptions {
  std::vector<std::string> scenes;
  std::vector<double> rates_dps{30.0, 90.0, 360.0};
  int seeds = 3;
  double duration_s = 10.0;
  double skip_s = 0.5;
};

/// One spin of one scene at one rate and seed; stats per mode (kModes order).
std::array<ModeStats, 3> run_sim_case(const SceneSpec& scene, double rate_dps, std::uint64_t seed,
                                      const SimRunOptions& o) {
  runtime::SimLoopConfig c;
  runtime::ScenarioOptions so;
  so.scenario = runtime::Scenario::kSpin;
  so.max_rate_dps = rate_dps;
  so.duration_s = o.duration_s;
  runtime::apply_scenario(so, c);
  runtime::SceneOptions sc;
  sc.scene = scene.name;
  sc.distractor = scene.distractor;
  runtime::apply_scene(sc, c);
  c.seed = seed;
  c.estimator.mode = estimate::Mode::kRefined;  // named explicitly: the suite never relies on a default
  c.estimator.hold_line = true;
  c.estimator.latency_compensation_us = runtime::nominal_pipeline_delay_us(c);
  estimate::EstimatorConfig paper_cfg;
  paper_cfg.mode = estimate::Mode::kPaper;
  paper_cfg.geometry = c.estimator.geometry;
  estimate::EstimatorConfig gated_cfg = c.estimator;
  gated_cfg.hold_line = false;
  estimate::HorizonEstimator paper(paper_cfg), gated(gated_cfg);
  runtime::SimLoop loop(c);
  loop.set_packet_observer([&](const events::EventPacket& p) {
    paper.on_packet(p);
    gated.on_packet(p);
  });
  std::array<std::vector<double>, 3> err;
  std::array<std::vector<std::uint8_t>, 3> valid, locked;
  const double skip_us = o.skip_s * 1e6;
  const runtime::SimSummary sum = loop.run([&](const runtime::TickRecord& r) {
    const estimate::Estimate ep = paper.on_tick(r.t_us, 0.0);
    const estimate::Estimate eg = gated.on_tick(r.t_us, 0.0);
    if (static_cast<double>(r.t_us) < skip_us) return;
    const double truth = r.true_angle_deg;
    err[0].push_back(ep.angle_rad * kDegPerRad - truth);
    err[1].push_back(r.est_angle_deg - truth);
    err[2].push_back(eg.angle_rad * kDegPerRad - truth);
    valid[0].push_back(ep.meas_valid);
    valid[1].push_back(r.meas_valid);
    valid[2].push_back(eg.meas_valid);
    locked[0].push_back(ep.locked);
    locked[1].push_back(r.locked);
    locked[2].push_back(eg.locked);
  });
  std::array<ModeStats, 3> out;
  out[0] = score(err[0], valid[0], locked[0], scene, paper.line_switches(), paper.side_flips());
  out[1] = score(err[1], valid[1], locked[1], scene, sum.line_switches, sum.side_flips);
  out[2] = score(err[2], valid[2], locked[2], scene, gated.line_switches(), gated.side_flips());
  return out;
}

struct SimRow {
  std::string scene;
  double rate_dps = 0.0;
  std::array<ModeStats, 3> modes;
};

std::vector<SimRow> run_sim_suite(const SimRunOptions& o, bool quiet) {
  std::vector<SimRow> rows;
  for (const std::string& s : o.scenes) {
    SceneSpec spec;
    spec.name = s;
    if (s.size() > 4 && s.substr(s.size() - 4) == "+bar") {
      spec.name = s.substr(0, s.size() - 4);
      spec.distractor = true;
    }
    for (double rate : o.rates_dps) {
      SimRow row;
      row.scene = spec.label();
      row.rate_dps = rate;
      for (int seed = 1; seed <= o.seeds; ++seed) {
        const auto r = run_sim_case(spec, rate, static_cast<std::uint64_t>(seed), o);
        for (std::size_t m = 0; m < 3; ++m) row.modes[m].merge(r[m]);
      }
      if (!quiet) {
        std::fprintf(stderr, "  %-16s %6.0f °/s: refined %.3f° (%llu switches, %llu hops)\n", row.scene.c_str(), rate,
                     row.modes[1].rmse180(), static_cast<unsigned long long>(row.modes[1].switches),
                     static_cast<unsigned long long>(row.modes[1].hops));
      }
      rows.push_back(row);
    }
  }
  return rows;
}

// --- real recordings ----------------------------------------------------------

/// The strongest line of a set of events: fine Hough (0.5°, 1 px) then TLS
/// over the events within 1.5 px of it. α = −β modulo 180° [rad].
struct RefLine {
  bool ok = false;
  double alpha = 0.0;
  int inliers = 0;
};

RefLine reference_line(const std::vector<events::Event>& ev, std::size_t lo, std::size_t hi, double cx, double cy,
                       std::vector<int>& acc) {
  constexpr int kTheta = 360;
  const int n_rho = static_cast<int>(std::ceil(2.0 * std::hypot(cx, cy))) + 3;
  acc.assign(static_cast<std::size_t>(kTheta * n_rho), 0);
  static std::array<double, kTheta> cs, sn;
  static bool init = false;
  if (!init) {
    for (int k = 0; k < kTheta; ++k) {
      cs[k] = std::cos(k * units::kPi / kTheta);
      sn[k] = std::sin(k * units::kPi / kTheta);
    }
    init = true;
  }
  const double half = 0.5 * (n_rho - 1);
  int best = 0, bk = 0, bj = 0;
  for (std::size_t i = lo; i < hi; ++i) {
    const double u = ev[i].x - cx, v = cy - ev[i].y;
    for (int k = 0; k < kTheta; ++k) {
      const int j = static_cast<int>(std::lround(u * cs[k] + v * sn[k] + half));
      int& a = acc[static_cast<std::size_t>(k * n_rho + j)];
      if (++a > best) {
        best = a;
        bk = k;
        bj = j;
      }
    }
  }
  RefLine r;
  if (best < 20) return r;
  // TLS over the inliers of the peak line, twice.
  double nu = cs[bk], nv = sn[bk], rho = bj - half;
  for (int pass = 0; pass < 2; ++pass) {
    std::array<double, 6> m{};  // Σ 1, u, v, u², uv, v² over the inliers
    for (std::size_t i = lo; i < hi; ++i) {
      const double u = ev[i].x - cx, v = cy - ev[i].y;
      if (std::abs(u * nu + v * nv - rho) > 1.5) continue;
      const std::array<double, 6> term{1.0, u, v, u * u, u * v, v * v};
      for (std::size_t q = 0; q < m.size(); ++q) m[q] += term[q];
    }
    const double n = m[0];
    if (n < 10) return r;
    const double mu = m[1] / n, mv = m[2] / n;
    const double cuu = m[3] / n - mu * mu, cvv = m[5] / n - mv * mv, cuv = m[4] / n - mu * mv;
    const double beta = 0.5 * std::atan2(2.0 * cuv, cuu - cvv);
    nu = -std::sin(beta);
    nv = std::cos(beta);
    rho = mu * nu + mv * nv;
    r.inliers = static_cast<int>(n);
    r.alpha = -beta;
  }
  r.ok = true;
  return r;
}

struct RealRow {
  std::string file;
  double duration_s = 0.0;
  std::size_t events = 0, ref_slices = 0;
  double ref_rate_dps = 0.0;  ///< median |rate| of the reference
  struct Mode {
    double valid = 0.0, locked = 0.0;
    std::uint64_t switches = 0, flips = 0;
    double agree = 0.0;       ///< ticks within 3° (mod 180°) of the reference, of ticks with a reference line
    double rmse_agree = 0.0;  ///< RMSE over those ticks [deg]
    double agree_any = 0.0;   ///< ... within 3° of one of the reference's lines of the whole record's symmetry
  };
  std::array<Mode, 2> modes;  ///< paper, refined
};

RealRow run_real(const std::filesystem::path& path, const std::string& label) {
  auto reader = io::open_reader(path);
  std::vector<events::Event> ev;
  io::BatchView b;
  for (;;) {
    const auto st = reader->next_view(b);
    if (st != io::ReadStatus::kOk) break;
    ev.insert(ev.end(), b.events.begin(), b.events.end());
  }
  RealRow row;
  row.file = label;
  row.events = ev.size();
  if (ev.empty()) return row;
  const events::SensorGeometry g = reader->info().geometry;
  const double cx = g.cx(), cy = g.cy();
  const std::int64_t t0 = (ev.front().t_us / 1000 + 1) * 1000;
  const std::int64_t t1 = ev.back().t_us;
  row.duration_s = static_cast<double>(t1 - ev.front().t_us) * 1e-6;
  // Reference per tick t: the events of [t − 1 ms, t + 1 ms).
  std::vector<std::int64_t> ticks;
  for (std::int64_t t = t0; t <= t1; t += 1000) ticks.push_back(t);
  std::vector<RefLine> ref(ticks.size());
  std::vector<int> acc;
  std::size_t lo = 0, hi = 0;
  for (std::size_t k = 0; k < ticks.size(); ++k) {
    while (lo < ev.size() && ev[lo].t_us < ticks[k] - 1000) ++lo;
    hi = std::max(hi, lo);
    while (hi < ev.size() && ev[hi].t_us < ticks[k] + 1000) ++hi;
    ref[k] = reference_line(ev, lo, hi, cx, cy, acc);
    row.ref_slices += ref[k].ok ? 1 : 0;
  }
  std::vector<double> rates;
  for (std::size_t k = 2; k < ticks.size(); k += 2) {
    if (ref[k].ok && ref[k - 2].ok) {
      rates.push_back(std::abs(estimate::wrap_centered(ref[k].alpha - ref[k - 2].alpha, units::kPi)) * kDegPerRad *
                      500.0);
    }
  }
  if (!rates.empty()) {
    std::nth_element(rates.begin(), rates.begin() + static_cast<std::ptrdiff_t>(rates.size() / 2), rates.end());
    row.ref_rate_dps = rates[rates.size() / 2];
  }
  for (int mi = 0; mi < 2; ++mi) {
    estimate::EstimatorConfig cfg;
    cfg.mode = mi == 0 ? estimate::Mode::kPaper : estimate::Mode::kRefined;
    cfg.geometry = g;
    estimate::HorizonEstimator est(cfg);
    std::size_t i = 0, n_ref = 0, n_agree = 0;
    std::size_t valid = 0, locked = 0;
    double sum2 = 0.0;
    for (std::size_t k = 0; k < ticks.size(); ++k) {
      std::size_t j = i;
      while (j < ev.size() && ev[j].t_us <= ticks[k]) ++j;
      if (j > i) {
        events::EventPacket p;
        p.events = std::span<const events::Event>(ev.data() + i, j - i);
        est.on_packet(p);
        i = j;
      }
      const estimate::Estimate e = est.on_tick(ticks[k], 0.0);
      valid += e.meas_valid;
      locked += e.locked;
      if (!ref[k].ok || !e.locked) continue;
      ++n_ref;
      const double d = estimate::wrap_centered(e.angle_rad - ref[k].alpha, units::kPi) * kDegPerRad;
      if (std::abs(d) <= 3.0) {
        ++n_agree;
        sum2 += d * d;
      }
    }
    RealRow::Mode& m = row.modes[static_cast<std::size_t>(mi)];
    m.valid = static_cast<double>(valid) / static_cast<double>(ticks.size());
    m.locked = static_cast<double>(locked) / static_cast<double>(ticks.size());
    m.switches = est.line_switches();
    m.flips = est.side_flips();
    m.agree = n_ref ? static_cast<double>(n_agree) / static_cast<double>(n_ref) : 0.0;
    m.rmse_agree = n_agree ? std::sqrt(sum2 / static_cast<double>(n_agree)) : NAN;
  }
  return row;
}

/// The recordings that show a rotation: the DAVIS346 wheel crops and the DVS128 bar takes.
std::vector<std::filesystem::path> rotation_recordings(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  for (const char* sub : {"davis346-wheel", "dvs128"}) {
    const auto d = dir / sub;
    if (!std::filesystem::is_directory(d)) continue;
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(d)) {
      if (e.is_regular_file() && (e.path().extension() == ".aedat4" || e.path().extension() == ".aedat"))
        files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    out.insert(out.end(), files.begin(), files.end());
  }
  return out;
}

// --- output -------------------------------------------------------------------

nlohmann::json to_json(const ModeStats& m) {
  return {{"orientation_rmse_deg", m.rmse180()},
          {"rmse_360_deg", m.rmse360()},
          {"max_abs_deg", m.max_180},
          {"line_switches", m.switches},
          {"hops", m.hops},
          {"side_flips", m.flips},
          {"valid_fraction", m.valid_frac()},
          {"locked_fraction", m.locked_frac()},
          {"ticks", m.n}};
}

void print_sim(const std::vector<SimRow>& rows, const SimRunOptions& o) {
  std::printf("Accuracy, simulation: %d seed(s) × %.1f s per scene and speed, first %.1f s not scored\n", o.seeds,
              o.duration_s, o.skip_s);
  std::printf("  %-16s %7s %-14s %9s %9s %8s %5s %6s %6s %6s\n", "scene", "°/s", "mode", "RMSE °", "360° RMSE",
              "switches", "hops", "flips", "valid", "locked");
  for (const SimRow& r : rows) {
    for (std::size_t m = 0; m < 3; ++m) {
      const ModeStats& s = r.modes[m];
      std::printf("  %-16s %7.0f %-14s %9.3f %9.3f %8llu %5llu %6llu %5.1f%% %5.1f%%\n", r.scene.c_str(), r.rate_dps,
                  kModes[m], s.rmse180(), s.rmse360(), static_cast<unsigned long long>(s.switches),
                  static_cast<unsigned long long>(s.hops), static_cast<unsigned long long>(s.flips),
                  100.0 * s.valid_frac(), 100.0 * s.locked_frac());
    }
  }
}

void print_real(const std::vector<RealRow>& rows) {
  if (rows.empty()) return;
  std::printf("Accuracy, real recordings (reference: strongest line per 2 ms, fine Hough 0.5° / 1 px + TLS)\n");
  std::printf("  %-44s %6s %8s %6s %-8s %6s %6s %8s %6s %7s %8s\n", "file", "s", "ref °/s", "ref %", "mode", "valid",
              "locked", "switches", "flips", "agree", "RMSE °");
  for (const RealRow& r : rows) {
    for (std::size_t m = 0; m < 2; ++m) {
      const auto& s = r.modes[m];
      std::printf(
          "  %-44s %6.2f %8.0f %5.1f%% %-8s %5.1f%% %5.1f%% %8llu %6llu %6.1f%% %8.3f\n", r.file.c_str(), r.duration_s,
          r.ref_rate_dps, 100.0 * static_cast<double>(r.ref_slices) / std::max(1.0, r.duration_s * 1000.0),
          m == 0 ? "paper" : "refined", 100.0 * s.valid, 100.0 * s.locked, static_cast<unsigned long long>(s.switches),
          static_cast<unsigned long long>(s.flips), 100.0 * s.agree, s.rmse_agree);
    }
  }
}

}  // namespace

void setup_accuracy(CLI::App* parent, int& exit_code) {
  struct Opts {
    SimRunOptions sim;
    bool quick = false;
    bool no_real = false;
    std::string data_dir;
    OutputFlags out;
    bool quiet = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = parent->add_subcommand(
      "accuracy",
      "the estimator on many scenes (spokes, off-centre, texture, distractor, lens, flicker, hot pixels, noise, low "
      "contrast) × speeds × modes, and on the real rotation recordings: one table");
  c->add_option("--scenes", o->sim.scenes, "scenes (horizon sim --scene names; NAME+bar adds the distractor)")
      ->delimiter(',');
  c->add_option("--rates-dps", o->sim.rates_dps, "spin rates [°/s]")
      ->delimiter(',')
      ->capture_default_str()
      ->check(number(kSimRate));
  c->add_option("--seeds", o->sim.seeds, "seeds per scene and rate")->capture_default_str();
  c->add_option("--duration-s", o->sim.duration_s, "simulated seconds per run")
      ->capture_default_str()
      ->check(number(kSimSeconds));
  c->add_option("--skip-s", o->sim.skip_s, "seconds at the start of each run not scored")
      ->capture_default_str()
      ->check(number({"seconds", 0.0, 3600.0, false, "a run is at most an hour (and must be longer than this)"}));
  c->add_flag("--quick", o->quick, "the CI form: 4 scenes, 90 °/s, 1 seed, 1 s, no real recordings");
  c->add_option("--data-dir", o->data_dir, "real recordings (default $HORIZON_SHARED_DATA_DIR)");
  c->add_flag("--no-real", o->no_real, "skip the real recordings");
  c->add_flag("--quiet", o->quiet, "no progress on stderr");
  add_output_flags(c, o->out);
  on_run(c, exit_code, [o] {
    SimRunOptions so = o->sim;
    if (so.seeds < 1) throw UsageError("--seeds: expected ≥ 1, got " + std::to_string(so.seeds));
    if (!(so.duration_s > so.skip_s)) throw UsageError("--duration-s: must be longer than --skip-s");
    for (double r : so.rates_dps) {
      if (!(r >= 0.0) || !std::isfinite(r)) throw UsageError("--rates-dps: expected rates ≥ 0");
    }
    const bool quick = o->quick;
    if (so.scenes.empty()) {
      if (quick) {
        so.scenes = {"disk", "spokes8", "spokes4+bar", "partial"};
      } else {
        so.scenes = {"disk",      "spokes2",    "spokes4",   "spokes8", "spokes2+bar", "spokes4+bar", "spokes8+bar",
                     "sectors4",  "sectors8",   "offcentre", "partial", "texture",     "distractor",  "lens",
                     "flicker50", "flicker100", "hot",       "noisy",   "lowcontrast"};
      }
    }
    for (const std::string& s : so.scenes) {
      const std::string base = s.size() > 4 && s.substr(s.size() - 4) == "+bar" ? s.substr(0, s.size() - 4) : s;
      const auto& names = runtime::scene_names();
      if (std::find(names.begin(), names.end(), base) == names.end()) {
        throw UsageError("--scenes: unknown scene '" + s + "'");
      }
    }
    if (quick) {
      if (o->sim.rates_dps == SimRunOptions{}.rates_dps) so.rates_dps = {90.0};
      if (o->sim.seeds == SimRunOptions{}.seeds) so.seeds = 1;
      if (o->sim.duration_s == SimRunOptions{}.duration_s) so.duration_s = 1.0;
      if (o->sim.skip_s == SimRunOptions{}.skip_s) so.skip_s = 0.3;
    }
    const std::vector<SimRow> rows = run_sim_suite(so, o->quiet || o->out.json == "-");
    std::vector<RealRow> real;
    std::string dir = o->data_dir;
    if (dir.empty()) {
      if (const char* env = std::getenv("HORIZON_SHARED_DATA_DIR"); env != nullptr) dir = env;
    }
    if (!quick && !o->no_real && !dir.empty()) {
      for (const auto& p : rotation_recordings(dir)) {
        real.push_back(run_real(p, p.parent_path().filename().string() + "/" + p.filename().string()));
      }
    }
    nlohmann::json j;
    j["seeds"] = so.seeds;
    j["duration_s"] = so.duration_s;
    j["skip_s"] = so.skip_s;
    for (const SimRow& r : rows) {
      nlohmann::json row = {{"scene", r.scene}, {"speed_dps", r.rate_dps}};
      for (std::size_t m = 0; m < 3; ++m) row["modes"][kModes[m]] = to_json(r.modes[m]);
      j["sim"].push_back(row);
    }
    for (const RealRow& r : real) {
      nlohmann::json row = {
          {"file", r.file},
          {"duration_s", r.duration_s},
          {"events", r.events},
          {"reference_fraction", static_cast<double>(r.ref_slices) / std::max(1.0, r.duration_s * 1000.0)},
          {"reference_rate_dps", r.ref_rate_dps}};
      for (std::size_t m = 0; m < 2; ++m) {
        const auto& s = r.modes[m];
        row["modes"][m == 0 ? "paper" : "refined"] = {
            {"valid_fraction", s.valid}, {"locked_fraction", s.locked}, {"line_switches", s.switches},
            {"side_flips", s.flips},     {"agreement", s.agree},        {"agreement_rmse_deg", s.rmse_agree}};
      }
      j["real"].push_back(row);
    }
    if (!o->out.plot_dir.empty())
      plot_or_warn("experiment accuracy", "plot_accuracy.py", o->out.plot_dir, "accuracy", j);
    if (!emit_json(o->out, j)) {
      print_sim(rows, so);
      print_real(real);
    }
    return 0;
  });
}

}  // namespace horizon::cli::exp
