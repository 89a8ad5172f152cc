"""tests/badinput/harness.py — how badinput.py runs one case and makes its inputs.

A Case is one `horizon` command line with the exit codes it may end with, the
inputs whose sha256 must not change and the paths whose kind (FIFO, device,
folder) must survive; run_case() runs it under a timeout and says what went
wrong. Inputs generates every bad input once per group run under WORK/in.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import random
import re
import shutil
import stat
import subprocess
import time
from pathlib import Path

OK, USAGE, INPUT, RUNTIME = 0, 1, 2, 3


@dataclasses.dataclass
class Case:
    name: str
    argv: list[str]
    expect: tuple[int, ...]
    inputs: list[Path] = dataclasses.field(default_factory=list)
    timeout: float = 0.0  # 0: the group default
    cwd: Path | None = None
    group: str = ""
    # Paths that must still be of the same kind afterwards (a FIFO still a FIFO, ...).
    keep_kind: list[Path] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Result:
    case: Case
    ok: bool
    why: str
    rc: int | None
    seconds: float
    stderr: str


CRASH_MARKERS = re.compile(
    r"terminate called|AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer|runtime error:|"
    r"Assertion .* failed|Segmentation fault|core dumped|what\(\):|std::bad_alloc|stack smashing"
)


def sha256(p: Path) -> str | None:
    try:
        st = p.lstat()
    except FileNotFoundError:
        return None
    if stat.S_ISLNK(st.st_mode):
        return "symlink:" + os.readlink(p)
    if stat.S_ISDIR(st.st_mode):
        return "dir:" + ",".join(sorted(f"{e.name}={sha256(e)}" for e in os.scandir(p)))
    if not stat.S_ISREG(st.st_mode):
        return f"kind:{stat.S_IFMT(st.st_mode)}:{st.st_rdev}"
    h = hashlib.sha256()
    with open(p, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def kind_of(p: Path) -> str:
    try:
        m = p.lstat().st_mode
    except FileNotFoundError:
        return "missing"
    for test, name in ((stat.S_ISFIFO, "fifo"), (stat.S_ISCHR, "chardev"), (stat.S_ISDIR, "dir"),
                       (stat.S_ISLNK, "symlink"), (stat.S_ISREG, "file")):
        if test(m):
            return name
    return "other"


def run_case(horizon: str, case: Case, default_timeout: float) -> Result:
    timeout = case.timeout or default_timeout
    before = {p: sha256(p) for p in case.inputs}
    kinds = {p: kind_of(p) for p in case.keep_kind}
    t0 = time.monotonic()
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1:abort_on_error=0")
    env["UBSAN_OPTIONS"] = "halt_on_error=1:print_stacktrace=1"
    try:
        p = subprocess.run([horizon] + case.argv, cwd=case.cwd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, timeout=timeout, env=env)
    except subprocess.TimeoutExpired as e:
        err = (e.stderr or b"").decode("utf-8", "replace")
        return Result(case, False, f"no exit within {timeout:.0f} s (killed)", None, time.monotonic() - t0, err)
    dt = time.monotonic() - t0
    err = p.stderr.decode("utf-8", "replace")
    rc = p.returncode
    problems = []
    if rc < 0:
        problems.append(f"killed by signal {-rc}")
    elif rc not in case.expect:
        problems.append(f"exit {rc}, expected {' or '.join(map(str, case.expect))}")
    if CRASH_MARKERS.search(err):
        problems.append("stderr looks like a crash: " + CRASH_MARKERS.search(err).group(0))
    if rc > 0:
        lines = [ln for ln in err.splitlines() if re.match(r"^horizon( [a-z0-9_-]+)*: error: \S", ln)]
        if not lines and rc != USAGE:
            problems.append("no 'horizon <command>: error: <what>' line on stderr")
        elif rc == USAGE and not lines and not err.strip():
            problems.append("usage error without a message")
        for ln in lines:
            if len(ln) > 600:
                problems.append(f"error line of {len(ln)} characters")
                break
    for path, h in before.items():
        if sha256(path) != h:
            problems.append(f"input changed: {path}")
    for path, k in kinds.items():
        if kind_of(path) != k:
            problems.append(f"{path} was a {k}, is now a {kind_of(path)}")
    return Result(case, not problems, "; ".join(problems), rc, dt, err)


# ---------------------------------------------------------------------------
# Inputs


class Inputs:
    """Generated inputs under WORK/in (made once per group run)."""

    def __init__(self, work: Path, make_inputs: str, shared: Path | None):
        self.work = work
        self.data = shared if shared and shared.is_dir() else None
        self.dir = work / "in"
        if self.dir.exists():
            shutil.rmtree(self.dir)
        self.dir.mkdir(parents=True)
        gen = self.dir / "gen"
        subprocess.run([make_inputs, str(gen)], check=True, stdout=subprocess.DEVNULL)
        # One generated file per (format, variant) that make_inputs wrote.
        fmt_of_dir = {"aedat2": "aedat2", "aedat31": "aedat3", "aedat4": "aedat4", "ecd": "text",
                      "rosbag1": "rosbag1", "rosbag2": "rosbag2", "evt2": "evt2", "evt3": "evt3",
                      "capture": "capture", "mcap": "mcap", "dat": "dat", "hdf5": "hdf5"}
        self.recordings: list[tuple[str, Path]] = []  # (format, file)
        for d, fmt in sorted(fmt_of_dir.items()):
            for f in sorted((gen / d).glob("*")):
                if f.is_file() and f.stat().st_size > 0:
                    self.recordings.append((fmt, f))
        # The first file of each format (the cuts are made of these).
        self.one_per_format: dict[str, Path] = {}
        for fmt, f in self.recordings:
            self.one_per_format.setdefault(fmt, f)
        rnd = random.Random(14)
        self.empty = self.put("empty.bin", b"")
        self.random = self.put("random.bin", bytes(rnd.getrandbits(8) for _ in range(64 * 1024)))
        self.random_small = self.put("random_small.bin", bytes(rnd.getrandbits(8) for _ in range(37)))
        self.text_garbage = self.put("garbage.txt", b"hello world\nthis is not a recording\n")
        self.nul = self.put("nul.bin", b"\0" * 4096)
        # (format, file, codes): a cut inside a header or a record is an input error; only a
        # text file cut at the end of a line is a shorter valid recording.
        self.cuts: list[tuple[str, Path, tuple[int, ...]]] = []
        self.cuts_for_all: set[Path] = set()  # the cuts every reading command gets, not only info
        for fmt, f in sorted(self.one_per_format.items()):
            data = f.read_bytes()
            for at in sorted({1, 8, 40, 100, len(data) // 3, len(data) // 2 + 1, len(data) - 1}):
                if 0 < at < len(data):
                    codes = (OK, INPUT) if fmt == "text" and data[at:at + 1] in (b"\n", b"\r") else (INPUT,)
                    cut = self.put(f"cut/{fmt}_{f.name}_{at}", data[:at])
                    self.cuts.append((fmt, cut, codes))
                    if at in (8, len(data) // 2 + 1, len(data) - 1):
                        self.cuts_for_all.add(cut)
        self.a_dir = self.dir / "a_dir"
        self.a_dir.mkdir()
        (self.a_dir / "note.txt").write_text("not a recording\n")
        self.empty_dir = self.dir / "empty_dir"
        self.empty_dir.mkdir()
        self.missing = self.dir / "no_such_folder" / "x.aedat4"
        self.fifo = self.dir / "a_fifo"
        os.mkfifo(self.fifo)
        # /dev/full: as root a copy of the node in the scratch folder, so a failing
        # case could at worst replace that copy, never the system's node.
        self.full = Path("/dev/full")
        if os.geteuid() == 0:
            try:
                os.mknod(self.dir / "full", 0o666 | stat.S_IFCHR, os.makedev(1, 7))
                self.full = self.dir / "full"
            except OSError:
                pass
        # A good recording and the same file under other spellings.
        self.good = self.dir / "good.aedat4"
        shutil.copyfile(self.one_per_format["aedat4"], self.good)
        self.good_dot = Path("./in/good.aedat4")  # relative to work (cases run there)
        self.good_link = self.dir / "link.aedat4"
        os.symlink(self.good.name, self.good_link)
        self.good_hard = self.dir / "hard.aedat4"
        os.link(self.good, self.good_hard)

    def put(self, rel: str, data: bytes) -> Path:
        p = self.dir / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
        return p

    def real_recordings(self) -> list[Path]:
        if not self.data:
            return []
        skip = {".md", ".yaml", ".mat"}
        out = []
        for p in sorted(self.data.rglob("*")):
            if p.is_file() and p.suffix not in skip and p.name != "calib.txt":
                out.append(p)
        return out
