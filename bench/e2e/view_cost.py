#!/usr/bin/env python3
"""bench/e2e/view_cost.py — what the live view costs the daemon (docs/view.md).

One run, three settings, interleaved over --rounds: the view off; the view on
with one headless Chromium showing the page; the view on with a Chromium that
stops reading (SIGSTOP on its process group 2 s after it connected, so its
TCP window fills and it answers no pings). Each is `horizon run` with the replay
camera on a real recording (looped, real time) and its UART on a
pseudo-terminal that this script drains, like bench/e2e/daemon_latency.py.
From each run's --json summary: the tick path (timer wake → end of the tick
handler, observer included) p50 / p99, USB arrival → UART command submitted
p50 / p99, missed ticks; from its stderr `view:` line: snapshots per second,
frames sent / dropped, kB/s. Each round starts with the machine's floor: a 1 kHz
sleeper doing nothing else, on the reactor's CPU at the reactor's priority, whose
missed periods are the machine's (on a virtual machine, its wake-up latency).
Prints ONE JSON object on stdout (medians over the rounds per setting, the floor,
and every run); logs go to WORK.

--rt runs the daemon as the robot does (SCHED_FIFO, mlockall; --cpu N also pins
its reactor thread to CPU N, and this script, the daemon's other threads and
everything they start keep off CPU N), and --browser-cpu N keeps Chromium on
CPU N, so that the browser's own work and the view's cost can be told apart.

--sched (with --cpu) also records the scheduler on the reactor's CPU with
`perf sched record` (perf itself on another CPU) and counts the times the
reactor was runnable but kept waiting more than 0.5 ms, by what ran instead:
the daemon's own threads, Chromium, or the rest of the machine.

Only the Python standard library.
"""
import argparse
import json
import os
import re
import select
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
import tty
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from daemon_latency import write_config  # noqa: E402  (the same daemon setup: replay camera, UART to a pty)

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--window-size=1320,1180"]


def viewers(url):
    """Viewers connected, from the server's /status.json (0 when it does not answer)."""
    try:
        with urllib.request.urlopen(url + "status.json", timeout=1) as r:
            return int(json.load(r).get("viewers", 0))
    except (OSError, ValueError):
        return 0


def reactor_delays(perf_data, reactor_tid):
    """From `perf sched timehist`: the reactor's scheduling delays > 0.5 ms, by what ran before."""
    out = subprocess.run(["perf", "sched", "timehist", "-i", perf_data], capture_output=True, text=True).stdout
    rows = []
    for line in out.splitlines():
        f = line.split()
        if len(f) < 6 or not f[0][0].isdigit():
            continue
        try:
            rows.append((f[2], float(f[-3]), float(f[-2]), float(f[-1])))  # task[tid], wait, sched delay, run [ms]
        except ValueError:
            continue
    by, total, long_runs, long_sleeps = {}, 0, 0, 0
    for i, (task, wait, delay, run) in enumerate(rows):
        if not task.endswith(f"[{reactor_tid}]"):
            continue
        long_runs += run > 0.5
        long_sleeps += wait - delay > 1.1  # off the CPU and not runnable: blocked, not waiting for its timer
        if delay > 0.5 and i > 0:
            total += 1
            culprit = rows[i - 1][0].rsplit("[", 1)[0] or "?"
            by[culprit] = by.get(culprit, 0) + 1
    return {"reactor_delays_over_0.5ms": total, "by_culprit": dict(sorted(by.items(), key=lambda kv: -kv[1])[:8]),
            "reactor_runs_over_0.5ms": long_runs, "reactor_blocked_over_1.1ms": long_sleeps}


FLOOR = r"""
import os, sys, time
cpu, secs = int(sys.argv[1]), float(sys.argv[2])
if cpu >= 0:
    os.sched_setaffinity(0, {cpu})
try:
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(80))
except PermissionError:
    pass
period = 1e-3
t0 = time.monotonic()
next_t, wakes, missed, late_over_1ms = t0 + period, 0, 0, 0
while next_t < t0 + secs:
    d = next_t - time.monotonic()
    if d > 0:
        time.sleep(d)
    late = time.monotonic() - next_t
    skipped = int(late // period)  # periods that went by with no wake, as a timerfd counts them
    missed += skipped
    late_over_1ms += late > period
    wakes += 1
    next_t += period * (1 + skipped)
print(wakes, missed, late_over_1ms)
"""


