// src/cli/experiment_all.cpp — `horizon experiment all --out DIR`: every experiment, one report.
//
// Runs the simulated default under horizon's low-latency driver settings and
// the paper era's libcaer defaults, writes DIR/report.md with tables next to the
// paper's numbers, DIR/results.json, and PNG plots (tools/plot_*.py). The
// sections live in experiment_all_<section>.cpp (see experiment_all.hpp); this
// file holds the options, the Plan and the order of the sections.
#include "experiment_all.hpp"

#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "guarded.hpp"
#include "json_out.hpp"

namespace horizon::cli::exp {
namespace all {

const char* key(Setting s) {
  switch (s) {
    case Setting::kLowLatency: return "low_latency";
    case Setting::kPaperEra: return "paper_era";
    case Setting::kPaperEraNewest: return "paper_era_newest";
    case Setting::kPaperEraPaced: return "paper_era_paced";
  }
  throw std::logic_error("experiment all: unknown setting");
}

bool container_command_hold(Loop l) { return l == Loop::kEncoderContainer || l == Loop::kVisionContainer; }
bool container_feedback_hold(Loop l) { return container_command_hold(l) || l == Loop::kEncoderSampled; }

const SimOptions& Plan::sim(Setting s) const {
  switch (s) {
    case Setting::kLowLatency: return low_latency;
    case Setting::kPaperEra: return paper_era;
    case Setting::kPaperEraNewest: return paper_era_newest;
    case Setting::kPaperEraPaced: return paper_era_paced;
  }
  throw std::logic_error("experiment all: unknown setting");
}

std::string Plan::label(Setting s) const {
  switch (s) {
    case Setting::kLowLatency: return "horizon low-latency (1 slice, 4 KiB, per-transfer packets)";
    case Setting::kPaperEra: return "paper-era libcaer defaults, horizon estimator (window cap from the tick)";
    case Setting::kPaperEraNewest: return "paper-era defaults, window cap from the newest event";
    case Setting::kPaperEraPaced:
      return "paper-era defaults, paced camera-time host loop (lag " + fmt(paced_lag_ms, 2) + " ms)";
  }
  throw std::logic_error("experiment all: unknown setting");
}

Plan make_plan(const SimOptions& sim, bool quick) {
  Plan p;
  p.base = sim;
  p.quick = quick;
  p.sweep.duration_s = 1.0;
  if (quick) p.sweep.rates_dps = {100, 400, 700, 1000};
  p.lat_sweep = p.sweep;
  p.lat_sweep.rates_dps = quick ? std::vector<double>{300, 700, 1000} : std::vector<double>{200, 400, 600, 800, 1000};
  p.bode.points = quick ? 6 : 12;
  p.bode.min_periods = quick ? 2 : 4;  // ≥ 4 whole periods: the batch-means σ has ≥ 4 parts
  p.bode.min_analysis_s = quick ? 2.0 : 6.0;
  p.bode.settle_s = 1.0;
  p.bode_paper = p.bode;
  p.bode_paper.rate_feedforward = false;
  p.repeat_seeds = quick ? 2 : 5;

  p.low_latency = sim;
  p.low_latency.driver = "low-latency";
  p.paper_era = sim;
  p.paper_era.driver = "paper-era";  // actuator "auto" → the paper-era UART/FC/DShot chain
  p.paper_era_newest = p.paper_era;
  p.paper_era_newest.window_ref = "newest";
  // A host loop that consumes events in camera-time order at a fixed 1 kHz
  // pace must run behind by the worst-case delivery delay: container interval
  // + early-packet delay + USB latency + bus time of a full transfer
  // (sim::TransportConfig::paced_lag_us; late events are counted).
  p.paced_lag_ms = sim::TransportConfig::paper_era().paced_lag_worst_case_us() / 1000.0;
  p.paper_era_paced = p.paper_era;
  p.paper_era_paced.host_loop = "paced";
  return p;
}

std::string pct(double got, double want) { return fmt(100.0 * (got - want) / want, 2) + " %"; }

std::string delay_pm(const analysis::DelayFit& f) {
  return f.ok ? fmt(f.delay_s * 1e3, 2) + " ± " + fmt(f.delay_stderr_s * 1e3, 2) : "not reported: " + fit_verdict(f);
}

std::string bias_pm(const RmseSpeedResult& r) {
  return r.bias_ok ? fmt(r.bias_fit.b * 1e3, 2) + " ± " + fmt(r.bias_fit.se_b * 1e3, 2) : "n/a";
}

namespace {

/// Every section, computed in report order (the simulations run in this order).
struct Report {
  RmseSection rmse;
  StepSection step;
  BodeSection bode;
  InertiaSection inertia;
  LatencySection latency;
  SummarySection summary;
  PaperSection paper;
};

Report run_report(const Plan& plan) {
  Report r;
  r.rmse = run_rmse(plan);
  r.step = run_step(plan);
  r.bode = run_bode(plan);
  r.inertia = run_inertia(plan, r.bode);
  r.latency = run_latency(plan);
  r.summary = run_summary(plan, r.rmse, r.bode, r.latency);
  r.paper = run_paper(plan, r.rmse, r.bode, r.summary);
  return r;
}

std::string report_markdown(const Plan& plan, const Report& r, const DrawFigure& draw) {
  std::ostringstream md;
  md << "# horizon experiment report\n\nSimulated default (seed " << plan.base.seed << ", estimator mode `"
     << plan.base.mode << "`). Every number below was produced by this run of `horizon experiment all`.\n\n";
  md << rmse_markdown(plan, r.rmse, draw) << step_markdown(r.step, draw) << bode_markdown(plan, r.bode, draw)
     << inertia_markdown(r.inertia) << latency_markdown(r.latency, draw) << summary_markdown(r.summary)
     << paper_markdown(r.paper);
  return md.str();
}

nlohmann::json report_json(const Plan& plan, const Report& r) {
  nlohmann::json res;
  rmse_json(plan, r.rmse, res);
  step_json(r.step, res);
  bode_json(r.bode, res);
  inertia_json(r.inertia, res);
  latency_json(r.latency, res);
  summary_json(r.summary, res);
  paper_json(r.paper, res);
  return res;
}

/// Draws into `dir`; a figure that cannot be drawn is named in the report and on stderr.
/// A figure that fails its layout check is drawn, named in the report and counted in `layout_failures`.
DrawFigure figure_drawer(const std::filesystem::path& dir, std::vector<std::string>& layout_failures) {
  return [dir, &layout_failures](const Figure& f) {
    try {
      make_plot(f.script, dir, f.stem, f.data);
      return "![" + f.stem + "](" + f.stem + ".png)\n\n";
    } catch (const LayoutFailure& e) {
      std::fprintf(stderr, "horizon experiment all: plot %s: %s\n", f.stem.c_str(), e.what());
      layout_failures.push_back(f.stem);
      return "![" + f.stem + "](" + f.stem + ".png)\n\n(plot " + f.stem + " FAILED its layout check)\n\n";
    } catch (const Error& e) {
      std::fprintf(stderr, "horizon experiment all: plot %s skipped: %s\n", f.stem.c_str(), e.what());
      return "(plot " + f.stem + " skipped: " + e.what() + ")\n\n";
    }
  };
}

}  // namespace
}  // namespace all

void setup_all(CLI::App* parent, int& exit_code) {
  struct Opts {
    SimOptions sim;
    std::string out = "experiment-report";
    bool quick = false;
    std::string json;  ///< --json FILE|- (json_out.hpp)
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = parent->add_subcommand(
      "all", "run every experiment in simulation and write DIR/report.md with tables and PNG plots");
  c->add_option("--out", o->out, "output directory")->capture_default_str()->check(output_folder());
  c->add_option("--seed", o->sim.seed, "simulation seed")->capture_default_str();
  c->add_option("--mode", o->sim.mode, "estimator mode: paper | refined")->capture_default_str();
  c->add_option("--config", o->sim.config, "`horizon sim` TOML config applied first (default: none)")->each(input_path);
  c->add_flag("--quick", o->quick, "fewer rates and frequencies (smoke test, ~1 min)");
  c->add_flag("--quiet", o->sim.quiet, "no progress lines on stderr");
  add_json_option(c, o->json, "results.json (also written to DIR)");
  on_run(c, exit_code, [o] {
    const auto wall0 = std::chrono::steady_clock::now();
    namespace fs = std::filesystem;
    const fs::path dir = o->out;
    fs::create_directories(dir);
    const all::Plan plan = all::make_plan(o->sim, o->quick);
    const all::Report report = all::run_report(plan);
    std::vector<std::string> layout_failures;
    std::string md = all::report_markdown(plan, report, all::figure_drawer(dir, layout_failures));
    nlohmann::json res = all::report_json(plan, report);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    res["wall_s"] = wall;
    md += "---\nWall time of this run: " + fmt(wall, 1) + " s.\n";
    write_text(dir / "report.md", md);
    write_text(dir / "results.json", res.dump(1) + "\n");
    write_json(o->json, res.dump(2));
    if (!json_to_stdout(o->json)) std::printf("wrote %s (%.1f s)\n", (dir / "report.md").string().c_str(), wall);
    if (!layout_failures.empty()) {
      std::string names;
      for (const auto& n : layout_failures) names += (names.empty() ? "" : ", ") + n;
      throw RuntimeFailure("figures failed their layout check (docs/figures.md): " + names);
    }
    return 0;
  });
}

}  // namespace horizon::cli::exp
