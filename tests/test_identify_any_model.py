"""``symhyd identify --model FILE.py:NAME`` on a model the library does not have.

A linear mass–spring–damper declared in a user's file (q' = p/m,
p' = −k q − c p/m + F, y = q), a record simulated here with scipy at a known θ. The
transfer function q/F = 1/(m s² + c s + k) determines m, c and k, so the structural
verdict is "identifiable" and the fit must recover them.
"""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from symhyd.cli import main

TRUTH = {"m": 2.0, "c": 0.8, "k": 5.0}

MODEL_FILE = """
import sympy as sp
import symhyd as sh

m, c, k = sp.symbols("m c k", positive=True)
q, p, F = sp.symbols("q p F", real=True)
msd = sh.PortHamiltonianModel(
    name="msd", states={q: "m", p: "kg*m/s"}, inputs={F: "N"},
    parameters={m: "kg", c: "N*s/m", k: "N/m"},
    H=p**2 / (2 * m) + k * q**2 / 2, J=sp.Matrix([[0, 1], [-1, 0]]),
    R=sp.diag(0, c), g=sp.Matrix([0, 1]), outputs={"q": (q, "m")})
"""


def _force(t):
    return 1.0 * np.sin(0.9 * t) + 0.6 * np.sin(2.3 * t) + 0.3 * np.sin(4.1 * t)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("msd")
    (d / "my_model.py").write_text(MODEL_FILE)
    m, c, k = TRUTH.values()
    t = np.linspace(0.0, 30.0, 1201)
    sol = solve_ivp(
        lambda s, x: [x[1] / m, -k * x[0] - c * x[1] / m + _force(s)],
        (0.0, 30.0),
        [0.05, 0.0],
        t_eval=t,
        rtol=1e-11,
        atol=1e-13,
    )
    q = sol.y[0] + 1e-5 * np.random.default_rng(1).standard_normal(t.size)
    csv = d / "msd.csv"
    np.savetxt(csv, np.column_stack([t, _force(t), q]), delimiter=",", header="t,F,q", comments="")
    bad = d / "bad.csv"
    np.savetxt(
        bad, np.column_stack([t, _force(t), q, q]), delimiter=",", header="t,F,q,z", comments=""
    )
    return d


def _run(args):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(args)
    return rc, buf.getvalue()


def test_user_model_is_identified_from_its_file(files):
    spec = f"{files / 'my_model.py'}:msd"
    rc, out = _run(
        [
            "identify",
            "--model",
            spec,
            "--data",
            str(files / "msd.csv"),
            "--guess",
            "m=1.5,c=1.2,k=4",
            "--json",
            "--quiet",
            "--starts",
            "2",
        ]
    )
    assert rc == 0
    d = json.loads(out)
    assert d["identifiability_verdict"] == "identifiable"
    for n, v in TRUTH.items():
        assert d["status"][n] == "estimated"
        assert abs(d["theta"][n] / v - 1) < 1e-2, (n, d["theta"][n])
        lo, hi = d["ci95"][n]
        assert lo <= v <= hi or abs(d["theta"][n] / v - 1) < 1e-3, (n, lo, hi)


def test_a_column_the_model_does_not_have_lists_what_it_has(files, capsys):
    spec = f"{files / 'my_model.py'}:msd"
    rc = main(
        [
            "identify",
            "--model",
            spec,
            "--data",
            str(files / "bad.csv"),
            "--quiet",
            "--guess",
            "m=1,c=1,k=1",
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1, err
    assert "['z']" in err and "input F [N]" in err and "outputs q [m]" in err


def test_no_nominal_values_asks_for_a_guess(files, capsys):
    spec = f"{files / 'my_model.py'}:msd"
    rc = main(["identify", "--model", spec, "--data", str(files / "msd.csv"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1, err
    assert "--guess" in err and "'m'" in err and "'k'" in err
