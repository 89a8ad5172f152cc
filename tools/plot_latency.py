"""tools/plot_latency.py — latency budget as a stacked bar, one bar per setting.

Input JSON: {"budgets": [{"label", "stages": [{"name", "mean_ms", "stderr_ms", "resolved"}],
"measured_ms": {"<what>": value}, "measured_stderr_ms": {"<what>": value}}]}.
A stage whose time is not resolved (negative: the ablation cannot tell it from
zero) is not drawn as a bar; it is listed under the legend with its value and
uncertainty. The measured delay is a marker with its ±1σ error bar.
"""
import textwrap

from plot_common import HATCHES, colour, figure, legend_right, load_args, save
from matplotlib.patches import Patch
from matplotlib.lines import Line2D

data, out = load_args()
budgets = data["budgets"]


def resolved(s):
    return s.get("resolved", s["mean_ms"] >= 0.0)


names = []
for b in budgets:
    for s in b["stages"]:
        if resolved(s) and s["name"] not in names:
            names.append(s["name"])
fig, ax = figure(9.5, 4.8)
x = list(range(len(budgets)))
bottom = [0.0] * len(budgets)
handles, labels = [], []
for k, n in enumerate(names):
    vals = [sum(s["mean_ms"] for s in b["stages"] if s["name"] == n and resolved(s)) for b in budgets]
    ax.bar(x, vals, bottom=bottom, color=colour(k), hatch=HATCHES[(k // 8 + k) % len(HATCHES)], edgecolor="white",
           linewidth=0.5, width=0.55)
    handles.append(Patch(facecolor=colour(k), hatch=HATCHES[(k // 8 + k) % len(HATCHES)], edgecolor="white"))
    labels.append(n)
    bottom = [a + v for a, v in zip(bottom, vals)]
markers = ["D", "o", "s", "^"]
top = max(bottom + [0.0])
for j, what in enumerate(sorted({k for b in budgets for k in b.get("measured_ms", {})})):
    xs, ys, es = [], [], []
    for i, b in enumerate(budgets):
        if what in b.get("measured_ms", {}):
            xs.append(i + 0.36)
            ys.append(b["measured_ms"][what])
            es.append(b.get("measured_stderr_ms", {}).get(what, 0.0))
    ax.errorbar(xs, ys, yerr=es, fmt=markers[j % len(markers)], color="black", ms=5, capsize=3, lw=1)
    handles.append(Line2D([], [], color="black", marker=markers[j % len(markers)], ls="none"))
    labels.append(f"{what} ± 1σ")
    top = max([top] + [y + e for y, e in zip(ys, es)])
# Not-resolved stages, one legend line per stage and value (the settings that share it named together).
unresolved = {}
for b in budgets:
    for s in b["stages"]:
        if not resolved(s):
            key = (s["name"], f"{s['mean_ms']:.3f} ± {s.get('stderr_ms', 0.0):.3f} ms")
            unresolved.setdefault(key, []).append(b["label"].replace("_", " "))
for (name, value), where in unresolved.items():
    handles.append(Patch(facecolor="none", edgecolor="none"))
    labels.append(textwrap.fill(f"not resolved (not drawn): {name}, {value} in {', '.join(where)}", 46))
ax.set_xticks(x)
ax.set_xticklabels([textwrap.fill(b["label"].replace("_", " "), 12) for b in budgets])
ax.set_xlim(-0.5, len(budgets) - 0.3)
ax.set_ylim(0.0, top * 1.08 if top > 0 else 1.0)
ax.set_ylabel("delay [ms]")
ax.set_xlabel("driver setting")
ax.set_title("Latency budget, pixel → estimate (bars: stages; markers: measured)")
ax.grid(True, axis="y")
ax.grid(False, axis="x")
legend_right(ax, handles, labels)
save(fig, out)
