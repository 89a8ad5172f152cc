#!/usr/bin/env python3
"""Reads a recording, runs the horizon estimator on it and plots the estimated roll angle.

    PYTHONPATH=build/default/python tools/horizon_angle.py recording.aedat4 -o angle.png

An example of the Python module (docs/python.md): horizon.open() streams the
file in 10 ms batches, horizon.Estimator.run() ticks at 1 kHz in recording time
(the numbers of `horizon replay --log`), matplotlib draws the angle, the ticks
with a measured line, and the rate.
"""

import argparse
import sys

import numpy as np

import horizon


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("recording", help="any recording horizon reads")
    ap.add_argument("--mode", default="refined", choices=["paper", "refined"], help="estimator mode (refined)")
    ap.add_argument("--tick-hz", type=float, default=1000.0, help="tick rate in recording time (1000)")
    ap.add_argument("-o", "--output", default="horizon_angle.png", help="PNG to write (horizon_angle.png)")
    a = ap.parse_args()

    import matplotlib
    matplotlib.use("Agg")  # writes a file; no display needed
    import matplotlib.pyplot as plt

    try:
        with horizon.open(a.recording, delta_t_us=10000) as reader:
            est = horizon.Estimator(mode=a.mode, width=reader.width or 240, height=reader.height or 180)
            ticks = est.run(reader, tick_hz=a.tick_hz)
            n_events = reader.events_read
    except (OSError, ValueError) as e:
        print("horizon_angle: error: %s" % e, file=sys.stderr)
        return 2
    if len(ticks) == 0:
        print("horizon_angle: %s holds no events" % a.recording, file=sys.stderr)
        return 2

    t = (ticks["t"] - ticks["t"][0]) * 1e-6
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5), constrained_layout=True)
    ax1.plot(t, ticks["angle_deg"], lw=1, label="estimate (Kalman)")
    valid = ticks["valid"]
    ax1.plot(t[valid], ticks["meas_angle_deg"][valid], ".", ms=1.5, alpha=0.5, label="measured line")
    ax1.set_ylabel("roll angle [°]")
    ax1.legend(loc="best", fontsize="small")
    ax1.grid(alpha=0.3)
    ax2.plot(t, ticks["rate_dps"], lw=1, color="C2")
    ax2.set_ylabel("roll rate [°/s]")
    ax2.set_xlabel("recording time [s]")
    ax2.grid(alpha=0.3)
    fig.suptitle("%s — %s estimator, %d events" % (a.recording.split("/")[-1], a.mode, n_events), fontsize="medium")
    fig.savefig(a.output, dpi=120)
    print("horizon_angle: %d events, %d ticks (%.1f %% with a line), %s" %
          (n_events, len(ticks), 100.0 * np.mean(valid), a.output))
    return 0


if __name__ == "__main__":
    sys.exit(main())
