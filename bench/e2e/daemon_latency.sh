#!/usr/bin/env bash
# bench/e2e/daemon_latency.sh — daemon USB-arrival -> UART-write latency, tick and packet triggers.
#
#   bench/e2e/daemon_latency.sh [WORKDIR]
#
# Builds nothing (tools/bench builds first). horizon: $HORIZON_EXE (default
# build/bench/horizon); recordings: $HORIZON_SHARED_DATA_DIR (default
# ../shared/data). Replays the real DAVIS240C recording
# davis240c/IMU_translBoxes.aedat in real time (looped, 250 us packets turned
# into DAVIS wire bytes and decoded on delivery) for $DAEMON_LATENCY_DURATION_S
# (default 10) seconds per trigger mode, UART frames to a pty read by
# bench/e2e/daemon_latency.py, and prints ONE JSON object on stdout: per mode
# USB-arrival -> UART-write p50/p99/p99.9/max, tick jitter, missed ticks, frames
# counted on the pty, peak RSS. Logs and traces stay in WORKDIR.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
exe=${HORIZON_EXE:-$root/build/bench/horizon}
data=${HORIZON_SHARED_DATA_DIR:-$root/../shared/data}
work=${1:-$root/build/bench-results/e2e-daemon_latency}
duration=${DAEMON_LATENCY_DURATION_S:-10}
rec=$data/davis240c/IMU_translBoxes.aedat
mkdir -p "$work"
if [[ ! -x $exe ]]; then
  echo "daemon_latency: horizon executable '$exe' not found (set HORIZON_EXE or run tools/bench)" >&2
  exit 1
fi
if [[ ! -f $rec ]]; then
  echo "{\"skipped\": \"recording $rec absent (HORIZON_SHARED_DATA_DIR)\"}"
  exit 0
fi
exec /usr/bin/python3 "$here/daemon_latency.py" --exe "$exe" --recording "$rec" --work "$work" \
  --duration-s "$duration" ${DAEMON_LATENCY_ARGS:-}
