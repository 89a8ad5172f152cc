"""tools/plot_step.py — step responses overlaid.

Input JSON: {"ref_deg": 90, "series": [{"label", "t_s": [...], "angle_deg": [...],
"metrics": {...}}]}.
"""
from plot_common import load_args, plt, save

data, out = load_args()
fig, ax = plt.subplots(figsize=(7, 4.5))
for i, s in enumerate(data["series"]):
    m = s.get("metrics", {})
    extra = ""
    if m:
        extra = f" (rise {m['rise_time_s']*1000:.0f} ms, OS {m['overshoot_pct']:.1f} %)"
    ax.plot(s["t_s"], s["angle_deg"], color=f"C{i}", label=s["label"] + extra)
if "ref_t_s" in data:
    ax.plot(data["ref_t_s"], data["ref_angle_deg"], "k--", lw=1, label="reference")
elif "ref_deg" in data:
    ax.axhline(data["ref_deg"], color="k", ls="--", lw=1, label="reference")
ax.set_xlabel("time [s]")
ax.set_ylabel("roll [°]")
ax.set_title("90° step response")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=8)
save(fig, out)
