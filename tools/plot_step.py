"""tools/plot_step.py — step responses overlaid (paper Fig. 7).

Input JSON: {"ref_deg": 90, "series": [{"label", "t_s": [...], "angle_deg": [...],
"metrics": {...}, "lag_ms": optional}], "lag_reference": optional label, "ref_t_s", "ref_angle_deg"}.
"lag_ms" is the cross-correlation lag of a response behind the reference run named by
"lag_reference" (the statistic the eye sees when the curves are shifted copies).
"""
import textwrap

from plot_common import figure, legend_right, load_args, save, style

data, out = load_args()
fig, ax = figure(9.0, 4.6)
for i, s in enumerate(data["series"]):
    m = s.get("metrics", {})
    extra = []
    if m:
        extra.append(f"rise {m['rise_time_s'] * 1000:.0f} ms, overshoot {m['overshoot_pct']:.1f} %")
    if "lag_ms" in s:
        extra.append(f"lag {s['lag_ms']:+.0f} ms behind {data.get('lag_reference', 'the reference run')}")
    label = s["label"] + (" (" + "; ".join(extra) + ")" if extra else "")
    st = style(i)
    ax.plot(s["t_s"], s["angle_deg"], color=st["color"], ls=st["linestyle"], lw=1.5, label=textwrap.fill(label, 40))
if "ref_t_s" in data:
    ax.plot(data["ref_t_s"], data["ref_angle_deg"], color="black", ls=":", lw=1, label="reference α_des")
elif "ref_deg" in data:
    ax.axhline(data["ref_deg"], color="black", ls=":", lw=1, label="reference α_des")
ax.set_xlabel("time [s]")
ax.set_ylabel("roll [°]")
ax.set_title(f"{data.get('ref_deg', 90):.0f}° step response (true angle)")
legend_right(ax)
save(fig, out)
