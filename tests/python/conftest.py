"""Fixtures of the horizon Python tests (docs/python.md): the module, the CLI, generated and shared data.

CTest runs each test file with PYTHONPATH set to the build tree's python/ folder,
HORIZON_EXE (the `horizon` executable of the same build) and HORIZON_SHARED_DATA_DIR
(third-party recordings; tests that need them skip when the folder is absent).
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import horizon


def horizon_exe() -> str:
    exe = os.environ.get("HORIZON_EXE")
    if not exe or not os.path.exists(exe):
        pytest.skip("HORIZON_EXE is not set (run the tests through CTest)")
    return exe


def run_cli(*args, check=True, **kw):
    """Runs `horizon ARGS`; returns the CompletedProcess (text)."""
    r = subprocess.run([horizon_exe(), *map(str, args)], capture_output=True, text=True, **kw)
    if check and r.returncode != 0:
        raise AssertionError("horizon %s failed (%d): %s" % (" ".join(map(str, args)), r.returncode, r.stderr))
    return r


@pytest.fixture(scope="session")
def cli():
    return run_cli


@pytest.fixture(scope="session")
def shared_data() -> pathlib.Path:
    d = pathlib.Path(os.environ.get("HORIZON_SHARED_DATA_DIR", "/nonexistent"))
    if not d.is_dir():
        pytest.skip("no shared recordings at %s" % d)
    return d


@pytest.fixture(scope="session")
def spin_capture(tmp_path_factory) -> pathlib.Path:
    """A horizon capture of the simulated camera on a 0.4 s spin at 720 °/s (DAVIS wire bytes + arrival times)."""
    p = tmp_path_factory.mktemp("data") / "spin.hcap"
    run_cli("sim", "--scenario", "spin", "--max-rate-dps", 720, "--duration-s", 0.4, "--quiet", "--events-out", p)
    return p


def synthetic_events(n=20000, width=240, height=180, seed=3, t0=1000):
    """Random events (time-ordered, with equal timestamps in runs) on a width × height sensor."""
    rng = np.random.default_rng(seed)
    ev = np.empty(n, horizon.EVENT_DTYPE)
    ev["t"] = t0 + np.cumsum(rng.integers(0, 40, n))
    ev["x"] = rng.integers(0, width, n)
    ev["y"] = rng.integers(0, height, n)
    ev["p"] = rng.integers(0, 2, n)
    return ev


def synthetic_imu(t_first, t_last, n=200, seed=4):
    rng = np.random.default_rng(seed)
    imu = np.zeros(n, horizon.IMU_DTYPE)
    imu["t"] = np.linspace(t_first, t_last, n).astype(np.int64)
    for f in ("ax", "ay", "az", "gx", "gy", "gz"):
        imu[f] = rng.normal(0, 1, n).astype(np.float32)
    imu["temperature"] = 30.5
    return imu


def read_text_events(path):
    """Events of a `horizon convert ... out.txt` file ("t x y p", t in seconds), as EVENT_DTYPE."""
    rows = [l.split() for l in pathlib.Path(path).read_text().splitlines() if l and not l.startswith("#")]
    ev = np.empty(len(rows), horizon.EVENT_DTYPE)
    if rows:
        a = np.array(rows)
        ev["t"] = [round(float(t) * 1e6) for t in a[:, 0]]
        ev["x"] = a[:, 1].astype(int)
        ev["y"] = a[:, 2].astype(int)
        ev["p"] = a[:, 3].astype(int)
    return ev
