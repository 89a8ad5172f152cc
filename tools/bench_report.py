#!/usr/bin/python3
"""Merge Google Benchmark JSON outputs and e2e results into one report.

Inputs: a folder of raw JSON files (bench_*.json from --benchmark_out, and
e2e_*.json objects from bench/e2e/*.sh), and a ratios file listing pairs
{"name", "ours", "baseline"} of benchmark names (regular expressions allowed).
Outputs: bench-results.json (machine, per-benchmark median / min / max / IQR
of the real time per iteration, counters, ratios, e2e results) and a markdown
table. Medians of repetitions are used throughout; ratios are
median(baseline) / median(ours), both measured in the same process run.
"""
import argparse
import json
import os
import platform
import re
import statistics
import subprocess


def machine():
    cpu = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem_kib = 0
    try:
        with open("/proc/meminfo") as f:
            mem_kib = int(f.readline().split()[1])
    except (OSError, ValueError, IndexError):
        pass
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, check=False).stdout.strip()
    except OSError:
        commit = ""
    return {"cpu": cpu, "cores": os.cpu_count(), "kernel": platform.release(),
            "memory_gib": round(mem_kib / 1048576, 1), "commit": commit}


def to_ns(value, unit):
    return value * {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}[unit]


def load_micro(raw_dir):
    results = {}
    for fn in sorted(os.listdir(raw_dir)):
        if not (fn.startswith("bench_") and fn.endswith(".json")):
            continue
        with open(os.path.join(raw_dir, fn)) as f:
            data = json.load(f)
        for b in data.get("benchmarks", []):
            if b.get("run_type") == "aggregate":
                continue
            name = b.get("run_name", b["name"])
            entry = results.setdefault(name, {"program": fn[:-5], "samples_ns": [], "cpu_ns": [], "counters": {}})
            entry["samples_ns"].append(to_ns(b["real_time"], b.get("time_unit", "ns")))
            entry["cpu_ns"].append(to_ns(b["cpu_time"], b.get("time_unit", "ns")))
            for k, v in b.items():
                if k in ("name", "run_name", "run_type", "repetitions", "repetition_index",
                         "threads", "iterations", "real_time", "cpu_time", "time_unit",
                         "family_index", "per_family_instance_index", "aggregate_name",
                         "aggregate_unit", "label", "error_occurred", "error_message"):
                    continue
                if isinstance(v, (int, float)):
                    entry["counters"].setdefault(k, []).append(v)
            if b.get("label"):
                entry["label"] = b["label"]
    out = {}
    for name, e in results.items():
        s = sorted(e["samples_ns"])
        q = statistics.quantiles(s, n=4) if len(s) >= 2 else [s[0], s[0], s[0]]
        c = sorted(e["cpu_ns"])
        qc = statistics.quantiles(c, n=4) if len(c) >= 2 else [c[0], c[0], c[0]]
        out[name] = {
            "cpu_median_ns": statistics.median(c),
            "cpu_min_ns": c[0],
            "cpu_iqr_ns": qc[2] - qc[0],
            "program": e["program"],
            "repetitions": len(s),
            "median_ns": statistics.median(s),
            "min_ns": s[0],
            "max_ns": s[-1],
            "iqr_ns": q[2] - q[0],
            "counters": {k: statistics.median(v) for k, v in e["counters"].items()},
        }
        if "label" in e:
            out[name]["label"] = e["label"]
    return out


def find(micro, pattern):
    rx = re.compile(pattern)
    for name in micro:
        if name == pattern or rx.fullmatch(name):
            return name
    return None


