"""tools/plot_latency.py — latency budget as a stacked bar, one bar per setting.

Input JSON: {"budgets": [{"label", "stages": [{"name", "mean_ms"}], "measured_ms": {...}}]}.
"""
from plot_common import load_args, plt, save

data, out = load_args()
budgets = data["budgets"]
names = []
for b in budgets:
    for s in b["stages"]:
        if s["name"] not in names:
            names.append(s["name"])
fig, ax = plt.subplots(figsize=(8, 5))
x = list(range(len(budgets)))
bottom = [0.0] * len(budgets)
cmap = plt.get_cmap("tab20")
for k, n in enumerate(names):
    vals = []
    for b in budgets:
        vals.append(sum(s["mean_ms"] for s in b["stages"] if s["name"] == n))
    ax.bar(x, vals, bottom=bottom, color=cmap(k % 20), label=n, width=0.55)
    bottom = [a + v for a, v in zip(bottom, vals)]
for i, b in enumerate(budgets):
    for j, (lab, v) in enumerate(sorted(b.get("measured_ms", {}).items())):
        ax.plot([i - 0.35, i + 0.35], [v, v], color="k", lw=1.5, ls=["-", "--", ":", "-."][j % 4])
        ax.text(i + 0.37, v, f"{lab} {v:.1f}", fontsize=7, va="center")
ax.set_xticks(x)
ax.set_xticklabels([b["label"] for b in budgets])
ax.set_ylabel("delay [ms]")
ax.set_title("Latency budget, pixel → thrust (lines: measured)")
ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
ax.grid(True, axis="y", alpha=0.3)
save(fig, out)
