#!/usr/bin/env python3
"""The live view in a real browser: `horizon replay` of a real recording with --view,
opened in headless Chromium driven over the DevTools protocol.

Checks that the event image, the Hough accumulator, the strip charts and the
latency panel are drawn (non-blank canvases), that values in the DOM change over
2 s and agree with the replay's own per-tick log (--log), and saves a screenshot.
Exit 77 (skipped) without the recording or without chromium.
"""
import argparse
import csv
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from view_wsclient import Cdp  # noqa: E402

RECORDING = "dvs128/DVS128-2017-03-21-short.aedat"  # 6.2 s, a bar at several orientations
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--hide-scrollbars", "--window-size=1400,1000", "--remote-debugging-port=0"]

# Per canvas: how many pixels differ from the background colour (the page paints #0b0d10).
CANVAS_INK_JS = r"""
(() => {
  if (!document.body || !document.getElementById('conn')) return { frames: 0, latency: [] };  // still loading
  const ink = (c) => {
    if (!c) return 0;
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4)
      if (Math.abs(d[i] - 11) + Math.abs(d[i + 1] - 13) + Math.abs(d[i + 2] - 16) > 24) n++;
    return n;
  };
  const lat = [...document.querySelectorAll('#latency tbody tr')].map((tr) => ({
    stage: tr.dataset.stage, p50: tr.querySelector('.p50').textContent, p99: tr.querySelector('.p99').textContent,
    ink: ink(tr.querySelector('canvas')) }));
  const t = (id) => { const e = document.getElementById(id); return e ? e.textContent : null; };
  const ev = document.getElementById('events');
  return { frames: Number(document.body.dataset.frames || 0), conn: t('conn'), source: t('source'),
    events_canvas: ev ? [ev.width, ev.height] : null,
    tick_t_us: t('tick-t-us'), est: t('est-angle-deg'), votes: t('votes'), event_rate: t('event-rate'),
    events_total: t('events-total'), missed: t('missed'), snapshots: t('snapshots'), frames_text: t('frames'),
    events_ink: ink(document.getElementById('events')), hough_ink: ink(document.getElementById('hough')),
    charts_ink: ink(document.getElementById('charts')), latency: lat };
})()
"""


def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def pump(stream):
    """Reads a child's stream on a thread (so it never blocks on a full pipe); returns the lines list."""
    lines = []
    threading.Thread(target=lambda: lines.extend(iter(stream.readline, "")), daemon=True).start()
    return lines