def fmt_ns(ns):
    if ns >= 1e6:
        return f"{ns / 1e6:.3f} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.3f} µs"
    return f"{ns:.1f} ns"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--raw", required=True)
    ap.add_argument("--ratios", required=True)
    ap.add_argument("--json", required=True)
    ap.add_argument("--md", required=True)
    a = ap.parse_args()

    micro = load_micro(a.raw)
    ratios = []
    if os.path.exists(a.ratios):
        with open(a.ratios) as f:
            for r in json.load(f):
                ours = find(micro, r["ours"])
                base = find(micro, r["baseline"]) if "baseline" in r else None
                item = {"name": r["name"], "ours": ours, "baseline": base}
                if ours and base:
                    item["ratio"] = micro[base]["median_ns"] / micro[ours]["median_ns"]
                    item["ratio_cpu"] = micro[base]["cpu_median_ns"] / micro[ours]["cpu_median_ns"]
                    item["ours_median_ns"] = micro[ours]["median_ns"]
                    item["baseline_median_ns"] = micro[base]["median_ns"]
                    item["ours_cpu_median_ns"] = micro[ours]["cpu_median_ns"]
                    item["baseline_cpu_median_ns"] = micro[base]["cpu_median_ns"]
                    m = re.fullmatch(r">=\s*([0-9.]+)x", r.get("target", ""))
                    if m:
                        item["met"] = item["ratio"] >= float(m.group(1))
                        item["met_cpu"] = item["ratio_cpu"] >= float(m.group(1))
                if ours and "max_ns" in r:  # absolute target on the median
                    item["ours_median_ns"] = micro[ours]["median_ns"]
                    item["ours_cpu_median_ns"] = micro[ours]["cpu_median_ns"]
                    item["met"] = micro[ours]["median_ns"] <= r["max_ns"]
                    item["met_cpu"] = micro[ours]["cpu_median_ns"] <= r["max_ns"]
                if "target" in r:
                    item["target"] = r["target"]
                ratios.append(item)
    e2e = {}
    for fn in sorted(os.listdir(a.raw)):
        if fn.startswith("e2e_") and fn.endswith(".json"):
            try:
                with open(os.path.join(a.raw, fn)) as f:
                    e2e[fn[4:-5]] = json.load(f)
            except (OSError, json.JSONDecodeError) as err:
                e2e[fn[4:-5]] = {"error": str(err)}

    load = {}
    load_file = os.path.join(a.raw, "load.json")
    if os.path.exists(load_file):
        with open(load_file) as f:
            load = json.load(f)
    report = {"machine": machine(), "load": load, "micro": micro, "ratios": ratios, "e2e": e2e}
    with open(a.json, "w") as f:
        json.dump(report, f, indent=2, sort_keys=True)

    m = report["machine"]
    lines = ["# horizon benchmark results", "",
             f"Machine: {m['cpu']}, {m['cores']} cores, {m['memory_gib']} GiB, kernel {m['kernel']}, commit {m['commit']}.",
             "Times are the median real (wall) time per iteration over repetitions; spread is the IQR and [min, max]; "
             "CPU is the median CPU time of the benchmark thread (less sensitive to other load on a shared machine).",
             ""]
    if load:
        lines += [f"Load average (1/5/15 min) at start: {load.get('start', '?')}; at end: {load.get('end', '?')}.", ""]
    lines += ["## Micro benchmarks", "",
              "| benchmark | median | IQR | min | max | CPU median | counters |", "|---|---|---|---|---|---|---|"]
    for name, r in micro.items():
        counters = ", ".join(f"{k}={v:.4g}" for k, v in sorted(r["counters"].items()))
        lines.append(f"| `{name}` | {fmt_ns(r['median_ns'])} | {fmt_ns(r['iqr_ns'])} | {fmt_ns(r['min_ns'])} | "
                     f"{fmt_ns(r['max_ns'])} | {fmt_ns(r['cpu_median_ns'])} | {counters} |")
    yes = {True: "yes", False: "no"}
    lines += ["", "## Ratios against baselines and targets (same run)", "",
              "| comparison | ours | baseline | ratio (baseline / ours) | ratio, CPU time | target | met (wall / CPU) |",
              "|---|---|---|---|---|---|---|"]
    for r in ratios:
        met = f"{yes[r['met']]} / {yes[r['met_cpu']]}" if "met" in r else ""
        if "ratio" in r:
            lines.append(f"| {r['name']} | {fmt_ns(r['ours_median_ns'])} | {fmt_ns(r['baseline_median_ns'])} | "
                         f"{r['ratio']:.1f}× | {r['ratio_cpu']:.1f}× | {r.get('target', '')} | {met} |")
        elif "ours_median_ns" in r:
            lines.append(f"| {r['name']} | {fmt_ns(r['ours_median_ns'])} (CPU {fmt_ns(r['ours_cpu_median_ns'])}) | – | – "
                         f"| – | {r.get('target', '')} | {met} |")
        else:
            lines.append(f"| {r['name']} | {r['ours'] or 'missing'} | {r.get('baseline') or 'missing'} | – | – | "
                         f"{r.get('target', '')} | |")
    lines += ["", "## End-to-end", ""]
    for name, r in e2e.items():
        lines.append(f"### {name}")
        lines.append("")
        lines.append("```json")
        lines.append(json.dumps(r, indent=2, sort_keys=True))
        lines.append("```")
        lines.append("")
    with open(a.md, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
