"""tools/plot_angle.py — estimated vs true roll angle over time, and the error.

Input JSON: {"label", "truth_label", "t_s": [...], "est_deg": [...], "true_deg": [...]}.
"truth_label" names where the truth comes from ("true angle (simulator)", "encoder", ...).
"""
import textwrap

from plot_common import figure, legend_right, load_args, save, style

data, out = load_args()
fig, (a1, a2) = figure(8.0, 5.5, nrows=2, ncols=1, sharex=True, gridspec_kw={"height_ratios": [2, 1]})
t = data["t_s"]
truth = data.get("truth_label", "true angle")
a1.plot(t, data["true_deg"], color="black", lw=1.2, label=truth)
a1.plot(t, data["est_deg"], color=style(0)["color"], lw=1.0, ls="--", label="estimate")
a1.set_ylabel("roll [°]")
a1.set_title(textwrap.fill(data.get("label", "estimated vs true angle"), 80))
legend_right(a1)
a2.plot(t, [e - g for e, g in zip(data["est_deg"], data["true_deg"])], color=style(3)["color"], lw=0.8)
a2.set_ylabel("estimate − truth [°]")
a2.set_xlabel("time [s]")
save(fig, out)
