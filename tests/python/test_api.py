"""The package surface: docstrings document every argument, the .pyi stub matches, the example script runs."""

import ast
import inspect
import os
import pathlib
import subprocess
import sys

import pytest

import horizon

PUBLIC = [horizon.open, horizon.read, horizon.write, horizon.as_events, horizon.simulate, horizon.load_trace,
          horizon.fit_bode, horizon.fit_pd_loop, horizon.fit_phase_delay, horizon.fit_delay_from_rmse,
          horizon.Estimator, horizon.Estimator.tick, horizon.Estimator.run]


@pytest.mark.parametrize("fn", PUBLIC, ids=lambda f: f.__qualname__)
def test_every_argument_is_documented(fn):
    doc = inspect.getdoc(fn)
    assert doc, fn
    for name, p in inspect.signature(fn).parameters.items():
        if name in ("self", "config") or p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL):
            continue
        assert name in doc, "%s: argument %s is not documented" % (fn.__qualname__, name)


def test_the_stub_names_the_public_api():
    stub = pathlib.Path(horizon.__file__).with_name("__init__.pyi")
    tree = ast.parse(stub.read_text())
    names = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    names |= {t.id for n in tree.body if isinstance(n, (ast.Assign, ast.AnnAssign))
              for t in (n.targets if isinstance(n, ast.Assign) else [n.target]) if isinstance(t, ast.Name)}
    missing = set(horizon.__all__) - names
    assert not missing, missing
    # Every stub function's arguments are the real ones.
    for n in tree.body:
        if isinstance(n, ast.FunctionDef) and hasattr(horizon, n.name):
            real = getattr(horizon, n.name)
            try:
                params = list(inspect.signature(real).parameters)
            except ValueError:
                continue
            stub_params = [a.arg for a in n.args.posonlyargs + n.args.args + n.args.kwonlyargs]
            assert stub_params == params, n.name
    assert pathlib.Path(horizon.__file__).with_name("py.typed").exists()


def test_example_script_plots_the_angle(spin_capture, tmp_path):
    pytest.importorskip("matplotlib")
    script = pathlib.Path(__file__).resolve().parents[2] / "tools" / "horizon_angle.py"
    out = tmp_path / "angle.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, str(script), str(spin_capture), "--mode", "refined", "-o", str(out)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 10000 and out.read_bytes()[:4] == b"\x89PNG"
    assert "ticks" in r.stdout
