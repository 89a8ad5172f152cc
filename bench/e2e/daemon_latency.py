#!/usr/bin/env python3
"""bench/e2e/daemon_latency.py — the daemon's USB-arrival -> UART-write latency, replay camera, pty FC.

Runs `horizon run` with camera.kind = "replay" on a real recording in real time
(looping it to fill the duration), its UART on a pseudo-terminal whose master
this script reads (counting CRC-valid 10-byte motor frames), once per trigger
mode (tick, packet). From each run's trace (`horizon trace --json`):
USB arrival -> UART write submitted / completed p50, p99, p99.9, max, the tick
jitter (timerfd deadline -> wake), every stage's p50; from the summary: missed
ticks, commands, drops; from wait4(): the peak RSS. Prints ONE JSON object on
stdout (the tools/bench e2e contract); logs go to stderr and WORK.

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


def write_config(path, mode, recording, uart, duration_s, batch_us, trace_capacity, rt):
    with open(path, "w") as f:
        f.write(f"""[daemon]
duration_s = {duration_s}
trigger = "{mode}"
status_period_s = 0
arm_delay_s = 0.1
[rt]
enabled = {"true" if rt else "false"}
[trace]
capacity = {trace_capacity}
[camera]
kind = "replay"
[camera.replay]
file = "{recording}"
speed = 1.0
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


def run_mode(exe, recording, work, mode, duration_s, batch_us, trace_capacity, rt):
    master, slave = os.openpty()
    tty.setraw(slave)
    uart = os.ttyname(slave)
    os.close(slave)  # the daemon opens the slave by name; the master stays ours (not inherited)
    os.set_blocking(master, False)
    cfg = os.path.join(work, f"{mode}.toml")
    trace = os.path.join(work, f"trace_{mode}.json")
    summary_path = os.path.join(work, f"summary_{mode}.json")
    write_config(cfg, mode, recording, uart, duration_s, batch_us, trace_capacity, rt)
    counter = FrameCounter()
    with open(os.path.join(work, f"{mode}.out"), "w") as out, open(os.path.join(work, f"{mode}.err"), "w") as err:
        proc = subprocess.Popen([exe, "run", "--config", cfg, "--trace", trace, "--json", summary_path, "-q"],
                                stdout=out, stderr=err)
        deadline = time.monotonic() + duration_s + 60
        status = None
        rusage = None
        while status is None:
            r, _, _ = select.select([master], [], [], 0.05)
            if r:
                try:
                    counter.feed(os.read(master, 65536))
                except (BlockingIOError, OSError):
                    pass
            pid, st, ru = os.wait4(proc.pid, os.WNOHANG)
            if pid == proc.pid:
                status, rusage = st, ru
            elif time.monotonic() > deadline:
                proc.kill()
                _, status, rusage = os.wait4(proc.pid, 0)
                print(f"daemon_latency: {mode}: daemon did not stop; killed", file=sys.stderr)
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
    if proc.returncode != 0:
        raise RuntimeError(f"{mode}: horizon run exited {proc.returncode} (see {work}/{mode}.err)")
    with open(summary_path) as f:
        summary = json.load(f)
    budget = json.loads(subprocess.run([exe, "trace", trace, "--json"], check=True, capture_output=True,
                                       text=True).stdout)
    tick = pick(budget["stages"], "tick_wake")
    result = {
        "usb_arrival_to_uart_submit_us": pct(pick(budget["end_to_end"], "usb_arrival->uart_submit")),
        "usb_arrival_to_uart_complete_us": pct(pick(budget["end_to_end"], "usb_arrival->uart_complete")),
        "tick_jitter_us": {"p50": round(tick["p50_us"], 2), "p99": round(tick["p99_us"], 2),
                           "max": round(tick["max_us"], 2), "count": tick["count"]} if tick else {},
        "missed_ticks": summary["missed_ticks"],
        "ticks": summary["ticks"],
        "packets": summary["packets"],
        "events": summary["events"],
        "commands": summary["commands"],
        "frames_read_on_pty": counter.frames,
        "armed_frames_on_pty": counter.armed,
        "rejected_bytes_on_pty": counter.rejected,
        "sink_drops": summary["sink_drops"],
        "estimator_drops": summary["estimator_drops"],
        "rss_peak_kb": rusage.ru_maxrss,
        "rss_end_kb": summary["rss_kb"],
        "wall_s": round(summary["wall_s"], 3),
        "stop_reason": summary["stop_reason"],
        "backend": summary["backend"],
        "stage_p50_us": {s["name"]: round(s["p50_us"], 3) for s in budget["stages"] if s["count"] > 0},
        "stage_p99_us": {s["name"]: round(s["p99_us"], 3) for s in budget["stages"] if s["count"] > 0},
    }
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--exe", required=True)
    ap.add_argument("--recording", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--duration-s", type=float, default=10.0)
    ap.add_argument("--batch-us", type=float, default=250.0)
    ap.add_argument("--trace-capacity", type=int, default=1 << 19)
    ap.add_argument("--no-rt", action="store_true")
    ap.add_argument("--modes", default="tick,packet")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    out = {
        "what": "horizon run, replay camera (real time, looped) -> estimator -> PD -> UART frames to a pty",
        "recording": a.recording,
        "duration_s": a.duration_s,
        "batch_us": a.batch_us,
        "trace_ring_kb": a.trace_capacity * 32 // 1024,
        "target_packet_p50_us": 30.0,
        "modes": {},
    }
    for mode in a.modes.split(","):
        print(f"daemon_latency: {mode} mode, {a.duration_s} s ...", file=sys.stderr)
        out["modes"][mode] = run_mode(a.exe, a.recording, a.work, mode, a.duration_s, a.batch_us,
                                      a.trace_capacity, not a.no_rt)
    if "packet" in out["modes"]:
        p50 = out["modes"]["packet"]["usb_arrival_to_uart_submit_us"].get("p50")
        out["packet_p50_target_met"] = p50 is not None and p50 <= 30.0
    print(json.dumps(out, indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
