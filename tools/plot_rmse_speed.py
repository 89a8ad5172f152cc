"""tools/plot_rmse_speed.py — RMSE vs angular speed with the delay regression line.

Input JSON: {"series": [{"label", "points": [{"speed_dps", "rmse_deg", "used"}],
"linear": {"ok", "intercept_deg", "delay_ms", "delay_stderr_ms"}}], "paper": {...}}
(a single result object without "series" is accepted too).
"""
from plot_common import load_args, plt, save

data, out = load_args()
series = data.get("series") or [dict(data, label=data.get("label", "horizon"))]
fig, ax = plt.subplots(figsize=(7, 4.5))
for i, s in enumerate(series):
    colour = f"C{i}"
    xs = [p["speed_dps"] for p in s["points"]]
    ys = [p["rmse_deg"] for p in s["points"]]
    used = [p.get("used", True) for p in s["points"]]
    ax.plot([x for x, u in zip(xs, used) if u], [y for y, u in zip(ys, used) if u], "o", color=colour,
            label=s["label"])
    ax.plot([x for x, u in zip(xs, used) if not u], [y for y, u in zip(ys, used) if not u], "o",
            mfc="none", color=colour)
    fit = s.get("linear", {})
    if fit.get("ok") and xs:
        x0, x1 = 0.0, max(xs)
        c, tau = fit["intercept_deg"], fit["delay_ms"] / 1000.0
        ax.plot([x0, x1], [c + tau * x0, c + tau * x1], "-", color=colour,
                label=f"fit: {fit['delay_ms']:.1f} ± {fit['delay_stderr_ms']:.1f} ms")
paper = data.get("paper")
if paper:
    xs_all = [p["speed_dps"] for s in series for p in s["points"]] or [1000]
    x1 = max(xs_all)
    ax.plot([0, x1], [paper["floor_deg"], paper["floor_deg"] + paper["delay_ms"] / 1000.0 * x1], "k--",
            lw=1, label=f"paper: {paper['floor_deg']:.1f}° floor, {paper['delay_ms']:.0f} ms")
ax.set_xlabel("angular speed [°/s]")
ax.set_ylabel("RMSE [°]")
ax.set_title("Estimation RMSE vs angular speed (slope = delay)")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=8)
save(fig, out)
