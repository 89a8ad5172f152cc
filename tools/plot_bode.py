"""tools/plot_bode.py — Bode gain and phase with the fitted third-order-plus-delay model (paper Fig. 8).

Input JSON: {"series": [{"label", "points": [{"omega_rad_s", "gain_db", "phase_deg"}],
"fit": {"model": {"K", "wn_rad_s", "zeta", "T_s", "Td_s"}}}]}; optional per point
"gain_sigma_db", "phase_sigma_deg" (error bars) and "kept" (false: hollow, dropped by the
SNR rule), optional "fit_pd", "fit_weighted", "fit_joint" models and a "fit_loop" PD-loop
model. The model curves are evaluated here from the fitted parameters, over the
frequencies of the points.

"paper": {"wn_rad_s", "td_ms": {"vision": 13.8, "encoder": 5.9}} marks the paper's
numbers: ωn as a vertical line, and on the phase axis the series' plain fit with its Td
replaced by the paper's Td (the key the series' label starts with names which one applies).

With more than four series (or "grid": true) the series are drawn as small multiples,
one gain/phase pair per loop (a loop's series share the label up to " [output: ...]"),
plain fits only; otherwise all series share one pair of axes with every fit.
"""
import cmath
import math
import textwrap

from matplotlib.lines import Line2D

from plot_common import PAPER, figure, legend_right, load_args, plt, save, style, DPI

data, out = load_args()
series = data["series"]
paper = data.get("paper", {})
FITS = (("fit", "plain fit", "-"), ("fit_pd", "fit with PD zero", "--"), ("fit_weighted", "weighted fit", "-."),
        ("fit_joint", "joint fit", (0, (5, 1, 1, 1, 1, 1))))


def model(m, w, td_s=None):
    s = complex(0, w)
    wn = m["wn_rad_s"]
    tz = m.get("tz_s", 0.0)
    td = m["Td_s"] if td_s is None else td_s
    g = m["K"] * wn * wn / (s * s + 2 * m["zeta"] * wn * s + wn * wn) / (m["T_s"] * s + 1) * (1 + tz * s)
    gain = 20 * math.log10(abs(g))
    phase = (-math.atan2(2 * m["zeta"] * wn * w, wn * wn - w * w) - math.atan(w * m["T_s"]) - w * td
             + math.atan(w * tz))
    return gain, math.degrees(phase)


def grid_of(w):
    lo, hi = min(w), max(w)
    return [lo * (hi / lo) ** (k / 199) for k in range(200)]


def loop_curve(lf, grid):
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
    return gains, phases


def paper_td_ms(label):
    for key, v in paper.get("td_ms", {}).items():  # "vision" / "encoder"
        if label.startswith(key):
            return v
    return None


def points(ag, ap, s, st, face_kept=True):
    for kept in (True, False):
        sel = [p for p in s["points"] if p.get("kept", True) == kept]
        if not sel:
            continue
        ws = [p["omega_rad_s"] for p in sel]
        face = st["color"] if kept and face_kept else "none"
        for a, key, sig in ((ag, "gain_db", "gain_sigma_db"), (ap, "phase_deg", "phase_sigma_deg")):
            a.errorbar(ws, [p[key] for p in sel], yerr=[p.get(sig, 0.0) for p in sel], fmt=st["marker"],
                       color=st["color"], mfc=face, ms=4, capsize=2, lw=0.8)


def fit_label(name, m):
    return (f"{name}: ωn {m['wn_rad_s']:.2f} rad/s, ζ {m['zeta']:.2f}, T {m['T_s'] * 1000:.1f} ms, "
            f"Td {m['Td_s'] * 1000:.2f} ms")


def mark_paper_wn(axes_, handles, labels):
    if "wn_rad_s" not in paper:
        return
    for a in axes_:
        a.axvline(paper["wn_rad_s"], **PAPER)
    if handles is not None:
        handles.append(Line2D([], [], **PAPER))
        labels.append(f"paper ωn {paper['wn_rad_s']:.2f} rad/s")


PAPER_TD = dict(PAPER, linestyle=":", linewidth=1.4)
LOOP_LS = (0, (1, 1, 4, 1))  # the PD-loop fit
SERIES_LW = [1.9, 1.0, 1.4, 0.7]


def finish(ag, ap, bottom=True):
    ag.set_xscale("log")
    ap.set_xscale("log")
    ag.set_ylabel("gain [dB]")
    ap.set_ylabel("phase [°]")
    if bottom:
        ap.set_xlabel("ω [rad/s]")
    for a in (ag, ap):
        a.grid(True, which="both")


