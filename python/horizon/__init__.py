"""horizon for Python: event-camera recordings, the horizon estimator, the simulator and traces as NumPy.

    import horizon
    for events in horizon.open("recording.aedat4", delta_t_us=10000):
        ...                                    # a structured array: t [µs], x, y, p

Reading:     open(), read(), detect_format()
Writing:     write()
Estimating:  Estimator (feed / tick / run / hough)
Simulating:  simulate()
Traces:      load_trace()
Fits:        fit_bode(), fit_pd_loop(), fit_phase_delay(), fit_delay_from_rmse(),
             inertia_from_pd(), inertia_from_third_order(), unwrap_phase_deg()

Arrays of events have the dtype EVENT_DTYPE (t int64 µs, x and y uint16, p uint8
0/1; 16 bytes, the C++ layout, so no conversion happens on the way in or out);
as_events() converts other arrays. Bad input raises ValueError (malformed files,
bad arguments) or OSError (files that cannot be found, read or written), with
the message the `horizon` command prints. Long calls release the GIL.
See docs/python.md.
"""

from __future__ import annotations

import os as _os
from typing import Any, Iterable, Iterator, Optional, Union

import numpy as _np

from . import _horizon
from ._horizon import EVENT_DTYPE, IMU_DTYPE, TICK_DTYPE, TRIGGER_DTYPE, Estimate, Reader

__all__ = [
    "EVENT_DTYPE", "IMU_DTYPE", "TRIGGER_DTYPE", "TICK_DTYPE", "Reader", "Estimate", "Estimator",
    "open", "read", "write", "detect_format", "as_events", "simulate", "load_trace", "fit_bode",
    "fit_pd_loop", "fit_phase_delay", "fit_delay_from_rmse", "inertia_from_pd", "inertia_from_third_order",
    "unwrap_phase_deg",
]

PathLike = Union[str, "_os.PathLike[str]"]

_builtin_open = open


def _path(path: PathLike) -> str:
    return _os.fsdecode(_os.fspath(path))


def open(path: PathLike, format: Optional[str] = None, *, n_events: Optional[int] = None,
         delta_t_us: Optional[int] = None, keep_going: bool = False, batch_events: int = 65536) -> Reader:
    """Opens a recording and returns a Reader: an iterator of event batches.

    Every format horizon reads works (detected from the content, never the
    name): AEDAT 2.0 / 3.1 / 4.0, Event Camera Dataset text, ROS 1 bags, ROS 2
    bags (sqlite3 or MCAP), Prophesee RAW EVT 2.0 / 3.0 and DAT, HDF5, horizon
    captures.

    Arguments:
      path: the file (or, for ROS 2 bags and ECD sequences, the folder).
      format: overrides detection: "aedat2", "aedat3", "aedat4", "text",
        "rosbag1", "rosbag2", "mcap", "evt2", "evt3", "dat", "hdf5", "capture".
      n_events: batches of this many events (the last may be shorter).
      delta_t_us: batches of this time window [µs]; windows are aligned to
        multiples of delta_t_us, and a window without events is an empty batch,
        so batch k of a recording covers one known interval (Reader.window).
        With both, a batch ends at whichever comes first (a window may then come
        in several batches). With neither, delta_t_us=10000 (as Metavision's
        EventsIterator). n_events=0 and delta_t_us=0 together give the reader's
        own batches (the fastest way through a file).
      keep_going: resume after a corrupt record (skipping it) instead of
        stopping there with a ValueError.
      batch_events: events per decoded chunk (a soft bound; see below).

    Each batch is a 1-D NumPy array of EVENT_DTYPE (t int64 µs, x, y uint16,
    p uint8). Zero-copy: the reader decodes a chunk of about batch_events events
    into memory that the arrays then share, so a batch that lies inside one chunk
    is a view of it and costs nothing; a batch that spans two chunks is copied
    once into its own array. The arrays own (share) their memory: they stay valid
    after the iteration moves on or the reader is closed, and keeping a small
    view alive keeps its whole chunk (about batch_events × 16 bytes) alive.

    Metadata: .format .file .width .height (None if the file does not say)
    .camera .serial .calibration .attributes .streams (topics / streams with
    counts, complete after the iteration) .imu and .triggers (the IMU samples
    and triggers read so far, as IMU_DTYPE / TRIGGER_DTYPE arrays) .ground_truth
    (ECD poses: t, x, y, z, qx, qy, qz, qw) .errors .warnings .skipped
    .violations .complete .events_read .window (the [start, end) µs of the last
    time-window batch).

    Errors: FileNotFoundError / PermissionError if the file cannot be opened,
    ValueError if it is not a recording horizon reads or has a bad header; a
    corrupt record raises ValueError when the iteration reaches it, after every
    event before it has been returned. The GIL is released while decoding; one
    Reader may be shared by threads (calls are serialised). Use it as a context
    manager or call close() to free the file early.
    """
    return Reader(_path(path), format, n_events, delta_t_us, keep_going, batch_events)


