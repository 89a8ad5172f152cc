"""tools/plot_rmse_speed.py — RMSE vs angular speed with the delay regression line (paper Fig. 6).

Input JSON: {"series": [{"label", "points": [{"speed_dps", "rmse_deg", "samples", "used"}],
"linear": {"ok", "status", "intercept_deg", "delay_ms", "delay_stderr_ms", "r2", "points_used"}}],
"paper": {"floor_deg", "delay_ms", "delay_pm_ms"}} (a single result object without "series" is
accepted too). Filled markers: points in the paper-method fit; hollow: below its floor rule.
The fit is drawn only where the CLI reported it (linear.ok: enough points, RMSE rising with
speed), over the speeds of its points, with its uncertainty and number of points; otherwise
the legend says why there is no fit. The paper's line (floor + 12 ms slope) is dashed grey.
"""
import textwrap

from matplotlib.lines import Line2D

from plot_common import PAPER, figure, legend_right, load_args, save, style

data, out = load_args()
series = data.get("series") or [dict(data, label=data.get("label", "horizon"))]
fig, ax = figure(8.8, 4.6)
handles, labels = [], []
xs_all = [p["speed_dps"] for s in series for p in s["points"]]
for i, s in enumerate(series):
    st = style(i)
    pts = s["points"]
    used = [p for p in pts if p.get("used", True)]
    unused = [p for p in pts if not p.get("used", True)]
    ax.plot([p["speed_dps"] for p in used], [p["rmse_deg"] for p in used], st["marker"], color=st["color"], ms=6)
    ax.plot([p["speed_dps"] for p in unused], [p["rmse_deg"] for p in unused], st["marker"], color=st["color"],
            mfc="none", ms=6)
    handles.append(Line2D([], [], color=st["color"], marker=st["marker"], ls="none"))
    labels.append(s["label"].replace("_", " "))
    fit = s.get("linear", {})
    if fit.get("ok") and used:
        c, tau = fit["intercept_deg"], fit["delay_ms"] / 1000.0
        x0, x1 = min(p["speed_dps"] for p in used), max(p["speed_dps"] for p in used)
        if tau > 0 and c + tau * x0 < 0:  # nothing below zero: an RMSE cannot be negative
            x0 = -c / tau
        ax.plot([x0, x1], [c + tau * x0, c + tau * x1], ls=st["linestyle"], color=st["color"], lw=1.5)
        handles.append(Line2D([], [], color=st["color"], ls=st["linestyle"], lw=1.5))
        labels.append(f"  fit: {fit['delay_ms']:.2f} ± {fit['delay_stderr_ms']:.2f} ms, "
                      f"r² {fit.get('r2', 0):.3f}, n = {fit.get('points_used', len(used))}")
    else:
        handles.append(Line2D([], [], color="none"))
        labels.append(textwrap.fill(f"no fit: {fit.get('status', 'not fitted')}", 44, initial_indent="  ",
                                    subsequent_indent="  "))
paper = data.get("paper")
if paper and xs_all:
    x0, x1 = min(xs_all + [0.0]), max(xs_all)
    k = paper["delay_ms"] / 1000.0
    ax.plot([x0, x1], [paper["floor_deg"] + k * x0, paper["floor_deg"] + k * x1], **PAPER)
    handles.append(Line2D([], [], **PAPER))
    pm = f" ± {paper['delay_pm_ms']:.0f}" if "delay_pm_ms" in paper else ""
    labels.append(f"paper: {paper['floor_deg']:.1f}° floor, {paper['delay_ms']:.0f}{pm} ms")
ax.set_xlabel("angular speed [°/s]")
ax.set_ylabel("RMSE [°]")
ax.set_ylim(bottom=0.0)
ax.set_xlim(left=0.0)
ax.set_title("Estimation RMSE vs angular speed\n(slope = delay; hollow: below the floor rule, not fitted)")
legend_right(ax, handles, labels)
save(fig, out)
