"""horizon.load_trace(): the numbers of `horizon trace --json` from a real `horizon run --trace` file."""

import json

import numpy as np
import pytest

import horizon
from conftest import run_cli


@pytest.fixture(scope="module")
def trace_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("trace")
    cfg = d / "run.toml"
    cfg.write_text("[daemon]\nduration_s = 0.4\nstatus_period_s = 0.0\n[rt]\nenabled = false\n")
    trace = d / "trace.json"
    run_cli("run", "--config", cfg, "--trace", trace)
    return trace


def test_load_trace_equals_the_cli(trace_file):
    t = horizon.load_trace(trace_file)
    ref = json.loads(run_cli("trace", trace_file, "--json", "-").stdout)
    for key in ("packets", "commands", "mapping_valid"):
        assert t[key] == ref[key]
    assert t["drift_ppm"] == pytest.approx(ref["drift_ppm"], rel=1e-12, abs=1e-12)
    for part in ("stages", "end_to_end"):
        cols = t[part]
        assert list(cols["name"]) == [s["name"] for s in ref[part]]
        for col in ("count", "p50_us", "p90_us", "p99_us", "p999_us", "max_us", "mean_us"):
            assert np.allclose(cols[col], [s[col] for s in ref[part]], rtol=1e-12, atol=0), col
    assert t["packets"] > 100
    sp = t["spans"]
    assert len(sp["begin_ns"]) == len(sp["stage"]) > 0 and "usb_complete" in set(sp["stage"])


def test_load_trace_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        horizon.load_trace(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{ not json")
    with pytest.raises(ValueError) as e:
        horizon.load_trace(bad)
    assert str(bad) in str(e.value)