def read(path: PathLike, format: Optional[str] = None, *, keep_going: bool = False, imu: bool = False):
    """Reads a whole recording into one EVENT_DTYPE array.

    Arguments: path and format as for open(); keep_going: skip corrupt records
    instead of raising ValueError; imu: return (events, imu, triggers) instead of
    the events alone (IMU_DTYPE and TRIGGER_DTYPE arrays).
    The first decoded chunk's memory becomes the result's (no copy for a
    recording that fits one chunk). Errors as open(); the GIL is released.
    """
    r = Reader(_path(path), format, None, 0, keep_going, 1 << 20)
    try:
        events, imu_samples, triggers = r.read_all()
    finally:
        r.close()
    return (events, imu_samples, triggers) if imu else events


def as_events(a: Any, *, t: Any = None, x: Any = None, y: Any = None, p: Any = None) -> _np.ndarray:
    """Returns `a` as a contiguous EVENT_DTYPE array (itself if it already is one).

    `a` may be any structured array with fields t, x, y, p (any integer types;
    p may be bool), a dict of four arrays, or None with t, x, y, p given as
    arrays. Raises ValueError if a value does not fit (x, y outside 0 … 32767,
    p not 0/1).
    """
    if a is not None and isinstance(a, _np.ndarray) and a.dtype == EVENT_DTYPE and a.ndim == 1 \
            and a.flags.c_contiguous:
        return a
    if a is not None:
        if isinstance(a, dict):
            t, x, y, p = a["t"], a["x"], a["y"], a["p"]
        else:
            a = _np.asarray(a)
            if a.dtype.names is None or not {"t", "x", "y", "p"} <= set(a.dtype.names):
                raise ValueError("events: expected a structured array with fields t, x, y, p (got dtype %s)" % a.dtype)
            t, x, y, p = a["t"], a["x"], a["y"], a["p"]
    if t is None or x is None or y is None or p is None:
        raise ValueError("events: give an array with fields t, x, y, p or all of t=, x=, y=, p=")
    t, x, y, p = (_np.asarray(v).reshape(-1) for v in (t, x, y, p))
    if not (len(t) == len(x) == len(y) == len(p)):
        raise ValueError("events: t, x, y, p have different lengths (%d, %d, %d, %d)" % (len(t), len(x), len(y), len(p)))
    for name, v in (("x", x), ("y", y)):
        if v.size and (v.min() < 0 or v.max() > 32767):
            raise ValueError("events: %s must lie in 0 … 32767, got %s … %s" % (name, v.min(), v.max()))
    if p.dtype != _np.bool_ and p.size and (p.min() < 0 or p.max() > 1):
        raise ValueError("events: p must be 0 or 1 (or bool), got %s … %s" % (p.min(), p.max()))
    out = _np.empty(len(t), dtype=EVENT_DTYPE)
    out["t"] = t
    out["x"] = x
    out["y"] = y
    out["p"] = p
    return out


