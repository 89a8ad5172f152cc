"""horizon.simulate(): the arrays of `horizon sim` (--log rows, --json summary), events, errors."""

import csv
import json

import numpy as np
import pytest

import horizon
from conftest import run_cli

LOG_FORMATS = [("t_us", "%d", "t"), ("est_angle_deg", "%.5f", None), ("est_rate_dps", "%.4f", None),
               ("meas_valid", "%d", None), ("locked", "%d", None), ("votes", "%d", None), ("window_size", "%d", None),
               ("true_angle_deg", "%.5f", None), ("true_rate_dps", "%.4f", None), ("error_deg", "%.5f", None),
               ("ref_angle_deg", "%.5f", None), ("torque_nm", "%.6f", None), ("duty0", "%.5f", None),
               ("duty1", "%.5f", None), ("encoder_angle_deg", "%.5f", None)]


@pytest.mark.parametrize("args", [dict(scenario="spin", duration_s=0.3, max_rate_dps=900.0, mode="refined"),
                                  dict(scenario="step", duration_s=0.4, seed=7)])
def test_simulate_is_horizon_sim(tmp_path, args):
    res = horizon.simulate(**args)
    flags = []
    for k, v in args.items():
        flags += ["--" + k.replace("_", "-"), v]
    log, js = tmp_path / "sim.csv", tmp_path / "sim.json"
    run_cli("sim", *flags, "--quiet", "--log", log, "--json", js)
    with open(log) as f:
        rows = list(csv.DictReader(f))
    arr = res["log"]
    assert len(arr) == len(rows) > 200
    for col, fmt, field in LOG_FORMATS:
        values = arr[field or col]
        assert [r[col] for r in rows] == [fmt % v for v in values], col
    summary = json.loads(js.read_text())
    for k, v in summary.items():
        if k != "wall_s":
            assert res["summary"][k] == v, k
    assert np.array_equal(res["truth"]["angle_deg"], arr["true_angle_deg"])
    ev, pk = res["events"], res["packets"]
    assert ev.dtype == horizon.EVENT_DTYPE and len(ev) == pk["count"].sum() == arr["events"][-1]
    assert np.all(pk["first"][1:] == np.cumsum(pk["count"])[:-1])


def test_simulate_without_events():
    res = horizon.simulate("hold", duration_s=0.2, events=False)
    assert res["events"] is None and len(res["log"]) == 200


def test_simulate_errors(tmp_path):
    with pytest.raises(ValueError, match="--scenario"):
        horizon.simulate("loop-the-loop")
    with pytest.raises(ValueError, match="--mode: 'x' is not one of: paper, refined"):
        horizon.simulate(mode="x")
    with pytest.raises(ValueError, match="--duration-s: expected a finite number > 0"):
        horizon.simulate(duration_s=0.0)
    bad = tmp_path / "bad.toml"
    bad.write_text("[sim]\nnope = 1\n")
    with pytest.raises(ValueError, match="unknown key"):
        horizon.simulate(config=bad)
