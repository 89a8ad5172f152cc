"""horizon.Estimator: config keys, feed/tick, run bit-identical to `horizon replay --log`, the Hough accumulator."""

import csv

import numpy as np
import pytest

import horizon
from conftest import run_cli


def replay_log(path, tmp_path, mode):
    log = tmp_path / ("replay_%s.csv" % mode)
    run_cli("replay", path, "--mode", mode, "--log", log)
    with open(log) as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("mode", ["paper", "refined"])
def test_run_is_bit_identical_to_replay_log(spin_capture, tmp_path, mode):
    rows = replay_log(spin_capture, tmp_path, mode)
    # The reader's own batches, as `horizon replay` feeds them (packets split where its batches end).
    ticks = horizon.Estimator(mode=mode).run(horizon.open(spin_capture, n_events=0, delta_t_us=0))
    assert len(ticks) == len(rows) > 300
    for r, row in zip(ticks, rows):
        assert int(row["t_us"]) == r["t"]
        assert row["est_angle_deg"] == "%.6f" % r["angle_deg"]
        assert row["est_rate_dps"] == "%.6f" % r["rate_dps"]
        assert int(row["meas_valid"]) == r["valid"]
        assert int(row["votes"]) == r["votes"]
    # The same log from a streaming reader (tick phase carried across batches; the batch
    # boundaries make extra packets, which the replay columns do not depend on).
    streamed = horizon.Estimator(mode=mode).run(horizon.open(spin_capture, n_events=777))
    # Any iterable of arrays takes the Python loop; a Reader is streamed in C++: the same ticks.
    batches = [b.copy() for b in horizon.open(spin_capture, n_events=777)]
    looped = horizon.Estimator(mode=mode).run(iter(batches))
    for col in ("t", "angle_deg", "rate_dps", "valid", "votes", "locked"):
        assert np.array_equal(streamed[col], ticks[col]), col
        assert np.array_equal(looped[col], ticks[col]), col


def test_run_on_a_cut_file_raises_with_the_readers_message(spin_capture, tmp_path):
    cut = tmp_path / "cut.hcap"
    data = spin_capture.read_bytes() if hasattr(spin_capture, "read_bytes") else open(spin_capture, "rb").read()
    cut.write_bytes(data[: len(data) // 2])
    with horizon.open(cut, n_events=0, delta_t_us=0) as r:
        with pytest.raises(ValueError, match="cut|truncat|end of file|short"):
            horizon.Estimator(mode="refined").run(r)
    with pytest.raises(TypeError, match="horizon.Reader"):
        horizon._horizon._Estimator("refined", 240, 180, {}).run_reader([], 1000.0)


def test_feed_and_tick_give_the_run(spin_capture):
    ev = horizon.read(spin_capture)
    ref = horizon.Estimator(mode="refined").run(ev)
    est = horizon.Estimator(mode="refined")
    i = 0
    for row in ref[:200]:
        j = np.searchsorted(ev["t"], row["t"], side="right")
        est.feed(ev[i:j])
        i = j
        e = est.tick(int(row["t"]))
        assert e.t_us == row["t"] and e.angle_deg == row["angle_deg"] and e.rate_dps == row["rate_dps"]
        assert e.valid == row["valid"] and e.locked == row["locked"] and e.votes == row["votes"]
        assert e.covariance[0, 0] == row["var_angle"] and e.covariance[1, 1] == row["var_rate"]
    assert e.locked
    c = e.covariance
    assert c.shape == (2, 2) and c[0, 1] == c[1, 0] and np.all(np.linalg.eigvalsh(c) > 0)
    assert "angle_deg=" in repr(e)


def test_the_spin_is_tracked(spin_capture):
    ticks = horizon.Estimator(mode="refined").run(horizon.read(spin_capture))
    locked = ticks[ticks["locked"]]
    rate = np.median(np.abs(locked["rate_dps"][len(locked) // 2:]))
    assert 600 < rate < 840, rate  # 720 °/s simulated


def test_hough_accumulator(spin_capture):
    ev = horizon.read(spin_capture)
    est = horizon.Estimator(mode="paper", theta_bin_deg=5.0, rho_bin_px=5.0)
    est.feed(ev[:5000])
    e = est.tick(int(ev["t"][4999]))
    counts, theta, rho = est.hough()
    assert counts.shape == (36, len(rho)) and counts.dtype == np.uint16
    assert np.allclose(np.diff(theta), 5.0) and np.allclose(np.diff(rho), 5.0)
    assert counts.sum() == e.window_size * 36  # every window event votes once per θ column
    assert counts.max() == e.votes


def test_config_keys_and_their_errors():
    est = horizon.Estimator(mode="paper", window_events=120, min_votes=50, gate_deg=10.0, polarity_disambiguation=False)
    c = est.config
    assert c["mode"] == "paper" and c["window_events"] == 120 and c["min_votes"] == 50 and c["gate_deg"] == 10.0
    assert c["polarity_disambiguation"] is False and (c["width"], c["height"]) == (240, 180)
    with pytest.raises(ValueError, match=r"key 'estimator.window_events': expected a whole number in \[1, 100000\], got 0"):
        horizon.Estimator(window_events=0)
    with pytest.raises(ValueError, match="key 'estimator.bogus': unknown key"):
        horizon.Estimator(bogus=1)
    with pytest.raises(ValueError, match="key 'estimator.mode': 'fast' is not one of: paper, refined"):
        horizon.Estimator(mode="fast")
    with pytest.raises(ValueError, match="key 'estimator.window_events': expected an integer"):
        horizon.Estimator(window_events=1.5)
    with pytest.raises(ValueError, match=r"key 'estimator.q_angle': expected a finite number in \[0, 1e\+09\], got nan"):
        horizon.Estimator(q_angle=float("nan"))
    with pytest.raises(TypeError):
        horizon.Estimator(q_angle=[1])
    with pytest.raises(ValueError, match="--rate-hz"):
        horizon.Estimator().run(np.zeros(0, horizon.EVENT_DTYPE), tick_hz=0)
    with pytest.raises(ValueError):
        horizon.Estimator(width=0)


def test_events_outside_the_sensor_are_counted(spin_capture):
    ev = horizon.read(spin_capture)[:1000].copy()
    ev["x"][:10] = 400
    est = horizon.Estimator(width=240, height=180)
    est.feed(ev)
    assert est.dropped_out_of_sensor == 10


def test_shared_recording_runs(shared_data, tmp_path):
    p = shared_data / "davis240c" / "IMU_translBoxes.aedat"
    if not p.exists():
        pytest.skip("absent")
    rows = replay_log(p, tmp_path, "refined")
    ticks = horizon.Estimator(mode="refined").run(horizon.open(p, n_events=0, delta_t_us=0))
    assert len(ticks) == len(rows)
    assert all(row["est_angle_deg"] == "%.6f" % t["angle_deg"] for row, t in zip(rows, ticks))