def _as_records(a: Any, dtype: _np.dtype, what: str) -> Optional[_np.ndarray]:
    if a is None:
        return None
    a = _np.asarray(a)
    if a.dtype == dtype and a.ndim == 1 and a.flags.c_contiguous:
        return a
    if a.dtype.names is None:
        raise ValueError("%s: expected a structured array with fields %s" % (what, ", ".join(dtype.names)))
    out = _np.zeros(a.shape[0] if a.ndim else 1, dtype=dtype)
    if "temperature" in dtype.names:
        out["temperature"] = _np.nan
    for name in dtype.names:
        if name in a.dtype.names:
            out[name] = a[name]
        elif name not in ("temperature", "channel", "edge"):
            raise ValueError("%s: missing field %s" % (what, name))
    if "edge" in dtype.names and "edge" not in a.dtype.names:
        out["edge"] = 1
    return out


def write(path: PathLike, events: Any, imu: Any = None, format: Optional[str] = None, *, triggers: Any = None,
          width: int = 240, height: int = 180, camera: str = "", serial: str = "", codec: str = "",
          layout: str = "", topic: Optional[str] = None, overwrite: bool = False) -> dict:
    """Writes events (and IMU samples, triggers) to a recording in any format horizon writes.

    Arguments:
      path: the output file. Its extension names the format (.aedat .aedat4 .txt
        .hcap .db3 .mcap .h5 .hdf5) unless `format` does.
      events: EVENT_DTYPE array (or anything as_events() takes), time-ordered.
      imu: optional IMU_DTYPE samples (t, ax, ay, az [g], gx, gy, gz [°/s],
        temperature [°C]), time-ordered.
      format: "aedat2", "aedat4", "text", "capture", "db3", "mcap" or "hdf5"
        (the names of `horizon convert --to`); must agree with the extension.
      triggers: optional TRIGGER_DTYPE array (t, channel, edge).
      width, height: the sensor (events must lie on it).
      camera, serial: recorded where the format has a place for them.
      codec: AEDAT 4.0 / capture compression ("lz4", "zstd", "none"); MCAP chunks.
      layout: AEDAT 2.0 "davis" / "dvs128"; ROS 2 EventPacket "libcaer" / "evt3".
      topic: ROS 2 event topic (default /event_camera/events).
      overwrite: replace an existing file (otherwise that is an OSError).

    The file is written to a temporary beside `path` and renamed over it when
    complete: a failure never leaves a partial file or loses the old one.
    Returns {"format", "events", "imu", "triggers", "dropped": {kind: count},
    "notes": {kind: why}}: what the format could not hold (e.g. IMU samples in
    a text file) is counted there, never silently lost.
    Errors: ValueError for bad arguments or data, OSError for the file system.
    """
    ev = as_events(events)
    return _horizon._write(_path(path), ev, _as_records(imu, IMU_DTYPE, "imu"),
                           _as_records(triggers, TRIGGER_DTYPE, "triggers"), format, width, height, camera, serial,
                           codec, layout, topic, overwrite)


def detect_format(path: PathLike) -> str:
    """The format horizon detects from the file's content ("unknown" if none)."""
    return _horizon.detect_format(_path(path))


def _core_property(name: str, doc: str) -> property:
    """A read-only property that returns the C++ object's attribute `name`."""
    return property(lambda self: getattr(self._e, name), doc=doc)


