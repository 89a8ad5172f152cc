// src/cli/experiment_bode_print.cpp — the text report of one Bode sweep (`horizon experiment bode`).
#include <cstdio>

#include "experiment_common.hpp"
#include "experiment_sim.hpp"

namespace horizon::cli::exp {

namespace {

/// One SNR-rule fit: "  LABEL (RULE<kept> of <n> KEPT): ωn …, ζ …, T …, Td … (mean errors)".
void print_weighted_fit(const char* label, const char* rule, const char* kept_word, const std::vector<bool>& kept,
                        std::size_t n, const analysis::BodeFit& f) {
  int n_kept = 0;
  for (bool k : kept) n_kept += k ? 1 : 0;
  const auto& m = f.model;
  std::printf(
      "  %s (%s%d of %zu %s): ωn %.3f rad/s, ζ %.3f, T %.2f ms, Td %.2f ms (mean |ΔdB| %.3f, mean |Δφ| %.2f°)\n", label,
      rule, n_kept, n, kept_word, m.wn_rad_s, m.zeta, m.t_pole_s * 1e3, m.delay_s * 1e3, f.mean_abs_gain_db,
      f.mean_abs_phase_deg);
}

/// The fits of the true-angle output.
void print_true_output_fits(const BodeResult& r) {
  std::printf("Bode (%s): %zu frequencies, %.0f s simulated\n", r.label.c_str(), r.points.size(), r.sim_seconds);
  std::printf("  %10s %9s %10s\n", "ω rad/s", "gain dB", "phase °");
  for (const auto& p : r.points) std::printf("  %10.3f %9.3f %10.2f\n", p.omega_rad_s, p.gain_db, p.phase_deg);
  const auto& m = r.fit.model;
  std::printf(
      "  fit: K %.4f, ωn %.3f rad/s, ζ %.3f, T %.2f ms, Td %.2f ms (cost %.3f, mean |ΔdB| %.3f, mean |Δφ| %.2f°)\n",
      m.gain, m.wn_rad_s, m.zeta, m.t_pole_s * 1e3, m.delay_s * 1e3, r.fit.cost, r.fit.mean_abs_gain_db,
      r.fit.mean_abs_phase_deg);
  if (r.has_pd_fit) {
    const auto& p = r.fit_pd.model;
    std::printf(
        "  fit with the PD zero (1 + %.4f s·s): K %.4f, ωn %.3f rad/s, ζ %.3f, T %.2f ms, Td %.2f ms (cost %.3f, mean "
        "|ΔdB| %.3f, mean |Δφ| %.2f°)\n",
        p.zero_s, p.gain, p.wn_rad_s, p.zeta, p.t_pole_s * 1e3, p.delay_s * 1e3, r.fit_pd.cost,
        r.fit_pd.mean_abs_gain_db, r.fit_pd.mean_abs_phase_deg);
  }
  if (r.has_loop_fit) {
    const auto& p = r.loop_fit.model;
    std::printf(
        "  PD-loop fit (kp %.3f, kd %.3f known): J %.6f kg·m², motor lag %.2f ms, Td %.2f ms (mean |ΔdB| %.3f, mean "
        "|Δφ| %.2f°)\n",
        p.kp, p.kd, p.inertia_kg_m2, p.motor_tau_s * 1e3, p.delay_s * 1e3, r.loop_fit.mean_abs_gain_db,
        r.loop_fit.mean_abs_phase_deg);
  }
  if (r.has_weighted)
    print_weighted_fit("weighted fit", "SNR rule: ", "points kept", r.kept, r.points.size(), r.fit_weighted);
}

/// The fits of the feedback-signal output and both outputs point by point.
void print_feedback_output(const BodeResult& r) {
  const auto& fm = r.fit_feedback.model;
  std::printf(
      "  output = the feedback signal (%s): fit K %.4f, ωn %.3f rad/s, ζ %.3f, T %.2f ms, Td %.2f ms (mean |ΔdB| "
      "%.3f, mean |Δφ| %.2f°)\n",
      r.feedback == runtime::SimFeedback::kVision ? "vision estimate" : "encoder reading", fm.gain, fm.wn_rad_s,
      fm.zeta, fm.t_pole_s * 1e3, fm.delay_s * 1e3, r.fit_feedback.mean_abs_gain_db, r.fit_feedback.mean_abs_phase_deg);
  if (!r.kept_feedback.empty())
    print_weighted_fit("feedback output, weighted fit", "", "kept", r.kept_feedback, r.points_feedback.size(),
                       r.fit_feedback_weighted);
  std::printf("  %10s %9s %8s %10s %8s %6s | %9s %8s %10s %8s %6s | %9s %8s %6s\n", "ω rad/s", "true dB", "σ dB",
              "true °", "σ °", "kept", "fb dB", "σ dB", "fb °", "σ °", "kept", "fb/true °", "σ °", "kept");
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    auto sg = [](const std::vector<double>& v, std::size_t k, double scale) {
      return k < v.size() ? v[k] * scale : 0.0;
    };
    auto kp = [](const std::vector<bool>& v, std::size_t k) { return k < v.size() ? (v[k] ? "yes" : "no") : "-"; };
    const double dbs = 20.0 / std::log(10.0), degs = 180.0 / units::kPi;
    std::printf("  %10.3f %9.3f %8.3f %10.2f %8.2f %6s | %9.3f %8.3f %10.2f %8.2f %6s | %9.2f %8.2f %6s\n",
                r.points[i].omega_rad_s, r.points[i].gain_db, sg(r.rel_sigma, i, dbs), r.points[i].phase_deg,
                sg(r.rel_sigma, i, degs), kp(r.kept, i), r.points_feedback[i].gain_db, sg(r.rel_sigma_feedback, i, dbs),
                r.points_feedback[i].phase_deg, sg(r.rel_sigma_feedback, i, degs), kp(r.kept_feedback, i),
                i < r.ratio.size() ? r.ratio[i].point.phase_deg : 0.0,
                i < r.ratio.size() ? r.ratio[i].phase_sigma_deg : 0.0, kp(r.kept_ratio, i));
  }
}

/// The joint fits of both outputs and the model-free delay.
void print_joint_fits(const BodeResult& r) {
  const auto print_joint = [](const char* what, const analysis::JointBodeFit& f) {
    const auto& ma = f.model_a;
    std::printf(
        "  joint fit, %s (K, ωn, ζ, T shared): K %.4f, ωn %.3f rad/s, ζ %.3f, T %.2f ms; Td true %.2f ms, Td feedback "
        "%.2f ms, "
        "difference %.2f ms (true %.3f dB / %.2f°, feedback %.3f dB / %.2f°)\n",
        what, ma.gain, ma.wn_rad_s, ma.zeta, ma.t_pole_s * 1e3, ma.delay_s * 1e3, f.model_b.delay_s * 1e3,
        f.delay_difference_s() * 1e3, f.mean_abs_gain_db_a, f.mean_abs_phase_deg_a, f.mean_abs_gain_db_b,
        f.mean_abs_phase_deg_b);
  };
  if (r.has_joint) print_joint("plain points", r.joint);
  if (r.has_joint_weighted) print_joint("SNR rule", r.joint_weighted);
  if (r.has_loop_joint) {
    const auto& lm = r.loop_joint.model;
    std::printf(
        "  PD-loop joint fit (SNR rule; kp, kd known): J %.6f kg·m², motor lag %.2f ms, forward Td %.2f ms, feedback "
        "delay D %.2f ms, "
        "Td + D %.2f ms (true %.3f dB / %.2f°, feedback %.3f dB / %.2f°)\n",
        lm.inertia_kg_m2, lm.motor_tau_s * 1e3, lm.delay_s * 1e3, lm.feedback_delay_s * 1e3,
        (lm.delay_s + lm.feedback_delay_s) * 1e3, r.loop_joint.mean_abs_gain_db_a, r.loop_joint.mean_abs_phase_deg_a,
        r.loop_joint.mean_abs_gain_db_b, r.loop_joint.mean_abs_phase_deg_b);
  }
  if (r.has_ratio_delay) {
    std::printf("  model-free: phase slope of feedback/true over %d points: D = %.2f ± %.2f ms (χ²/dof %.2f)\n",
                r.ratio_delay.n, r.ratio_delay.delay_s * 1e3, r.ratio_delay.delay_stderr_s * 1e3,
                r.ratio_delay.chi2_per_dof);
  }
}

}  // namespace

void print_bode(const BodeResult& r) {
  print_true_output_fits(r);
  if (!r.points_feedback.empty()) print_feedback_output(r);
  print_joint_fits(r);
}

}  // namespace horizon::cli::exp