def single():
    fig, (ag, ap) = figure(11.5, 6.2, nrows=2, ncols=1, sharex=True)
    handles, labels = [], []
    paper_drawn = False
    for i, s in enumerate(series):
        st = style(i)
        # The fit kind sets the dash; the series sets colour, marker and line width (greyscale keeps the width).
        lw = SERIES_LW[i % len(SERIES_LW)]
        w = [p["omega_rad_s"] for p in s["points"]]
        points(ag, ap, s, st)
        n_kept = sum(1 for p in s["points"] if p.get("kept", True))
        handles.append(Line2D([], [], color=st["color"], marker=st["marker"], ls="none"))
        labels.append(textwrap.fill(f"{s['label']} ({len(w)} points, {n_kept} kept by the SNR rule; "
                                    "hollow: dropped)", 62))
        if not w:
            continue
        grid = grid_of(w)
        for key, name, ls in FITS:
            fit = s.get(key)
            if not fit:
                continue
            curve = [model(fit["model"], x) for x in grid]
            ag.plot(grid, [g for g, _ in curve], ls=ls, color=st["color"], lw=lw)
            ap.plot(grid, [p for _, p in curve], ls=ls, color=st["color"], lw=lw)
            handles.append(Line2D([], [], color=st["color"], ls=ls, lw=lw))
            labels.append("  " + fit_label(name, fit["model"]))
        lf = s.get("fit_loop")
        if lf:
            gains, phases = loop_curve(lf, grid)
            ag.plot(grid, gains, ls=LOOP_LS, color=st["color"], lw=lw)
            ap.plot(grid, phases, ls=LOOP_LS, color=st["color"], lw=lw)
            handles.append(Line2D([], [], color=st["color"], ls=LOOP_LS, lw=lw))
            labels.append(f"  PD-loop fit: J {lf['J_kg_m2']:.5f} kg·m², τm {lf['tau_m_s'] * 1000:.0f} ms, "
                          f"Td {lf['Td_s'] * 1000:.2f} ms")
        td = paper_td_ms(s["label"])
        if td is not None and s.get("fit") and not paper_drawn:
            paper_drawn = True  # once, for the first series the paper's Td applies to
            ap.plot(grid, [model(s["fit"]["model"], x, td / 1000.0)[1] for x in grid], **PAPER_TD)
            handles.append(Line2D([], [], **PAPER_TD))
            labels.append(f"  its plain fit with the paper's Td {td} ms (phase)")
    mark_paper_wn((ag, ap), handles, labels)
    finish(ag, ap)
    ag.set_title(textwrap.fill(data.get("title", "Closed-loop Bode plot, α_des → α"), 90))
    legend_right(ag, handles, labels)
    return fig


def small_multiples():
    groups = {}
    for s in series:
        base = s["label"].split(" [output:")[0]
        groups.setdefault(base, []).append(s)
    names = list(groups)
    ncols = min(3, len(names))
    nblocks = math.ceil(len(names) / ncols)
    fig = plt.figure(figsize=(4.6 * ncols, 3.5 * nblocks + 0.8), dpi=DPI, layout="constrained")
    gs = fig.add_gridspec(2 * nblocks + 1, ncols, height_ratios=[1.0, 1.0] * nblocks + [0.28])
    for k, base in enumerate(names):
        b, c = divmod(k, ncols)
        ag = fig.add_subplot(gs[2 * b, c])
        ap = fig.add_subplot(gs[2 * b + 1, c], sharex=ag)
        plt.setp(ag.get_xticklabels(), visible=False)
        tds = []
        w_all = []
        for j, s in enumerate(groups[base]):
            st = style(j)
            points(ag, ap, s, st)
            w = [p["omega_rad_s"] for p in s["points"]]
            w_all += w
            if w and s.get("fit"):
                grid = grid_of(w)
                curve = [model(s["fit"]["model"], x) for x in grid]
                ag.plot(grid, [g for g, _ in curve], ls=st["linestyle"], color=st["color"], lw=1.2)
                ap.plot(grid, [p for _, p in curve], ls=st["linestyle"], color=st["color"], lw=1.2)
                tds.append(f"{s['fit']['model']['Td_s'] * 1000:.1f}")
        td = paper_td_ms(base)
        first = groups[base][0]
        if td is not None and first.get("fit") and w_all:
            grid = grid_of(w_all)
            ap.plot(grid, [model(first["fit"]["model"], x, td / 1000.0)[1] for x in grid], **PAPER_TD)
        mark_paper_wn((ag, ap), None, None)
        finish(ag, ap)
        title = textwrap.fill(base, 48) + "\nplain-fit Td " + " / ".join(tds) + " ms"
        if td is not None:
            title += f" (paper {td} ms)"
        ag.set_title(title, fontsize=8)
    lax = fig.add_subplot(gs[2 * nblocks, :])
    lax.axis("off")
    s0, s1 = style(0), style(1)
    handles = [Line2D([], [], color=s0["color"], marker=s0["marker"], ls=s0["linestyle"]),
               Line2D([], [], color=s1["color"], marker=s1["marker"], ls=s1["linestyle"]),
               Line2D([], [], color="grey", marker="o", mfc="none", ls="none"),
               Line2D([], [], **PAPER), Line2D([], [], **PAPER_TD)]
    labels = ["output: true angle (points ± σ, plain fit)", "output: feedback signal (points ± σ, plain fit)",
              "hollow: point dropped by the SNR rule", f"paper ωn {paper.get('wn_rad_s', 0):.2f} rad/s",
              "true-angle plain fit with the paper's Td (phase)"]
    if "wn_rad_s" not in paper:
        handles, labels = handles[:3], labels[:3]
    lax.legend(handles, labels, loc="center", ncol=3, frameon=False)
    fig.suptitle(data.get("title", "Closed-loop Bode plots, α_des → α, one loop per panel pair"), fontsize=10)
    return fig


fig = small_multiples() if data.get("grid") or len(series) > 4 else single()
save(fig, out)
