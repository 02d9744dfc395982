"""FMUs of models declared in a user's file (``--model FILE.py:NAME``), checked in FMPy.

Truths, independent of symhyd: the closed-form response of a linear mass-spring-damper
and of a free damped oscillator (worked out below); scipy's Radau on the two-input model's
equations typed in below; the closed-form time at which an undamped oscillator reaches a
wall; FMPy's validator. ``symhyd.simulate`` is compared too, as a second opinion.
"""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.validation import validate_fmu, validate_model_description  # noqa: E402
from handover_models import NOMINAL, write  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import symhyd  # noqa: E402
from symhyd.codegen.fmu import build_fmu  # noqa: E402
from symhyd.errors import ParameterError  # noqa: E402
from symhyd.models import get_card  # noqa: E402
from symhyd.numeric.signals import constant, sine  # noqa: E402

KINDS = {"me": "ModelExchange", "cs": "CoSimulation"}
ROOT = Path(symhyd.__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    return write(tmp_path_factory.mktemp("user"))


def _simulate(path, kind, start, stop, dt, output):
    return simulate_fmu(
        str(path),
        fmi_type=KINDS[kind],
        start_values=start,
        stop_time=stop,
        output_interval=dt,
        relative_tolerance=1e-10 if kind == "me" else 1e-9,
        output=output,
        early_return_allowed=True,
    )


def damped_response(t, q0, v0, qs, m, c, k):
    """q(t), v(t) of m q'' + c q' + k (q - qs) = 0 from (q0, v0), underdamped (closed form)."""
    sig = c / (2 * m)
    wd = math.sqrt(k / m - sig**2)
    e = np.exp(-sig * t)
    x0 = q0 - qs
    q = qs + e * (x0 * np.cos(wd * t) + (v0 + sig * x0) / wd * np.sin(wd * t))
    v = e * (v0 * np.cos(wd * t) - (sig * v0 + (sig**2 + wd**2) * x0) / wd * np.sin(wd * t))
    return q, v


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("kind", ["me", "cs"])
def test_msd_step_response_matches_closed_form(model_file, tmp_path, fmi, kind):
    card = get_card(f"{model_file}:msd")
    path = build_fmu(tmp_path / "msd.fmu", card, fmi=fmi).path
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    var = {v.name: v for v in md.modelVariables}
    # Parameters under their own names, with units and the card's nominal values.
    for name, unit in (("m", "kg"), ("c", "N.s/m"), ("k", "N/m")):
        assert var[name].causality == "parameter" and var[name].unit == unit
        assert float(var[name].start) == NOMINAL[name]
    assert var["F"].causality == "input" and var["F"].unit == "N"
    assert [v.name for v in md.modelVariables if v.name.startswith("margin.")] == []  # no faces
    m, c, k = NOMINAL["m"], NOMINAL["c"], NOMINAL["k"]
    F0, q0, p0 = 5.0, -0.05, 0.3  # a step of 5 N from a moving start
    r = _simulate(
        path, kind, {"F": F0, "state.q": q0, "state.p": p0}, 3.0, 0.01, ["state.q", "state.p", "v"]
    )
    t = np.asarray(r["time"])
    q, v = damped_response(t, q0, p0 / m, F0 / k, m, c, k)
    assert t[-1] == pytest.approx(3.0)
    assert np.max(np.abs(r["state.q"] - q)) < 1e-7 * 0.1
    assert np.max(np.abs(r["v"] - v)) < 1e-7 * 1.0
    assert np.allclose(r["state.p"], m * r["v"], rtol=1e-14)
    # symhyd.simulate agrees too.
    ref = symhyd.simulate(card.model, card.theta(), [q0, p0], constant(F0), t)
    assert np.max(np.abs(ref.x[:, 0] - r["state.q"])) < 1e-7 * 0.1


def _msd2_rhs(t, x, th, u):
    # The two-input model as typed from its declaration (handover_models.msd2).
    m, c, k, k3 = th
    q, p = x
    F, w = u(t)
    return [p / m + w, -(k * q + k3 * q**3) - c * p / m + F]


@pytest.mark.parametrize("fmi", [2, 3])
def test_two_input_fmu_validates_and_simulates(model_file, tmp_path, fmi):
    card = get_card(f"{model_file}:msd2")
    path = build_fmu(tmp_path / "msd2.fmu", card, fmi=fmi).path
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert (
        validate_model_description(md, validate_variable_names=True, validate_model_structure=True)
        == []
    )
    var = {v.name: v for v in md.modelVariables}
    assert [v.name for v in md.modelVariables if v.causality == "input"] == ["F", "w"]
    assert (var["F"].unit, var["w"].unit, var["k3"].unit) == ("N", "m/s", "N/m3")
    assert var["w_amplitude"].unit == "m/s" and var["F_frequency"].unit == "Hz"
    th = card.theta()
    aF, fF, aw, fw = 4.0, 1.5, 0.1, 0.7
    start = {"F_amplitude": aF, "F_frequency": fF, "w_amplitude": aw, "w_frequency": fw}

    def u(t):
        return aF * math.sin(2 * math.pi * fF * t), aw * math.sin(2 * math.pi * fw * t)

    t = np.linspace(0.0, 4.0, 401)
    sol = solve_ivp(_msd2_rhs, (0, 4), [0.0, 0.0], "Radau", t, args=(th, u), rtol=1e-12, atol=1e-14)
    scale = np.max(np.abs(sol.y), axis=1)
    ref = symhyd.simulate(card.model, th, [0.0, 0.0], [sine(aF, fF), sine(aw, fw)], t)
    assert np.max(np.abs(ref.x - sol.y.T) / scale) < 1e-6
    for kind in ("me", "cs"):
        r = _simulate(path, kind, start, 4.0, 0.01, ["state.q", "state.p"])
        X = np.column_stack([np.interp(t, r["time"], r[n]) for n in ("state.q", "state.p")])
        err = np.max(np.abs(X - sol.y.T) / scale)
        assert err < 1e-6, (kind, err)


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("kind", ["me", "cs"])
def test_autonomous_model_fmu_free_response(model_file, tmp_path, fmi, kind):
    card = get_card(f"{model_file}:osc")
    path = build_fmu(tmp_path / "osc.fmu", card, fmi=fmi, kind=kind).path
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert [v.name for v in md.modelVariables if v.causality == "input"] == []
    m, c, k = NOMINAL["m"], NOMINAL["c"], NOMINAL["k"]
    q0, p0 = 0.1, -0.4
    r = _simulate(path, kind, {"state.q": q0, "state.p": p0}, 3.0, 0.01, ["q", "state.p"])
    q, v = damped_response(np.asarray(r["time"]), q0, p0 / m, 0.0, m, c, k)
    assert float(r["time"][-1]) == pytest.approx(3.0)
    assert np.max(np.abs(r["q"] - q)) < 1e-7 * q0
    assert np.max(np.abs(r["state.p"] / m - v)) < 1e-7
    ref = symhyd.simulate(card.model, card.theta(), [q0, p0], None, np.asarray(r["time"]))
    assert np.max(np.abs(ref.x[:, 0] - r["q"])) < 1e-7 * q0


def _cli(*args):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "symhyd", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )


