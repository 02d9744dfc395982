"""Models without inputs (``inputs={}``, g n×0) and models that are all drift.

Two user models the library does not ship, with answers worked out by hand:

* ``oscillator``: a damped linear oscillator with no input, H = p²/(2m) + k q²/2,
  J = [[0, 1], [−1, 0]], R = diag(0, c). With m = 1, k = 4, c = 0.4: ω0 = 2, ζ = 0.1,
  q(t) = e^{−ζω0 t}(q0 cos ωd t + (ζω0 q0/ωd) sin ωd t), ωd = ω0 sqrt(1 − ζ²), for
  q(0) = q0, p(0) = 0; p = m q'.
* ``decay``: x' = −a x + b y, y' = −b y (a drift, H = 0, no J/R structure):
  y = y0 e^{−b t}, x = (x0 + b y0 t) e^{−a t} for a = b.
"""

import importlib.util
import shutil
import subprocess

import numpy as np
import pytest
import sympy as sp

import symhyd as sh
from symhyd.errors import ParameterError
from symhyd.symbolic.phmodel import NOT_APPLICABLE

q, p = sp.symbols("q p", real=True)
m, k, c = sp.symbols("m k c", positive=True)
X, Y = sp.symbols("x y", real=True)
A, B = sp.symbols("a b", positive=True)


def oscillator(**change):
    spec = dict(
        name="free_oscillator",
        states={q: "m", p: "kg*m/s"},
        inputs={},
        parameters={m: "kg", k: "N/m", c: "N*s/m"},
        H=p**2 / (2 * m) + k * q**2 / 2,
        J=sp.Matrix([[0, 1], [-1, 0]]),
        R=sp.diag(0, c),
        g=sp.zeros(2, 0),
    )
    spec.update(change)
    return sh.PortHamiltonianModel(**spec)


def decay():
    return sh.PortHamiltonianModel(
        name="drift_decay",
        states={X: "1", Y: "1"},
        inputs={},
        parameters={A: "1/s", B: "1/s"},
        H=sp.Integer(0),
        J=sp.zeros(2, 2),
        R=sp.zeros(2, 2),
        g=sp.zeros(2, 0),
        drift=sp.Matrix([-A * X + B * Y, -B * Y]),
    )


OSC_THETA = {"m": 1.0, "k": 4.0, "c": 0.4}


def _oscillator_closed_form(t, q0=0.1):
    w0, zeta = 2.0, 0.1
    wd = w0 * np.sqrt(1 - zeta**2)
    e = np.exp(-zeta * w0 * t)
    qt = e * (q0 * np.cos(wd * t) + zeta * w0 * q0 / wd * np.sin(wd * t))
    # p = m q' (m = 1): differentiate the closed form by hand.
    dq = -zeta * w0 * qt + e * (-q0 * wd * np.sin(wd * t) + zeta * w0 * q0 * np.cos(wd * t))
    return np.stack([qt, dq], axis=1)


# ---- the symbolic layer ------------------------------------------------------------------


def test_rhs_and_port_of_a_model_without_inputs():
    mdl = oscillator()
    assert mdl.u.shape == (0, 1) and mdl.g.shape == (2, 0)
    assert sp.simplify(mdl.rhs - sp.Matrix([p / m, -k * q - c * p / m])) == sp.zeros(2, 1)
    assert mdl.port_output.shape == (0, 1)
    assert sp.simplify(decay().rhs - sp.Matrix([-A * X + B * Y, -B * Y])) == sp.zeros(2, 1)


def test_check_structure_without_inputs_reports_the_missing_port():
    rep = oscillator().check_structure()
    assert rep.J_skew and rep.R_symmetric and rep.R_psd is True
    assert rep.power_balance is True and rep.ok  # dH/dt = −c p²/m², no port term
    assert "port" in rep.not_applicable and "power balance" not in rep.not_applicable
    assert rep.as_dict()["not_applicable"] == rep.not_applicable


def test_check_structure_of_a_pure_drift_model_says_what_does_not_apply():
    rep = decay().check_structure()
    assert rep.power_balance == NOT_APPLICABLE
    assert {"port", "power balance", "J, R"} <= set(rep.not_applicable)
    assert rep.ok  # nothing that applies fails


