"""tools/plot_accuracy.py — the accuracy suite: orientation RMSE per scene, speed and mode.

Input JSON (written by `horizon experiment accuracy --plot DIR`):
{"sim": [{"scene", "speed_dps", "modes": {"paper"|"refined"|"refined-gated":
{"orientation_rmse_deg", "hops", "line_switches", ...}}}], "real": [...]}
Top: orientation RMSE (log scale) per scene, one group of bars per scene and
speed, one bar per mode; a bar whose run hopped to another line is hatched.
Bottom (when real recordings were run): agreement with the reference per file.
"""
from plot_common import load_args, plt, save

data, out = load_args()
sim = data.get("sim", [])
real = data.get("real", [])
modes = ["paper", "refined-gated", "refined"]
colours = {"paper": "C7", "refined-gated": "C1", "refined": "C0"}
rows = 2 if real else 1
fig, axes = plt.subplots(rows, 1, figsize=(max(8, 0.45 * len(sim) + 2), 4.5 * rows), squeeze=False)
ax = axes[0][0]
width = 0.8 / len(modes)
labels = []
for i, r in enumerate(sim):
    labels.append(f"{r['scene']}\n{r['speed_dps']:.0f}°/s")
    for k, m in enumerate(modes):
        s = r["modes"].get(m)
        if s is None:
            continue
        v = s["orientation_rmse_deg"]
        v = v if v == v and v > 0 else 1e-3
        hopped = s.get("hops", 0) > 0 or s.get("line_switches", 0) > 0
        ax.bar(i + (k - 1) * width, v, width, color=colours[m], hatch="//" if hopped else None,
               edgecolor="k" if hopped else colours[m], lw=0.5, label=m if i == 0 else None)
ax.set_yscale("log")
ax.axhline(1.0, color="k", ls="--", lw=0.8, label="1° (acceptance)")
ax.set_xticks(range(len(sim)))
ax.set_xticklabels(labels, rotation=90, fontsize=7)
ax.set_ylabel("orientation RMSE [°] (mod 180°, tracked line's offset removed)")
ax.set_title(f"Estimator accuracy by scene, speed and mode ({data.get('seeds', 1)} seed(s) × "
             f"{data.get('duration_s', 0):.0f} s; hatched = the run hopped to another line)")
ax.grid(True, axis="y", alpha=0.3)
ax.legend(fontsize=8)
if real:
    ax = axes[1][0]
    names = [r["file"].split("/")[-1].replace("dvSave-2024_11_26_", "").replace(".aedat4crop_100x100.aedat4", "")
             for r in real]
    for k, m in enumerate(["paper", "refined"]):
        ys = [100.0 * r["modes"][m]["agreement"] for r in real]
        ax.bar([i + (k - 0.5) * 0.4 for i in range(len(real))], ys, 0.4, color=colours[m], label=m)
    ax.set_xticks(range(len(real)))
    ax.set_xticklabels(names, rotation=90, fontsize=7)
    ax.set_ylabel("locked ticks within 3° of the reference [%]")
    ax.set_title("Real recordings: agreement with the fine-Hough reference (strongest line per 2 ms)")
    ax.set_ylim(0, 100)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
save(fig, out)
