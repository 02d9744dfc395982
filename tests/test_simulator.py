"""The prepared Simulator gives simulate()'s results, and many() gives N single calls.

The oracle is the direct path (``simulate_direct(..., method="rosenbrock")``: every check
and the integration on each call, nothing prepared), whose accuracy tests are those of
``simulate`` in tests/test_simulation.py and tests/test_compiled_integrator.py (plain
``simulate`` goes through a cached Simulator, so it is checked against the direct path
here too);
whose own accuracy tests live in tests/test_simulation.py and
tests/test_compiled_integrator.py; here the claim is identity: the same library, the same
parameter vector and grid, so bit-identical states, escape times and counts. ROBER's end
state is also checked against its literature value (Hairer & Wanner, Solving ODEs II,
§IV.10: y1(1e5) ≈ 1.7866e-2) so that the user model is integrated, not just reproduced.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from symhyd.errors import ParameterError
from symhyd.models import get
from symhyd.models.hydraulic_cylinder.parameters import theta_special
from symhyd.numeric import simulation
from symhyd.numeric.signals import constant, sine
from symhyd.numeric.simulate_direct import simulate_direct
from symhyd.numeric.simulation import simulate
from symhyd.numeric.simulator import Simulator
from symhyd.symbolic.phmodel import PortHamiltonianModel


def rober_model() -> PortHamiltonianModel:
    """ROBER as a user model: the reactions as the drift, a zero input column."""
    y1, y2, y3 = sp.symbols("y1 y2 y3", real=True)
    k1, k2, k3 = sp.symbols("k1 k2 k3", positive=True)
    Z = sp.zeros(3, 3)
    return PortHamiltonianModel(
        name="rober_test",
        states={y1: "1", y2: "1", y3: "1"},
        inputs={sp.Symbol("u", real=True): "1"},
        parameters={k1: "1/s", k2: "1/s", k3: "1/s"},
        H=sp.Integer(0),
        J=Z,
        R=Z,
        g=sp.zeros(3, 1),
        drift=sp.Matrix([-k1 * y1 + k3 * y2 * y3, k1 * y1 - k2 * y2**2 - k3 * y2 * y3, k2 * y2**2]),
    )


def same(a, b) -> None:
    """Bit-identical simulation results."""
    assert a.status == b.status
    assert a.message == b.message
    assert np.array_equal(a.t, b.t)
    assert np.array_equal(a.x, b.x)
    assert a.escape_time == b.escape_time
    assert a.escape_reason == b.escape_reason
    if a.x_escape is None:
        assert b.x_escape is None
    else:
        assert np.array_equal(a.x_escape, b.x_escape)
    assert (a.steps, a.rhs_evals) == (b.steps, b.rhs_evals)
    assert a.theta == b.theta


# (D*, A*, P*, f*) on [0, 400]: inside, escape through p_plus_low (t* ~ 4), at the wall
# s_upper (t* ~ 377), a start on the boundary (A* = 0.5: p-*(0) = P*; inside for the closed
# convention, an escape at t = 0 for the open one).
POINTS = [
    (1.0, 0.8, 0.07, 0.1),
    (0.0006, 0.6, 1.4e-5, 0.1),
    (6.721, 0.55, 0.049, 0.001),
    (1.0, 0.5, 0.07, 0.1),
]
GRID = np.linspace(0.0, 400.0, 801)


@pytest.mark.parametrize("boundary", ["closed", "open"])
def test_call_equals_simulate_on_the_cylinder(boundary):
    model = get("cylinder")
    t = GRID
    sim = Simulator(model, t, boundary=boundary)
    reasons = []
    for D, A, P, f in POINTS:
        th, x0, u = theta_special(D, A, P), (0.0, 0.0, P / 2, P / (2 * A)), sine(0.01, f)
        ref = simulate_direct(model, th, x0, u, t, boundary=boundary, method="rosenbrock")
        same(sim(th, x0, u), ref)
        same(sim(np.array(th), np.array(x0), u), ref)  # the fast path
        reasons.append(ref.escape_reason)
    assert reasons[:3] == [None, "p_plus_low", "s_upper"]
    assert reasons[3] == (None if boundary == "closed" else "p_minus_high")


def test_start_outside_and_bad_input():
    model = get("cylinder")
    t = np.linspace(0.0, 10.0, 11)
    sim = Simulator(model, t)
    th, x0 = theta_special(1.0, 0.8, 0.07), (0.0, 0.0, 0.08, 0.04)  # p+ > P*
    r = sim(th, x0, constant(0.0))
    same(r, simulate_direct(model, th, x0, constant(0.0), t, method="rosenbrock"))
    assert r.status == "escaped" and r.escape_time == 0.0 and r.escape_reason == "p_plus_high"
    with pytest.raises(ParameterError, match="x0"):
        sim(th, (0.0, 0.0, 0.03), 0.0)
    with pytest.raises(ParameterError):
        sim(np.array([1.0, -1.0, 1, 1, 0.8, 1, 1, 0.07]), x0, 0.0)
    with pytest.raises(ParameterError, match="rtol"):
        Simulator(model, t, rtol=2.0)
    with pytest.raises(ParameterError, match="named signal"):
        sim(th, x0, lambda tt: 0.0)


def test_many_equals_single_calls_with_mixed_outcomes():
    model = get("cylinder")
    sim = Simulator(model, GRID)
    pts = POINTS + [(1.0, 0.8, 0.08, 0.1)]
    ths = np.array([theta_special(D, A, P) for D, A, P, _ in pts])
    x0s = np.array([(0.0, 0.0, P / 2, P / (2 * A)) for _, A, P, _ in pts])
    x0s[-1, 2] = 0.09  # outside Ω at the start
    us = [sine(0.01, f) for *_, f in pts]
    for lanes in (1, 2, 3, 4):
        b = sim.many(ths, x0s, us=us, lanes=lanes)
        assert len(b) == len(pts)
        for i in range(len(pts)):
            one = sim(ths[i], x0s[i], us[i])
            same(b.result(i), one)
            assert b.status[i] == one.status
            assert np.array_equal(b.x[i, : b.n_in[i]], one.x)
            assert np.all(np.isnan(b.x[i, b.n_in[i] :]))
            assert b.steps[i] == one.steps
            assert (np.isnan(b.escape_time[i]) and one.escape_time is None) or (
                b.escape_time[i] == one.escape_time
            )
    assert b.status[-1] == "escaped" and b.escape_time[-1] == 0.0


def test_one_instance_in_any_order_of_calls_equals_the_direct_path():
    # A call writes the input (signal numbers, breakpoints) into its buffer only when
    # it changes, and many() writes over that buffer: single calls with a repeated u,
    # a changed u, a NaN or infinite θ in between, and single calls after many() must
    # each give what the direct path gives for that call alone.
    model = get("cylinder")
    t = np.linspace(0.0, 100.0, 201)
    sim = Simulator(model, t)
    th, x0 = np.array(theta_special(1.0, 0.8, 0.07)), np.array((0.0, 0.0, 0.035, 0.04375))
    u1, u2 = sine(0.01, 0.1), sine(0.03, 0.3)
    bad = th.copy()
    for v in (np.nan, np.inf, -1.0):
        bad[1] = v
        with pytest.raises(ParameterError):
            sim(bad, x0, u1)
    for u in (u1, u1, u2, u1, "many", u2, u2, "many", u1):
        if u == "many":
            sim.many(np.array([th, th]), x0, us=[u2, u1])
            continue
        same(sim(th, x0, u), simulate_direct(model, th, x0, u, t, method="rosenbrock"))


def test_rober_user_model_equals_simulate_and_the_literature():
    model = rober_model()
    t = np.linspace(0.0, 1e5, 1000)
    sim = Simulator(model, t, rtol=1e-8, atol=1e-8)
    th, x0 = (0.04, 3e7, 1e4), (1.0, 0.0, 0.0)
    r = sim(th, x0, 0.0)
    same(r, simulate_direct(model, th, x0, 0.0, t, rtol=1e-8, atol=1e-8, method="rosenbrock"))
    assert r.status == "inside"
    assert r.x[-1, 0] == pytest.approx(1.7866e-2, rel=1e-4)
    assert np.allclose(r.x.sum(axis=1), 1.0, atol=1e-7)  # mass conservation
    b = sim.many(np.tile(th, (3, 1)), x0, 0.0)
    for i in range(3):
        same(b.result(i), r)


def test_plain_simulate_goes_through_a_cached_simulator():
    # simulate() with the compiled method takes the prepared path: one Simulator per
    # (model, grid, options), reused by the next call with other θ, x0 or u; its results
    # are the direct path's, bit for bit, for every outcome (inside, escapes, a start on
    # the boundary under either convention).
    model = get("cylinder")
    simulation._SIMULATORS.clear()
    for boundary in ("closed", "open"):
        for D, A, P, f in POINTS:
            th, x0, u = theta_special(D, A, P), (0.0, 0.0, P / 2, P / (2 * A)), sine(0.01, f)
            r = simulate(model, th, x0, u, GRID, boundary=boundary)
            assert r.method == "rosenbrock"
            same(r, simulate_direct(model, th, x0, u, GRID, boundary=boundary, method="rosenbrock"))
    assert len(simulation._SIMULATORS) == 2  # one per boundary convention
    # Another grid, other options: other Simulators; a callable input: CVODES, direct.
    simulate(model, theta_special(1.0, 0.8, 0.07), (0, 0, 0.035, 0.04375), 0.0, GRID[:11])
    assert len(simulation._SIMULATORS) == 3
    r = simulate(
        model, theta_special(1.0, 0.8, 0.07), (0, 0, 0.035, 0.04375), lambda t: 0.0, GRID[:11]
    )
    assert r.method == "cvodes" and r.status == "inside"
    # Bad arguments keep their one-line errors on the prepared path.
    with pytest.raises(ParameterError, match="rtol"):
        simulate(model, theta_special(1.0, 0.8, 0.07), (0, 0, 0.035, 0.04375), 0.0, GRID, rtol=2)
    with pytest.raises(ParameterError, match="x0"):
        simulate(model, theta_special(1.0, 0.8, 0.07), (0, 0, 0.035), 0.0, GRID)
