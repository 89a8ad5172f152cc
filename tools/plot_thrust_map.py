"""tools/plot_thrust_map.py — load-cell thrust samples with the fitted quadratic.

Input JSON: {"series": [{"label", "duty": [...], "thrust_n": [...], "fit": {"a", "b", "c"}}]}.
"""
from plot_common import load_args, plt, save

data, out = load_args()
fig, ax = plt.subplots(figsize=(6, 4))
for i, s in enumerate(data["series"]):
    c = f"C{i}"
    ax.plot(s["duty"], s["thrust_n"], "o", color=c, ms=3, label=s["label"])
    f = s["fit"]
    xs = [k / 100 for k in range(101)]
    ax.plot(xs, [f["a"] * x * x + f["b"] * x + f["c"] for x in xs], "-", color=c,
            label=f"{f['a']:.3f}·d² + {f['b']:.3f}·d + {f['c']:.3f}")
ax.set_xlabel("duty")
ax.set_ylabel("thrust [N]")
ax.set_title("Thrust map (load cell)")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=8)
save(fig, out)
