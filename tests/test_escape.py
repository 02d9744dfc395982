"""Numerical existence: escape time and reason on cases with a known answer."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from symhyd.models import get
from symhyd.models.hydraulic_cylinder.parameters import theta_special
from symhyd.numeric.signals import sine
from symhyd.numeric.simulation import simulate

CYL = get("cylinder")
ESCAPE_REASONS = CYL.face_names

D_, A_, P_ = 0.2, 0.8, 1.0
TH = theta_special(D_, A_, P_)

# Closed valve (u ≡ 0) starts that leave through each pressure face.
CLOSED_VALVE = {
    "p_plus_low": [0.0, 0.5, 0.1, 0.3],
    "p_minus_high": [0.0, 0.5, 0.6, 0.9],
    "p_plus_high": [0.0, -0.5, 0.9, 0.6],
    "p_minus_low": [0.0, -0.5, 0.6, 0.1],
}


def _closed_valve_reference(x0, face):
    """Independent reference: with u ≡ 0, (3) integrates to
    p+* = p+*(0) − ln(1 + 2s*), p−* = p−*(0) − ln(1 − 2s*), leaving the 1-DOF ODE
    s̈ = −D ṡ + p+(s) − A p−(s); the face is reached where p± hits 0 or P."""
    s0, v0, pp0, pn0 = x0

    def rhs(t, y):
        s, v = y
        pp = pp0 - math.log(1 + 2 * s)
        pn = pn0 - math.log(1 - 2 * s)
        return [v, -D_ * v + pp - A_ * pn]

    # s at which the face is reached, from the closed-form pressures.
    s_face = {
        "p_plus_low": (math.exp(pp0) - 1) / 2,
        "p_plus_high": (math.exp(pp0 - P_) - 1) / 2,
        "p_minus_low": (1 - math.exp(pn0)) / 2,
        "p_minus_high": (1 - math.exp(pn0 - P_)) / 2,
    }[face]

    def event(t, y):
        return y[0] - s_face

    event.terminal = True
    sol = solve_ivp(rhs, (0, 20), [s0, v0], events=event, rtol=1e-12, atol=1e-14)
    return sol.t_events[0][0], s_face


@pytest.mark.parametrize("face", list(CLOSED_VALVE))
def test_closed_valve_escape_time_reason_and_invariant(face):
    x0 = CLOSED_VALVE[face]
    t = np.linspace(0.0, 20.0, 201)
    r = simulate(CYL, TH, x0, 0.0, t)
    assert r.status == "escaped" and r.escape_reason == face
    te_ref, s_face = _closed_valve_reference(x0, face)
    assert r.escape_time == pytest.approx(te_ref, rel=1e-6)
    # Root-found, not a grid point.
    assert np.min(np.abs(t - r.escape_time)) > 1e-4
    assert r.x_escape[0] == pytest.approx(s_face, abs=1e-7)
    # The invariant of the closed valve along the whole computed trajectory.
    s = r.x[:, 0]
    np.testing.assert_allclose(r.x[:, 2], x0[2] - np.log1p(2 * s), atol=1e-7)
    np.testing.assert_allclose(r.x[:, 3], x0[3] - np.log1p(-2 * s), atol=1e-7)
    assert np.all(np.isfinite(r.x)) and np.all(np.isfinite(r.y))


def _constant_velocity(u, Ds, As, Ps):
    """Exact solution of (3)(4) under a constant input: constant velocity v with constant
    pressures (ṗ± = 0, s̈ = 0), from the paper's flows (4):
    u > 0: v = u sqrt(P − p+), A v = u sqrt(p−); u < 0: v = u sqrt(p+),
    A v = u sqrt(P − p−); and p+ = A p− + D v. Solved for w = sqrt(p−) (u > 0) or
    w = sqrt(p+) (u < 0) by bracketing."""

    def state(w):
        if u > 0:
            pn = w * w
            v = u * w / As
            pp = As * pn + Ds * v
            return v, pp, pn, v - u * math.sqrt(max(Ps - pp, 0.0))
        pp = w * w
        v = u * w
        pn = (pp - Ds * v) / As
        return v, pp, pn, As * v - u * math.sqrt(max(Ps - pn, 0.0))

    hi = math.sqrt(Ps)
    w = brentq(lambda w: state(w)[3], 1e-12, hi * (1 - 1e-12), xtol=1e-15, rtol=1e-15)
    v, pp, pn, _ = state(w)
    return v, pp, pn


@pytest.mark.parametrize("u, face", [(0.01, "s_upper"), (-0.01, "s_lower")])
def test_constant_input_drives_s_to_the_end_at_the_computed_time(u, face):
    Ds, As, Ps = 1.0, 0.8, 0.5
    v, pp, pn = _constant_velocity(u, Ds, As, Ps)
    assert 0 < pp < Ps and 0 < pn < Ps
    s0 = 0.1
    t_ref = (0.5 - s0) / v if v > 0 else (-0.5 - s0) / v
    t = np.linspace(0.0, 1.7 * t_ref, 97)
    r = simulate(CYL, theta_special(Ds, As, Ps), [s0, v, pp, pn], u, t)
    assert r.status == "escaped" and r.escape_reason == face
    assert r.escape_time == pytest.approx(t_ref, rel=1e-6)
    assert np.all(np.isfinite(r.x))


def test_no_crash_on_each_of_the_six_faces():
    seen = set()
    for x0 in CLOSED_VALVE.values():
        r = simulate(CYL, TH, x0, 0.0, np.linspace(0, 20, 51))
        seen.add(r.escape_reason)
    for u in (0.01, -0.01):
        v, pp, pn = _constant_velocity(u, 1.0, 0.8, 0.5)
        r = simulate(
            CYL, theta_special(1.0, 0.8, 0.5), [0.0, v, pp, pn], u, np.linspace(0, 1e3, 11)
        )
        seen.add(r.escape_reason)
        assert np.all(np.isfinite(r.x)) and np.all(np.isfinite(r.y))
    assert seen == set(ESCAPE_REASONS)


def test_case_a_escapes_as_in_figure_4():
    # READING-NOTES §1: with x*(0) = (0, 0, P*/2, P*/(2A*)), CASE-a escapes through
    # s* -> +1/2 at t* ≈ 288 (f* = 0.001) and through p-* -> P* at t* ≈ 2.3 (f* = 0.3).
    Ds, As, Ps = 0.0006, 0.5, 0.07
    x0 = [0.0, 0.0, Ps / 2, Ps / (2 * As)]
    th = theta_special(Ds, As, Ps)
    r = simulate(CYL, th, x0, sine(0.01, 0.001), np.linspace(0, 5000, 10001))
    assert r.escape_reason == "s_upper" and 280 < r.escape_time < 300
    r = simulate(CYL, th, x0, sine(0.01, 0.3), np.linspace(0, 5 / 0.3, 1001))
    assert r.escape_reason == "p_minus_high" and 2.0 < r.escape_time < 2.6


def test_boundary_conventions_on_the_a_half_slice():
    Ds, As, Ps = 6.0, 0.5, 0.07
    x0 = [0.0, 0.0, Ps / 2, Ps / (2 * As)]  # p-*(0) = P*: on the closed boundary
    th = theta_special(Ds, As, Ps)
    t = np.linspace(0, 5 / 0.02, 501)
    closed = simulate(CYL, th, x0, sine(0.01, 0.02), t, boundary="closed")
    assert closed.status != "escaped" or closed.escape_time > 0
    for conv in ("open", "paper"):
        r = simulate(CYL, th, x0, sine(0.01, 0.02), t, boundary=conv)
        assert r.status == "escaped" and r.escape_time == 0.0
        assert r.escape_reason == "p_minus_high"
    # One ulp beyond P (as (A+/A-) P/2 can round) is still inside the closed Ω.
    x1 = list(x0)
    x1[3] = np.nextafter(Ps, 1.0)
    assert simulate(CYL, th, x1, sine(0.01, 0.02), t[:20]).status == "inside"


def test_escape_time_is_grid_independent():
    th = TH
    x0 = CLOSED_VALVE["p_plus_low"]
    times = [simulate(CYL, th, x0, 0.0, np.linspace(0, 20, n)).escape_time for n in (11, 137, 2001)]
    assert max(times) - min(times) < 1e-6 * times[0]


def test_constant_velocity_reference_is_self_consistent():
    # The reference itself: the steady state really is one (residuals of (3) vanish).
    Ds, As, Ps, u = 1.0, 0.8, 0.5, 0.01
    v, pp, pn = _constant_velocity(u, Ds, As, Ps)
    assert -Ds * v + pp - As * pn == pytest.approx(0, abs=1e-14)
    assert -v + u * math.sqrt(Ps - pp) == pytest.approx(0, abs=1e-14)
    assert v - u * math.sqrt(pn) / As == pytest.approx(0, abs=1e-14)
    v, pp, pn = _constant_velocity(-u, Ds, As, Ps)
    assert -Ds * v + pp - As * pn == pytest.approx(0, abs=1e-14)
    assert -v - u * math.sqrt(pp) == pytest.approx(0, abs=1e-14)
    assert v + u * math.sqrt(Ps - pn) / As == pytest.approx(0, abs=1e-14)
