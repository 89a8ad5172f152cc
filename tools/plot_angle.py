"""tools/plot_angle.py — estimated vs true roll angle over time, and the error.

Input JSON: {"label", "t_s": [...], "est_deg": [...], "true_deg": [...]}.
"""
from plot_common import load_args, plt, save

data, out = load_args()
fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
t = data["t_s"]
a1.plot(t, data["true_deg"], "k-", lw=1, label="true (encoder)")
a1.plot(t, data["est_deg"], "C0-", lw=1, label="estimate")
a1.set_ylabel("roll [°]")
a1.set_title(data.get("label", "estimated vs true angle"))
a1.legend(fontsize=8)
a2.plot(t, [e - g for e, g in zip(data["est_deg"], data["true_deg"])], "C3-", lw=0.8)
a2.set_ylabel("error [°]")
a2.set_xlabel("time [s]")
for a in (a1, a2):
    a.grid(True, alpha=0.3)
save(fig, out)
