"""The experiment fits on arrays: Bode (third order + delay, PD loop), phase delay, RMSE-vs-speed delay, inertia."""

import numpy as np
import pytest

import horizon


def third_order(w, k=1.0, wn=6.69, zeta=0.45, t=0.02, td=0.012):
    s = 1j * w
    return k * wn**2 / (s**2 + 2 * zeta * wn * s + wn**2) / (t * s + 1) * np.exp(-s * td)


def test_fit_bode_recovers_the_model():
    w = np.logspace(-0.3, 1.6, 18)
    h = third_order(w)
    gain = 20 * np.log10(np.abs(h))
    phase = horizon.unwrap_phase_deg(np.degrees(np.angle(h)))
    f = horizon.fit_bode(w, gain, phase)
    assert f["wn_rad_s"] == pytest.approx(6.69, rel=0.01)
    assert f["zeta"] == pytest.approx(0.45, rel=0.02)
    assert f["delay_s"] == pytest.approx(0.012, abs=0.002)
    assert f["mean_abs_gain_db"] < 0.05 and f["evals"] > 0
    j = horizon.inertia_from_third_order(0.353, f["wn_rad_s"], f["zeta"], f["t_pole_s"])
    assert j["inertia_kg_m2"] > 0 and j["motor_tau_s"] >= 0


def test_fit_pd_loop():
    kp, kd, J, tm, td = 0.353, 0.071, 0.00788, 0.03, 0.01
    w = np.logspace(-0.2, 1.5, 16)
    s = 1j * w
    L = (kd * s + kp) * np.exp(-s * td) / (J * s**2 * (tm * s + 1))
    h = L / (1 + L)
    f = horizon.fit_pd_loop(w, 20 * np.log10(np.abs(h)), horizon.unwrap_phase_deg(np.degrees(np.angle(h))), kp, kd)
    assert f["inertia_kg_m2"] == pytest.approx(J, rel=0.03)
    assert f["delay_s"] == pytest.approx(td, abs=0.002)


def test_phase_delay_and_rmse_delay():
    w = np.linspace(1, 30, 10)
    f = horizon.fit_phase_delay(w, -np.degrees(w * 0.004), np.full(10, 0.5))
    assert f["delay_s"] == pytest.approx(0.004, rel=1e-6) and f["n"] == 10
    speed = np.radians([50, 100, 200, 400, 800, 1600])
    rmse = np.radians(2.0) + 0.012 * speed
    rmse[0] = np.radians(2.0)
    d = horizon.fit_delay_from_rmse(speed, rmse)
    assert d["ok"] and d["delay_s"] == pytest.approx(0.012, rel=1e-6) and d["used"].dtype == bool
    q = horizon.fit_delay_from_rmse(speed, rmse, model="quadrature")
    assert q["ok"]


def test_inertia_from_pd_is_the_papers():
    r = horizon.inertia_from_pd(0.353, 0.071, 6.69)
    assert r["inertia_kg_m2"] == pytest.approx(0.353 / 6.69**2)
    assert r["tau_s"] == pytest.approx(1 / 6.69)


def test_fit_errors():
    with pytest.raises(ValueError):
        horizon.fit_bode([1, 2, 3], [0, 0, 0], [0, 0, 0])  # fewer than 4 points
    with pytest.raises(ValueError, match="one length"):
        horizon.fit_bode([1, 2, 3, 4], [0, 0, 0], [0, 0, 0, 0])
    with pytest.raises(ValueError):
        horizon.inertia_from_pd(-1.0, 0.1, 6.0)
    with pytest.raises(ValueError, match="axis: 'x' is not one of: constant, mean_abs_sine"):
        horizon.fit_delay_from_rmse([1, 2], [1, 2], axis="x")
    with pytest.raises(ValueError, match="model: 'cubic' is not one of: linear, quadrature"):
        horizon.fit_delay_from_rmse([1, 2], [1, 2], model="cubic")
    with pytest.raises(ValueError):
        horizon.fit_delay_from_rmse([-1, 2], [1, 2])
