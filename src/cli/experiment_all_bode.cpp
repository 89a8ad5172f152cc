// src/cli/experiment_all_bode.cpp — report section 3: closed-loop Bode fits (paper Fig. 8).
//
// 3a the paper's identification loop (α̇_des = 0) for every Loop; 3c the
// additions (per-point σ, SNR rule, joint fit, model-free delay) on the same
// runs; 3d two loops repeated over seeds; 3b horizon's loop with α̇_des fed
// forward; a fit-recovery check on the model itself.
#include <sstream>
#include <stdexcept>

#include "experiment_all.hpp"

namespace horizon::cli::exp::all {

namespace {

constexpr const char* kEncSampled = "encoder, paper-era actuator, what-if: encoder sampled once per container";
constexpr const char* kEncContainer = "encoder, paper-era actuator, what-if: container host loop";
constexpr const char* kVisContainer = "vision, paper-era, what-if: container host loop";

BodeRun sweep(Loop loop, const SimOptions& sim, runtime::SimFeedback feedback, const BodeSweepOptions& options,
              std::string label, const runtime::SimLoopConfig* config = nullptr) {
  BodeRun run{loop, bode_sim(sim, feedback, options, config)};
  run.result.label = std::move(label);
  return run;
}

/// The paper-method runs of 3a, in report order.
std::vector<BodeRun> paper_method_runs(const Plan& p) {
  using runtime::SimFeedback;
  const BodeSweepOptions& o = p.bode_paper;
  std::vector<BodeRun> runs;
  runs.push_back(sweep(Loop::kEncoderHorizon, p.low_latency, SimFeedback::kEncoder, o, "encoder, horizon actuator"));
  runs.push_back(sweep(Loop::kEncoderPaperEra, p.paper_era, SimFeedback::kEncoder, o, "encoder, paper-era actuator"));
  runs.push_back(sweep(Loop::kVisionLowLatency, p.low_latency, SimFeedback::kVision, o, "vision, low-latency"));
  if (!p.quick)
    runs.push_back(
        sweep(Loop::kVisionPaperEraNewest, p.paper_era_newest, SimFeedback::kVision, o, "vision, paper-era (newest)"));
  runs.push_back(sweep(Loop::kVisionPaced, p.paper_era_paced, SimFeedback::kVision, o, "vision, paper-era paced loop"));
  // What-if (not the default): the encoder *sampled* once per 10 ms packet
  // container while the control step still runs every tick (a measurement
  // hold only: the reading is what the host last got with a container).
  runtime::SimLoopConfig c100 = base_sim_config(p.paper_era);
  c100.encoder.rate_hz = 1e6 / sim::TransportConfig::paper_era().container_interval_us;
  runs.push_back(sweep(Loop::kEncoderSampled, p.paper_era, SimFeedback::kEncoder, o, kEncSampled, &c100));
  // What-if (not the default): a host loop that wakes when libcaer hands over
  // a packet container (every 10 ms) and runs its control step then: encoder
  // read, PD, command, held until the next container. Both controllers.
  SimOptions cont = p.paper_era;
  cont.host_loop = "container";
  runs.push_back(sweep(Loop::kEncoderContainer, cont, SimFeedback::kEncoder, o, kEncContainer));
  runs.push_back(sweep(Loop::kVisionContainer, cont, SimFeedback::kVision, o, kVisContainer));
  // The same loop at the previous session's 10° amplitude (noisier points).
  BodeSweepOptions b10 = o;
  b10.amplitude_deg = 10.0;
  runs.push_back(sweep(Loop::kVisionPaced10Deg, p.paper_era_paced, SimFeedback::kVision, b10,
                       "vision, paper-era paced loop, 10° amplitude"));
  // The same loop with the other estimator mode (refined: sub-bin peak).
  SimOptions other = p.paper_era_paced;
  other.mode = other.mode == "paper" ? "refined" : "paper";
  runs.push_back(sweep(Loop::kVisionPacedOtherMode, other, SimFeedback::kVision, o,
                       "vision, paper-era paced loop, " + other.mode + " estimator"));
  return runs;
}

/// 3d: the same sweep with more seeds, for the paced vision loop and the paper-era encoder loop.
std::vector<BodeRepeatRun> repeat_runs(const Plan& p, const std::vector<BodeRun>& paper_method) {
  struct Rep {
    Loop loop;
    const SimOptions& sim;
    runtime::SimFeedback feedback;
  };
  std::vector<BodeRepeatRun> out;
  for (const Rep& rep : {Rep{Loop::kVisionPaced, p.paper_era_paced, runtime::SimFeedback::kVision},
                         Rep{Loop::kEncoderPaperEra, p.paper_era, runtime::SimFeedback::kEncoder}}) {
    BodeRepeatRun r{rep.loop, {}, {}, {}};
    for (const auto& b : paper_method) {
      if (b.loop != rep.loop) continue;
      r.runs.push_back(b.result);
      r.seeds.push_back(p.base.seed);
    }
    const std::string label = r.runs.front().label;
    for (int k = 1; k < p.repeat_seeds; ++k) {
      SimOptions sk = rep.sim;
      sk.seed = p.base.seed + static_cast<std::uint64_t>(k);
      progress(p.base, "bode repeat: " + label + ", seed " + std::to_string(sk.seed));
      r.runs.push_back(bode_sim(sk, rep.feedback, p.bode_paper));
      r.runs.back().label = label;
      r.seeds.push_back(sk.seed);
    }
    r.table = bode_repeat(r.runs, r.seeds);
    out.push_back(std::move(r));
  }
  return out;
}

const char* paper_td(const BodeRun& b) { return b.encoder() ? "5.9" : "13.8"; }
const char* feedback_output(const BodeRun& b) { return b.encoder() ? "encoder reading" : "vision estimate"; }

/// One row of the 3a / 3b tables.
std::string fit_row(const std::string& label, const std::string& output, const analysis::BodeFit& f,
                    const std::string& paper) {
  const auto& m = f.model;
  std::ostringstream md;
  md << "| " << label << " | " << output << " | " << fmt(m.gain, 3) << " | " << fmt(m.wn_rad_s, 3) << " | "
     << fmt(m.zeta, 3) << " | " << fmt(m.t_pole_s * 1e3, 1) << " | **" << fmt(m.delay_s * 1e3, 2) << "** | "
     << fmt(f.mean_abs_gain_db, 3) << " | " << fmt(f.mean_abs_phase_deg, 2) << " | " << paper << " |\n";
  return md.str();
}

std::string section_3a(const Plan& p, const BodeSection& s, const DrawFigure& draw, const Figure& fig) {
  const BodeSweepOptions& bs = p.bode;
  std::ostringstream md;
  md << "## 3. Closed-loop Bode fit (paper Fig. 8: Td 13.8 ms vision, 5.9 ms encoder; ωn 6.69 rad/s)\n\n";
  md << "Reference α_des = " << fmt(bs.amplitude_deg, 0) << "° sin(ωt), " << bs.points << " frequencies "
     << fmt(bs.w_min, 1) << "–" << fmt(bs.w_max, 0) << " rad/s. Fit: L1 on gain dB + unwrapped phase °, " << bs.starts
     << " seeded restarts + 1 heuristic start. Each run is analysed twice: with the *true* relative roll "
        "as the output, and with the loop's *feedback signal* (vision estimate or encoder reading) as the "
        "output.\n\n";
  md << "### 3a. The paper's identification loop (α̇_des = 0: T* = kp(α_des − α) − kd·α̇)\n\n";
  md << "| loop | output | K | ωn rad/s | ζ | T ms | Td ms | mean abs ΔdB | mean abs Δphase ° | paper Td ms "
        "|\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& b : s.paper_method) {
    md << fit_row(b.result.label, "true angle", b.result.fit, paper_td(b))
       << fit_row(b.result.label, feedback_output(b), b.result.fit_feedback, paper_td(b));
  }
  md << "\n" << draw(fig);
  md << "| loop (α̇_des = 0) | PD-loop fit: J kg·m² | motor lag τm ms | forward Td ms | mean abs ΔdB | mean abs "
        "Δphase ° |\n|---|---|---|---|---|---|\n";
  for (const auto& run : s.paper_method) {
    const BodeResult& b = run.result;
    const auto& m = b.loop_fit.model;
    md << "| " << b.label << " | " << fmt(m.inertia_kg_m2, 6) << " | " << fmt(m.motor_tau_s * 1e3, 1) << " | "
       << fmt(m.delay_s * 1e3, 2) << " | " << fmt(b.loop_fit.mean_abs_gain_db, 3) << " | "
       << fmt(b.loop_fit.mean_abs_phase_deg, 2) << " |\n";
  }
  md << "\nWith the true angle as the output, α_des → α carries dead time only on the forward (actuation) path: a "
        "delay "
        "in the feedback path (the vision estimate) moves ωn, ζ and T but is not read as Td. With the feedback "
        "signal as "
        "the output the estimation delay is added to Td.\n\n";
  return md.str();
}

int count(const std::vector<bool>& v) {
  int k = 0;
  for (bool b : v) k += b ? 1 : 0;
  return k;
}

/// The two rows (true angle, feedback signal) of one run in the 3c table.
std::string additions_rows(const BodeRun& run) {
  const BodeResult& b = run.result;
  const auto& jw = b.joint_weighted;
  const std::string jshape = b.has_joint_weighted ? fmt(jw.model_a.wn_rad_s, 2) + " / " + fmt(jw.model_a.zeta, 2) +
                                                        " / " + fmt(jw.model_a.t_pole_s * 1e3, 1)
                                                  : "n/a";
  const std::string d = b.has_ratio_delay
                            ? fmt(b.ratio_delay.delay_s * 1e3, 2) + " ± " + fmt(b.ratio_delay.delay_stderr_s * 1e3, 2) +
                                  " (" + std::to_string(b.ratio_delay.n) + ")"
                            : "n/a";
  const auto& lj = b.loop_joint.model;
  const std::string ljs = b.has_loop_joint ? fmt(lj.delay_s * 1e3, 2) + " / " + fmt(lj.feedback_delay_s * 1e3, 2) +
                                                 " / " + fmt((lj.delay_s + lj.feedback_delay_s) * 1e3, 2)
                                           : "n/a";
  std::ostringstream md;
  md << "| " << b.label << " | true angle | " << count(b.kept) << "/" << b.points.size() << " | "
     << fmt(b.fit.model.delay_s * 1e3, 2) << " | "
     << (b.has_weighted ? fmt(b.fit_weighted.model.delay_s * 1e3, 2) : "n/a") << " | "
     << (b.has_joint ? fmt(b.joint.model_a.delay_s * 1e3, 2) : "n/a") << " | "
     << (b.has_joint_weighted ? fmt(jw.model_a.delay_s * 1e3, 2) : "n/a") << " | " << jshape << " | " << ljs
     << " | — | " << paper_td(run) << " |\n";
  md << "| " << b.label << " | " << feedback_output(run) << " | " << count(b.kept_feedback) << "/"
     << b.points_feedback.size() << " | " << fmt(b.fit_feedback.model.delay_s * 1e3, 2) << " | "
     << (b.kept_feedback.empty() ? "n/a" : fmt(b.fit_feedback_weighted.model.delay_s * 1e3, 2)) << " | "
     << (b.has_joint ? "**" + fmt(b.joint.model_b.delay_s * 1e3, 2) + "**" : "n/a") << " | "
     << (b.has_joint_weighted ? "**" + fmt(jw.model_b.delay_s * 1e3, 2) + "**" : "n/a") << " | " << jshape << " | "
     << ljs << " | **" << d << "** | " << paper_td(run) << " |\n";
  return md.str();
}

std::string section_3c(const Plan& p, const BodeSection& s) {
  const BodeSweepOptions& bs = p.bode;
  std::ostringstream md;
  md << "### 3c. Per-point uncertainty, SNR rule, joint fit, model-free delay (additions)\n\n"
        "Each frequency is analysed over at least "
     << bs.min_periods << " whole periods and " << fmt(bs.min_analysis_s, 0)
     << " s. Per-point uncertainty: batch means (the analysed record cut into up to " << bs.segments
     << " parts of ≥ 1 period, H fitted on each; σ = spread / √parts). *SNR rule*: a point with |H|/σ < "
     << fmt(bs.snr_rule.min_snr, 0) << " is dropped, the others are weighted 1/max(σ/|H|, "
     << fmt(bs.snr_rule.rel_sigma_floor, 3)
     << ") in the same L1 cost. *Joint fit*: the true-angle and feedback-signal outputs of the same runs with K, "
        "ωn, ζ, T "
        "shared and a Td each, same cost and restarts. *Model-free D*: weighted least-squares slope of the phase "
        "of "
        "H_feedback/H_true (feedback signal against the true angle, same run) through the origin, points under the "
        "same "
        "SNR rule. The plain fits of 3a are unchanged.\n\n"
        "| loop | output | points kept (SNR ≥ "
     << fmt(bs.snr_rule.min_snr, 0)
     << ") | plain fit Td ms | weighted fit Td ms | "
        "joint fit Td ms (plain) | joint fit Td ms (SNR rule) | joint ωn / ζ / T ms (SNR rule) | PD-loop joint "
        "fit: forward Td / D / Td + D ms | "
        "model-free D ms (points) | paper Td ms |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& b : s.paper_method) md << additions_rows(b);
  md << "\n";
  return md.str();
}

std::string section_3d(const Plan& p, const BodeSection& s) {
  std::ostringstream md;
  md << "### 3d. Repeatability over " << p.repeat_seeds << " seeds (seed " << p.base.seed << " is the run above)\n\n"
     << "The same sweep repeated with seeds " << p.base.seed << "–"
     << p.base.seed + static_cast<std::uint64_t>(p.repeat_seeds - 1)
     << " (camera noise, event timing and encoder noise change; the loop does not). A number whose range is wide "
        "is "
        "where the noise put it, not a property of the loop. `horizon experiment bode --seeds N` gives the same "
        "table for any "
        "setting.\n\n";
  for (const auto& r : s.repeats) md << "**" << r.runs.front().label << "**\n\n" << repeat_markdown(r.table) << "\n";
  return md.str();
}

std::string section_3b(const BodeSection& s, const DrawFigure& draw, const Figure& fig) {
  std::ostringstream md;
  md << "### 3b. horizon's loop (α̇_des fed forward)\n\n| loop | output | K | ωn rad/s | ζ | T ms | Td ms | mean "
        "abs ΔdB | mean abs Δphase ° | paper Td ms |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& run : s.feedforward) {
    const BodeResult& b = run.result;
    md << fit_row(b.label, "true angle", b.fit, paper_td(run));
    if (b.has_pd_fit) md << fit_row(b.label + ", model with the PD zero", "true angle", b.fit_pd, "");
  }
  md << "\nFeeding α̇_des forward puts the zero of kd·s + kp (" << fmt(s.feedforward_zero_rad_s, 2)
     << " rad/s) into the closed loop; its phase lead is why the paper's model puts Td at 0 on this loop.\n\n"
     << draw(fig);
  const analysis::ThirdOrderDelay& truth = s.model_truth;
  const auto& fm = s.model_fit.fit.model;
  md << "Fit recovery on a known plant (time-domain sine sweeps of the model, 16 frequencies 0.5–60 rad/s, 0.05° "
        "noise): "
     << "ωn " << fmt(fm.wn_rad_s, 3) << " (" << pct(fm.wn_rad_s, truth.wn_rad_s) << "), ζ " << fmt(fm.zeta, 3) << " ("
     << pct(fm.zeta, truth.zeta) << "), T " << fmt(fm.t_pole_s * 1e3, 2) << " ms (" << pct(fm.t_pole_s, truth.t_pole_s)
     << "), Td " << fmt(fm.delay_s * 1e3, 2) << " ms (" << pct(fm.delay_s, truth.delay_s) << ").\n\n";
  return md.str();
}

