#!/usr/bin/env bash
# bench/e2e/replay_throughput.sh [OUTDIR] — end-to-end replay throughput (issue 7).
#
# Replays real recordings from ../shared/data and long simulated streams through
# the whole host pipeline (file reader, zstd/LZ4, DAVIS wire decode for
# captures, paper estimator with 1 kHz ticks) at `horizon replay --pace max`,
# RUNS times each; reports the median events/s and ns/event (the replay's own
# wall clock: reading + decoding + estimating, not process start-up), the
# events per CPU second of the whole process (user + sys, start-up included:
# what it costs when it is not waiting for a core on a shared machine) and the
# peak RSS of the process. The simulated streams are written once with
# `horizon sim --scenario spin --events-out` (10 s at 1600 °/s and at 360 °/s,
# horizon captures with the simulated USB packets and arrival times).
# Prints ONE JSON object on stdout; details go to OUTDIR. Environment:
# HORIZON_EXE (default build/bench/horizon), HORIZON_SHARED_DATA_DIR,
# HORIZON_E2E_RUNS (default 3), HORIZON_E2E_SIM_S (default 10).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-build/bench-results/e2e-replay_throughput}
mkdir -p "$out"
exe=${HORIZON_EXE:-build/bench/horizon}
data=${HORIZON_SHARED_DATA_DIR:-../shared/data}
runs=${HORIZON_E2E_RUNS:-3}
sim_s=${HORIZON_E2E_SIM_S:-10}
[[ -x $exe ]] || { echo "replay_throughput: $exe not built" >&2; exit 1; }

inputs=()
for f in davis240c/IMU_translBoxes.aedat dvs128/DVS128-2017-03-21T16-00-20-0700-0.aedat \
         prophesee/evt2_sample.raw ros2-bag/libcaer_rollover_0.db3 \
         davis346-wheel/dvSave-2024_11_26_11_35_19.aedat4crop_100x100.aedat4 dvxplorer/sample.aedat4; do
  [[ -f $data/$f ]] && inputs+=("$data/$f")
done
# A real DAVIS240C recording as a horizon capture too (wire decode in the loop).
if [[ -f $data/davis240c/IMU_translBoxes.aedat ]]; then
  "$exe" convert "$data/davis240c/IMU_translBoxes.aedat" "$out/translBoxes.cap" --to capture >"$out/convert.log" 2>&1 && \
    inputs+=("$out/translBoxes.cap")
fi
for rate in 1600 360; do
  cap=$out/spin${rate}_${sim_s}s.cap
  if [[ ! -s $cap ]]; then
    "$exe" sim --scenario spin --max-rate-dps "$rate" --duration-s "$sim_s" --events-out "$cap" --quiet \
      >"$out/sim_$rate.log" 2>&1
  fi
  inputs+=("$cap")
done

results=$out/results.jsonl
: >"$results"
for f in "${inputs[@]}"; do
  for ((r = 0; r < runs; ++r)); do
    j=$out/run.json
    if /usr/bin/time -f '%M %U %S' -o "$out/rss.txt" "$exe" replay "$f" --pace max --json "$j" >"$out/replay.log" 2>&1; then
      python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); t=open(sys.argv[2]).read().split()[-3:]; d["peak_rss_kib"]=int(t[0]); d["process_cpu_s"]=float(t[1])+float(t[2]); d["input"]=sys.argv[3]; print(json.dumps(d))' \
        "$j" "$out/rss.txt" "$f" >>"$results"
    else
      echo "{\"input\": \"$f\", \"error\": \"replay failed: $(tail -1 "$out/replay.log" | tr -d '"\\')\"}" >>"$results"
    fi
  done
done

python3 - "$results" "$runs" <<'PY'
import json, os, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
by = {}
for r in rows:
    by.setdefault(r["input"], []).append(r)
files = []
for path, rs in by.items():
    ok = [r for r in rs if "error" not in r]
    if not ok:
        files.append({"input": os.path.basename(path), "error": rs[0]["error"]})
        continue
    eps = statistics.median(r["events_per_s"] for r in ok)
    wall = statistics.median(r["wall_s"] for r in ok)
    rec_s = None
    files.append({
        "input": os.path.basename(path),
        "format": ok[0].get("format"),
        "events": ok[0]["events"],
        "ticks": ok[0]["ticks"],
        "recording_s": ok[0]["ticks"] / 1000.0,
        "valid_fraction": ok[0]["valid_fraction"],
        "dropped_events": ok[0].get("dropped_events", 0),
        "runs": len(ok),
        "wall_s_median": wall,
        "events_per_s_median": eps,
        "events_per_s_min": min(r["events_per_s"] for r in ok),
        "events_per_s_max": max(r["events_per_s"] for r in ok),
        "ns_per_event_median": 1e9 / eps if eps > 0 else None,
        # CPU time of the whole process (start-up and file open included): what the
        # pipeline costs when it is not waiting for a core on a shared machine.
        "process_cpu_s_median": statistics.median(r["process_cpu_s"] for r in ok),
        "cpu_events_per_s_median": ok[0]["events"] / max(statistics.median(r["process_cpu_s"] for r in ok), 1e-3),
        "peak_rss_kib_max": max(r["peak_rss_kib"] for r in ok),
    })
measured = [f for f in files if "events_per_s_median" in f]
big = [f for f in measured if f["events"] >= 1_000_000]
sim1600 = [f for f in measured if f["input"].startswith("spin1600")]
target = 20e6
print(json.dumps({
    "benchmark": "replay_throughput",
    "command": "horizon replay FILE --pace max --json J (median of %s runs), /usr/bin/time -f %%M" % sys.argv[2],
    "target_events_per_s": target,
    "files": files,
    "min_events_per_s_real_recordings": min((f["events_per_s_median"] for f in measured if not f["input"].endswith(".cap") or f["input"] == "translBoxes.cap"), default=None),
    "sim_1600dps_events_per_s": sim1600[0]["events_per_s_median"] if sim1600 else None,
    "sim_1600dps_event_rate_per_s": (sim1600[0]["events"] / sim1600[0]["recording_s"]) if sim1600 else None,
    "sim_1600dps_cpu_events_per_s": sim1600[0]["cpu_events_per_s_median"] if sim1600 else None,
    "met_sim_1600dps": bool(sim1600) and sim1600[0]["events_per_s_median"] >= target,
    "met_sim_1600dps_cpu": bool(sim1600) and sim1600[0]["cpu_events_per_s_median"] >= target,
    "met_all_ge_1M_events": bool(big) and all(f["events_per_s_median"] >= target for f in big),
    "peak_rss_kib_max": max((f["peak_rss_kib_max"] for f in measured), default=None),
}, indent=1))
PY
