#!/usr/bin/env bash
# bench/e2e/davis_usb_latency.sh — USB completion -> UART write through the real libusb stack,
# emulated DAVIS240C (umockdev) against the replay camera, interleaved in one run.
#
#   bench/e2e/davis_usb_latency.sh [BUILD_DIR]
#
# Builds nothing. BUILD_DIR (default build/default) must hold tests/test_integration_umockdev
# and horizon. Runs the measurement test DavisDaemon.latency_through_the_emulated_usb_stack_*
# under umockdev-wrapper: `horizon run` (packet trigger, $E2E_DURATION_S s each, default 10)
# on the emulated camera fed with davis240c/IMU_translBoxes.aedat, then on the replay camera
# of the same recording (looped), $E2E_ROUNDS times (default 3), UART frames to a pty. Prints
# ONE JSON object: per run the trace budget (usb_complete, decode, ... and the end-to-end
# usb_arrival->uart_submit / ->uart_complete, p50/p99/max in µs), and the medians per camera
# with the difference (what the emulation adds). Needs umockdev and the shared recordings.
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
  umockdev-wrapper "$exe" --gtest_filter='DavisDaemon.latency_through_the_emulated_usb_stack_against_the_replay_camera' \
  --gtest_also_run_disabled_tests 2>/dev/null | sed -n 's/^E2E_JSON //p')
[[ -n $out ]] || { echo "davis_usb_latency: the measurement printed nothing (run it by hand to see why)" >&2; exit 1; }
/usr/bin/python3 - "$out" <<'PY'
import json, statistics, sys
runs = json.loads(sys.argv[1])
keys = ["usb_complete", "decode", "uart_submit", "usb_arrival->uart_submit", "usb_arrival->uart_complete"]
med = {}
for cam in ("davis", "replay"):
    rows = [r for r in runs if r["camera"] == cam]
    med[cam] = {k: {q: statistics.median(r[k][q] for r in rows if k in r) for q in ("p50_us", "p99_us")}
                for k in keys if all(k in r for r in rows)}
added = {k: {q: med["davis"][k][q] - med["replay"][k][q] for q in ("p50_us", "p99_us")}
         for k in keys if k in med["davis"] and k in med["replay"]}
print(json.dumps({"what": "horizon run, packet trigger: emulated DAVIS240C through libusb + umockdev vs replay camera",
                  "runs": runs, "median": med, "emulation_adds": added}, indent=2))
PY