def test_parameter_without_nominal_value_is_asked_for_not_defaulted(model_file, tmp_path):
    # The silent-default case of issue 21: a user model's parameter named L (as the paper's
    # cylinder's stroke, 0.075 m) with no nominal value. The export names it and asks.
    spec = f"{model_file}:bounded"
    out = tmp_path / "bounded.fmu"
    proc = _cli("fmu", "--model", spec, "--out", str(out))
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and "'L'" in err[0] and "--theta" in err[0], err
    assert "0.075" not in proc.stderr + proc.stdout and not out.exists()
    with pytest.raises(ParameterError, match=r"\['L'\]"):
        build_fmu(out, get_card(spec))
    # Given, it is the FMU's start value, under its own name and with its unit.
    proc = _cli("fmu", "--model", spec, "--theta", "L=20 cm", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    var = {v.name: v for v in read_model_description(str(out)).modelVariables}
    assert float(var["L"].start) == pytest.approx(0.2, rel=1e-15) and var["L"].unit == "m"


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("kind", ["me", "cs"])
def test_user_model_escape_time_in_both_interfaces(model_file, tmp_path, fmi, kind):
    # An undamped mass (m = 2 kg, k = 50 N/m: omega = 5 rad/s) from q = 0 with p0 = 2 kg m/s
    # swings with amplitude p0 / (m omega) = 0.2 m and meets the wall at L/2 = 0.1 m when
    # 0.2 sin(5 t) = 0.1: t_e = asin(1/2) / 5 = pi / 30. The last row shows the escape.
    card = get_card(f"{model_file}:bounded")
    path = build_fmu(tmp_path / "b.fmu", card, fmi=fmi, theta={"L": 0.2}).path
    r = _simulate(
        path, kind, {"state.p": 2.0}, 1.0, 0.01, ["q", "escaped", "escape_face", "escape_time"]
    )
    t_e = math.pi / 30
    assert abs(float(r["time"][-1]) - t_e) < 1e-6 * t_e
    assert r["escaped"][-1] and r["escape_face"][-1] == 1  # 1 = q_upper
    assert abs(float(r["escape_time"][-1]) - t_e) < 1e-6 * t_e
    assert r["q"][-1] == pytest.approx(0.1, rel=1e-6)


def test_user_model_nondimensional_fmu(model_file, tmp_path):
    # The two-input model's scaling with its card's unity set (m, k, k3) leaves one group,
    # c* = c / sqrt(m k) (twice the damping ratio: the only dimensionless product of m [kg],
    # c [kg/s], k [kg/s^2] with c to the first power). The FMU's parameter is that group,
    # and its model is the same equations at theta_special = (1, c*, 1, 1) in scaled time.
    card = get_card(f"{model_file}:msd2")
    m, c, k, _ = card.theta()
    path = build_fmu(tmp_path / "msd2_nd.fmu", card, representation="nondimensional").path
    assert validate_fmu(str(path)) == []
    par = {
        v.name: v
        for v in read_model_description(str(path)).modelVariables
        if v.causality == "parameter" and not v.name.startswith(("F_", "w_", "boundary"))
    }
    assert list(par) == ["c_star"] and par["c_star"].unit == "1"
    c_star = c / math.sqrt(m * k)
    assert float(par["c_star"].start) == pytest.approx(c_star, rel=1e-14)
    t = np.linspace(0.0, 5.0, 501)
    sol = solve_ivp(
        _msd2_rhs, (0, 5), [0.3, 0.0], "Radau", t, args=((1.0, c_star, 1.0, 1.0), lambda t: (0, 0)),
        rtol=1e-12, atol=1e-14,
    )  # fmt: skip
    for kind in ("me", "cs"):
        r = _simulate(path, kind, {"state.q": 0.3}, 5.0, 0.01, ["state.q", "state.p"])
        X = np.column_stack([np.interp(t, r["time"], r[n]) for n in ("state.q", "state.p")])
        scale = np.max(np.abs(sol.y), axis=1)
        assert np.max(np.abs(X - sol.y.T) / scale) < 1e-6, kind


def test_fmu_variable_names_that_collide_are_refused():
    # A parameter named like an input's test-sine parameter: one line naming it, no FMU.
    import sympy as sp

    from symhyd.codegen.fmu.layout import fmu_layout
    from symhyd.numeric.model_access import model_access

    m, a = sp.symbols("m F_amplitude", positive=True)
    q, p, F = sp.symbols("q p F", real=True)
    model = symhyd.PortHamiltonianModel(
        name="clash", states={q: "m", p: "kg*m/s"}, inputs={F: "N"},
        parameters={m: "kg", a: "N/m"}, H=p**2 / (2 * m) + a * q**2 / 2,
        J=sp.Matrix([[0, 1], [-1, 0]]), R=sp.zeros(2, 2), g=sp.Matrix([0, 1]),
    )  # fmt: skip
    with pytest.raises(ParameterError, match=r"\['F_amplitude'\] used twice"):
        fmu_layout(model_access(model), theta={"m": 1.0, "F_amplitude": 2.0})
