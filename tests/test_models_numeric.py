"""Remark 1's library models in numbers: Theorem 1, the awkward corners, generated code.

Theorem 1 uses the paper's printed scales (T_s, X_s, U_s of Proposition 1) and the groups
worked out by hand in tests/test_models_library.py, not the code's scaling: the same
simulator at θ_special must reproduce X_s⁻¹ x(T_s t*) to 1e-6.
"""

from __future__ import annotations

import importlib.util
import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from test_models_library import ALL, hand_groups, hand_scales

from symhyd.models import get
from symhyd.numeric.signals import sine
from symhyd.numeric.simulation import simulate

#: Figure 2's θ plus physical values of the additions (SI): a 1e-12 m^3/(s Pa) cross-piston
#: leak, half that to drain, 200 N friction smoothed over 5 mm/s, a 5 ms spool, 2e5 N/m.
PHYSICAL = {
    "M": 14.0,
    "D": 3200.0,
    "L": 0.075,
    "A+": 7e-4,
    "A-": 5.4e-4,
    "b": 5.3e8,
    "C": 1.6e-4,
    "P": 7e6,
    "C_i": 1e-12,
    "C_e": 5e-13,
    "F_c": 200.0,
    "v_s": 5e-3,
    "tau": 5e-3,
    "K": 2e5,
}


def _numbers(model, exprs):
    subs = {model.params[k]: PHYSICAL[k] for k in model.parameter_names}
    return [float(sp.sympify(e).subs(subs)) for e in exprs]


def _x0(model):
    """The paper's test state (0, 0, P/2, (A+/A-) P/2) in SI, the spool at rest."""
    P, ratio = PHYSICAL["P"], PHYSICAL["A+"] / PHYSICAL["A-"]
    return np.array([0.0, 0.0, P / 2, ratio * P / 2] + [0.0] * (len(model.states) - 4))


@pytest.mark.parametrize("name", ALL)
def test_theorem1_in_numbers(name):
    m = get(name)
    T_s, X_s, U_s = hand_scales(m)
    (T,) = _numbers(m, [T_s])
    X = np.array(_numbers(m, X_s))
    (U,) = _numbers(m, U_s)
    groups = hand_groups(m)
    theta_star = dict(zip(groups, _numbers(m, groups.values()), strict=True))
    theta = {k: PHYSICAL[k] for k in m.parameter_names}
    f_phys, amp = 20.0, 2e-5
    t = np.linspace(0.0, 0.2, 401)
    orig = simulate(m, theta, _x0(m), sine(amp, f_phys), t)
    star = simulate(m, theta_star, _x0(m) / X, sine(amp / U, f_phys * T), t / T)
    assert orig.status == star.status == "inside", (orig.status, orig.message, star.message)
    err = np.max(np.abs(orig.x / X - star.x)) / np.max(np.abs(star.x))
    assert err <= 1e-6, (name, err)


# ---- corners: no NaN and no integrator failure --------------------------------------------

#: Nondimensional θ_special (unity M, L, A+, b, C) of a model at (D*, A*, P*) and its groups.


def _theta_star(model, D=2.0, A=0.8, P=0.05, **extra):
    th = {n: 1.0 for n in model.parameter_names}
    th.update({"D": D, "A-": A, "P": P})
    defaults = {"C_i": 0.01, "C_e": 0.01, "F_c": 0.002, "v_s": 1e-4, "tau": 2.0, "K": 0.5}
    th.update({k: v for k, v in {**defaults, **extra}.items() if k in th})
    return th


def _assert_clean(r, label):
    assert r.status in ("inside", "escaped"), (label, r.status, r.message)
    assert np.all(np.isfinite(r.x)), label
    if r.x_escape is not None:
        assert np.all(np.isfinite(r.x_escape)), label