def wait_line(lines, pattern, timeout, what):
    deadline = time.time() + timeout
    rx = re.compile(pattern)
    while time.time() < deadline:
        for line in list(lines):
            m = rx.search(line)
            if m:
                return m
        time.sleep(0.05)
    fail(f"{what}: no line matching {pattern!r} within {timeout} s; got:\n" + "".join(lines[-20:]))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--horizon", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--screenshot", required=True)
    ap.add_argument("--screenshot-scale", type=float, default=1.0, help="e.g. 0.7 for a small copy (docs/view.png)")
    ap.add_argument("--chromium", default=shutil.which("chromium") or shutil.which("chromium-browser") or "")
    a = ap.parse_args()
    rec = os.path.join(a.data, RECORDING)
    if not os.path.exists(rec):
        print(f"skipped: {rec} not found")
        return 77
    if not a.chromium:
        print("skipped: chromium not installed (tools/setup installs it)")
        return 77

    tmp = tempfile.mkdtemp(prefix="horizon-view-browser-")
    log_csv = os.path.join(tmp, "log.csv")
    replay = subprocess.Popen([a.horizon, "replay", rec, "--pace", "realtime", "--log", log_csv, "--view", "0",
                               "--view-wait-s", "60"], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    browser = None
    try:
        replay_err = pump(replay.stderr)
        url = wait_line(replay_err, r"view: (http://127\.0\.0\.1:\d+/)", 20, "horizon replay").group(1)
        browser = subprocess.Popen([a.chromium] + CHROMIUM_FLAGS + [f"--user-data-dir={tmp}/profile", url],
                                   stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
        devtools = wait_line(pump(browser.stderr), r"DevTools listening on ws://127\.0\.0\.1:(\d+)/", 30, "chromium")
        port = devtools.group(1)
        page = None
        for _ in range(100):
            targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5))
            page = next((t for t in targets if t.get("type") == "page" and t.get("url", "").startswith(url)), None)
            if page:
                break
            time.sleep(0.1)
        if not page:
            fail("the page target did not appear in Chromium")
        cdp = Cdp(page["webSocketDebuggerUrl"])
        # Wait until frames flow and the latency panel has had a histogram.
        s0 = None
        deadline = time.time() + 30
        while time.time() < deadline:
            s = cdp.evaluate(CANVAS_INK_JS)
            if s["frames"] >= 10 and any(r["p50"] not in ("—", "") for r in s["latency"]):
                s0 = s
                break
            time.sleep(0.2)
        if not s0:
            fail(f"no live frames in the page within 30 s: {cdp.evaluate(CANVAS_INK_JS)}")
        # 2 s later, sampling on the way: the accumulator is empty whenever the recording is quiet
        # for a window, so each canvas counts as drawn by its most inked sample.
        ink_max = {k: s0[k] for k in ("events_ink", "hough_ink", "charts_ink")}
        t_end = time.time() + 2.0
        while True:
            s1 = cdp.evaluate(CANVAS_INK_JS)
            for k in ink_max:
                ink_max[k] = max(ink_max[k], s1[k])
            if time.time() >= t_end:
                break
            time.sleep(0.2)
        # The whole page, not only the window.
        size = cdp.call("Page.getLayoutMetrics")["cssContentSize"]
        cdp.call("Emulation.setDeviceMetricsOverride", width=int(size["width"]), height=int(size["height"]),
                 deviceScaleFactor=1, mobile=False)
        shot = cdp.call("Page.captureScreenshot", format="png",
                        clip={"x": 0, "y": 0, "width": size["width"], "height": size["height"],
                              "scale": a.screenshot_scale})
        os.makedirs(os.path.dirname(os.path.abspath(a.screenshot)), exist_ok=True)
        import base64
        with open(a.screenshot, "wb") as f:
            f.write(base64.b64decode(shot["data"]))
    finally:
        if browser:
            browser.terminate()
            try:
                browser.wait(10)
            except subprocess.TimeoutExpired:
                browser.kill()
    try:
        replay.wait(timeout=60)
    except subprocess.TimeoutExpired:
        replay.send_signal(signal.SIGINT)
        replay.wait(timeout=10)
        fail("horizon replay did not finish")
    time.sleep(0.2)  # the pump thread reads the last lines
    err = "".join(replay_err)
    if replay.returncode != 0:
        fail(f"horizon replay exited {replay.returncode}: {err}")

    print("t0:", json.dumps({k: v for k, v in s0.items() if k != "latency"}))
    print("t1:", json.dumps({k: v for k, v in s1.items() if k != "latency"}))
    print("latency t1:", json.dumps(s1["latency"]))
    # The event image is the sensor's (128 × 128 px, drawn at an integer scale).
    w, h = s1["events_canvas"]
    if "128×128" not in (s1["source"] or "") or w != h or w % 128 != 0:
        fail(f"event image not at the sensor's resolution: {s1['source']} canvas {w}×{h}")
    # Drawn: every main canvas has ink, the latency histogram of the estimator stages too.
    print("most inked:", json.dumps(ink_max))
    for k, n in ink_max.items():
        if n < 200:
            fail(f"{k}: at most {n} pixels drawn over 2 s")
    lat = {r["stage"]: r for r in s1["latency"]}
    for stage in ("window_hough", "peak_kalman"):
        r = lat.get(stage)
        if not r or r["p50"] in ("—", "") or r["ink"] < 10:
            fail(f"latency row {stage} not drawn: {r}")
        if not (0 < float(r["p50"]) <= float(r["p99"])):
            fail(f"latency row {stage}: p50 {r['p50']} / p99 {r['p99']} not ordered")
    # Changing over 2 s.
    if not s1["frames"] > s0["frames"] + 20:
        fail(f"frames {s0['frames']} → {s1['frames']} over 2 s")
    if s1["tick_t_us"] == s0["tick_t_us"] or s1["events_total"] == s0["events_total"]:
        fail("tick time / events did not change over 2 s")
    # The DOM's tick and angle are rows of the replay's own log.
    rows = {int(r["t_us"]): r for r in csv.DictReader(open(log_csv))}
    for s in (s0, s1):
        t = int(s["tick_t_us"])
        if t not in rows:
            fail(f"tick t_us {t} shown in the page is not in the replay's log")
        logged = float(rows[t]["est_angle_deg"])
        if abs(logged - float(s["est"])) > 0.0015:
            fail(f"angle at {t}: page {s['est']} vs log {logged}")
        if int(rows[t]["votes"]) != int(s["votes"]):
            fail(f"votes at {t}: page {s['votes']} vs log {rows[t]['votes']}")
    m = re.search(r"view: (\d+) snapshots published \(([\d.]+)/s.*?(\d+) sent \(([\d.]+) kB, ([\d.]+) kB/s\), (\d+) dropped", err)
    if not m:
        fail("no view summary line: " + err)
    print("replay:", m.group(0))
    print(f"screenshot: {a.screenshot} ({os.path.getsize(a.screenshot)} bytes)")
    shutil.rmtree(tmp, ignore_errors=True)
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
