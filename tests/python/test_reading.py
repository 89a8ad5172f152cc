"""horizon.open() / horizon.read(): batching, zero-copy views, metadata, errors, threads."""

import pathlib
import sys
import threading
import time

import numpy as np
import pytest

import horizon
from conftest import read_text_events, run_cli, synthetic_events


def test_read_matches_the_cpp_reader(spin_capture, tmp_path):
    ev = horizon.read(spin_capture)
    assert ev.dtype == horizon.EVENT_DTYPE and len(ev) > 10000
    txt = tmp_path / "spin.txt"
    run_cli("convert", spin_capture, txt)
    ref = read_text_events(txt)
    assert np.array_equal(ev, ref)


@pytest.mark.parametrize("kw", [dict(n_events=1000), dict(delta_t_us=10000), dict(delta_t_us=3000, n_events=500),
                                dict(n_events=0, delta_t_us=0), dict()])
def test_batches_concatenate_to_the_recording(spin_capture, kw):
    whole = horizon.read(spin_capture)
    with horizon.open(spin_capture, **kw) as r:
        batches = list(r)
    assert np.array_equal(np.concatenate(batches), whole)
    n = kw.get("n_events")
    dt = kw.get("delta_t_us", 0 if "n_events" in kw else 10000)
    if n:
        assert all(len(b) <= n for b in batches)
        if not dt:
            assert all(len(b) == n for b in batches[:-1])
    if dt:
        # Every batch lies inside one aligned window; windows follow each other (empty ones included).
        windows = [int(b["t"][0]) // dt for b in batches if len(b)]
        for b in batches:
            if len(b):
                assert b["t"][0] // dt == b["t"][-1] // dt
        assert windows == sorted(windows)
        if not n:
            assert len(batches) == windows[-1] - windows[0] + 1
    if n == 0 and dt == 0:
        assert all(len(b) for b in batches)  # the reader's own batches


def test_time_windows_yield_empty_batches_for_gaps(tmp_path):
    ev = synthetic_events(300)
    ev["t"][150:] += 55000  # a 55 ms gap
    p = tmp_path / "gap.aedat4"
    horizon.write(p, ev)
    r = horizon.open(p, delta_t_us=10000)
    batches, windows = [], []
    for b in r:
        batches.append(b)
        windows.append(r.window)
    assert np.array_equal(np.concatenate(batches), ev)
    assert sum(1 for b in batches if len(b) == 0) >= 4
    for (t0, t1), b in zip(windows, batches):
        assert t1 - t0 == 10000 and t0 % 10000 == 0
        assert np.all((b["t"] >= t0) & (b["t"] < t1))
    assert [w[0] for w in windows] == list(range(windows[0][0], windows[-1][0] + 1, 10000))


def test_batches_inside_a_chunk_are_views(spin_capture):
    r = horizon.open(spin_capture, n_events=100, batch_events=1 << 20)
    a, b = next(r), next(r)
    assert not a.flags.owndata and a.base is not None  # a view of the decoded chunk
    assert not b.flags.owndata and b.base is not None
    del r  # the arrays keep their memory
    assert len(a) == 100 and np.all(np.diff(a["t"]) >= 0)


def test_metadata(spin_capture):
    r = horizon.open(spin_capture)
    assert r.format == "capture" and r.width == 240 and r.height == 180
    assert "DAVIS240C" in r.camera
    for _ in r:
        pass
    assert r.complete and r.errors == [] and r.events_read == len(horizon.read(spin_capture))
    assert r.imu.dtype == horizon.IMU_DTYPE and r.triggers.dtype == horizon.TRIGGER_DTYPE
    assert horizon.detect_format(spin_capture) == "capture"


def test_imu_comes_back_as_its_own_arrays(tmp_path):
    from conftest import synthetic_imu
    ev = synthetic_events(5000)
    imu = synthetic_imu(ev["t"][0], ev["t"][-1])
    p = tmp_path / "imu.aedat4"
    horizon.write(p, ev, imu)
    e2, imu2, trig = horizon.read(p, imu=True)
    assert np.array_equal(e2, ev) and len(trig) == 0
    assert np.array_equal(imu2, imu)
    r = horizon.open(p, n_events=1000)
    for _ in r:
        pass
    assert np.array_equal(r.imu, imu)


def test_missing_file_is_file_not_found(tmp_path, cli):
    missing = tmp_path / "nope.aedat4"
    with pytest.raises(FileNotFoundError) as e:
        horizon.open(missing)
    cli_err = cli("info", missing, check=False).stderr
    assert str(e.value) in cli_err


def test_garbage_is_a_value_error_with_the_cli_message(tmp_path, cli):
    p = tmp_path / "junk.bin"
    p.write_bytes(b"\x01\x02not a recording\n" * 10)
    with pytest.raises(ValueError) as e:
        horizon.read(p)
    assert str(e.value) and str(e.value) in cli("info", p, check=False).stderr
    with pytest.raises(ValueError, match="--format xyz: expected one of"):
        horizon.open(p, format="xyz")
    with pytest.raises(ValueError, match="n_events"):
        horizon.open(p, n_events=-1)


def test_a_corrupt_record_raises_after_the_good_events(spin_capture, tmp_path, cli):
    data = spin_capture.read_bytes()
    cut = tmp_path / "cut.hcap"
    cut.write_bytes(data[: len(data) * 2 // 3] + b"\xff" * 64)
    got = []
    with pytest.raises(ValueError) as e:
        for b in horizon.open(cut, n_events=5000):
            got.append(b)
    assert sum(map(len, got)) > 0
    ref = cli("replay", cut, check=False).stderr
    assert str(e.value) in ref
    # keep_going reads on
    ev = horizon.read(cut, keep_going=True)
    assert len(ev) >= sum(map(len, got))


HDF5_CORPUS = pathlib.Path(__file__).resolve().parents[1] / "fuzz" / "corpus" / "hdf5"


@pytest.mark.parametrize("name,signal", [("finding-libhdf5-segv-in-h5gopen2", "SIGSEGV"),
                                         ("finding-libhdf5-chunk-division-by-zero", "SIGFPE")])
def test_an_hdf5_file_that_crashes_libhdf5_raises_and_the_interpreter_reads_on(tmp_path, cli, name, signal):
    # libhdf5 runs in a helper process: its crash on a damaged file is an error, not the end of Python.
    with pytest.raises(ValueError) as e:
        horizon.read(HDF5_CORPUS / name)
    assert f"libhdf5 crashed on it ({signal}" in str(e.value)
    assert str(e.value) in cli("info", HDF5_CORPUS / name, check=False).stderr
    ev = synthetic_events(5000)
    horizon.write(tmp_path / "good.h5", ev)
    assert np.array_equal(horizon.read(tmp_path / "good.h5"), ev)
    # A forked interpreter starts its own helpers and reads HDF5 files too.
    import multiprocessing
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(1) as pool:
        assert pool.apply(_count_events, (str(tmp_path / "good.h5"),)) == len(ev)
    assert np.array_equal(horizon.read(tmp_path / "good.h5"), ev)


def _count_events(path):
    return len(horizon.read(path))


def test_a_closed_reader_says_so(spin_capture):
    r = horizon.open(spin_capture)
    r.close()
    with pytest.raises(ValueError, match="closed"):
        next(r)


def test_two_threads_read_two_files_and_the_gil_is_released(spin_capture, tmp_path):
    # A bigger file: the spin capture's events repeated in time, so one read() call lasts long enough to watch.
    base = horizon.read(spin_capture)
    span = int(base["t"][-1] - base["t"][0]) + 1
    big = np.concatenate([base] * 12)
    big["t"] += np.repeat(np.arange(12, dtype=np.int64) * span, len(base))
    f1, f2 = tmp_path / "a.hcap", tmp_path / "b.aedat4"
    horizon.write(f1, big)
    horizon.write(f2, big)
    expected = {str(f1): big, str(f2): big}
    results, times = {}, {}

    def work(path):
        t0 = time.perf_counter()
        results[path] = horizon.read(path)
        times[path] = (t0, time.perf_counter())

    sys.setswitchinterval(1e-4)
    threads = [threading.Thread(target=work, args=(str(p),)) for p in (f1, f2)]
    ticks = []
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):
        ticks.append(time.perf_counter())  # pure Python: runs only while no thread holds the GIL
    for t in threads:
        t.join()
    for p, ev in expected.items():
        assert np.array_equal(results[p], ev)
    # The main thread kept running during the C++ read calls: they do not hold the GIL.
    inside = [x for x in ticks if any(a < x < b for a, b in times.values())]
    longest = max(b - a for a, b in times.values())
    assert longest > 0.005, "the reads were too short to show anything"
    assert len(inside) > 50, "main thread made %d steps during %.1f ms of reading" % (len(inside), longest * 1e3)


SHARED = [("davis240c/IMU_translBoxes.aedat", 162771, 4833), ("dvxplorer/sample.aedat4", 111954, 475),
          ("dvs128/DVS128-2017-03-21-short.aedat", 130114, 0), ("prophesee/evt2_sample.raw", 539481, 0),
          ("prophesee/evt3_sample.raw", 219596, 0), ("ecd-text/boxes_rotation", 30000, 0),
          ("ros2-bag", 334331, 0), ("davis346-wheel/dvSave-2024_11_26_11_34_19.aedat4crop_100x100.aedat4", 137177, 0)]


@pytest.mark.parametrize("rel,n_events,n_imu", SHARED)
def test_shared_recordings(shared_data, rel, n_events, n_imu):
    path = shared_data / rel
    if not path.exists():
        pytest.skip("%s absent" % path)
    ev, imu, _ = horizon.read(path, imu=True)
    assert len(ev) == n_events
    assert len(imu) == n_imu
    n = 0
    with horizon.open(path, delta_t_us=10000) as r:
        for b in r:
            n += len(b)
        assert r.width is None or (r.width > 0 and r.height > 0)
        assert r.streams is not None
    assert n == n_events
