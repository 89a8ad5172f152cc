"""tools/plot_repeat.py — fitted Bode delays over several seeds, one panel per loop.

Input JSON: {"series": [{"label", "seeds": [...], "quantities": [{"name", "values", "median", ...}]}],
             "paper_td_ms": {"<label substring>": value}}.
Each row is one fitted delay (quantities whose name ends in "[ms]"); dots are the
seeds, the bar is the median; the paper's Td is a dashed line where it applies.
"""
import textwrap

from matplotlib.lines import Line2D

from plot_common import PAPER, colour, figure, load_args, save

data, out = load_args()
series = data["series"]
paper = data.get("paper_td_ms", {})
fig, axes = figure(6.0 * len(series), 5.2, nrows=1, ncols=len(series), squeeze=False)
for ax, s in zip(axes[0], series):
    rows = [q for q in s["quantities"] if q["name"].endswith("[ms]")]
    # Absurd fits (a PD-loop Td of hundreds of ms on a short record) would hide
    # the rest: the axis stops at 60 ms and such values sit at the edge, labelled.
    marks = [v for key, v in paper.items() if key in s["label"]]
    xmax = min(60.0, max([v for q in rows for v in q["values"]] + marks + [1.0]) * 1.05)
    handles = [Line2D([], [], marker="o", color=colour(0), ls="none", alpha=0.7),
               Line2D([], [], marker="|", color="black", ms=10, mew=2, ls="none")]
    labels = [f"{len(s['seeds'])} seeds", "median"]
    for i, q in enumerate(rows):
        inside = [v for v in q["values"] if v <= xmax]
        beyond = [v for v in q["values"] if v > xmax]
        ax.scatter(inside, [i] * len(inside), s=18, color=colour(0), alpha=0.7, zorder=3)
        if beyond:
            ax.scatter([xmax] * len(beyond), [i] * len(beyond), s=30, marker=">", color=colour(1), zorder=3)
            ax.annotate("off scale: " + ", ".join(f"{v:.0f}" for v in beyond), (xmax, i), xytext=(-8, 7),
                        textcoords="offset points", fontsize=7, ha="right", va="bottom")
        if q["median"] <= xmax:
            ax.plot([q["median"], q["median"]], [i - 0.3, i + 0.3], color="black", lw=2, zorder=4)
    for key, v in paper.items():
        if key in s["label"]:
            ax.axvline(v, **PAPER)
            handles.append(Line2D([], [], **PAPER))
            labels.append(f"paper Td {v} ms")
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([q["name"].replace(" [ms]", "") for q in rows], fontsize=8)
    ax.set_ylim(len(rows) - 0.4, -1.4)  # inverted, with a free row on top for the off-scale labels
    # Delays cannot be negative; a fitted value slightly below zero (noise) stays visible.
    ax.set_xlim(min([0.0] + [v for q in rows for v in q["values"]]) - 0.5, xmax + 0.5)
    ax.set_xlabel("delay [ms]")
    ax.set_title(textwrap.fill(f"{s['label']}: {len(s['seeds'])} seeds (dots), median (bar)", 60), fontsize=9)
    ax.grid(True, axis="x")
    ax.grid(False, axis="y")
    ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(0.0, -0.12), ncol=len(labels), frameon=False)
save(fig, out)