nlohmann::json labelled(const BodeResult& b) {
  nlohmann::json j = to_json(b);
  j["label"] = b.label;
  return j;
}

}  // namespace

const BodeRun& BodeSection::at(Loop l) const {
  for (const auto& b : paper_method)
    if (b.loop == l) return b;
  for (const auto& b : feedforward)
    if (b.loop == l) return b;
  throw std::logic_error("experiment all: no Bode run of loop " + std::to_string(static_cast<int>(l)));
}

const BodeRepeatRun* BodeSection::repeat(Loop l) const {
  for (const auto& r : repeats)
    if (r.loop == l) return &r;
  return nullptr;
}

BodeSection run_bode(const Plan& p) {
  BodeSection s;
  s.paper_method = paper_method_runs(p);
  s.repeats = repeat_runs(p, s.paper_method);
  s.feedforward.push_back(
      sweep(Loop::kEncoderFeedforward, p.low_latency, runtime::SimFeedback::kEncoder, p.bode, "encoder (rate ff)"));
  s.feedforward.push_back(sweep(Loop::kVisionFeedforward, p.low_latency, runtime::SimFeedback::kVision, p.bode,
                                "vision, low-latency (rate ff)"));
  const runtime::SimLoopConfig ll = base_sim_config(p.low_latency);
  s.feedforward_zero_rad_s = ll.pd.gains.kp / ll.pd.gains.kd;
  // Fit recovery on a plant with known parameters (the model itself, 0.05° noise).
  s.model_truth = {1.0, 6.69, 0.7, 0.03, 0.0059};
  BodeSweepOptions ms = p.bode;
  ms.points = 16;
  ms.w_max = 60.0;
  s.model_fit = bode_model(s.model_truth, ms, 0.05, p.base.seed);
  return s;
}

