"""horizon.write(): every output format, read back by horizon.read() and by the C++ reader of `horizon convert`."""

import numpy as np
import pytest

import horizon
from conftest import read_text_events, run_cli, synthetic_events, synthetic_imu

FORMATS = [("aedat", None), ("aedat4", None), ("txt", None), ("hcap", None), ("db3", None), ("mcap", None),
           ("h5", None), ("out", "aedat4")]


@pytest.mark.parametrize("ext,fmt", FORMATS)
def test_written_files_read_back(tmp_path, ext, fmt):
    ev = synthetic_events(30000)
    imu = synthetic_imu(ev["t"][0], ev["t"][-1])
    p = tmp_path / ("rec." + ext)
    info = horizon.write(p, ev, imu, format=fmt, camera="DAVIS240C")
    assert info["events"] == len(ev)
    back, imu_back, _ = horizon.read(p, imu=True)
    assert np.array_equal(back, ev), ext
    # What the format cannot hold is reported, the rest comes back.
    if "imu_samples" in info["dropped"]:
        assert info["dropped"]["imu_samples"] == len(imu) and info["notes"]["imu_samples"]
        assert len(imu_back) == 0
    else:
        assert len(imu_back) == len(imu)
        assert np.array_equal(imu_back["t"], imu["t"])
        # AEDAT 2.0 keeps the DAVIS IMU's 16-bit words (steps of 1/131 °/s, 1/8192 g): quantised.
        assert np.allclose(imu_back["gz"], imu["gz"], atol=0.01)
        assert np.allclose(imu_back["ax"], imu["ax"], atol=0.001)
    # The C++ reader of `horizon convert` sees the same events.
    txt = tmp_path / "check.txt"
    run_cli("convert", p, txt)
    assert np.array_equal(read_text_events(txt), ev)


def test_write_takes_plain_structured_arrays(tmp_path):
    ev = synthetic_events(1000)
    plain = np.zeros(len(ev), dtype=[("t", "<f8"), ("x", "<i4"), ("y", "<i4"), ("p", "?")])
    for f in "txyp":
        plain[f] = ev[f]
    p = tmp_path / "plain.aedat4"
    horizon.write(p, plain)
    assert np.array_equal(horizon.read(p), ev)
    horizon.write(tmp_path / "fields.aedat4", dict(t=ev["t"], x=ev["x"], y=ev["y"], p=ev["p"]))
    assert np.array_equal(horizon.read(tmp_path / "fields.aedat4"), ev)


def test_write_never_replaces_a_file_unless_asked(tmp_path):
    ev = synthetic_events(100)
    p = tmp_path / "a.aedat4"
    horizon.write(p, ev)
    with pytest.raises(ValueError, match="exists; use --force"):
        horizon.write(p, ev[:10])
    assert np.array_equal(horizon.read(p), ev)
    horizon.write(p, ev[:10], overwrite=True)
    assert np.array_equal(horizon.read(p), ev[:10])
    assert not [f for f in tmp_path.iterdir() if "horizon-tmp" in f.name]


def test_bad_arguments(tmp_path):
    ev = synthetic_events(100)
    with pytest.raises(ValueError, match="cannot tell the output format"):
        horizon.write(tmp_path / "x.unknown", ev)
    with pytest.raises(ValueError, match="the extension names"):
        horizon.write(tmp_path / "x.aedat4", ev, format="hdf5")
    with pytest.raises(ValueError, match="expected aedat2, aedat4"):
        horizon.write(tmp_path / "x.bin", ev, format="nope")
    with pytest.raises(ValueError, match="ROS 1"):
        horizon.write(tmp_path / "x.bag", ev)
    bad = ev.copy()
    bad["x"][5] = 500
    with pytest.raises(ValueError, match="must lie on the 240 x 180 sensor"):
        horizon.write(tmp_path / "x.aedat4", bad)
    unsorted = ev[::-1].copy()
    with pytest.raises(ValueError, match="must not decrease"):
        horizon.write(tmp_path / "y.aedat4", unsorted)
    with pytest.raises(ValueError, match="p must be 0 or 1"):
        horizon.as_events(dict(t=[1], x=[1], y=[1], p=[3]))
    with pytest.raises(ValueError, match="does not exist"):
        horizon.write(tmp_path / "no" / "dir" / "x.aedat4", ev)
    with pytest.raises(TypeError):
        horizon._horizon._write(str(tmp_path / "z.aedat4"), np.zeros(3, dtype=np.int64))
    assert not list(tmp_path.glob("*.aedat4"))
