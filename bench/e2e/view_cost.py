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
frames sent / dropped, kB/s. Prints ONE JSON object on stdout (medians over the
rounds per setting and every run); logs go to WORK.

--rt runs the daemon as the robot does (SCHED_FIFO, mlockall; --cpu N also pins
its reactor thread to CPU N), and --browser-cpu N keeps Chromium on CPU N, so
that the browser's own work and the view's cost can be told apart.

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


def run_one(exe, chromium, recording, work, setting, idx, duration_s, rt=False, cpu=-1, browser_cpu=-1):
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
    a = ap.parse_args()
    rec = os.path.join(a.data, "davis240c", "IMU_translBoxes.aedat")
    if not os.path.exists(rec):
        print(json.dumps({"skipped": f"recording {rec} absent"}))
        return 0
    if not a.chromium:
        print(json.dumps({"skipped": "chromium not installed"}))
        return 0
    os.makedirs(a.work, exist_ok=True)
    runs = []
    for i in range(a.rounds):
        for setting in ("off", "browser", "stuck"):
            r = run_one(a.exe, a.chromium, rec, a.work, setting, i, a.duration_s, a.rt, a.cpu, a.browser_cpu)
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
    print(json.dumps({"duration_s": a.duration_s, "rounds": a.rounds, "rt": a.rt, "cpu": a.cpu,
                      "browser_cpu": a.browser_cpu, "load_avg": os.getloadavg(), "median": med,
                      "vs_off": verdict, "runs": runs}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