std::string bode_markdown(const Plan& p, const BodeSection& s, const DrawFigure& draw) {
  const std::vector<Figure> f = bode_figures(s);  // bode, paper-era vision, paper-era encoder, repeat, ff
  return section_3a(p, s, draw, f[0]) + section_3c(p, s) + draw(f[1]) + draw(f[2]) + section_3d(p, s) + draw(f[3]) +
         section_3b(s, draw, f[4]);
}

void bode_json(const BodeSection& s, nlohmann::json& results) {
  for (const auto& b : s.paper_method) results["bode_paper_method"].push_back(labelled(b.result));
  results["bode_repeat"] = nlohmann::json::array();
  for (const auto& r : s.repeats) results["bode_repeat"].push_back(to_json(r.table));
  for (const auto& b : s.feedforward) results["bode"].push_back(labelled(b.result));
  results["bode_model_recovery"] = {{"true", to_json(s.model_truth)}, {"fit", to_json(s.model_fit.fit)}};
}

std::vector<Figure> bode_figures(const BodeSection& s) {
  // The paper's Fig. 8 numbers, marked on the figures of its identification loop (α̇_des = 0).
  const nlohmann::json paper = {
      {"wn_rad_s", Paper::wn_rad_s},
      {"td_ms", {{"vision", Paper::bode_vision_td_ms}, {"encoder", Paper::bode_encoder_td_ms}}}};
  nlohmann::json all = {{"series", nlohmann::json::array()},
                        {"grid", true},
                        {"paper", paper},
                        {"title", "Closed-loop Bode plots of the paper's identification loop (α̇_des = 0), α_des → α"}};
  for (const auto& b : s.paper_method) {
    all["series"].push_back(labelled(b.result));
    all["series"].push_back(feedback_series_json(b.result));
  }
  // One plot per controller of the paper era, both outputs, every fit.
  const auto both_outputs = [&s, &paper](Loop loop, const char* title) {
    nlohmann::json j = {{"title", title}, {"series", nlohmann::json::array()}, {"paper", paper}};
    const BodeResult& b = s.at(loop).result;
    nlohmann::json bj = to_json(b);
    bj["label"] = b.label + " [output: true angle]";
    bj.erase("fit_loop");
    j["series"].push_back(bj);
    j["series"].push_back(feedback_series_json(b));
    return j;
  };
  nlohmann::json repeat = {
      {"series", nlohmann::json::array()},
      {"paper_td_ms", {{"vision", Paper::bode_vision_td_ms}, {"encoder", Paper::bode_encoder_td_ms}}}};
  for (const auto& r : s.repeats) repeat["series"].push_back(to_json(r.table));
  nlohmann::json ff = {{"series", nlohmann::json::array()},
                       {"title", "Closed-loop Bode plot of horizon's loop (α̇_des fed forward), α_des → α"}};
  for (const auto& b : s.feedforward) ff["series"].push_back(labelled(b.result));
  return {{"plot_bode.py", "bode", all},
          {"plot_bode.py", "bode_paper_era_vision",
           both_outputs(Loop::kVisionPaced, "paper era, vision (paced host loop): true angle and vision estimate")},
          {"plot_bode.py", "bode_paper_era_encoder",
           both_outputs(Loop::kEncoderPaperEra, "paper era, encoder: true angle and encoder reading")},
          {"plot_repeat.py", "bode_repeat", repeat},
          {"plot_bode.py", "bode_ff", ff}};
}

}  // namespace horizon::cli::exp::all
