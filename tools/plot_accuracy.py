"""tools/plot_accuracy.py — the accuracy suite: orientation RMSE per scene, speed and mode.

Input JSON (written by `horizon experiment accuracy --plot DIR`):
{"seeds", "duration_s", "sim": [{"scene", "speed_dps", "modes": {"paper"|"refined-gated"|"refined":
{"orientation_rmse_deg", "hops", "line_switches", ...}}}], "real": [{"file", "modes": {"paper"|"refined":
{"agreement", ...}}}]}
One panel per speed: orientation RMSE (modulo 180°, the tracked line's offset
removed) per scene, one bar per mode (colour and hatch per mode); a run that
hopped to another line or switched is outlined black and listed in the legend.
The axis is linear up to 1° and logarithmic above (symlog), so the sub-degree
refined numbers and the paper's tens of degrees are both readable; it starts
at zero. The 1° acceptance line is marked. Last panel (when real recordings
were run): locked ticks within 3° of the reference per file and mode.
"""
from matplotlib.patches import Patch
from matplotlib.lines import Line2D

from plot_common import HATCHES, colour, figure, legend_right, load_args, save

data, out = load_args()
sim = data.get("sim", [])
real = data.get("real", [])
modes = ["paper", "refined-gated", "refined"]
style = {m: (colour(k), HATCHES[k + 1]) for k, m in enumerate(modes)}
speeds = sorted({r["speed_dps"] for r in sim})
scenes = []
for r in sim:
    if r["scene"] not in scenes:
        scenes.append(r["scene"])
panels = len(speeds) + (1 if real else 0)
width_in = max(7.0, 0.42 * max(len(scenes), len(real)) + 3.5)
fig, axes = figure(width_in, 2.9 * max(panels, 1) + 0.6, nrows=max(panels, 1), ncols=1, squeeze=False)
bar_w = 0.8 / len(modes)
hopped_runs = []
for p, speed in enumerate(speeds):
    ax = axes[p][0]
    top = 1.0
    for i, scene in enumerate(scenes):
        row = next((r for r in sim if r["scene"] == scene and r["speed_dps"] == speed), None)
        if row is None:
            continue
        for k, m in enumerate(modes):
            s = row["modes"].get(m)
            if s is None:
                continue
            v = s["orientation_rmse_deg"]
            if v is None or v != v:
                continue
            hopped = s.get("hops", 0) > 0 or s.get("line_switches", 0) > 0
            if hopped:
                hopped_runs.append(f"{m} {scene} {speed:.0f}°/s")
            c, h = style[m]
            ax.bar(i + (k - 1) * bar_w, v, bar_w, color=c, hatch=h, edgecolor="black" if hopped else "white",
                   linewidth=1.2 if hopped else 0.4)
            top = max(top, v)
    ax.set_yscale("symlog", linthresh=1.0, linscale=1.0)
    ax.set_ylim(0.0, top * 1.6)
    ax.axhline(1.0, color="#555555", ls=(0, (4, 2)), lw=1.0)
    ax.set_xlim(-0.6, len(scenes) - 0.4)
    ax.set_xticks(range(len(scenes)))
    ax.set_xticklabels(scenes, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("RMSE [°]")
    ax.set_title(f"{speed:.0f} °/s: orientation RMSE (mod 180°, tracked line's offset removed)")
handles = [Patch(facecolor=style[m][0], hatch=style[m][1], edgecolor="white") for m in modes]
labels = list(modes)
handles.append(Line2D([], [], color="#555555", ls=(0, (4, 2)), lw=1.0))
labels.append("1° (acceptance)")
handles.append(Patch(facecolor="white", edgecolor="black", linewidth=1.2))
labels.append(f"outlined: hopped or switched ({len(hopped_runs)} run(s))")
if speeds:
    legend_right(axes[0][0], handles, labels, fontsize=7)
if real:
    ax = axes[len(speeds)][0]
    names = [r["file"].split("/")[-1].replace("dvSave-2024_11_26_", "").replace(".aedat4crop_100x100.aedat4", "")
             for r in real]
    for k, m in enumerate(["paper", "refined"]):
        c, h = style[m]
        ys = [100.0 * r["modes"][m]["agreement"] for r in real]
        ax.bar([i + (k - 0.5) * 0.4 for i in range(len(real))], ys, 0.4, color=c, hatch=h, edgecolor="white",
               linewidth=0.4)
    ax.set_xlim(-0.6, len(real) - 0.4)
    ax.set_xticks(range(len(real)))
    ax.set_xticklabels(names, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("agreement [% of locked ticks]")
    ax.set_ylim(0, 100)
    ax.set_title("Real recordings: locked ticks within 3° of the fine-Hough reference (strongest line per 2 ms)")
    legend_right(ax, handles[0:1] + handles[2:3], ["paper", "refined"], fontsize=7)
fig.suptitle(f"Estimator accuracy: {data.get('seeds', 1)} seed(s) × {data.get('duration_s', 0):g} s per scene "
             f"and speed", fontsize=10)
save(fig, out)