class Estimator:
    """The horizon estimator (sliding-window Hough → line fit → Kalman) on NumPy events.

    Estimator(mode="refined", width=240, height=180, **config)

    Arguments:
      mode: "refined" (sub-bin line fit, gating, 360° polarity, line memory) or
        "paper" (the ICRA 2020 estimator exactly).
      width, height: the sensor (events outside it are dropped and counted).
      **config: the keys of the `[estimator]` section of a horizon config file,
        with its ranges: window_events, window_us, rho_bin_px, theta_bin_deg,
        min_votes, q_angle, q_rate, r_meas, gate_deg, latency_compensation_us,
        polarity_disambiguation. An unknown key or a value out of range raises
        ValueError with the config loader's message.

    feed(events) adds events; tick(t_us) runs the peak search and the Kalman
    step and returns an Estimate (angle_deg, rate_dps, valid, locked, votes,
    covariance, diagnostics). run(events, tick_hz=1000) does both over a whole
    recording the way `horizon replay` does and returns one TICK_DTYPE row per
    tick. hough() returns the accumulator. Roll sign: docs/conventions.md.
    """

    def __init__(self, mode: str = "refined", width: int = 240, height: int = 180, **config: Any) -> None:
        self._e = _horizon._Estimator(mode, width, height, config)

    def feed(self, events: Any) -> None:
        """Adds events (EVENT_DTYPE, time-ordered; older than the newest seen: dropped and counted)."""
        self._e.feed(as_events(events))

    def tick(self, t_us: int, input_accel_rad_s2: float = 0.0) -> Estimate:
        """Runs one tick at t_us [µs, camera clock]: window eviction, peak search, Kalman step.

        input_accel_rad_s2 is the Kalman model input (commanded angular
        acceleration; 0 when unknown). Returns an Estimate: t_us, angle_deg,
        rate_dps (also angle_rad, rate_rad_s), valid (a line was measured this
        tick), locked (the filter is initialised), votes, window_size,
        meas_angle_deg, covariance (2×2 Kalman P of angle [rad] and rate
        [rad/s]) and the refined mode's diagnostics.
        """
        return self._e.tick(int(t_us), float(input_accel_rad_s2))

    def run(self, events: Any, tick_hz: float = 1000.0) -> _np.ndarray:
        """Runs the estimator over a whole recording with ticks at tick_hz in recording time.

        `events` is an EVENT_DTYPE array or an iterable of them (e.g. a Reader
        from horizon.open(); the tick phase carries across batches). Ticks fall
        on the whole tick periods at or after the first event; events up to and
        including a tick's time are fed before it; one more tick follows the last
        event. This is `horizon replay`'s loop: on a fresh Estimator, given the
        reader's own batches (horizon.open(path, n_events=0, delta_t_us=0)), which
        is how replay feeds them, the angle_deg, rate_dps, valid and votes columns
        equal `horizon replay --log` bit for bit. (A batch boundary inside a tick
        period makes an extra packet; the paper estimator does not depend on
        packet boundaries, the refined one can, slightly.) A Reader is streamed
        in C++, batch by batch, without a Python call per batch. Returns a TICK_DTYPE array (t, angle_deg, rate_dps, valid,
        locked, votes, window_size, meas_angle_deg, diagnostics, var_angle,
        cov_angle_rate, var_rate, ambiguous, line_switch, line_switches). The GIL is released.
        """
        if isinstance(events, Reader):  # streamed in C++: no Python call per batch
            return self._e.run_reader(events, float(tick_hz))
        if isinstance(events, _np.ndarray) or isinstance(events, dict):
            return self._e.run(as_events(events), float(tick_hz), True)
        parts = [self._e.run(as_events(b), float(tick_hz), False) for b in events]
        parts.append(self._e.run(_np.empty(0, EVENT_DTYPE), float(tick_hz), True))
        return _np.concatenate(parts) if len(parts) > 1 else parts[0]

    def hough(self):
        """The Hough accumulator now: (counts, theta_deg, rho_px).

        counts is a 2-D uint16 array [θ column, ρ bin] of votes of the events in
        the window (pending work included); theta_deg and rho_px are the bins'
        line-normal angles [deg] and distances from the optical centre [px]
        (ρ = u·cos θ + v·sin θ). For plotting: imshow(counts.T, extent=...).
        """
        return self._e.hough()

    def reset(self) -> None:
        """Forgets all state (window, accumulator, filter, tick phase)."""
        self._e.reset()

    config = _core_property("config", "The effective configuration (every [estimator] key, width and height).")
    dropped_out_of_sensor = _core_property("dropped_out_of_sensor",
                                           "Events dropped because they lie outside width × height.")
    dropped_out_of_order = _core_property("dropped_out_of_order",
                                          "Events dropped because they are older than the newest event seen.")
    side_flips = _core_property("side_flips", "180° side flips made by the polarity disambiguation (refined).")
    line_switches = _core_property(
        "line_switches", "Re-acquisitions onto a line inconsistent with the prediction (refined, hold_line).")