@pytest.mark.parametrize(
    ("F_c", "v_s", "amp"), list(itertools.product((1e-3, 0.02), (1e-6, 1e-3), (0.0, 0.01)))
)
def test_friction_at_zero_velocity(F_c, v_s, amp):
    """Start at rest (v = 0), with and without input: tanh(v/v_s) at v = 0 and across it.

    With no input the test state is an equilibrium, and friction (zero at v = 0) keeps it.
    """
    m = get("cylinder-coulomb-friction")
    th = _theta_star(m, F_c=F_c, v_s=v_s)
    x0 = [0.0, 0.0, 0.025, 0.025 / 0.8]
    r = simulate(m, th, x0, sine(amp, 0.05), np.linspace(0.0, 60.0, 301))
    _assert_clean(r, (F_c, v_s, amp))
    if amp == 0.0:
        assert r.exists and np.max(np.abs(r.x - x0)) < 1e-12


@pytest.mark.parametrize("name", ["cylinder-internal-leakage", "cylinder-external-leakage"])
@pytest.mark.parametrize(("pp", "pn"), [(0.0, 0.0), (0.0, 0.05), (0.05, 0.0), (0.05, 0.05)])
def test_leakage_at_empty_and_full_chambers(name, pp, pn):
    """Chambers starting at 0 (empty) or at P* (full), strong leaks, a moving valve."""
    m = get(name)
    th = _theta_star(m, C_i=0.1, C_e=0.1)
    r = simulate(m, th, [0.0, 0.0, pp, pn], sine(0.01, 0.02), np.linspace(0.0, 100.0, 201))
    _assert_clean(r, (name, pp, pn))


@pytest.mark.parametrize(
    ("tau", "xv0"), list(itertools.product((1e-3, 2.0, 100.0), (-0.01, 0.0, 0.01)))
)
def test_spool_at_its_limits(tau, xv0):
    """The spool starting at either extreme of its reference's range, fast and slow lags.

    The lag is monotone, so |x_v| never exceeds max(|x_v(0)|, amplitude) (hand bound).
    """
    m = get("cylinder-servo-valve")
    th = _theta_star(m, tau=tau)
    r = simulate(
        m, th, [0.0, 0.0, 0.025, 0.025 / 0.8, xv0], sine(0.01, 0.02), np.linspace(0.0, 100.0, 401)
    )
    _assert_clean(r, (tau, xv0))
    assert np.max(np.abs(r.x[:, 4])) <= 0.01 * (1 + 1e-9)


def test_extended_model_corners():
    """Every addition at once, at rest on empty chambers and with the spool at a limit."""
    m = get("cylinder-extended")
    for tau, pp, xv0 in itertools.product((1e-3, 5.0), (0.0, 0.025), (-0.01, 0.01)):
        th = _theta_star(m, tau=tau)
        r = simulate(
            m, th, [0.0, 0.0, pp, 0.025 / 0.8, xv0], sine(0.01, 0.05), np.linspace(0.0, 60.0, 121)
        )
        _assert_clean(r, (tau, pp, xv0))


# ---- generated code against sympy ------------------------------------------------------------


@pytest.mark.parametrize("name", ALL)
def test_generated_code_matches_sympy(name, tmp_path):
    import symhyd

    if not hasattr(symhyd, "generate_code"):
        pytest.skip("symhyd.generate_code(model, dir) has not landed yet")
    m = get(name)
    symhyd.generate_code(m, tmp_path)
    (path,) = Path(tmp_path).glob("*_numpy.py")  # the library cylinder keeps hydcyl_numpy.py
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    th = [PHYSICAL[k] for k in m.parameter_names]
    for sign in (1.0, -1.0):
        xs = [0.004, 0.3 * sign, 3.1e6, 4.2e6] + [sign * 1e-5] * (len(m.states) - 4)
        us = 1.5e-5 * sign
        got = np.asarray(mod.rhs(np.array(xs), us, th), dtype=float).ravel()
        vals = {v.symbol: x for v, x in zip(m.states, xs, strict=True)}
        vals.update({v.symbol: us for v in m.inputs})
        vals.update({m.params[k]: PHYSICAL[k] for k in m.parameter_names})
        want = np.array([float(e.subs(vals)) for e in m.rhs])
        assert np.allclose(got, want, rtol=1e-10, atol=0), (name, got, want)
    assert not math.isnan(float(np.sum(got)))
