#!/usr/bin/env python3
"""bench/e2e/daemon_latency.py — the daemon's USB-arrival -> UART-write latency, replay camera, pty FC.

Runs `horizon run` with camera.kind = "replay" on a real recording in real time
(looping it to fill the duration), its UART on a pseudo-terminal whose master
this script reads (counting CRC-valid 10-byte motor frames), once per trigger
mode (tick, packet). From each run's trace (`horizon trace --json`):
USB arrival -> UART write submitted / completed p50, p99, p99.9, max, the tick
jitter (timerfd deadline -> wake), every stage's p50; from the summary: missed
ticks, commands, drops, transfers shed under overload; from wait4(): the peak
RSS (it includes the exit-time trace dump); from /proc/PID/status sampled every
50 ms while it runs: the peak and steady (median of the second half) RSS before
the dump. The load average is recorded before and after each mode. A daemon
that has not exited `--cap-s` seconds after its duration is killed and reported
as hung (the script never hangs). Prints ONE JSON object on stdout (the
tools/bench e2e contract); logs go to stderr and WORK.

Only the Python standard library (os.openpty, select, os.wait4).
"""
import argparse
import json
import os
import select
import subprocess
import sys
import time
import tty

FRAME = 10


def crc16_ccitt(data):
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


class FrameCounter:
    """Resynchronising parser for A5 5A motor frames (CRC-16/CCITT-FALSE over bytes 2..7, LE)."""

    def __init__(self):
        self.buf = bytearray()
        self.frames = 0
        self.armed = 0
        self.rejected = 0
        self.bytes = 0

    def feed(self, data):
        self.bytes += len(data)
        self.buf += data
        i = 0
        n = len(self.buf)
        while i + FRAME <= n:
            if self.buf[i] != 0xA5 or self.buf[i + 1] != 0x5A:
                i += 1
                continue
            f = self.buf[i:i + FRAME]
            if crc16_ccitt(f[2:8]) == (f[8] | (f[9] << 8)):
                self.frames += 1
                if f[3] & 0x01:
                    self.armed += 1
                i += FRAME
            else:
                self.rejected += 1
                i += 1
        del self.buf[:i]


def write_config(path, mode, recording, uart, duration_s, batch_us, trace_capacity, rt, speed):
    trace = f"[trace]\ncapacity = {trace_capacity}\n" if trace_capacity > 0 else ""
    with open(path, "w") as f:
        f.write(f"""[daemon]
duration_s = {duration_s}
trigger = "{mode}"
status_period_s = 0
arm_delay_s = 0.1
[rt]
enabled = {"true" if rt else "false"}
{trace}[camera]
kind = "replay"
[camera.replay]
file = "{recording}"
speed = {speed}
loop = true
batch_us = {batch_us}
[motors]
sink = "uart"
[uart]
device = "{uart}"
[encoder]
kind = "none"
""")


def pick(stats, name):
    for s in stats:
        if s["name"] == name:
            return s
    return None


def pct(s):
    if not s or s["count"] == 0:
        return {"count": 0}
    return {"count": s["count"], "p50": round(s["p50_us"], 2), "p90": round(s["p90_us"], 2),
            "p99": round(s["p99_us"], 2), "p99.9": round(s["p999_us"], 2), "max": round(s["max_us"], 2)}