def simulate(scenario: str = "step", *, mode: Optional[str] = None, loop: Optional[str] = None,
             feedback: Optional[str] = None, fc: Optional[str] = None, transport: Optional[str] = None,
             max_rate_dps: Optional[float] = None, amplitude_deg: Optional[float] = None,
             freq_hz: Optional[float] = None, duration_s: Optional[float] = None, seed: Optional[int] = None,
             extra_delay_us: Optional[float] = None, speed_bin_dps: Optional[float] = None,
             config: Optional[PathLike] = None, events: bool = True) -> dict:
    """Runs the simulator as `horizon sim` does and returns its outputs as arrays.

    Arguments (those of `horizon sim`; None keeps the scenario's default):
      scenario: "hold", "step", "spin", "ramp" or "sine".
      mode: estimator "paper" (default) or "refined".
      loop: "estimate" (the body follows the profile) or "closed" (the PD tracks
        the disk); hold/step/sine default to closed, spin/ramp to estimate.
      feedback: closed loop "vision" (default) or "encoder".
      fc: flight controller "delayed" (default) or "firmware".
      transport: USB/driver preset "low_latency" (default) or "paper_era".
      max_rate_dps: spin rate / ramp final rate [°/s] (spin 360, ramp 1600).
      amplitude_deg: step height / sine amplitude [°] (step 90, sine 30).
      freq_hz: sine frequency [Hz] (1).
      duration_s: simulated time [s] (hold 2, step 2.5, spin 3, ramp/sine 5).
      seed: random seed (1).
      extra_delay_us: injected extra camera→host delay [µs].
      speed_bin_dps: width of the RMSE-by-speed bins [°/s] (100).
      config: a `horizon sim --config` TOML file, applied before the options.
      events: also return the events the estimator received (memory: 16 bytes
        per event).

    Returns a dict: "log" (one row per tick: the columns of `horizon sim --log`
    plus feedback_angle_deg and events), "truth" (t, angle_deg, rate_dps),
    "events" (EVENT_DTYPE, as delivered to the estimator) and "packets"
    (arrival_ns, first, count: events[first:first+count] arrived together), and
    "summary" (the `horizon sim --json` summary). ValueError on a bad option or
    config file (the CLI's messages); the GIL is released while it runs.
    """
    return _horizon._simulate(scenario, mode, loop, feedback, fc, transport, max_rate_dps, amplitude_deg, freq_hz,
                              duration_s, seed, extra_delay_us, speed_bin_dps,
                              None if config is None else _path(config), events)


def load_trace(path: PathLike) -> dict:
    """Reads a `horizon run --trace` file and returns its latency budget as arrays.

    Returns {"stages": {...}, "end_to_end": {...}, "packets", "commands",
    "mapping_valid", "drift_ppm", "meta": {backend, trigger, camera,
    overwritten}, "spans": {...}}. "stages" and "end_to_end" hold one array per
    column (name, count, p50_us, p90_us, p99_us, p999_us, max_us, mean_us), one
    entry per stage / end-to-end path: the numbers of `horizon trace --json`.
    "spans" holds the spans (begin_ns, duration_ns, kind, id, stage, packet_id,
    payload). FileNotFoundError if the file is missing, ValueError if malformed.
    """
    return _horizon._load_trace(_path(path))


