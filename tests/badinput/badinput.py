#!/usr/bin/env python3
"""tests/badinput/badinput.py — every horizon subcommand against generated bad input.

A table-driven suite (docs/building.md, "Bad-input suite"). Each case runs one
`horizon` command line under a timeout and checks that it

  * ends by itself, without a signal, within the timeout;
  * exits with the code the case expects (docs/cli.md: 0 ok, 1 usage, 2 input
    data, 3 runtime);
  * says why in one line: a failing exit prints `horizon <command>: error: ...`
    on stderr, and nothing on stderr looks like a crash (terminate, sanitizer
    report, assertion);
  * changes none of its inputs (sha256 of every input before and after), and
    leaves no device, FIFO or directory it was pointed at replaced.

The inputs are generated here: one small file of every format horizon reads
(written by the make_inputs tool, i.e. tests/fuzz/make_corpus.cpp), empty files,
files cut inside their header and mid-record, random bytes, a directory, a
missing folder, /dev/full, a FIFO, and the input under another spelling (./x, a
symlink, a hard link). The real recordings of HORIZON_SHARED_DATA_DIR, when the
folder is there, get every --format forced onto them.

Usage: badinput.py --horizon EXE --make-inputs EXE --work DIR [--data DIR]
                   [--group NAME ...] [--jobs N] [--list] [-k SUBSTRING]
Groups: files, formats, paths, options, coverage. Exit 0 when every case passed.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import fnmatch
import os
import random
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from harness import INPUT, OK, RUNTIME, USAGE, Case, Inputs, Result, run_case

# ---------------------------------------------------------------------------
# Known failures: cases that fail today for a reason already being worked on
# elsewhere, each listed here with the reason (never silently skipped). A listed
# case that passes is reported, so the list shrinks as the fixes land. Keys are
# case names or fnmatch patterns.
KNOWN_FAILURES: dict[str, str] = {}

# Every subcommand (and experiment) must have at least one case: a new one on main
# without a row here fails the `coverage` group.
SUBCOMMANDS = ["run", "record", "replay", "sim", "info", "convert", "trace", "devices", "experiment"]


FORMATS = ["aedat2", "aedat3", "aedat4", "text", "rosbag1", "rosbag2", "mcap", "evt2", "evt3", "dat", "hdf5",
           "capture"]


# ---------------------------------------------------------------------------
# Case tables


def files_cases(inp: Inputs) -> list[Case]:
    """Bad recordings into every command that reads one."""
    cases: list[Case] = []
    out = inp.work / "out"
    out.mkdir(exist_ok=True)
    bad = [("empty", inp.empty, (INPUT,)), ("random", inp.random, (INPUT,)),
           ("random_small", inp.random_small, (INPUT,)), ("garbage_text", inp.text_garbage, (INPUT,)),
           ("nul", inp.nul, (INPUT,))]
    bad += [(f"cut_{p.name}", p, codes) for _, p, codes in inp.cuts]
    for label, p, codes in bad:
        cases.append(Case(f"info/{label}", ["info", str(p)], codes, [p]))
        # replay and convert read the same readers: the cuts in a header, mid-file and by one byte.
        if label.startswith("cut_") and p not in inp.cuts_for_all:
            continue
        cases.append(Case(f"replay/{label}", ["replay", str(p)], codes, [p]))
        cases.append(Case(f"convert/{label}", ["convert", str(p), str(out / f"{label}.aedat4"), "--force"], codes,
                          [p]))
    # Forced formats onto one generated file per format: every other format is an input error.
    for fmt, p in sorted(inp.one_per_format.items()):
        for forced in FORMATS:
            if forced == fmt:
                continue
            cases.append(Case(f"info/{fmt}_{p.name}/as_{forced}", ["info", "--format", forced, str(p)], (INPUT,),
                              [p]))
    for fmt, p in inp.recordings:
        cases.append(Case(f"info/{fmt}_{p.name}/good", ["info", str(p)], (OK,), [p]))
    # Paths that are not recordings.
    for label, p, codes in [("dir", inp.a_dir, (INPUT,)), ("empty_dir", inp.empty_dir, (INPUT,)),
                            ("missing", inp.missing, (INPUT,)), ("fifo", inp.fifo, (INPUT,)),
                            ("dev_full", inp.full, (INPUT,))]:
        keep = [p] if p.exists() else []
        cases.append(Case(f"info/{label}", ["info", str(p)], codes, [], keep_kind=keep))
        cases.append(Case(f"replay/{label}", ["replay", str(p)], codes, [], keep_kind=keep))
        cases.append(Case(f"convert/{label}", ["convert", str(p), str(out / f"{label}.aedat4"), "--force"], codes, [],
                          keep_kind=keep))
        cases.append(Case(f"trace/{label}", ["trace", str(p)], codes, [], keep_kind=keep))
        cases.append(Case(f"run/config_{label}", ["run", "--duration-s", "0.2", "-c", str(p)], codes, [],
                          timeout=8, keep_kind=keep))
    # Experiments that read a file: the load-cell CSV and tick logs.
    csv_bad = {"empty": inp.empty, "random": inp.random, "garbage": inp.text_garbage,
               "no_numbers": inp.put("csv/no_numbers.csv", b"duty,thrust_n\nx,y\n"),
               "nan": inp.put("csv/nan.csv", b"duty,thrust_n\nnan,1\n0.5,inf\n"),
               "header_only": inp.put("csv/header.csv", b"duty,thrust_n\n")}
    for label, p in csv_bad.items():
        cases.append(Case(f"experiment_thrust_map/{label}", ["experiment", "thrust-map", "--data", str(p)], (INPUT,),
                          [p]))
        cases.append(Case(f"experiment_rmse_log/{label}", ["experiment", "rmse-speed", "--log-in", str(p)], (INPUT,),
                          [p]))
    for label, p in [("dir", inp.a_dir), ("missing", inp.missing), ("fifo", inp.fifo)]:
        keep = [p] if p.exists() else []
        cases.append(Case(f"experiment_thrust_map/{label}", ["experiment", "thrust-map", "--data", str(p)], (INPUT,),
                          [], timeout=8, keep_kind=keep))
        cases.append(Case(f"experiment_rmse_log/{label}", ["experiment", "rmse-speed", "--log-in", str(p)], (INPUT,),
                          [], timeout=8, keep_kind=keep))
    # run with the replay camera reads recordings too.
    for label, p, codes in bad[:5] + [(f"cut_{c.name}", c, k) for _, c, k in inp.cuts if c in inp.cuts_for_all][:6]:
        cases.append(Case(f"run_replay/{label}", ["run", "--no-rt", "-q", "--duration-s", "1", "--replay", str(p)],
                          codes, [p], timeout=10))
    # Traces.
    traces = {
        "empty": b"",
        "not_json": b"{\"traceEvents\": [ {\"ph\":",
        "no_events": b"{\"traceEvents\":[]}",
        "array_of_nothing": b"[]",
        "foreign": b"{\"traceEvents\":[{\"ph\":\"X\",\"name\":\"paint\",\"ts\":1,\"dur\":2,\"pid\":1,\"tid\":1}]}",
        "wrong_types": b"{\"traceEvents\":[{\"ph\":\"X\",\"name\":\"decode\",\"ts\":\"soon\"}]}",
        "nan_ts": b"{\"traceEvents\":[{\"ph\":\"X\",\"name\":\"decode\",\"ts\":1e999}]}",
        "negative_dur": b"{\"traceEvents\":[{\"ph\":\"X\",\"name\":\"decode\",\"ts\":1,\"dur\":-5}]}",
        "huge_packet": b"{\"traceEvents\":[{\"ph\":\"X\",\"name\":\"decode\",\"ts\":1,\"args\":{\"packet\":-1}}]}",
    }
    for label, body in traces.items():
        p = inp.put(f"trace/{label}.json", body)
        cases.append(Case(f"trace/{label}", ["trace", str(p)], (INPUT,), [p]))
    for label, p in [("random", inp.random), ("nul", inp.nul)] + [(f"cut_{p.name}", p) for _, p, _ in inp.cuts[:3]]:
        cases.append(Case(f"trace/{label}", ["trace", str(p)], (INPUT,), [p]))
    # Configs.
    configs = {
        "empty": (b"", OK),
        "random": (bytes(random.Random(3).getrandbits(8) for _ in range(300)), INPUT),
        "not_toml": (b"[daemon\nduration_s = \n", INPUT),
        "unknown_key": (b"[daemon]\nno_such_key = 1\n", INPUT),
        "duplicate_key": (b"[daemon]\ntick_hz = 1000\ntick_hz = 500\n", INPUT),
        "wrong_type": (b"[daemon]\ntick_hz = \"fast\"\n", INPUT),
        "nul_bytes": (b"[daemon]\0\0\0", INPUT),
    }
    for label, (body, code) in configs.items():
        p = inp.put(f"config/{label}.toml", body)
        cases.append(Case(f"run/config_{label}", ["run", "--duration-s", "0.2", "-c", str(p)], (code,), [p]))
    return cases


def paths_cases(inp: Inputs) -> list[Case]:
    """Output paths that must be refused (or fail cleanly) and never replace what they name."""
    cases: list[Case] = []
    good = inp.good
    out = inp.work / "out"
    out.mkdir(exist_ok=True)
    # (label, path, expected codes, paths whose kind must survive)
    targets = [
        ("dir", inp.a_dir, (USAGE,), [inp.a_dir]),
        ("missing_folder", inp.missing, (USAGE,), []),
        ("dev_full", inp.full, (USAGE, RUNTIME), [inp.full]),
        ("fifo", inp.fifo, (USAGE, RUNTIME), [inp.fifo]),
    ]
    # Commands with an output path, with the input they read (if any) first.
    writers = [
        ("convert", lambda o: ["convert", str(good), str(o), "--force"]),
        ("convert_noforce", lambda o: ["convert", str(good), str(o)]),
        ("replay_log", lambda o: ["replay", str(good), "--log", str(o)]),
        ("replay_json", lambda o: ["replay", str(good), "--json", str(o)]),
        ("run_trace", lambda o: ["run", "--duration-s", "0.3", "--no-rt", "-q", "--replay", str(good), "--trace",
                                 str(o)]),
        ("run_json", lambda o: ["run", "--duration-s", "0.3", "--no-rt", "-q", "--replay", str(good), "--json",
                                str(o)]),
    ]
    no_input_writers = [
        ("sim_log", lambda o: ["sim", "--duration-s", "0.3", "--quiet", "--log", str(o)]),
        ("sim_json", lambda o: ["sim", "--duration-s", "0.3", "--quiet", "--json", str(o)]),
        ("sim_events_out", lambda o: ["sim", "--scenario", "spin", "--duration-s", "0.3", "--quiet", "--events-out",
                                      str(o)]),
        ("record_out", lambda o: ["record", "--duration-s", "0.3", "--no-rt", "-q", "-o", str(o)]),
        ("devices_json", lambda o: ["devices", "--json", str(o)]),
        ("experiment_all_out", lambda o: ["experiment", "all", "--quick", "--quiet", "--out", str(o)]),
    ]
    for name, argv in writers + no_input_writers:
        for label, target, codes, keep in targets:
            if name == "experiment_all_out" and label in ("dir", "missing_folder"):
                continue  # a folder (new or not) is what --out takes
            cases.append(Case(f"{name}/{label}", argv(target), codes, [good], keep_kind=keep, timeout=15))
    regular = inp.put("a_regular_file", b"not a folder\n")
    cases.append(Case("experiment_all_out/regular_file", no_input_writers[-1][1](regular), (USAGE,), [regular],
                      timeout=15))
    # The input itself as the output, under every spelling: each case on its own copy (a
    # failing case destroys its input), run from that copy's folder for ./x.
    for name, argv in writers:
        for label in ("same", "dot", "symlink", "hardlink"):
            d = inp.dir / "spell" / f"{name}_{label}"
            d.mkdir(parents=True)
            src = d / "in.aedat4"
            shutil.copyfile(good, src)
            spelled = {"same": src, "dot": Path("./in.aedat4"), "symlink": d / "link.aedat4",
                       "hardlink": d / "hard.aedat4"}[label]
            if label == "symlink":
                os.symlink("in.aedat4", spelled)
            if label == "hardlink":
                os.link(src, spelled)
            argv_ = [str(src) if a == str(good) else a for a in argv(spelled)]
            cases.append(Case(f"{name}/input_{label}", argv_, (USAGE,), [src], cwd=d))
    # An existing regular file: convert needs --force; the others replace it (their own earlier output).
    existing = inp.put("existing.aedat4", inp.good.read_bytes())
    cases.append(Case("convert_noforce/existing", ["convert", str(good), str(existing)], (USAGE,), [good, existing]))
    return cases


NUMERIC_OPTION = re.compile(r"^\s+(?:-\w,)?(--[a-z0-9-]+)\s+(FLOAT|INT|UINT|NUMBER)\b(\S*)")
# Units whose values cannot be negative (and a count, INT/UINT, cannot be either).
NON_NEGATIVE_UNITS = ("seconds", "Hz", "rad/s", "deg/s", "kg", "microseconds", "NONNEGATIVE")


def help_subcommands(horizon: str, path: list[str]) -> list[str]:
    """Subcommand names listed by `horizon PATH --help`."""
    out = subprocess.run([horizon, *path, "--help"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         timeout=30).stdout.decode()
    names, on = [], False
    for ln in out.splitlines():
        if re.match(r"^(Subcommands|SUBCOMMANDS):", ln):
            on = True
        elif on and re.match(r"^  ([a-z][a-z0-9-]*)\b", ln):
            names.append(ln.split()[0])
        elif on and ln.strip() and not ln.startswith(" "):
            on = False
    return names


def numeric_options(horizon: str, path: list[str]) -> list[tuple[str, str, str]]:
    """(option, type, unit text) of every numeric option in `horizon PATH --help`."""
    out = subprocess.run([horizon, *path, "--help"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         timeout=30).stdout.decode()
    found = []
    for ln in out.splitlines():
        m = NUMERIC_OPTION.match(ln)
        if m and m.group(1) != "--help":
            found.append((m.group(1), m.group(2), m.group(3)))
    return found


def options_cases(inp: Inputs, horizon: str) -> list[Case]:
    """Every numeric option of every subcommand set to nan, inf, 1e300, -1 and 0.

    nan, inf and 1e300 are refused (exit 1) by every option; -1 by every count and every
    option in a unit that cannot be negative; 0 must end cleanly, accepted or refused, where the
    command is short (experiments would run a whole simulation on an accepted 0: not run).
    The options are read from each command's --help, so a new one is covered the day it lands."""
    cases: list[Case] = []
    out = inp.work / "out"
    out.mkdir(exist_ok=True)
    csv = inp.put("thrust.csv", b"duty,thrust_n\n0.1,0.05\n0.5,1.2\n0.9,3.4\n")
    bases: dict[tuple[str, ...], list[str]] = {
        ("run",): ["run", "--no-rt", "-q", "--duration-s", "0.2"],
        ("record",): ["record", "-o", "{out}", "--no-rt", "-q", "--duration-s", "0.2"],
        ("replay",): ["replay", str(inp.good)],
        ("sim",): ["sim", "--quiet", "--duration-s", "0.3"],
        ("convert",): ["convert", str(inp.good), "{out}", "--force"],
    }
    short = set(bases)
    for name in help_subcommands(horizon, ["experiment"]):
        bases[("experiment", name)] = ["experiment", name] + (["--data", str(csv)] if name == "thrust-map" else [])
    n = 0
    for path, base in bases.items():
        for opt, typ, unit in numeric_options(horizon, list(path)):
            for value in ("nan", "inf", "1e300", "-1", "0"):
                if value == "-1" and not (typ in ("INT", "UINT") or any(u in unit for u in NON_NEGATIVE_UNITS)):
                    continue
                if value == "0" and path not in short:
                    continue
                if value == "0" and opt == "--duration-s" and path in (("run",), ("record",)):
                    continue  # 0 = until SIGINT: valid, and endless by design
                argv, skip = [], False
                for i, a in enumerate(base):  # drop the base's own value of this option
                    if skip:
                        skip = False
                        continue
                    if a == opt:
                        skip = True
                        continue
                    argv.append(a)
                n += 1
                target = str(out / f"opt{n}.{'hcap' if path == ('record',) else 'aedat4'}")
                argv = [target if a == "{out}" else a for a in argv] + [opt, value]
                codes = (OK, USAGE) if value == "0" else (USAGE,)
                # A refused value exits at once; an accepted one starts the work (killed after 5 s).
                cases.append(Case(f"options/{' '.join(path)}/{opt}={value}", argv, codes, [inp.good, csv],
                                  timeout=15 if value == "0" else 5))
    return cases


