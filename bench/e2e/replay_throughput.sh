#!/usr/bin/env bash
# bench/e2e/replay_throughput.sh [OUTDIR] — end-to-end replay throughput (issue 7).
#
# Replays real recordings from ../shared/data and long simulated streams through
# the whole host pipeline (file reader, zstd/LZ4, DAVIS wire decode for
# captures, paper estimator with 1 kHz ticks) at `horizon replay --pace max`,
# RUNS times each, and reports per file the medians of two throughputs:
#   loop_*    the replay loop's own: events / loop wall time (reading +
#             decompressing + decoding + estimating; process start-up and file
#             open excluded), and events per CPU second of the loop;
#   process_* the whole process: events / process wall time (fork + exec +
#             dynamic loading + open + loop + exit, timed here) and events per
#             CPU second of the process (user + sys from /usr/bin/time),
# plus ns/event and the peak RSS. Small real files (0.1–0.5 M events) are
# dominated by start-up in process_*; loop_* measures them fairly.
# The simulated streams are written once with `horizon sim --scenario spin
# --events-out` (horizon captures, zstd chunks, with the simulated USB packets
# and arrival times): 10 s at 1600 °/s and 360 °/s with the default camera
# (~2.0 / ~0.45 M events/s), and 10 s at 1600 °/s with a camera configured to
# give ~4 M events/s (the rate the issue assumes for 1600 °/s; see SIM4M below
# and bench/README.md). The 1600 °/s stream is also converted to AEDAT 4.0 with
# LZ4 and with zstd packets (the AEDAT 4.0 reader at volume), and rewritten as a
# capture with uncompressed chunks (python3 + the zstd tool; same transfers).
# Prints ONE JSON object on stdout (with the load average before and after);
# details go to OUTDIR. Environment: HORIZON_EXE (default build/bench/horizon),
# HORIZON_SHARED_DATA_DIR, HORIZON_E2E_RUNS (default 3), HORIZON_E2E_SIM_S
# (default 10), HORIZON_E2E_ONLY (a substring: replay only matching inputs).
# Works with older `horizon` builds too (their JSON lacks the loop CPU time).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-build/bench-results/e2e-replay_throughput}
mkdir -p "$out"
exe=${HORIZON_EXE:-build/bench/horizon}
data=${HORIZON_SHARED_DATA_DIR:-../shared/data}
runs=${HORIZON_E2E_RUNS:-3}
sim_s=${HORIZON_E2E_SIM_S:-10}
only=${HORIZON_E2E_ONLY:-}
[[ -x $exe ]] || { echo "replay_throughput: $exe not built" >&2; exit 1; }
load_before=$(cut -d' ' -f1-3 /proc/loadavg)

inputs=()
for f in davis240c/IMU_translBoxes.aedat dvs128/DVS128-2017-03-21T16-00-20-0700-0.aedat \
         prophesee/evt2_sample.raw ros2-bag/libcaer_rollover_0.db3 \
         davis346-wheel/dvSave-2024_11_26_11_35_19.aedat4crop_100x100.aedat4 dvxplorer/sample.aedat4; do
  [[ -f $data/$f ]] && inputs+=("$data/$f")
done
# A real DAVIS240C recording as a horizon capture too (wire decode in the loop).
if [[ -f $data/davis240c/IMU_translBoxes.aedat ]]; then
  [[ -s $out/translBoxes.cap ]] ||
    "$exe" convert "$data/davis240c/IMU_translBoxes.aedat" "$out/translBoxes.cap" --to capture >"$out/convert.log" 2>&1
  [[ -s $out/translBoxes.cap ]] && inputs+=("$out/translBoxes.cap")
