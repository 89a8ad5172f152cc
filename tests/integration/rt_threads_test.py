#!/usr/bin/env python3
"""The daemon's helper threads keep off the real-time reactor's CPU and priority.

`horizon run` with rt.enabled and rt.cpu = 0 (simulated devices), the live view on and a
trace dump asked for with SIGUSR1 mid-run: the reactor (the main thread) is pinned to CPU 0
at SCHED_FIFO; every other thread seen while it runs — the view's server, the trace writer
(which would inherit the reactor's CPU and FIFO priority) — leaves for SCHED_OTHER and the
other CPUs as its first step: it may be seen in what it inherited only before it has run
5 ms on a CPU (/proc schedstat), and is SCHED_OTHER and not allowed on CPU 0 after.
Exit 77 (skipped) on a one-CPU machine.
"""
import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time


def on_cpu_ns(pid, tid):
    """How long the thread has run on a CPU so far [ns] (/proc schedstat, first field)."""
    with open(f"/proc/{pid}/task/{tid}/schedstat") as f:
        return int(f.read().split()[0])


def threads(pid):
    """{tid: (allowed CPUs, policy, ns on a CPU)} of the process's threads now."""
    out = {}
    try:
        tids = os.listdir(f"/proc/{pid}/task")
    except FileNotFoundError:
        return out
    for t in tids:
        try:
            out[int(t)] = (os.sched_getaffinity(int(t)), os.sched_getscheduler(int(t)), on_cpu_ns(pid, t))
        except (ProcessLookupError, PermissionError, OSError):
            pass
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--horizon", required=True)
    a = ap.parse_args()
    if len(os.sched_getaffinity(0)) < 2 or 0 not in os.sched_getaffinity(0):
        print("skipped: needs CPU 0 and another CPU")
        return 77
    work = tempfile.mkdtemp(prefix="horizon-rt-threads-")
    cfg = os.path.join(work, "rt.toml")
    with open(cfg, "w") as f:
        f.write("[rt]\nenabled = true\ncpu = 0\n[trace]\ncapacity = 524288\n")
    trace = os.path.join(work, "trace.json")
    p = subprocess.Popen([a.horizon, "run", "-c", cfg, "-q", "--duration-s", "6", "--view", "0", "--trace", trace],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    seen = {}
    t0 = time.monotonic()
    dumped = False
    while p.poll() is None and time.monotonic() - t0 < 30:
        now = time.monotonic()
        for tid, st in threads(p.pid).items():
            seen.setdefault(tid, []).append((now, frozenset(st[0]), st[1], st[2]))
        if not dumped and time.monotonic() - t0 > 3:
            os.kill(p.pid, signal.SIGUSR1)  # a trace dump while flying: its writer thread
            dumped = True
        time.sleep(0.002)
    err = p.communicate(timeout=30)[1]
    fails = []
    main_states = {(cpus, pol) for _, cpus, pol, _ in seen.pop(p.pid, [])}
    if p.returncode != 0:
        fails.append(f"horizon run exited {p.returncode}: {err.strip().splitlines()[-1:] }")
    # The reactor: pinned to CPU 0 once it runs (SCHED_FIFO where permitted: root or CAP_SYS_NICE).
    if not any(cpus == frozenset({0}) for cpus, _ in main_states):
        fails.append(f"the reactor was never pinned to CPU 0: {main_states}")
    if os.geteuid() == 0 and not any(pol == os.SCHED_FIFO for _, pol in main_states):
        fails.append(f"the reactor never ran SCHED_FIFO: {main_states}")
    for tid, samples in sorted(seen.items()):
        born = samples[0][0]
        for when, cpus, pol, ran_ns in samples:
            # Leaving is the thread's first step: one seen in what it inherited after 5 ms on a
            # CPU did not leave (its start, stack faults included, took up to 0.31 ms here; a
            # loaded machine may keep a new thread waiting for its first turn far longer than
            # that, so wall time would not tell). Helper threads run 39-96 ms of CPU in 5 s.
            if (0 in cpus or pol != os.SCHED_OTHER) and ran_ns > 5_000_000:
                fails.append(f"thread {tid} ran with CPUs {sorted(cpus)} and policy {pol} after "
                             f"{ran_ns / 1e6:.2f} ms on a CPU ({1000 * (when - born):.0f} ms after it was first seen)")
                break
    print(f"{len(seen)} helper threads seen; trace written: {os.path.exists(trace)}")
    if len(seen) < 2:
        fails.append(f"expected the view server and the trace writer among the threads, saw {len(seen)}")
    for f in fails:
        print("FAIL " + f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
