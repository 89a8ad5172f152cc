#!/usr/bin/env python3
"""bench/e2e/python_throughput.py [OUTDIR] — the Python module against the C++ it wraps (docs/python.md).

Two comparisons, each in the same process and run, rounds interleaved, medians
reported (the machine is shared; one-off timings are noise):

  read:  iterating a 20 M-event horizon capture in 10 ms batches from Python
         (for b in horizon.open(f, delta_t_us=10000)) against the C++ reader
         alone on the same file (next_view() over the file, no Python in the
         loop; horizon._horizon._cpp_read_throughput). Target: Python ≥ 80 % of
         the C++ events/s.
  run:   horizon.Estimator.run() streaming the 10 s of 1600 °/s events from the
         file (reading + decoding + estimating, as the replay loop does)
         against `horizon replay --pace max` on the same file (its loop_wall_s:
         the same work, file open excluded). Target: within 10 %.

The capture is written once with `horizon sim --scenario spin --max-rate-dps
1600 --duration-s 10 --events-out` (the simulated camera's USB packets; about
2 M events/s, so 20 M events). Prints one JSON object on stdout; the capture
and per-round numbers go to OUTDIR. Environment: HORIZON_EXE (default
build/bench/horizon, else build/default/horizon), PYTHONPATH must reach the
horizon package of the same build (e.g. build/default/python),
HORIZON_E2E_RUNS (rounds, default 5), HORIZON_E2E_SIM_S (default 10).
"""

import json
import os
import pathlib
import statistics
import subprocess
import sys
import time

import horizon


def find_exe() -> str:
    exe = os.environ.get("HORIZON_EXE")
    for c in ([exe] if exe else []) + ["build/bench/horizon", "build/default/horizon"]:
        if c and os.access(c, os.X_OK):
            return c
    sys.exit("python_throughput: no horizon executable (set HORIZON_EXE)")


def py_iterate(path: str, delta_t_us: int = 10000):
    t0, c0 = time.perf_counter(), time.thread_time()
    n = batches = 0
    for b in horizon.open(path, delta_t_us=delta_t_us):
        n += len(b)
        batches += 1
    return {"events": n, "batches": batches, "wall_s": time.perf_counter() - t0, "cpu_s": time.thread_time() - c0}


def py_run(path: str, mode: str):
    t0, c0 = time.perf_counter(), time.thread_time()
    est = horizon.Estimator(mode=mode)
    with horizon.open(path, n_events=0, delta_t_us=0) as r:
        ticks = est.run(r)
        n = r.events_read
    return {"events": n, "ticks": len(ticks), "wall_s": time.perf_counter() - t0, "cpu_s": time.thread_time() - c0}


def cli_replay(exe: str, path: str, mode: str, out: pathlib.Path):
    j = out / ("replay_%s.json" % mode)
    subprocess.run([exe, "replay", path, "--mode", mode, "--pace", "max", "--json", str(j)], check=True,
                   capture_output=True)
    r = json.loads(j.read_text())
    return {"events": r["events"], "ticks": r["ticks"], "wall_s": r["loop_wall_s"], "cpu_s": r["loop_cpu_s"]}


def med(rounds, key):
    return statistics.median(r[key] for r in rounds)


def main() -> int:
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "build/bench-results/e2e-python_throughput")
    out.mkdir(parents=True, exist_ok=True)
    exe = find_exe()
    runs = int(os.environ.get("HORIZON_E2E_RUNS", "5"))
    sim_s = float(os.environ.get("HORIZON_E2E_SIM_S", "10"))
    cap = out / ("spin1600_%gs.hcap" % sim_s)
    if not cap.exists():
        subprocess.run([exe, "sim", "--scenario", "spin", "--max-rate-dps", "1600", "--duration-s", str(sim_s),
                        "--quiet", "--events-out", str(cap)], check=True, capture_output=True)
    path = str(cap)
    load_before = open("/proc/loadavg").read().split()[:3]
    rounds = {"cpp_read": [], "py_iter_10ms": [], "py_run_paper": [], "replay_paper": [], "py_run_refined": [],
              "replay_refined": []}
    for _ in range(runs):
        rounds["cpp_read"].append(horizon._horizon._cpp_read_throughput(path))
        rounds["py_iter_10ms"].append(py_iterate(path))
        for mode in ("paper", "refined"):
            rounds["replay_" + mode].append(cli_replay(exe, path, mode, out))
            rounds["py_run_" + mode].append(py_run(path, mode))
    events = rounds["cpp_read"][0]["events"]
    for name, rs in rounds.items():
        assert all(r["events"] == events for r in rs), name
    res = {"file": path, "events": events, "runs": runs, "load_before": load_before,
           "load_after": open("/proc/loadavg").read().split()[:3]}
    for name, rs in rounds.items():
        res[name] = {"wall_s": med(rs, "wall_s"), "cpu_s": med(rs, "cpu_s"),
                     "events_per_s": events / med(rs, "wall_s"), "cpu_events_per_s": events / med(rs, "cpu_s")}
    res["py_batches_10ms"] = rounds["py_iter_10ms"][0]["batches"]
    res["read_ratio_wall"] = res["py_iter_10ms"]["events_per_s"] / res["cpp_read"]["events_per_s"]
    res["read_ratio_cpu"] = res["py_iter_10ms"]["cpu_events_per_s"] / res["cpp_read"]["cpu_events_per_s"]
    for mode in ("paper", "refined"):
        res["run_vs_replay_%s_wall" % mode] = res["py_run_" + mode]["wall_s"] / res["replay_" + mode]["wall_s"]
        res["run_vs_replay_%s_cpu" % mode] = res["py_run_" + mode]["cpu_s"] / res["replay_" + mode]["cpu_s"]
    (out / "rounds.json").write_text(json.dumps(rounds, indent=2))
    print(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