fi
# SIM4M: the 1600 °/s spin seen by a more sensitive camera: contrast thresholds
# 0.1 instead of 0.25 (σ 0.012 instead of 0.03, the same relative spread) gives
# ~4 M events/s at 1600 °/s; everything else is the default camera.
sim4m=$out/sim_4m.toml
printf '# bench/e2e/replay_throughput.sh: ~4 M events/s at 1600 deg/s\n[camera]\ncontrast_on = 0.1\ncontrast_off = 0.1\ncontrast_sigma = 0.012\n' >"$sim4m"
for spec in 1600: 360: 1600:4m; do
  rate=${spec%%:*} tag=${spec#*:}
  cap=$out/spin${rate}${tag:+_$tag}_${sim_s}s.cap
  if [[ ! -s $cap ]]; then
    cfg=()
    [[ $tag == 4m ]] && cfg=(--config "$sim4m")
    "$exe" sim "${cfg[@]}" --scenario spin --max-rate-dps "$rate" --duration-s "$sim_s" --events-out "$cap" --quiet \
      >"$out/sim_${rate}${tag}.log" 2>&1
  fi
  inputs+=("$cap")
done
# The 1600 °/s capture with uncompressed chunks too (the sim writes zstd chunks;
# this rewrites each chunk as stored, same transfers, fresh CRCs and index).
raw_cap=$out/spin1600_${sim_s}s_raw.cap
[[ -s $raw_cap ]] || python3 - "$out/spin1600_${sim_s}s.cap" "$raw_cap" <<'PY'
import struct, subprocess, sys, zlib
src = open(sys.argv[1], "rb").read()
assert src[:8] == b"HZNCAP01"
(h,) = struct.unpack_from("<I", src, 8)
pos, out, index = 16 + h, bytearray(src[:16 + h]), []
(end,) = struct.unpack_from("<Q", src, len(src) - 16)
while pos < end:
    magic, flags, stored, raw, n, crc, first, last = struct.unpack_from("<4sIIIIIqq", src, pos)
    assert magic == b"HCHK"
    payload = src[pos + 40:pos + 40 + stored]
    if flags & 1:
        payload = subprocess.run(["zstd", "-d", "-c", "-q"], input=payload, stdout=subprocess.PIPE, check=True).stdout
    assert len(payload) == raw
    index.append((len(out), first, last, n))
    out += struct.pack("<4sIIIIIqq", b"HCHK", 0, raw, raw, n, zlib.crc32(payload), first, last) + payload
    pos += 40 + stored
at = len(out)
idx = b"HIDX" + struct.pack("<I", len(index)) + b"".join(struct.pack("<QqqII", *e, 0) for e in index)
out += idx + struct.pack("<I", zlib.crc32(idx)) + struct.pack("<Q", at) + b"HZNEND01"
open(sys.argv[2], "wb").write(out)
PY
inputs+=("$raw_cap")
for codec in lz4 zstd; do
  a4=$out/spin1600_${sim_s}s_$codec.aedat4
  [[ -s $a4 ]] || "$exe" convert "$out/spin1600_${sim_s}s.cap" "$a4" --to aedat4 --codec "$codec" >"$out/convert_$codec.log" 2>&1
  inputs+=("$a4")
done

results=$out/results.jsonl
: >"$results"
for f in "${inputs[@]}"; do
  [[ -z $only || $f == *"$only"* ]] || continue
  for ((r = 0; r < runs; ++r)); do
    j=$out/run.json
    rm -f "$j"
    t0=$(date +%s%N)
    if /usr/bin/time -f '%M %U %S' -o "$out/rss.txt" "$exe" replay "$f" --pace max --json "$j" >"$out/replay.log" 2>&1; then
      t1=$(date +%s%N)
      python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); t=open(sys.argv[2]).read().split()[-3:]; d["peak_rss_kib"]=int(t[0]); d["process_cpu_s"]=float(t[1])+float(t[2]); d["process_wall_s"]=(int(sys.argv[4])-int(sys.argv[5]))*1e-9; d["input"]=sys.argv[3]; d["loadavg"]=open("/proc/loadavg").read().split()[0]; print(json.dumps(d))' \
        "$j" "$out/rss.txt" "$f" "$t1" "$t0" >>"$results"
    else
      echo "{\"input\": \"$f\", \"error\": \"replay failed: $(tail -1 "$out/replay.log" | tr -d '"\\')\"}" >>"$results"
    fi
  done
done

python3 - "$results" "$runs" "$load_before" "$(cut -d' ' -f1-3 /proc/loadavg)" "$sim_s" <<'PY'
import json, os, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
by = {}
for r in rows:
    by.setdefault(r["input"], []).append(r)
