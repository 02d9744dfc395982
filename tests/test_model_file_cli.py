"""``--model FILE.py:NAME``: a model in the user's own file on the command line.

Truths: the paper's introduction (d* = d/sqrt(m k) for the mass-damper-spring, here the
Duffing oscillator's damping group c/sqrt(k m)); the Duffing right-hand side written out
by hand; one-line errors with exit 2.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import sympy as sp

SOURCE = textwrap.dedent(
    """
    import sympy as sp
    import symhyd as sh
    from symhyd.models.card import ModelCard

    m, c, k, k3 = sp.symbols("m c k k3", positive=True)
    q, p, F = sp.symbols("q p F", real=True)
    duffing = sh.PortHamiltonianModel(
        name="duffing",
        states={q: "m", p: "kg*m/s"}, inputs={F: "N"},
        parameters={m: "kg", c: "N*s/m", k: "N/m", k3: "N/m**3"},
        H=p**2 / (2 * m) + k * q**2 / 2 + k3 * q**4 / 4,
        J=sp.Matrix([[0, 1], [-1, 0]]), R=sp.diag(0, c), g=sp.Matrix([0, 1]),
        outputs={"q": (q, "m")},
        domain={"stroke": 1 - q**2 * k3 / k},
    )
    card = ModelCard(duffing, nominal={"m": 2.0, "c": 0.5, "k": 8.0, "k3": 1.0},
                     nominal_source="test values", unity=("m", "k", "k3"))
    """
)


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("user") / "my_model.py"
    path.write_text(SOURCE)
    return path


def _symhyd(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "symhyd", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def test_derive_on_a_users_file(model_file):
    r = _symhyd("derive", "--model", f"{model_file}:duffing", "--no-enumeration", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    c, k, m = sp.symbols("c k m", positive=True)
    group = sp.sympify(out["theta_special"]["c"]["expression"], locals={"c": c, "k": k, "m": m})
    assert sp.simplify(group - c / sp.sqrt(k * m)) == 0
    assert out["structure_preserving"]["preserved"] is True


def test_models_prints_the_card(model_file):
    r = _symhyd("models", f"{model_file}:card", "--json")
    assert r.returncode == 0, r.stderr
    (info,) = json.loads(r.stdout)
    assert info["card"]["nominal"] == {"m": 2.0, "c": 0.5, "k": 8.0, "k3": 1.0}
    assert info["card"]["unity"] == ["m", "k", "k3"]
    assert [o["name"] for o in info["outputs"]] == ["q"]


def test_codegen_on_a_users_file(model_file, tmp_path):
    r = _symhyd("codegen", "--model", f"{model_file}:duffing", "--out", str(tmp_path / "gen"))
    assert r.returncode == 0, r.stderr
    path = tmp_path / "gen" / "duffing_numpy.py"
    spec = importlib.util.spec_from_file_location("duffing_numpy", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    m, c, k, k3 = 2.0, 0.5, 8.0, 1.0
    q, p, F = 0.3, -0.7, 0.25
    # q' = p/m, p' = -k q - k3 q^3 - c p/m + F
    want = [p / m, -k * q - k3 * q**3 - c * p / m + F]
    got = np.asarray(mod.rhs([q, p], [F], [m, c, k, k3]), dtype=float).ravel()
    assert np.allclose(got, want, rtol=1e-12)


@pytest.mark.parametrize(
    "spec, needle",
    [("{f}:nothere", "has no name 'nothere'"), ("{d}/missing.py:x", "no such file"),
     ("not-a-model", "unknown model 'not-a-model'")],
)  # fmt: skip
def test_bad_model_specs_are_one_line(model_file, spec, needle):
    text = spec.format(f=model_file, d=model_file.parent)
    r = _symhyd("derive", "--model", text)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "--model" in lines[0] and needle in lines[0], r.stderr
    assert "Traceback" not in r.stderr


def test_fmu_asks_for_parameters_without_nominal_values(model_file, tmp_path):
    r = _symhyd("fmu", "--model", f"{model_file}:duffing", "--out", str(tmp_path / "d.fmu"))
    assert r.returncode == 2
    assert all(n in r.stderr for n in ("'m'", "'c'", "'k'", "'k3'")), r.stderr
    assert not (tmp_path / "d.fmu").exists()


MSD_SOURCE = textwrap.dedent(
    """
    import sympy as sp
    import symhyd as sh
    from symhyd.models.card import ModelCard

    m, c, k, L = sp.symbols("m c k L", positive=True)
    q, p, F = sp.symbols("q p F", real=True)
    msd = sh.PortHamiltonianModel(
        name="msd", states={q: "m", p: "kg*m/s"}, inputs={F: "N"},
        parameters={m: "kg", c: "N*s/m", k: "N/m", L: "m"},
        H=p**2 / (2 * m) + k * q**2 / 2,
        J=sp.Matrix([[0, 1], [-1, 0]]), R=sp.diag(0, c), g=sp.Matrix([0, 1]),
        outputs={"q": (q, "m")}, domain={"q_upper": L - q, "q_lower": L + q},
    )
    card = ModelCard(msd, unity=("m", "k", "L"))
    """
)


def _msd_closed_form(c, amplitude, f, t):
    # q'' + c q' + q = a sin(2 pi f t) from rest, scaled (unity m, k, L): the input's sine
    # and cosine appended as states make the system autonomous, so expm gives it exactly.
    from scipy.linalg import expm

    w = 2 * np.pi * f
    A = np.array([[0, 1, 0, 0], [-1, -c, amplitude, 0], [0, 0, 0, w], [0, 0, -w, 0]], dtype=float)
    x0 = np.array([0.0, 0.0, 0.0, 1.0])  # (q, q', sin, cos) at t = 0
    return np.array([(expm(A * tk) @ x0)[0] for tk in t])


@pytest.mark.parametrize("amplitude, exists", [(0.1, True), (1.5, False)])
def test_point_on_a_users_linear_model_against_its_closed_form(tmp_path, amplitude, exists):
    path = tmp_path / "msd.py"
    path.write_text(MSD_SOURCE)
    c, f = 0.2, 0.16
    out = _symhyd(
        "point", "--model", f"{path}:card", "--group", f"c={c}", "--freq", str(f),
        "--amplitude", str(amplitude), "--json",
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout)
    assert r["groups"] == {"c*": c}
    t = np.linspace(0.0, 5 / f, 4001)
    q = _msd_closed_form(c, amplitude, f, t)
    assert r["exists"] is exists == bool(np.all(np.abs(q) < 1))
    # The linearization of a linear model is the model: FIT = 100 %.
    assert r["fit"]["q"] == pytest.approx(100.0, abs=1e-5)
    if not exists:
        first = t[np.argmax(np.abs(q) >= 1)]  # the closed form's first crossing, on its grid
        assert r["escape_time"] == pytest.approx(first, abs=t[1] - t[0])
        assert r["escape_reason"] == ("q_upper" if q[np.argmax(np.abs(q) >= 1)] > 0 else "q_lower")


def test_point_on_a_users_file_refuses_the_papers_group_options(model_file):
    out = _symhyd("point", "--model", f"{model_file}:card", "--dstar", "1", "--freq", "0.1")
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "--dstar" in out.stderr
