"""The one simulator: Theorem 1 in numbers, the power balance, options and bad input."""

import math

import numpy as np
import pytest

from symhyd.codegen import load_generated_rhs
from symhyd.models import get
from symhyd.models.hydraulic_cylinder.paper import numeric_scales
from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA, ParameterError, theta_special
from symhyd.numeric.functions import port_output_function
from symhyd.numeric.signals import constant, sine
from symhyd.numeric.simulation import natural_state_scale, simulate

CYL = get("cylinder")

RNG = np.random.default_rng(7)


def _paper_x0(theta):
    # Section IV-A's test initial state, typed from the paper: (0, 0, P/2, (A+/A-) P/2).
    M, D, L, Ap, Am, b, C, P = theta
    return np.array([0.0, 0.0, P / 2, Ap / Am * P / 2])


def _theorem1_pair(theta, fstar, tstar_end, **kw):
    """Original run x(t) and X_s x*(t/T_s) from the nondimensional run, same t* grid."""
    sc = numeric_scales(theta)
    Ts, Xs, Us = sc["T_s"], sc["X_s"], sc["U_s"]
    tstar = np.linspace(0.0, tstar_end, 2001)
    x0 = _paper_x0(theta)
    u_star = sine(0.01, fstar)
    orig = simulate(CYL, theta, x0, sine(0.01 * Us, fstar / Ts), Ts * tstar, **kw)
    th_sp = theta_special(sc["Dstar"], sc["Astar"], sc["Pstar"])
    nd = simulate(CYL, th_sp, x0 / Xs, u_star, tstar, **kw)
    return orig, nd, Xs


def _max_rel_error(orig, nd, Xs):
    assert orig.status == nd.status == "inside"
    back = nd.x * Xs
    scale = np.max(np.abs(orig.x), axis=0)
    return np.max(np.abs(orig.x - back), axis=0) / scale


def _random_theta():
    M = 10 ** RNG.uniform(0.5, 2.5)
    L = 10 ** RNG.uniform(-1.5, 0)
    Ap = 10 ** RNG.uniform(-4, -2.5)
    Am = Ap * RNG.uniform(0.6, 1.0)
    b = 10 ** RNG.uniform(8.5, 9.3)
    C = 10 ** RNG.uniform(-4.5, -3.5)
    P = b * RNG.uniform(0.005, 0.05)
    # D from a moderate D* so that the test signal keeps the state inside Ω.
    Dstar = RNG.uniform(0.5, 4.0)
    D = Dstar / math.sqrt(L / (M * b * Ap))
    return (M, D, L, Ap, Am, b, C, P)


@pytest.mark.parametrize("which", ["figure2", "random1", "random2"])
def test_theorem1_in_numbers(which):
    theta = FIGURE2_THETA if which == "figure2" else _random_theta()
    if which == "random2":
        theta = _random_theta()
    # Both runs are accurate to ~rtol; 1e-10 leaves the agreement at 1e-6 a wide margin
    # (at the default tolerances the two step sequences may differ near the 1e-6 level).
    orig, nd, Xs = _theorem1_pair(theta, 0.1, 40.0, rtol=1e-10, atol=1e-12)
    err = _max_rel_error(orig, nd, Xs)
    assert np.all(err <= 1e-6), err


def test_theorem1_without_covariant_error_weights():
    # With error weights that do not transform like the state (engineering units for the
    # original run, plain units for the nondimensional one) the steps differ; the states
    # must still agree to 1e-6 at tight tolerances (atol dominates for the small momentum).
    theta = FIGURE2_THETA
    sc = numeric_scales(theta)
    Ts, Xs, Us = sc["T_s"], sc["X_s"], sc["U_s"]
    tstar = np.linspace(0.0, 40.0, 801)
    x0 = _paper_x0(theta)
    orig = simulate(
        CYL,
        theta,
        x0,
        sine(0.01 * Us, 0.1 / Ts),
        Ts * tstar,
        rtol=1e-11,
        atol=1e-12,
        x_scale=[1e-3, 1e-1, 1e5, 1e5],
    )
    th_sp = theta_special(sc["Dstar"], sc["Astar"], sc["Pstar"])
    nd = simulate(
        CYL, th_sp, x0 / Xs, sine(0.01, 0.1), tstar, rtol=1e-11, atol=1e-15, x_scale=np.ones(4)
    )
    err = _max_rel_error(orig, nd, Xs)
    assert np.all(err <= 1e-6), err


