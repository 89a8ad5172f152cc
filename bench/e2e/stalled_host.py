#!/usr/bin/env python3
"""bench/e2e/stalled_host.py — the simulated daemon on a host that stalls it.

Runs `horizon run` (the simulated default: the disk held still, the loop
balancing the body) --rounds times for --duration-s each, and while it runs
stops the whole process with SIGSTOP for --stop-ms every --period-ms (from 1 s
on), with --load busy loops beside it. This is what a starved robot computer
does to the daemon: no tick, no packet, no command for tens of milliseconds,
then a burst of late packets. From each run's --json summary: missed ticks,
estimate vs encoder RMS, simulated tracking error RMS, the estimator's side
flips and line switches. With the disk held still, every side flip is the
estimator turning its estimate by 180° for no reason (docs/daemon.md).

Prints ONE JSON object on stdout: the settings, how many runs flipped, and every run
(each run's line also goes to stderr as it ends).
Only the Python standard library.
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time


def busy_loops(n):
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def one_run(exe, duration_s, stop_ms, period_ms, extra, work):
    out = os.path.join(work, "summary.json")
    if os.path.exists(out):
        os.remove(out)
    p = subprocess.Popen([exe, "run", "--duration-s", str(duration_s), "--json", out] + extra,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(1.0)
    while p.poll() is None and stop_ms > 0:
        try:
            os.kill(p.pid, signal.SIGSTOP)
            time.sleep(stop_ms / 1000.0)
        finally:
            os.kill(p.pid, signal.SIGCONT)
        time.sleep(period_ms / 1000.0)
    rc = p.wait()
    if rc != 0 or not os.path.exists(out):
        raise SystemExit(f"stalled_host: horizon run exited {rc} without a summary")
    with open(out) as f:
        s = json.load(f)
    keys = ("missed_ticks", "ticks", "est_rmse_deg", "track_rmse_deg", "side_flips", "line_switches")
    return {k: s.get(k) for k in keys}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizon", default="build/default/horizon", help="the horizon executable")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--duration-s", type=float, default=10.0)
    ap.add_argument("--stop-ms", type=float, default=50.0, help="length of each stall (0: none)")
    ap.add_argument("--period-ms", type=float, default=400.0, help="running time between stalls")
    ap.add_argument("--load", type=int, default=2, help="busy loops beside the daemon")
    ap.add_argument("extra", nargs="*", help="more arguments for `horizon run` (after --)")
    a = ap.parse_args()
    if not os.access(a.horizon, os.X_OK):
        raise SystemExit(f"stalled_host: {a.horizon} is not an executable (--horizon)")
    runs = []
    loops = busy_loops(a.load)
    try:
        with tempfile.TemporaryDirectory(prefix="horizon-stall-") as work:
            for _ in range(a.rounds):
                runs.append(one_run(a.horizon, a.duration_s, a.stop_ms, a.period_ms, a.extra, work))
                print(json.dumps(runs[-1]), file=sys.stderr)
    finally:
        for b in loops:
            b.kill()
            b.wait()
    flipped = [r for r in runs if r["side_flips"]]
    print(json.dumps({"settings": {"rounds": a.rounds, "duration_s": a.duration_s, "stop_ms": a.stop_ms,
                                   "period_ms": a.period_ms, "load": a.load, "extra": a.extra},
                      "runs_with_a_flip": len(flipped), "runs": runs}, indent=1))


if __name__ == "__main__":
    main()
