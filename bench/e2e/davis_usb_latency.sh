#!/usr/bin/env bash
# bench/e2e/davis_usb_latency.sh — USB completion -> UART write through the real libusb stack,
# each emulated camera (umockdev) against the replay camera of its recording, interleaved in one run.
#
#   bench/e2e/davis_usb_latency.sh [BUILD_DIR]
#
# Builds nothing. BUILD_DIR (default build/default) must hold tests/test_integration_umockdev
# and horizon. Runs the measurement test DavisDaemon.latency_through_the_emulated_usb_stack_*
# under umockdev-wrapper: for each model of $E2E_MODELS (default "DAVIS240C DAVIS346B
# DVXplorer_Lite") and trigger of $E2E_TRIGGERS (default "packet"), `horizon run`
# ($E2E_DURATION_S s each, default 10) on the emulated camera fed with the model's recording
# (davis240c/IMU_translBoxes.aedat, davis346-wheel/dvSave-2024_11_26_11_34_19..., dvxplorer/
# sample.aedat4), then on the replay camera of the same recording (looped), $E2E_ROUNDS times
# (default 3), UART frames to a pty. Prints ONE JSON object: per run the trace budget (every
# stage from usb_complete to uart_complete and the end-to-end usb_arrival->uart_submit /
# ->uart_complete, p50/p99/max in µs), the medians per model, trigger and camera, and the
# difference (what the emulation adds). Needs umockdev and the shared recordings.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=${1:-$root/build/default}
exe=$build/tests/test_integration_umockdev
if [[ ! -x $exe ]]; then
  echo "davis_usb_latency: $exe not found (build test_integration_umockdev)" >&2
  exit 1
fi
command -v umockdev-wrapper >/dev/null || { echo "davis_usb_latency: umockdev-wrapper not found" >&2; exit 1; }
out=$(HORIZON_E2E_DAVIS_LATENCY=1 HORIZON_E2E_DURATION_S=${E2E_DURATION_S:-10} HORIZON_E2E_ROUNDS=${E2E_ROUNDS:-3} \
  HORIZON_E2E_MODELS=${E2E_MODELS:-DAVIS240C DAVIS346B DVXplorer_Lite} HORIZON_E2E_TRIGGERS=${E2E_TRIGGERS:-packet} \
  umockdev-wrapper "$exe" --gtest_filter='DavisDaemon.latency_through_the_emulated_usb_stack_against_the_replay_camera' \
  --gtest_also_run_disabled_tests 2>/dev/null | sed -n 's/^E2E_JSON //p')
[[ -n $out ]] || { echo "davis_usb_latency: the measurement printed nothing (run it by hand to see why)" >&2; exit 1; }
/usr/bin/python3 - "$out" <<'PY'
import json, statistics, sys
runs = json.loads(sys.argv[1])
keys = ["usb_complete", "decode", "window_hough", "peak_kalman", "pd_alloc", "frame_encode", "uart_submit",
        "uart_complete", "usb_arrival->uart_submit", "usb_arrival->uart_complete"]
med, added = {}, {}
for model, trigger in sorted({(r["model"], r["trigger"]) for r in runs}):
    name = f"{model} {trigger}"
    med[name] = {}
    for cam in ("davis", "replay"):
        rows = [r for r in runs if (r["model"], r["trigger"], r["camera"]) == (model, trigger, cam)]
        med[name][cam] = {k: {q: statistics.median(r[k][q] for r in rows) for q in ("p50_us", "p99_us")}
                          for k in keys if rows and all(k in r for r in rows)}
        med[name][cam]["events"] = statistics.median(r["events"] for r in rows) if rows else 0
        med[name][cam]["decode_violations"] = max((r["decode_violations"] for r in rows), default=0)
    d, p = med[name]["davis"], med[name]["replay"]
    added[name] = {k: {q: d[k][q] - p[k][q] for q in ("p50_us", "p99_us")} for k in keys if k in d and k in p}
print(json.dumps({"what": "horizon run: each emulated camera through libusb + umockdev vs the replay camera of its recording",
                  "runs": runs, "median": med, "emulation_adds": added}, indent=2))
PY
