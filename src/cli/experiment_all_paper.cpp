// src/cli/experiment_all_paper.cpp — report section 7: what the paper's own numbers imply.
//
// The exact PD loop with a forward (actuation) dead time Tf and a feedback
// (measurement) delay D obeys (tests/analysis/bode_delay_identifiability_test.cpp):
// a fit of the feedback-signal output reads Td ≈ Tf + D; a fit of the
// true-angle output reads Tf whatever D is. The paper's three numbers (RMSE
// slope 12 ± 1 ms, Bode Td 13.8 ms vision, 5.9 ms encoder) are read both ways
// against horizon's paper-era runs of sections 1, 3 and 6.
#include <cmath>
#include <sstream>

#include "experiment_all.hpp"

namespace horizon::cli::exp::all {

namespace {

/// The true-angle fits of 3d that section 7 reads, with their short names.
struct TrueFit {
  RepeatQuantity id;
  const char* name;
};
constexpr TrueFit kTrueFits[] = {{RepeatQuantity::kPlainTdTrue, "plain fit Td"},
                                 {RepeatQuantity::kWeightedTdTrue, "weighted fit Td"},
                                 {RepeatQuantity::kJointTdTrue, "joint fit Td (SNR rule)"}};

bool near(double a, double b) { return std::abs(a - b) <= 2.0; }
std::string yes(bool b) { return b ? "yes" : "no"; }
std::string dms(const BodeResult& b) {
  return b.has_ratio_delay ? fmt(b.ratio_delay.delay_s * 1e3, 2) : std::string("n/a");
}

/// "plain fit Td median 13.10 ms (range 12.90–13.30); ... over N seeds", and the verdict against 13.8 ms.
void true_fit_text(const PaperSection& s, std::string& fits, std::string& verdict) {
  fits = "no repeat data";
  verdict = "n/a";
  if (s.true_fit_seeds == 0) return;
  fits.clear();
  bool plain_ok = false, joint_ok = false;
  for (const auto& f : s.true_fits) {
    fits += (fits.empty() ? "" : "; ") + f.fit + " median " + fmt(f.spread.median, 2) + " ms (range " +
            fmt(f.spread.min, 2) + "–" + fmt(f.spread.max, 2) + ")";
    if (f.paper_method) plain_ok = near(f.spread.median, Paper::bode_vision_td_ms);
    if (f.joint) joint_ok = near(f.spread.median, Paper::bode_vision_td_ms);
  }
  fits += " over " + std::to_string(s.true_fit_seeds) + " seeds";
  verdict = "plain fit (the paper's method): " + yes(plain_ok) + "; joint fit, SNR rule: " + yes(joint_ok);
}

std::string reading_a(const PaperSection& s) {
  const double fwd = s.forward_td_ms, fwd_paper = s.forward_td_from_paper_ms;
  const double d_vis_paper = s.vision_d_required_ms, d_enc_paper = s.encoder_d_required_ms;
  const double est_lag_freq_ms = s.estimator_lag_at_frequency_ms;
  const BodeResult &pv = *s.paced_vision, &pe_enc = *s.paper_encoder, &w1 = *s.encoder_sampled;
  const RmseSpeedResult& rr = *s.paced_rmse;
  const double w1_fb = w1.fit_feedback.model.delay_s * 1e3;
  std::ostringstream md;
  md << "**Reading A — the outputs were the feedback signals (vision estimate, encoder reading as used).**\n\n"
        "| quantity | required by the paper's numbers | horizon, paper era | within ±2 ms? |\n|---|---|---|---|\n"
     << "| forward Tf = Td(vision) − RMSE-slope delay | " << fmt(Paper::bode_vision_td_ms, 1) << " − "
     << fmt(Paper::rmse_delay_ms, 0) << " = " << fmt(fwd_paper, 1) << " ± 1 ms | " << fmt(fwd, 2) << " ms | "
     << yes(near(fwd, fwd_paper)) << " |\n"
     << "| vision measurement delay D = Td(vision) − Tf | " << fmt(d_vis_paper, 2) << " ms | paced loop: model-free D "
     << dms(pv) << " ms (RMSE slope "
     << (rr.linear.ok ? fmt(rr.linear.delay_s * 1e3, 2) + " ms" : "not reported: " + fit_verdict(rr.linear)) << ") | "
     << yes(pv.has_ratio_delay && near(pv.ratio_delay.delay_s * 1e3, d_vis_paper)) << " |\n"
     << "| encoder measurement delay D = Td(encoder) − Tf | " << fmt(d_enc_paper, 2) << " ms | read every tick: D "
     << dms(pe_enc) << " ms, Td " << fmt(pe_enc.fit_feedback.model.delay_s * 1e3, 2)
     << " ms; what-if, sampled once per container: D " << dms(w1) << " ms, Td " << fmt(w1_fb, 2)
     << " ms | every tick: " << yes(near(pe_enc.fit_feedback.model.delay_s * 1e3, Paper::bode_encoder_td_ms))
     << "; sampled per container: " << yes(near(w1_fb, Paper::bode_encoder_td_ms)) << " |\n"
     << "| alternative: one actuation delay common to both loops, Tf = Td(encoder) | vision D = "
     << fmt(Paper::bode_vision_td_ms, 1) << " − " << fmt(Paper::bode_encoder_td_ms, 1) << " = "
     << fmt(Paper::bode_vision_td_ms - Paper::bode_encoder_td_ms, 1) << " ms, "
     << fmt(Paper::rmse_delay_ms - (Paper::bode_vision_td_ms - Paper::bode_encoder_td_ms), 1)
     << " ms below the paper's own RMSE-slope delay | the estimate lags *more* under sinusoids than at constant "
        "rates ("
     << fmt(est_lag_freq_ms, 2) << " ms more, section 6), not less | no |\n\n";
  return md.str();
}

std::string reading_b(const PaperSection& s) {
  const double fwd = s.forward_td_ms, lag_ms = s.lag_ms;
  const double w2_true = s.encoder_container->fit.model.delay_s * 1e3;
  const double enc_true = s.paper_encoder->fit.model.delay_s * 1e3;
  std::string true_fits, true_verdict;
  true_fit_text(s, true_fits, true_verdict);
  std::ostringstream md;
  md << "**Reading B — the outputs were the true angle (the encoders as ground truth).** Then each Td is the "
        "forward delay "
        "of its loop, and a measurement delay is not read at all.\n\n"
        "| quantity | required | horizon, paper era | within ±2 ms? |\n|---|---|---|---|\n"
     << "| encoder loop forward delay | " << fmt(Paper::bode_encoder_td_ms, 1) << " ms | control step every tick: Td "
     << fmt(enc_true, 2)
     << " ms; what-if, container host loop (read, PD and command once per 10 ms container, so the "
        "reference is sampled and the command held for 10 ms): Td "
     << fmt(w2_true, 2) << " ms | every tick: " << yes(near(enc_true, Paper::bode_encoder_td_ms))
     << "; container loop: " << yes(near(w2_true, Paper::bode_encoder_td_ms)) << " |\n"
     << "| vision loop, true-angle Td | " << fmt(Paper::bode_vision_td_ms, 1) << " ms | paced loop, " << true_fits
     << ". On the exact linear loop the paced loop's " << fmt(lag_ms, 2)
     << " ms lag is a measurement delay and is not read at all; the simulated loop (5° bins, Kalman input, "
        "noise) "
        "is not that linear model, and only the SNR-ruled fits read part of it. A loop that generated α_des on "
        "its lagged "
        "camera-time clock would put the lag on the forward path: Tf + L = "
     << fmt(fwd + lag_ms, 2) << " ms (identity, not simulated) | " << true_verdict << " |\n\n";
  return md.str();
}

}  // namespace

PaperSection run_paper(const Plan& plan, const RmseSection& rmse, const BodeSection& bode,
                       const SummarySection& summary) {
  PaperSection s;
  s.forward_td_ms = forward_td_ms(bode, true);
  s.lag_ms = plan.paced_lag_ms;
  s.forward_td_from_paper_ms = Paper::bode_vision_td_ms - Paper::rmse_delay_ms;
  s.vision_d_required_ms = Paper::bode_vision_td_ms - s.forward_td_ms;
  s.encoder_d_required_ms = Paper::bode_encoder_td_ms - s.forward_td_ms;
  s.paced_vision = &bode.at(Loop::kVisionPaced).result;
  s.paper_encoder = &bode.at(Loop::kEncoderPaperEra).result;
  s.encoder_sampled = &bode.at(Loop::kEncoderSampled).result;
  s.encoder_container = &bode.at(Loop::kEncoderContainer).result;
  s.paced_rmse = &rmse.at(Setting::kPaperEraPaced);
  s.estimator_lag_at_frequency_ms = summary.estimator_lag_at_frequency_ms;
  // The paced vision loop's true-angle fits over the seeds of 3d.
  if (const BodeRepeatRun* r = bode.repeat(Loop::kVisionPaced)) {
    s.true_fit_seeds = r->seeds.size();
    for (const TrueFit& f : kTrueFits) {
      if (const auto* q = r->table.find(f.id))
        s.true_fits.push_back({f.name, analysis::spread(q->values), f.id == RepeatQuantity::kPlainTdTrue,
                               f.id == RepeatQuantity::kJointTdTrue});
    }
  }
  return s;
}

std::string paper_markdown(const PaperSection& s) {
  const double fwd = s.forward_td_ms;
  std::ostringstream md;
  md << "## 7. What the paper's own numbers imply\n\n"
        "The exact PD loop with a forward (actuation) dead time Tf and a feedback (measurement) delay D obeys: a "
        "third-order "
        "fit of the *feedback-signal* output reads Td ≈ Tf + D; a fit of the *true-angle* output reads Td ≈ Tf "
        "whatever D is "
        "(tests/analysis/bode_delay_identifiability_test.cpp). The paper does not say which output its Bode fits "
        "used, so "
        "both readings are checked against its three numbers (RMSE slope 12 ± 1 ms, Td 13.8 ms vision, 5.9 ms "
        "encoder). "
        "horizon's paper-era forward path is Tf = "
     << fmt(fwd, 2) << " ms (plain fit of the encoder loop, section 3a).\n\n"
     << reading_a(s) << reading_b(s)
     << "Either way, the paper's encoder loop needs about 4.5–5.9 ms that an encoder read and command sent at "
        "every 1 kHz "
        "tick do not have. A host loop tied to libcaer's 10 ms packet containers (a documented default) supplies "
        "it: sampled "
        "per container it is a measurement delay (reading A), with the control step per container a forward "
        "delay (reading "
        "B). That the paper's host loop worked so is not documented; both rows are what-ifs, not horizon's "
        "defaults.\n\n";
  return md.str();
}

void paper_json(const PaperSection& s, nlohmann::json& results) {
  const BodeResult &pv = *s.paced_vision, &pe_enc = *s.paper_encoder;
  results["paper_implied"] = {
      {"forward_td_from_paper_ms", s.forward_td_from_paper_ms},
      {"forward_td_horizon_ms", s.forward_td_ms},
      {"vision_feedback_delay_required_ms", s.vision_d_required_ms},
      {"encoder_feedback_delay_required_ms", s.encoder_d_required_ms},
      {"vision_model_free_d_ms", pv.has_ratio_delay ? pv.ratio_delay.delay_s * 1e3 : -1.0},
      {"encoder_model_free_d_ms", pe_enc.has_ratio_delay ? pe_enc.ratio_delay.delay_s * 1e3 : -1.0},
      {"encoder_sampled_per_container_td_feedback_ms", s.encoder_sampled->fit_feedback.model.delay_s * 1e3},
      {"encoder_container_loop_td_true_ms", s.encoder_container->fit.model.delay_s * 1e3},
      {"vision_paced_forward_if_reference_on_loop_clock_ms", s.forward_td_ms + s.lag_ms}};
}

}  // namespace horizon::cli::exp::all