def fit_bode(omega_rad_s: Any, gain_db: Any, phase_deg: Any, *, weight: Any = None, phase_weight: float = 1.0,
             fixed_gain: Optional[float] = None, fit_pole: bool = True, zero_s: float = 0.0, starts: int = 12,
             seed: int = 1) -> dict:
    """Fits K·ωn²/(s² + 2ζωn·s + ωn²)·(1 + tz·s)/(T·s + 1)·e^(−s·Td) to Bode points (L1 cost, as `horizon experiment bode`).

    omega_rad_s, gain_db, phase_deg (unwrapped, see unwrap_phase_deg) and the
    optional per-point weight are arrays of one length (≥ 4 points).
    phase_weight: weight of 1° of phase against 1 dB; fixed_gain holds K;
    fit_pole=False holds T = 0; zero_s is a known zero; starts/seed: the
    Nelder–Mead restarts. Returns {gain, wn_rad_s, zeta, t_pole_s, delay_s,
    zero_s, cost, mean_abs_gain_db, mean_abs_phase_deg, evals}.
    """
    return _horizon._fit_bode(omega_rad_s, gain_db, phase_deg, weight, phase_weight, fixed_gain, fit_pole, zero_s,
                              starts, seed)


def fit_pd_loop(omega_rad_s: Any, gain_db: Any, phase_deg: Any, kp: float, kd: float, *, weight: Any = None,
                rate_feedforward: bool = True, phase_weight: float = 1.0, starts: int = 12, seed: int = 1) -> dict:
    """Fits the inertia J, motor lag τm and dead time Td of a PD loop (kp, kd known) to Bode points.

    omega_rad_s, gain_db, phase_deg (unwrapped) and the optional weight are
    arrays of one length (≥ 4 points); kp, kd are the known gains. The model is
    (kd·s + kp)·e^(−s·Td)/(J·s²·(τm·s + 1)) closed with (or, with
    rate_feedforward=False, without) the reference rate fed forward;
    phase_weight, starts, seed as for fit_bode(). Returns
    {kp, kd, inertia_kg_m2, motor_tau_s, delay_s, rate_feedforward, cost,
    mean_abs_gain_db, mean_abs_phase_deg, evals}.
    """
    return _horizon._fit_pd_loop(omega_rad_s, gain_db, phase_deg, weight, kp, kd, rate_feedforward, phase_weight,
                                 starts, seed)


def fit_phase_delay(omega_rad_s: Any, phase_deg: Any, phase_sigma_deg: Any) -> dict:
    """Model-free delay between two outputs: weighted least squares of φ = −ω·D through the origin.

    omega_rad_s, phase_deg (of the ratio of the two responses, unwrapped) and
    phase_sigma_deg (> 0) are arrays of one length (≥ 2 points). Returns {delay_s, delay_stderr_s, chi2_per_dof, n}.
    """
    return _horizon._fit_phase_delay(omega_rad_s, phase_deg, phase_sigma_deg)


def fit_delay_from_rmse(speed: Any, rmse: Any, *, axis: str = "constant", model: str = "linear",
                        floor_ratio: float = 1.5, min_speed: float = 0.0) -> dict:
    """Delay from the slope of RMSE against angular speed (`horizon experiment rmse-speed`).

    speed [rad/s] and rmse [rad] are arrays of one length. axis: "constant"
    (constant rate or RMS speed) or "mean_abs_sine" (mean |θ̇| of sinusoids);
    model: "linear" (the paper: through the points above floor_ratio × floor)
    or "quadrature" (RMSE² = c² + τ²·v²); points slower than min_speed are
    never used for the slope. Returns {ok, floor, intercept,
    delay_s, delay_stderr_s, r2, n_used, used}; ok is False with fewer than two
    usable points.
    """
    return _horizon._fit_delay_from_rmse(speed, rmse, axis, model, floor_ratio, min_speed)


inertia_from_pd = _horizon.inertia_from_pd
inertia_from_third_order = _horizon.inertia_from_third_order
unwrap_phase_deg = _horizon.unwrap_phase_deg