med = statistics.median
files = []
for path, rs in by.items():
    ok = [r for r in rs if "error" not in r]
    if not ok:
        files.append({"input": os.path.basename(path), "error": rs[0]["error"]})
        continue
    ev = ok[0]["events"]
    loop_eps = med(r["events_per_s"] for r in ok)
    loop_cpu = [r["loop_cpu_s"] for r in ok if "loop_cpu_s" in r]
    proc_wall = med(r["process_wall_s"] for r in ok)
    proc_cpu = med(r["process_cpu_s"] for r in ok)
    files.append({
        "input": os.path.basename(path),
        "format": ok[0].get("format"),
        "events": ev,
        "ticks": ok[0]["ticks"],
        "recording_s": ok[0]["ticks"] / 1000.0,
        "recording_events_per_s": ev / max(ok[0]["ticks"] / 1000.0, 1e-3),
        "valid_fraction": ok[0]["valid_fraction"],
        "dropped_events": ok[0].get("dropped_events", 0),
        "runs": len(ok),
        # The replay loop's own throughput (file open and start-up excluded).
        "loop_wall_s_median": med(r["wall_s"] for r in ok),
        "loop_events_per_s_median": loop_eps,
        "loop_events_per_s_min": min(r["events_per_s"] for r in ok),
        "loop_events_per_s_max": max(r["events_per_s"] for r in ok),
        "loop_ns_per_event_median": 1e9 / loop_eps if loop_eps > 0 else None,
        "loop_cpu_events_per_s_median": ev / max(med(loop_cpu), 1e-6) if loop_cpu else None,
        # The whole process (fork/exec, dynamic loading, open, loop, exit).
        "process_wall_s_median": proc_wall,
        "process_events_per_s_median": ev / max(proc_wall, 1e-6),
        "process_cpu_s_median": proc_cpu,
        "process_cpu_events_per_s_median": ev / max(proc_cpu, 1e-3),
        "peak_rss_kib_max": max(r["peak_rss_kib"] for r in ok),
        "loadavg_1min": [float(r["loadavg"]) for r in ok],
    })
measured = [f for f in files if "loop_events_per_s_median" in f]
def pick(prefix):
    m = [f for f in measured if f["input"].startswith(prefix)]
    return m[0] if m else None
real = [f for f in measured if not f["input"].startswith("spin")]
target = 20e6
summary = {
    "benchmark": "replay_throughput",
    "command": "horizon replay FILE --pace max --json J (median of %s runs), /usr/bin/time -f '%%M %%U %%S', wall by date +%%s%%N" % sys.argv[2],
    "loadavg_before": sys.argv[3], "loadavg_after": sys.argv[4],
    "target_events_per_s": target,
    "files": files,
    "min_loop_events_per_s_real_recordings": min((f["loop_events_per_s_median"] for f in real), default=None),
    "min_process_events_per_s_real_recordings": min((f["process_events_per_s_median"] for f in real), default=None),
}
sim_s = sys.argv[5]
for key, name in (("sim_1600dps", "spin1600_%ss.cap"), ("sim_1600dps_4m", "spin1600_4m_%ss.cap"),
                  ("sim_1600dps_raw_capture", "spin1600_%ss_raw.cap"),
                  ("sim_1600dps_aedat4_lz4", "spin1600_%ss_lz4.aedat4"), ("sim_1600dps_aedat4_zstd", "spin1600_%ss_zstd.aedat4")):
    f = pick(name % sim_s)
    if f is None:
        continue
    summary[key + "_event_rate_per_s"] = f["recording_events_per_s"]
    summary[key + "_loop_events_per_s"] = f["loop_events_per_s_median"]
    summary[key + "_loop_cpu_events_per_s"] = f["loop_cpu_events_per_s_median"]
    summary[key + "_process_events_per_s"] = f["process_events_per_s_median"]
    summary[key + "_process_cpu_events_per_s"] = f["process_cpu_events_per_s_median"]
    summary["met_" + key + "_loop"] = f["loop_events_per_s_median"] >= target
    summary["met_" + key + "_process"] = f["process_events_per_s_median"] >= target
summary["peak_rss_kib_max"] = max((f["peak_rss_kib_max"] for f in measured), default=None)
print(json.dumps(summary, indent=1))
PY
