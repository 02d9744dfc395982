"""The linearized model (12): exact response, transfer-function gains, StateSpace."""

import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from symhyd.models import get
from symhyd.models.hydraulic_cylinder.linear import (
    group_symbols,
    laplace_variable,
    paper_transfer_matrix,
    transfer_matrix,
)
from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA, ParameterError, theta_special
from symhyd.numeric.functions import linear_matrices
from symhyd.numeric.linear_response import (
    frequency_response,
    linear_response,
    tf_gains,
    to_statespace,
)
from symhyd.numeric.signals import constant, sine

CYL = get("cylinder")
CASES = [(0.0006, 0.5, 0.07), (6.0, 0.9, 0.07), (2.0 * math.sqrt(2 * 1.8), 0.8, 0.02)]


def _reference(theta, x0, u, t):
    # Independent: integrate d x̂/dt = A x̂ + B u(t) with scipy at tight tolerance.
    A, B, C, D = linear_matrices(CYL, theta)
    sol = solve_ivp(
        lambda tt, x: A @ x + B * u(tt),
        (t[0], t[-1]),
        x0,
        t_eval=t,
        rtol=1e-12,
        atol=1e-15,
        method="DOP853",
    )
    return sol.y.T


@pytest.mark.parametrize("groups", CASES)
def test_exact_response_matches_an_independent_integration(groups):
    # The third case is critically damped (D* = 2 sqrt(2(1+A*))): no eigendecomposition.
    th = theta_special(*groups)
    x0 = [0.0, 0.0, groups[2] / 2, groups[2] / (2 * groups[1])]
    t = np.linspace(0.0, 60.0, 1201)
    sig = sine(0.01, 0.05)
    r = linear_response(CYL, th, x0, sig, t)
    ref = _reference(th, x0, sig, t)
    scale = np.max(np.abs(ref), axis=0) + 1e-300
    assert np.all(np.max(np.abs(r.x - ref), axis=0) / scale < 1e-8)
    np.testing.assert_allclose(r.u, sig(t), atol=1e-15)
    # Outputs (p+, p-, f, s) from the states.
    np.testing.assert_allclose(r.y[:, 0], r.x[:, 2])
    np.testing.assert_allclose(r.y[:, 2], r.x[:, 2] - groups[1] * r.x[:, 3], atol=1e-15)
    np.testing.assert_allclose(r.y[:, 3], r.x[:, 0])


def test_original_units_constant_input_and_time_offset():
    th = FIGURE2_THETA
    M, D, L, Ap, Am, b, C, P = th
    x0 = [0.0, 0.0, P / 2, Ap / Am * P / 2]
    t = np.linspace(0.01, 0.2, 401)
    for sig in (constant(1e-4), sine(1e-4, 20.0, 0.3)):
        r = linear_response(CYL, th, x0, sig, t)
        ref = _reference(th, x0, sig, t)
        scale = np.max(np.abs(ref), axis=0) + 1e-300
        assert np.all(np.max(np.abs(r.x - ref), axis=0) / scale < 1e-7)


def test_first_order_hold_for_callables():
    th = theta_special(2.0, 0.8, 0.05)
    x0 = [0.0, 0.0, 0.025, 0.025 / 0.8]
    t = np.linspace(0.0, 30.0, 3001)
    sig = sine(0.01, 0.05)
    exact = linear_response(CYL, th, x0, sig, t)
    foh = linear_response(CYL, th, x0, lambda tt: float(sig(tt)), t)
    scale = np.max(np.abs(exact.x), axis=0)
    assert np.all(np.max(np.abs(foh.x - exact.x), axis=0) / scale < 1e-5)


def test_linear_response_rejects_nonuniform_grid():
    with pytest.raises(ParameterError, match="uniform"):
        linear_response(CYL, theta_special(1, 1, 0.1), [0, 0, 0.05, 0.05], 0.0, [0, 1, 3])


@pytest.mark.parametrize("groups", CASES + [(11.2, 1.0, 1.4e-5)])
def test_tf_gains_against_the_symbolic_matrix(groups):
    Ds, As, Ps = group_symbols()
    p = laplace_variable()
    G = transfer_matrix(nondimensional=True)
    Gp = paper_transfer_matrix()
    freqs = np.array([1e-3, 0.02, 0.3, 10.0])
    num = frequency_response(CYL, theta_special(*groups), freqs)
    sub = dict(zip((Ds, As, Ps), groups, strict=True))
    for i, f in enumerate(freqs):
        w = 2 * math.pi * f
        for k in range(4):
            sym = complex(sp.N(G[k].subs(sub).subs(p, sp.I * w), 20))
            paper = complex(sp.N(Gp[k].subs(sub).subs(p, sp.I * w), 20))
            assert num[i, k] == pytest.approx(sym, rel=1e-7)
            assert abs(num[i, k]) == pytest.approx(abs(paper), rel=1e-7)
    np.testing.assert_allclose(tf_gains(CYL, theta_special(*groups), freqs), np.abs(num))


def test_tf_gains_original_units_match_theorem1():
    # |G(jω)| in SI at ω = 2π f equals the nondimensional gain at f* = T_s f, scaled.
    from symhyd.models.hydraulic_cylinder.paper import numeric_scales

    th = FIGURE2_THETA
    sc = numeric_scales(th)
    fstar = np.array([0.01, 0.2, 3.0])
    g = frequency_response(CYL, th, fstar / sc["T_s"])
    g_star = frequency_response(CYL, theta_special(sc["Dstar"], sc["Astar"], sc["Pstar"]), fstar)
    M, D, L, Ap, Am, b, C, P = th
    out_scale = np.array([b, b, b * Ap, L]) / sc["U_s"]
    np.testing.assert_allclose(g / out_scale, g_star, rtol=1e-9)


def test_frequency_must_be_positive():
    with pytest.raises(ParameterError, match="frequencies"):
        tf_gains(CYL, theta_special(1, 1, 0.1), [0.0])


def test_statespace_for_control_engineers():
    control = pytest.importorskip("control")
    th = theta_special(6.0, 0.9, 0.07)
    sys = to_statespace(CYL, th)
    assert isinstance(sys, control.StateSpace)
    A, B, C, D = linear_matrices(CYL, th)
    np.testing.assert_allclose(sys.A, A)
    w = 2 * math.pi * np.array([0.02, 0.3])
    resp = sys(1j * w)  # (outputs, inputs, freqs)
    np.testing.assert_allclose(np.abs(resp[:, 0, :]).T, tf_gains(CYL, th, [0.02, 0.3]), rtol=1e-9)