def vm_rss_kb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def run_mode(exe, recording, work, mode, duration_s, batch_us, trace_capacity, rt, speed, cap_s):
    master, slave = os.openpty()
    tty.setraw(slave)
    uart = os.ttyname(slave)
    os.close(slave)  # the daemon opens the slave by name; the master stays ours (not inherited)
    os.set_blocking(master, False)
    cfg = os.path.join(work, f"{mode}.toml")
    trace = os.path.join(work, f"trace_{mode}.json")
    summary_path = os.path.join(work, f"summary_{mode}.json")
    write_config(cfg, mode, recording, uart, duration_s, batch_us, trace_capacity, rt, speed)
    counter = FrameCounter()
    load_before = os.getloadavg()
    rss_samples = []  # (t since start, VmRSS kB) while running
    hung = False
    with open(os.path.join(work, f"{mode}.out"), "w") as out, open(os.path.join(work, f"{mode}.err"), "w") as err:
        proc = subprocess.Popen([exe, "run", "--config", cfg, "--trace", trace, "--json", summary_path, "-q"],
                                stdout=out, stderr=err)
        started = time.monotonic()
        deadline = started + duration_s + cap_s
        status = None
        rusage = None
        next_sample = started
        while status is None:
            r, _, _ = select.select([master], [], [], 0.02)
            if r:
                try:
                    counter.feed(os.read(master, 65536))
                except (BlockingIOError, OSError):
                    pass
            now = time.monotonic()
            if now >= next_sample and now - started <= duration_s:
                kb = vm_rss_kb(proc.pid)
                if kb is not None:
                    rss_samples.append((now - started, kb))
                next_sample = now + 0.05
            pid, st, ru = os.wait4(proc.pid, os.WNOHANG)
            if pid == proc.pid:
                status, rusage = st, ru
            elif now > deadline:
                proc.kill()
                _, status, rusage = os.wait4(proc.pid, 0)
                hung = True
                print(f"daemon_latency: {mode}: daemon did not stop within duration + {cap_s} s; killed (hung)",
                      file=sys.stderr)
        exit_s = time.monotonic() - started
        proc.returncode = os.waitstatus_to_exitcode(status)
    try:
        while True:
            data = os.read(master, 65536)
            if not data:
                break
            counter.feed(data)
    except (BlockingIOError, OSError):
        pass
    os.close(master)
    load_after = os.getloadavg()
    second_half = sorted(kb for t, kb in rss_samples if t >= duration_s / 2)
    base = {
        "hung": hung,
        "exit_code": proc.returncode,
        "process_exit_s": round(exit_s, 3),
        "load_avg_before": [round(x, 2) for x in load_before],
        "load_avg_after": [round(x, 2) for x in load_after],
        "rss_peak_kb": rusage.ru_maxrss if rusage else None,
        "rss_running_peak_kb": max((kb for _, kb in rss_samples), default=None),
        "rss_steady_kb": second_half[len(second_half) // 2] if second_half else None,
        "frames_read_on_pty": counter.frames,
    }
    if hung or proc.returncode != 0:
        print(f"daemon_latency: {mode}: horizon run exited {proc.returncode} (see {work}/{mode}.err)", file=sys.stderr)
        base["stopped_on_time"] = False
        return base
    with open(summary_path) as f:
        summary = json.load(f)
    budget = json.loads(subprocess.run([exe, "trace", trace, "--json", "-"], check=True, capture_output=True,
                                       text=True).stdout)
    tick = pick(budget["stages"], "tick_wake")
    result = dict(base)
    result.update({
        "usb_arrival_to_uart_submit_us": pct(pick(budget["end_to_end"], "usb_arrival->uart_submit")),
        "usb_arrival_to_uart_complete_us": pct(pick(budget["end_to_end"], "usb_arrival->uart_complete")),
        "tick_jitter_us": {"p50": round(tick["p50_us"], 2), "p99": round(tick["p99_us"], 2),
                           "max": round(tick["max_us"], 2), "count": tick["count"]} if tick else {},
        "missed_ticks": summary["missed_ticks"],
        "ticks": summary["ticks"],
        "packets": summary["packets"],
        "events": summary["events"],
        "commands": summary["commands"],
        "armed_frames_on_pty": counter.armed,
        "rejected_bytes_on_pty": counter.rejected,
        "sink_drops": summary["sink_drops"],
        "estimator_drops": summary["estimator_drops"],
        "rss_end_kb": summary["rss_kb"],
        "wall_s": round(summary["wall_s"], 3),
        "stop_reason": summary["stop_reason"],
        # stopped at its duration (20 ms stop sequence + slack), and the process exited soon after
        "stopped_on_time": summary["stop_reason"] == "duration reached" and summary["wall_s"] <= duration_s + 0.5,
        "shed_transfers": summary.get("shed_transfers"),
        "shed_bytes": summary.get("shed_bytes"),
        "shed_events_estimate": summary.get("shed_events"),
        "shed_fraction_of_transfers": (round(summary["shed_transfers"] / max(summary["shed_transfers"] + summary["packets"], 1), 4)
                                       if "shed_transfers" in summary else None),
        "shed_warnings": count_warnings(os.path.join(work, f"{mode}.err")),
        "backend": summary["backend"],
        "stage_p50_us": {s["name"]: round(s["p50_us"], 3) for s in budget["stages"] if s["count"] > 0},
        "stage_p99_us": {s["name"]: round(s["p99_us"], 3) for s in budget["stages"] if s["count"] > 0},
    })
    return result


def count_warnings(path):
    try:
        with open(path) as f:
            return sum(1 for line in f if "overload: shed" in line)
    except OSError:
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--exe", required=True)
    ap.add_argument("--recording", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--duration-s", type=float, default=10.0)
    ap.add_argument("--batch-us", type=float, default=250.0)
    ap.add_argument("--trace-capacity", type=int, default=1 << 19, help="spans in the trace ring (0 = the default)")
    ap.add_argument("--speed", type=float, default=1.0, help="replay speed (camera.replay.speed)")
    ap.add_argument("--cap-s", type=float, default=30.0, help="kill (and report hung) this long after the duration")
    ap.add_argument("--no-rt", action="store_true")
    ap.add_argument("--modes", default="tick,packet")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    out = {
        "what": "horizon run, replay camera (real time, looped) -> estimator -> PD -> UART frames to a pty",
        "recording": a.recording,
        "duration_s": a.duration_s,
        "batch_us": a.batch_us,
        "trace_ring_kb": (a.trace_capacity or (1 << 18)) * 32 // 1024,
        "speed": a.speed,
        "rt": not a.no_rt,
        "target_packet_p50_us": 30.0,
        "modes": {},
    }
    for mode in a.modes.split(","):
        print(f"daemon_latency: {mode} mode, {a.duration_s} s ...", file=sys.stderr)
        out["modes"][mode] = run_mode(a.exe, a.recording, a.work, mode, a.duration_s, a.batch_us,
                                      a.trace_capacity, not a.no_rt, a.speed, a.cap_s)
    if "packet" in out["modes"]:
        p50 = out["modes"]["packet"].get("usb_arrival_to_uart_submit_us", {}).get("p50")
        out["packet_p50_target_met"] = p50 is not None and p50 <= 30.0
    print(json.dumps(out, indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