def formats_cases(inp: Inputs) -> list[Case]:
    """Every --format forced onto each real recording (skipped without the shared data)."""
    cases: list[Case] = []
    for p in inp.real_recordings():
        rel = p.relative_to(inp.data)
        for forced in FORMATS:
            cases.append(Case(f"real/{rel}/as_{forced}", ["info", "--format", forced, str(p)], (OK, INPUT), [p],
                              group="formats"))
    return cases


def coverage(horizon: str, inp: Inputs) -> int:
    """Every subcommand and experiment horizon lists has cases in the other groups."""
    cases = files_cases(inp) + paths_cases(inp) + options_cases(inp, horizon)
    seen = {tuple(c.argv[:2]) if c.argv[0] == "experiment" else (c.argv[0],) for c in cases}
    missing = [(s,) for s in help_subcommands(horizon, []) if s != "experiment" and (s,) not in seen]
    missing += [("experiment", e) for e in help_subcommands(horizon, ["experiment"]) if ("experiment", e) not in seen]
    listed = set(SUBCOMMANDS)
    unlisted = [s for s in help_subcommands(horizon, []) if s not in listed]
    for m in missing:
        print(f"FAIL coverage: `horizon {' '.join(m)}` has no bad-input case")
    for u in unlisted:
        print(f"FAIL coverage: `horizon {u}` is not in SUBCOMMANDS (add it and its cases)")
    print(f"coverage: {len(help_subcommands(horizon, []))} subcommands, "
          f"{len(help_subcommands(horizon, ['experiment']))} experiments, {len(cases)} cases, "
          f"{len(missing) + len(unlisted)} gaps")
    return 1 if missing or unlisted else 0