def run_floor(duration_s, cpu, rt):
    """The machine's own floor: a 1 kHz sleeper (SCHED_FIFO on the reactor's CPU with --rt) that
    does nothing but wake; the ticks it misses are the machine's, not horizon's."""
    out = subprocess.run([sys.executable, "-c", FLOOR, str(cpu if rt else -1), str(duration_s)], capture_output=True,
                         text=True, check=True).stdout.split()
    return {"setting": "floor", "wakes": int(out[0]), "missed_ticks": int(out[1]), "wakes_late_over_1ms": int(out[2])}


def run_one(exe, chromium, recording, work, setting, idx, duration_s, rt=False, cpu=-1, browser_cpu=-1, sched=False):
    master, slave = os.openpty()
    tty.setraw(slave)
    uart = os.ttyname(slave)
    os.close(slave)
    os.set_blocking(master, False)
    cfg = os.path.join(work, f"{setting}_{idx}.toml")
    summary = os.path.join(work, f"{setting}_{idx}.json")
    write_config(cfg, "tick", recording, uart, duration_s, batch_us=250, trace_capacity=0, rt=rt, speed=1.0)
    if rt and cpu >= 0:
        with open(cfg) as f:
            text = f.read()
        with open(cfg, "w") as f:
            f.write(text.replace("[rt]\nenabled = true\n", f"[rt]\nenabled = true\ncpu = {cpu}\n"))
    cmd = [exe, "run", "--config", cfg, "--json", summary, "-q"]
    if setting != "off":
        cmd += ["--view", "0"]
    err_path = os.path.join(work, f"{setting}_{idx}.err")
    errf = open(err_path, "w+")
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=errf)
    perf, perf_data = None, os.path.join(work, f"{setting}_{idx}.sched.data")
    if sched and cpu >= 0:
        others = sorted(os.sched_getaffinity(0) - {cpu})
        perf = subprocess.Popen(["taskset", "-c", str(others[0]), "perf", "sched", "record", "-C", str(cpu), "-o",
                                 perf_data, "--", "sleep", str(duration_s)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    browser, profile, stopped, viewing_since = None, None, False, None
    t0 = time.monotonic()
    uart_bytes = 0
    url = None
    while proc.poll() is None:
        r, _, _ = select.select([master], [], [], 0.05)
        if r:
            try:
                uart_bytes += len(os.read(master, 65536))
            except OSError:
                pass
        if setting != "off" and url is None:
            errf.flush()
            with open(err_path) as e:
                m = re.search(r"view: (http://127\.0\.0\.1:\d+/)", e.read())
            if m:
                url = m.group(1)
                profile = tempfile.mkdtemp(prefix="horizon-view-cost-")
                pin = ["taskset", "-c", str(browser_cpu)] if browser_cpu >= 0 else []
                browser = subprocess.Popen(pin + [chromium] + CHROMIUM_FLAGS + [f"--user-data-dir={profile}", url],
                                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        if setting == "stuck" and browser and not stopped and viewing_since is None and viewers(url) > 0:
            viewing_since = time.monotonic()
        if setting == "stuck" and viewing_since is not None and not stopped and time.monotonic() - viewing_since > 2.0:
            os.killpg(browser.pid, signal.SIGSTOP)  # 2 s after it connected: it stops reading and answering
            stopped = True
        if time.monotonic() - t0 > duration_s + 60:
            proc.kill()
    os.close(master)
    if perf:
        perf.wait()
    if browser:
        if stopped:
            os.killpg(browser.pid, signal.SIGCONT)
        os.killpg(browser.pid, signal.SIGTERM)
        try:
            browser.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(browser.pid, signal.SIGKILL)
        shutil.rmtree(profile, ignore_errors=True)
    errf.seek(0)
    err = errf.read()
    errf.close()
    s = json.load(open(summary))
    out = {"setting": setting, "round": idx, "rc": proc.returncode,
           "tick_path_p50_us": s.get("tick_path_p50_us"), "tick_path_p99_us": s.get("tick_path_p99_us"),
           "usb_to_uart_submit_p50_us": s["latency_p50_us"], "usb_to_uart_submit_p99_us": s["latency_p99_us"],
           "missed_ticks": s["missed_ticks"], "ticks": s["ticks"], "commands": s["commands"], "uart_bytes": uart_bytes}
    m = re.search(r"view: (\d+) snapshots published \(([\d.]+)/s, (\d+) replaced unread\), (\d+) frames built, "
                  r"(\d+) sent \(([\d.]+) kB, ([\d.]+) kB/s\), (\d+) dropped to slow viewers, (\d+) viewers, "
                  r"(\d+) refused, (\d+) closed unresponsive", err)
    if m:
        out.update({"snapshots": int(m.group(1)), "snapshots_per_s": float(m.group(2)), "frames_sent": int(m.group(5)),
                    "kB_sent": float(m.group(6)), "kB_per_s": float(m.group(7)), "frames_dropped": int(m.group(8)),
                    "viewers": int(m.group(9)), "closed_unresponsive": int(m.group(11))})
    if perf:
        out.update(reactor_delays(perf_data, proc.pid))
        os.remove(perf_data)
    return out


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.abspath(os.path.join(here, "..", ".."))
    ap = argparse.ArgumentParser()
    ap.add_argument("--exe", default=os.environ.get("HORIZON_EXE", os.path.join(root, "build/default/horizon")))
    ap.add_argument("--data", default=os.environ.get("HORIZON_SHARED_DATA_DIR", os.path.join(root, "..", "shared", "data")))
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--work", default=os.path.join(root, "build", "bench-results", "e2e-view_cost"))
    ap.add_argument("--chromium", default=shutil.which("chromium") or "")
    ap.add_argument("--rt", action="store_true", help="the daemon with SCHED_FIFO and mlockall, as on the robot")
    ap.add_argument("--cpu", type=int, default=-1, help="with --rt: the CPU of the daemon's reactor thread")
    ap.add_argument("--browser-cpu", type=int, default=-1, help="the CPU Chromium runs on (taskset)")
    ap.add_argument("--sched", action="store_true", help="with --cpu: who kept the reactor waiting (perf sched)")
    a = ap.parse_args()
    if a.rt and a.cpu >= 0 and len(os.sched_getaffinity(0)) > 1:
        os.sched_setaffinity(0, os.sched_getaffinity(0) - {a.cpu})  # this script and what it starts
    rec = os.path.join(a.data, "davis240c", "IMU_translBoxes.aedat")
    if not os.path.exists(rec):
        print(json.dumps({"skipped": f"recording {rec} absent"}))
        return 0
    if not a.chromium:
        print(json.dumps({"skipped": "chromium not installed"}))
        return 0
    os.makedirs(a.work, exist_ok=True)
    runs = []
    floors = []
    for i in range(a.rounds):
        f = run_floor(a.duration_s, a.cpu, a.rt)
        f["round"] = i
        print(json.dumps(f), file=sys.stderr)
        floors.append(f)
        for setting in ("off", "browser", "stuck"):
            r = run_one(a.exe, a.chromium, rec, a.work, setting, i, a.duration_s, a.rt, a.cpu, a.browser_cpu, a.sched)
            print(json.dumps(r), file=sys.stderr)
            runs.append(r)
    med = {}
    for setting in ("off", "browser", "stuck"):
        rs = [r for r in runs if r["setting"] == setting]
        med[setting] = {k: statistics.median([r[k] for r in rs]) for k in rs[0]
                        if isinstance(rs[0][k], (int, float)) and k not in ("round", "rc") and all(k in r for r in rs)}
    off = med["off"]
    verdict = {s: {"tick_path_p99_delta_us": round(med[s]["tick_path_p99_us"] - off["tick_path_p99_us"], 2),
                   "usb_to_uart_p99_delta_us": round(med[s]["usb_to_uart_submit_p99_us"] - off["usb_to_uart_submit_p99_us"], 2),
                   "extra_missed_ticks": med[s]["missed_ticks"] - off["missed_ticks"]} for s in ("browser", "stuck")}
    floor = {"missed_ticks": statistics.median(f["missed_ticks"] for f in floors),
             "missed_ticks_per_round": [f["missed_ticks"] for f in floors]}
    print(json.dumps({"duration_s": a.duration_s, "rounds": a.rounds, "rt": a.rt, "cpu": a.cpu,
                      "browser_cpu": a.browser_cpu, "load_avg": os.getloadavg(), "machine_floor": floor, "median": med,
                      "vs_off": verdict, "runs": runs}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