def test_natural_scale_transforms_like_the_state():
    theta = FIGURE2_THETA
    sc = numeric_scales(theta)
    th_sp = theta_special(sc["Dstar"], sc["Astar"], sc["Pstar"])
    np.testing.assert_allclose(
        natural_state_scale(CYL, theta) / sc["X_s"], natural_state_scale(CYL, th_sp), rtol=1e-13
    )


def _paper_energy(theta, x):
    # H = p_m²/(2M) − V+(s)(b + p+) − V−(s)(b + p−), typed from the paper.
    M, D, L, Ap, Am, b, C, P = theta
    s, pm, pp, pn = x.T
    return pm**2 / (2 * M) - Ap * (L / 2 + s) * (b + pp) - Am * (L / 2 - s) * (b + pn)


def _paper_port_power(theta, x, u):
    # y u = b (Q− − Q+) with Bernoulli flows (2), typed from the paper.
    M, D, L, Ap, Am, b, C, P = theta
    pp, pn = x[:, 2], x[:, 3]
    Qp = np.where(u > 0, C * np.sqrt(np.clip(P - pp, 0, None)), C * np.sqrt(np.clip(pp, 0, None)))
    Qm = np.where(-u > 0, C * np.sqrt(np.clip(P - pn, 0, None)), C * np.sqrt(np.clip(pn, 0, None)))
    return b * (Qm - Qp) * u


def test_power_balance_along_a_trajectory():
    # dH/dt = −D v² + y u, with dH/dt from finite differences of the (typed) energy.
    th = theta_special(0.8, 0.7, 0.05)
    x0 = [0.0, 0.0, 0.025, 0.025 / 0.7]
    t = np.linspace(0.0, 60.0, 60001)
    sig = sine(0.02, 0.05)
    r = simulate(CYL, th, x0, sig, t, rtol=1e-11, atol=1e-13)
    assert r.exists
    H = _paper_energy(th, r.x)
    dHdt = np.gradient(H, t, edge_order=2)
    v = r.x[:, 1] / th[0]
    u = sig(t)
    power = -th[1] * v**2 + _paper_port_power(th, r.x, u)
    scale = np.max(np.abs(power))
    inner = slice(5, -5)
    # u changes sign (the valve kinks): compare away from the kinks pointwise, and the
    # integral everywhere.
    smooth = np.abs(u[inner]) > 1e-4
    assert np.max(np.abs(dHdt[inner] - power[inner])[smooth]) < 1e-5 * scale
    integral = np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t))
    assert abs((H[-1] - H[0]) - integral) < 1e-6 * scale * t[-1]
    # The model's own port output agrees with the typed one.
    y_model = np.array(
        [float(port_output_function(CYL)(r.x[k], u[k], th)) for k in range(0, 60001, 997)]
    )
    np.testing.assert_allclose(
        y_model * u[::997], _paper_port_power(th, r.x[::997], u[::997]), rtol=1e-9, atol=1e-14
    )


def test_callable_input_matches_named_signal():
    th = theta_special(2.0, 0.8, 0.05)
    x0 = [0.0, 0.0, 0.025, 0.025 / 0.8]
    t = np.linspace(0.0, 20.0, 401)
    named = simulate(CYL, th, x0, sine(0.01, 0.1), t)
    f = sine(0.01, 0.1)
    called = simulate(CYL, th, x0, lambda tt: float(f(tt)), t)
    # The callable is linear between grid points: O(h²) input error.
    err = np.max(np.abs(named.x - called.x), axis=0) / np.max(np.abs(named.x), axis=0)
    assert np.all(err < 1e-3)