GROUPS = {"files": files_cases, "formats": formats_cases, "paths": paths_cases, "options": options_cases,
          "coverage": None}


def known_failure(name: str) -> str | None:
    for k, why in KNOWN_FAILURES.items():
        if fnmatch.fnmatchcase(name, k):
            return why
    return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--horizon", required=True)
    ap.add_argument("--make-inputs", required=True)
    ap.add_argument("--work", required=True, type=Path)
    ap.add_argument("--data", type=Path)
    ap.add_argument("--group", action="append", choices=sorted(GROUPS))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds per case")
    ap.add_argument("-k", help="only cases whose name contains this")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("-v", "--verbose", action="store_true")
    a = ap.parse_args()
    work = a.work.resolve()
    work.mkdir(parents=True, exist_ok=True)
    inp = Inputs(work, a.make_inputs, a.data)
    groups = a.group or sorted(GROUPS)
    if "coverage" in groups:
        return coverage(a.horizon, inp)
    cases: list[Case] = []
    for g in groups:
        for c in (GROUPS[g](inp, a.horizon) if g == "options" else GROUPS[g](inp)):
            c.group = g
            c.cwd = c.cwd or work
            cases.append(c)
    if a.k:
        cases = [c for c in cases if a.k in c.name]
    if a.list:
        for c in cases:
            print(f"{c.name}: horizon {' '.join(c.argv)} -> {c.expect}")
        return 0
    if "formats" in groups and not inp.data:
        print("formats: no shared data folder; the forced-format cases on real recordings are skipped")
    t0 = time.monotonic()
    results: list[Result] = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        for r in pool.map(lambda c: run_case(a.horizon, c, a.timeout), cases):
            results.append(r)
            if a.verbose:
                print(f"{'ok ' if r.ok else 'FAIL'} {r.seconds:6.2f}s rc={r.rc} {r.case.name}")
    failed, unexpected_pass, known = [], [], []
    for r in results:
        why = known_failure(r.case.name)
        if r.ok and why:
            unexpected_pass.append(r)
        elif not r.ok and why:
            known.append((r, why))
        elif not r.ok:
            failed.append(r)
    for r in failed:
        first = next((ln for ln in r.stderr.splitlines() if ln.strip()), "")
        print(f"FAIL {r.case.name}: {r.why}\n     horizon {' '.join(r.case.argv)}\n     stderr: {first[:300]}")
    for r, why in known:
        print(f"known failure {r.case.name}: {r.why} ({why})")
    for r in unexpected_pass:
        print(f"now passing (remove from KNOWN_FAILURES): {r.case.name}")
    slow = max(results, key=lambda r: r.seconds, default=None)
    print(f"{len(results)} cases in {time.monotonic() - t0:.1f} s: {len(results) - len(failed) - len(known)} passed, "
          f"{len(failed)} failed, {len(known)} known failures"
          + (f"; slowest {slow.seconds:.2f} s ({slow.case.name})" if slow else ""))
    return 1 if failed or unexpected_pass else 0  # a passing known failure must leave the list


if __name__ == "__main__":
    sys.exit(main())