def test_check_structure_still_fails_what_applies():
    rep = oscillator(J=sp.Matrix([[0, 1], [1, 0]])).check_structure()
    assert not rep.J_skew and not rep.ok
    assert rep.power_balance is False  # dH/dt gains 2 k q p / m, not in the balance


def test_drift_with_a_hamiltonian_enters_the_power_balance():
    # A cubic spring force as drift: dH/dt = −c p²/m² + ∇Hᵀ drift = ... − e q³ p/m.
    e = sp.Symbol("e", positive=True)
    mdl = oscillator(
        parameters={m: "kg", k: "N/m", c: "N*s/m", e: "N/m**3"},
        drift=sp.Matrix([0, -e * q**3]),
    )
    rep = mdl.check_structure()
    assert rep.power_balance is True and "port" in rep.not_applicable


# ---- simulate ----------------------------------------------------------------------------


@pytest.mark.parametrize("method", ["rosenbrock", "cvodes"])
def test_simulate_a_model_without_inputs_against_the_closed_form(method):
    mdl = oscillator()
    t = np.linspace(0.0, 10.0, 201)
    ref = _oscillator_closed_form(t)
    runs = [sh.simulate(mdl, OSC_THETA, ref[0], u, t, method=method) for u in (None, [], ())]
    for r in runs:
        assert r.status == "inside" and r.method == method
        np.testing.assert_array_equal(r.x, runs[0].x)
    np.testing.assert_allclose(runs[0].x, ref, rtol=0, atol=1e-8)
    np.testing.assert_allclose(runs[0].y, runs[0].x)  # outputs: the states by default


@pytest.mark.parametrize("method", ["rosenbrock", "cvodes"])
def test_simulate_a_pure_drift_model(method):
    t = np.linspace(0.0, 3.0, 31)
    r = sh.simulate(decay(), {"a": 1.5, "b": 1.5}, [1.0, 2.0], [], t, method=method)
    want = np.stack([(1.0 + 1.5 * 2.0 * t) * np.exp(-1.5 * t), 2.0 * np.exp(-1.5 * t)], axis=1)
    np.testing.assert_allclose(r.x, want, rtol=1e-7)


def test_an_input_for_a_model_without_inputs_is_refused():
    with pytest.raises(ParameterError, match="has no inputs"):
        sh.simulate(oscillator(), OSC_THETA, [0.1, 0.0], 0.0, [0.0, 1.0])


# ---- code generation ---------------------------------------------------------------------


def _import(path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    out = tmp_path_factory.mktemp("autonomous")
    sh.generate_code(decay(), out)
    return out


def test_numpy_code_of_a_model_without_inputs(generated):
    mod = _import(generated / "drift_decay_numpy.py")
    assert mod.INPUT_NAMES == ()
    th = [1.5, 0.5]
    want = [-1.5 * 0.3 + 0.5 * 0.2, -0.5 * 0.2]
    for u in (None, [], np.zeros(0)):
        np.testing.assert_allclose(mod.rhs([0.3, 0.2], u, th), want, rtol=1e-15)
    xs = np.array([[0.3, 1.0, 2.0], [0.2, 0.0, -1.0]])
    batch = mod.rhs(xs, None, th)
    assert batch.shape == (2, 3)
    np.testing.assert_allclose(batch[:, 0], want, rtol=1e-15)
    assert mod.port_output(xs, None, th).shape == (0, 3)
    assert mod.faces(xs, th).shape == (0, 3)  # no domain declared
    assert mod.rhs_jacobian([0.3, 0.2], None, th).tolist() == [[-1.5, 0.5], [0.0, -0.5]]


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_c_code_of_a_model_without_inputs(generated):
    import casadi as ca

    subprocess.run(["make", "-s", "-C", str(generated)], check=True, capture_output=True)
    f = ca.external("drift_decay_rhs", str(generated / "libdrift_decay.so"))
    assert f.numel_in(1) == 0
    got = np.asarray(f([0.3, 0.2], [], [1.5, 0.5])).ravel()
    np.testing.assert_allclose(got, [-1.5 * 0.3 + 0.5 * 0.2, -0.5 * 0.2], rtol=1e-15)
    header = (generated / "drift_decay.h").read_text()
    assert "u[0]: no entries" in header