def test_constant_and_number_inputs_agree():
    th = theta_special(2.0, 0.8, 0.05)
    x0 = [0.0, 0.0, 0.025, 0.025 / 0.8]
    t = np.linspace(0.0, 5.0, 51)
    a = simulate(CYL, th, x0, constant(0.003), t)
    b = simulate(CYL, th, x0, 0.003, t)
    np.testing.assert_array_equal(a.x, b.x)


@pytest.mark.parametrize("method, name", [("cvodes", "CVODES"), ("rosenbrock", "Rodas5P")])
def test_integrator_failure_is_reported(method, name):
    th = theta_special(2.0, 0.8, 0.05)
    r = simulate(
        CYL,
        th,
        [0.0, 0.0, 0.025, 0.03],
        sine(0.01, 0.1),
        np.linspace(0, 50, 3),
        max_steps=2,
        method=method,
    )
    assert r.status == "integrator_failure" and r.method == method
    assert name in r.message
    assert not np.isnan(r.x).any()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"boundary": "half-open"}, "boundary"),
        ({"backend": "fortran"}, "backend"),
        ({"rtol": -1.0}, "rtol"),
        ({"atol": 0.0}, "atol"),
        ({"max_steps": 0}, "max_steps"),
        ({"x_scale": [1, 1, 1]}, "x_scale"),
    ],
)
def test_bad_options_name_the_parameter(kwargs, match):
    th = theta_special(2.0, 0.8, 0.05)
    with pytest.raises(ParameterError, match=match):
        simulate(CYL, th, [0, 0, 0.02, 0.02], sine(0.01, 0.1), np.linspace(0, 1, 5), **kwargs)


def test_bad_theta_grid_state_and_signal():
    th = list(theta_special(2.0, 0.8, 0.05))
    bad = th.copy()
    bad[0] = -1.0
    with pytest.raises(ParameterError, match="M"):
        simulate(CYL, bad, [0, 0, 0.02, 0.02], 0.0, [0, 1])
    with pytest.raises(ParameterError, match="t_grid"):
        simulate(CYL, th, [0, 0, 0.02, 0.02], 0.0, [1, 0])
    with pytest.raises(ParameterError, match="x0"):
        simulate(CYL, th, [0, 0, 0.02], 0.0, [0, 1])
    with pytest.raises(ParameterError, match="frequency"):
        sine(0.01, 0.0)
    with pytest.raises(ParameterError, match="u must"):
        simulate(CYL, th, [0, 0, 0.02, 0.02], "sine", [0, 1])


def test_generated_backend_gives_the_same_trajectory():
    # The compiled generated right-hand side is a drop-in (same signature as `rhs`).
    try:
        load_generated_rhs()
    except Exception as exc:  # no compiler / generated code not built here
        pytest.skip(f"generated backend unavailable: {exc}")
    th = theta_special(0.0006, 0.5, 0.07)
    x0 = [0.0, 0.0, 0.035, 0.07]
    t = np.linspace(0, 5 / 0.3, 1001)
    # The same integrator on both right-hand sides (a Function backend runs CVODES).
    a = simulate(CYL, th, x0, sine(0.01, 0.3), t, method="cvodes")
    b = simulate(CYL, th, x0, sine(0.01, 0.3), t, backend=load_generated_rhs())
    assert b.method == "cvodes"
    assert a.escape_reason == b.escape_reason == "p_minus_high"
    assert b.escape_time == pytest.approx(a.escape_time, rel=1e-9)
    np.testing.assert_allclose(b.x, a.x, rtol=1e-9, atol=1e-12)
