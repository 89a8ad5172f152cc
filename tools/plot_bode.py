"""tools/plot_bode.py — Bode gain and phase with the fitted third-order-plus-delay model.

Input JSON: {"series": [{"label", "points": [{"omega_rad_s", "gain_db", "phase_deg"}],
"fit": {"model": {"K", "wn_rad_s", "zeta", "T_s", "Td_s"}}}]}; optional per point
"gain_sigma_db", "phase_sigma_deg" (error bars) and "kept" (false: hollow, dropped by the
SNR rule), optional "fit_pd", "fit_weighted", "fit_joint" models. The model curves are
evaluated here from the fitted parameters.
"""
import cmath
import math

from plot_common import load_args, plt, save

data, out = load_args()


def model(m, w):
    s = complex(0, w)
    wn = m["wn_rad_s"]
    tz = m.get("tz_s", 0.0)
    g = m["K"] * wn * wn / (s * s + 2 * m["zeta"] * wn * s + wn * wn) / (m["T_s"] * s + 1) * (1 + tz * s)
    gain = 20 * math.log10(abs(g))
    phase = (-math.atan2(2 * m["zeta"] * wn * w, wn * wn - w * w) - math.atan(w * m["T_s"]) - w * m["Td_s"]
             + math.atan(w * tz))
    return gain, math.degrees(phase)


fig, (ag, ap) = plt.subplots(2, 1, figsize=(12, 6.5), sharex=True)
for i, s in enumerate(data["series"]):
    c = f"C{i}"
    w = [p["omega_rad_s"] for p in s["points"]]
    # Points the SNR rule dropped are drawn hollow; error bars are the batch-means σ.
    for kept in (True, False):
        sel = [p for p in s["points"] if p.get("kept", True) == kept]
        if not sel:
            continue
        ws = [p["omega_rad_s"] for p in sel]
        face = c if kept else "none"
        lab = s["label"] if kept else None
        ag.errorbar(ws, [p["gain_db"] for p in sel], yerr=[p.get("gain_sigma_db", 0.0) for p in sel], fmt="o",
                    color=c, mfc=face, label=lab, capsize=2)
        ap.errorbar(ws, [p["phase_deg"] for p in sel], yerr=[p.get("phase_sigma_deg", 0.0) for p in sel], fmt="o",
                    color=c, mfc=face, capsize=2)
    ag.set_xscale("log")
    for key, ls in (("fit", "-"), ("fit_pd", "--"), ("fit_weighted", "-."), ("fit_joint", (0, (5, 1, 1, 1, 1, 1)))):
      fit = s.get(key)
      if fit and w:
        m = fit["model"]
        lo, hi = min(w), max(w)
        grid = [lo * (hi / lo) ** (k / 199) for k in range(200)]
        curve = [model(m, x) for x in grid]
        lab = (f"{key}: ωn {m['wn_rad_s']:.2f} rad/s, ζ {m['zeta']:.2f}, T {m['T_s']*1000:.1f} ms, "
               f"Td {m['Td_s']*1000:.1f} ms")
        ag.semilogx(grid, [g for g, _ in curve], linestyle=ls, color=c, label=lab)
        ap.semilogx(grid, [p for _, p in curve], linestyle=ls, color=c)
    lf = s.get("fit_loop")
    if lf and w:
        lo, hi = min(w), max(w)
        grid = [lo * (hi / lo) ** (k / 199) for k in range(200)]
        gains, phases, prev = [], [], None
        for x in grid:
            sj = complex(0, x)
            plant = cmath.exp(-sj * lf["Td_s"]) / (lf["J_kg_m2"] * sj * sj * (lf["tau_m_s"] * sj + 1))
            lval = (lf["kd"] * sj + lf["kp"]) * plant
            # Without rate feed-forward (α̇_des = 0) only kp acts on the reference.
            h = (lval if lf.get("rate_feedforward", True) else lf["kp"] * plant) / (1 + lval)
            p = math.degrees(cmath.phase(h))
            if prev is not None:
                while p - prev > 180:
                    p -= 360
                while p - prev <= -180:
                    p += 360
            prev = p
            gains.append(20 * math.log10(abs(h)))
            phases.append(p)
        lab = f"PD loop: J {lf['J_kg_m2']:.5f}, τm {lf['tau_m_s']*1000:.0f} ms, Td {lf['Td_s']*1000:.1f} ms"
        ag.semilogx(grid, gains, ":", color=c, label=lab)
        ap.semilogx(grid, phases, ":", color=c)
ag.set_ylabel("gain [dB]")
ap.set_ylabel("phase [°]")
ap.set_xlabel("ω [rad/s]")
ag.set_title(data.get("title", "Closed-loop Bode plot, α_des → α"))
for a in (ag, ap):
    a.grid(True, which="both", alpha=0.3)
ag.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
save(fig, out)
