"""tools/plot_thrust_map.py — load-cell thrust samples with the fitted quadratic.

Input JSON: {"series": [{"label", "duty": [...], "thrust_n": [...], "fit": {"a", "b", "c",
"rms_residual_n", "points"}}]}. The fit is drawn over the duties of its samples and
clipped at zero thrust (a thrust below zero is not a load-cell reading).
"""
from plot_common import figure, legend_right, load_args, save, style

data, out = load_args()
fig, ax = figure(9.5, 4.2)
for i, s in enumerate(data["series"]):
    st = style(i)
    ax.plot(s["duty"], s["thrust_n"], st["marker"], color=st["color"], ms=3, ls="none", label=s["label"])
    f = s["fit"]
    lo, hi = min(s["duty"]), max(s["duty"])
    xs = [lo + (hi - lo) * k / 100 for k in range(101)]
    ys = [f["a"] * x * x + f["b"] * x + f["c"] for x in xs]
    kept = [(x, y) for x, y in zip(xs, ys) if y >= 0]
    n = f.get("points", len(s["duty"]))
    rms = f" ± {f['rms_residual_n']:.3f} N rms" if "rms_residual_n" in f else ""
    ax.plot([x for x, _ in kept], [y for _, y in kept], ls=st["linestyle"], color=st["color"],
            label=f"{f['a']:.3f}·d² + {f['b']:.3f}·d + {f['c']:.3f} N{rms}, n = {n}")
ax.set_xlabel("duty d [fraction of full throttle]")
ax.set_ylabel("thrust [N]")
ax.set_ylim(bottom=0.0)
ax.set_title("Thrust map (load cell)")
legend_right(ax)
save(fig, out)
