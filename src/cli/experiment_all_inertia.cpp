// src/cli/experiment_all_inertia.cpp — report section 4: inertia from the Bode fits of the PD loop.
//
// The paper's method (J = kp/ωn² from the fitted ωn), the same fit's motor lag
// taken into account (J = kp(1+2ζωnT)/ωn²), and the PD-loop fit, for every
// paper-method loop of section 3, against the plant's inertia.
#include <sstream>

#include "experiment_all.hpp"
#include "horizon/analysis/inertia.hpp"

namespace horizon::cli::exp::all {

InertiaSection run_inertia(const Plan& plan, const BodeSection& bode) {
  const runtime::SimLoopConfig base = base_sim_config(plan.low_latency);
  InertiaSection s;
  s.kp = base.pd.gains.kp;
  s.kd = base.pd.gains.kd;
  s.plant_inertia_kg_m2 = base.plant.inertia_kg_m2;
  s.motor_tau_s = base.plant.motor_tau_s;
  for (const auto& run : bode.paper_method) {
    const auto& m = run.result.fit.model;
    s.rows.push_back({run.result.label, analysis::inertia_from_pd(s.kp, s.kd, m.wn_rad_s),
                      analysis::inertia_from_third_order(s.kp, m.wn_rad_s, m.zeta, m.t_pole_s),
                      run.result.loop_fit.model.inertia_kg_m2});
  }
  return s;
}

std::string inertia_markdown(const InertiaSection& s) {
  const double j_true = s.plant_inertia_kg_m2;
  std::ostringstream md;
  md << "## 4. Inertia from the Bode fit of the PD loop (paper: 6.69 rad/s → τ 0.149 s → J 0.00788 kg·m²)\n\n"
        "The paper's method on the α̇_des = 0 loop: ωn of the paper's model → τ = 1/ωn → J = kp/ωn². The same fit's "
        "lag T "
        "is the motor lag inside the loop; matching the closed loop kp/(J·τm·s³ + J·s² + kd·s + kp) to "
        "K·ωn²/((s²+2ζωn s+ωn²)(Ts+1)) coefficient by coefficient gives J = kp·(1 + 2ζωn·T)/ωn² (= kp/ωn² when T = "
        "0).\n\n"
        "| loop | ωn rad/s | τ s | J = kp/ωn² | error | J = kp(1+2ζωnT)/ωn² | error | implied kd (known "
     << fmt(s.kd, 3) << ") | PD-loop fit J | error |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : s.rows) {
    md << "| " << r.label << " | " << fmt(r.pd.wn_rad_s, 3) << " | " << fmt(r.pd.tau_s, 4) << " | "
       << fmt(r.pd.inertia_kg_m2, 6) << " | " << pct(r.pd.inertia_kg_m2, j_true) << " | "
       << fmt(r.third.inertia_kg_m2, 6) << " | " << pct(r.third.inertia_kg_m2, j_true) << " | "
       << fmt(r.third.kd_implied, 4) << " | " << fmt(r.loop_fit_inertia_kg_m2, 6) << " | "
       << pct(r.loop_fit_inertia_kg_m2, j_true) << " |\n";
  }
  md << "| paper | 6.69 | 0.149 | 0.00788 | — | — | — | — | — | — |\n\nPlant: J " << fmt(j_true, 5)
     << " kg·m², motor lag " << fmt(s.motor_tau_s * 1e3, 0) << " ms; kp = " << fmt(s.kp, 3)
     << " N·m/rad, kd = " << fmt(s.kd, 3) << " N·m·s/rad.\n\n";
  return md.str();
}

void inertia_json(const InertiaSection& s, nlohmann::json& results) {
  const double j_true = s.plant_inertia_kg_m2;
  const auto error_pct = [j_true](double j) { return 100 * (j - j_true) / j_true; };
  for (const auto& r : s.rows) {
    results["inertia"].push_back({{"label", r.label},
                                  {"wn_rad_s", r.pd.wn_rad_s},
                                  {"tau_s", r.pd.tau_s},
                                  {"inertia_kg_m2", r.pd.inertia_kg_m2},
                                  {"plant_inertia_kg_m2", j_true},
                                  {"error_pct", error_pct(r.pd.inertia_kg_m2)},
                                  {"third_order_inertia_kg_m2", r.third.inertia_kg_m2},
                                  {"third_order_error_pct", error_pct(r.third.inertia_kg_m2)},
                                  {"third_order_motor_tau_s", r.third.motor_tau_s},
                                  {"kd_implied", r.third.kd_implied},
                                  {"loop_fit_inertia_kg_m2", r.loop_fit_inertia_kg_m2},
                                  {"loop_fit_error_pct", error_pct(r.loop_fit_inertia_kg_m2)}});
  }
}

}  // namespace horizon::cli::exp::all
