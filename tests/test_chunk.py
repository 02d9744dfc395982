"""The whole experiment in C (symhyd.paper.experiment.chunk) against the Python path.

Independent truth: the established path — simulate() (compiled integration, dense grid
output), the exact linear response by expm doubling (scipy) and the numpy FIT — run
on the same points. Acceptance of issue 14: identical existence and escape faces,
escape times within 1e-6 relative, FITs within 0.05 points.
"""

import math

import numpy as np
import pytest

from symhyd.errors import ParameterError
from symhyd.paper.experiment.chunk import run_chunk

# A sample of the paper's grid: escapes through both walls and pressure faces, and stays.
POINTS = [
    (1.0, 0.8, 0.07, 10.0),
    (0.0006, 0.5, 0.07, 0.001),
    (0.006, 0.5, 0.7, 0.03),
    (0.06, 0.9, 7.0, 0.3),
    (6.0, 0.2, 0.07, 1.0),
    (0.6, 0.7, 70.0, 0.003),
    (0.0006, 1.0, 0.7, 0.1),
    (60.0, 0.4, 7.0, 3.0),
]
OPTS = {"amplitude": 0.01, "periods": 5.0}  # the other options: the simulator's defaults


def _python_path(D, A, P, f, method="rosenbrock", representation="nondimensional"):
    # The paper's point through Python: the generic experiment on the cylinder's card
    # (symhyd.paper.experiment.point.run_point's CVODES route), its simulator result kept.
    from symhyd.experiment.card_point import _simulate_point, run_generic_point
    from symhyd.models import get_card
    from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA
    from symhyd.numeric.fit import FIT_KEYS

    card = get_card("cylinder")
    values = {"D": D, "A-": A, "P": P}
    opts = {"amplitude": 0.01, "periods": 5.0, "method": method}
    opts.update(representation=representation, base_theta=FIGURE2_THETA)
    sim = _simulate_point(card, values, f, **opts).sim
    r = run_generic_point(card, values, f, **opts)
    fits = dict(zip(FIT_KEYS, (r.fit[k] for k in card.fit_output_names), strict=True))
    return sim, fits, r.escape_time


# "cvodes": an independent integrator (SUNDIALS' BDF, its own step control and event
# location), so that a change of the compiled integrator's numerics cannot pass unseen.
@pytest.mark.parametrize("method", ["rosenbrock", "cvodes"])
def test_chunk_matches_the_python_path(method):
    r = run_chunk(POINTS, **OPTS)
    n_escape = 0
    for i, p in enumerate(POINTS):
        sim, fits, te = _python_path(*p, method=method)
        assert bool(r.exists[i]) == sim.exists, p
        assert r.escape_reason(i) == sim.escape_reason, p
        if te is not None:
            n_escape += 1
            assert abs(r.escape_time[i] - te) <= 1e-6 * te, p
        for k, v in fits.items():
            w = r.fit_dict(i)[k]
            assert (math.isnan(v) and math.isnan(w)) or abs(w - v) < 0.05, (p, k, v, w)
        assert r.n_fit[i] == len(sim.t)
    assert n_escape >= 3  # the sample exercises the escape path


def test_chunk_keeps_states_on_request_and_they_match():
    p = POINTS[1]
    r = run_chunk([p], keep_states=True, **OPTS)
    sim, _, _ = _python_path(*p)
    assert r.x.shape == sim.x.shape
    np.testing.assert_allclose(r.x, sim.x, rtol=1e-9, atol=1e-12)
    assert r.x_hat.shape == r.x.shape
    # x̂(0) = x(0) (the paper's start of the linearized model)
    np.testing.assert_array_equal(r.x_hat[0], r.x[0])


def test_chunk_rejects_bad_points():
    from symhyd.errors import ParameterError

    with pytest.raises(ParameterError, match="A\\*"):
        run_chunk([(1.0, 1.5, 0.07, 1.0)], **OPTS)
    with pytest.raises(ParameterError, match="f\\*"):
        run_chunk([(1.0, 0.5, 0.07, -1.0)], **OPTS)
    with pytest.raises(ParameterError, match="keep_states"):
        run_chunk(POINTS[:2], keep_states=True, **OPTS)


def test_chunk_clocks_each_point_inside_the_call():
    # The per-point C clock (benchmarks' in-chunk cost) is positive and, summed, cannot
    # exceed the wall time of the call that contains it.
    import time

    t0 = time.perf_counter()
    r = run_chunk(POINTS[:3], **OPTS)
    wall = time.perf_counter() - t0
    assert np.all(r.c_seconds > 0)
    assert float(np.sum(r.c_seconds)) <= wall


def test_chunk_in_the_original_representation_matches_cvodes_and_theorem_1():
    # The original representation runs the general model functions in SI units in the
    # same C loop. Independent truths: CVODES on the Python path in SI units (existence,
    # faces, t*_e within 1e-6, FITs within 0.05), and Theorem 1 (the nondimensional
    # chunk gives the same experiment in t*).
    r = run_chunk(POINTS, representation="original", **OPTS)
    rn = run_chunk(POINTS, **OPTS)
    for i, p in enumerate(POINTS):
        sim, fits, te = _python_path(*p, method="cvodes", representation="original")
        assert bool(r.exists[i]) == sim.exists == bool(rn.exists[i]), p
        assert r.escape_reason(i) == sim.escape_reason == rn.escape_reason(i), p
        if te is not None:
            assert abs(r.escape_time[i] - te) <= 1e-6 * te, p
            assert abs(r.escape_time[i] - rn.escape_time[i]) <= 1e-6 * te, p
        for k, v in fits.items():
            w, wn = r.fit_dict(i)[k], rn.fit_dict(i)[k]
            if math.isnan(v):
                assert math.isnan(w) and math.isnan(wn), (p, k)
            else:
                assert abs(w - v) < 0.05 and abs(w - wn) < 0.05, (p, k, v, w, wn)
        assert r.n_fit[i] == len(sim.t) == rn.n_fit[i]
    with pytest.raises(ParameterError, match="representation"):
        run_chunk(POINTS[:1], representation="physical", **OPTS)


def test_several_lanes_give_the_same_numbers_as_one():
    # ros_experiment integrates up to four points at a time, their steps computed
    # together (ros_steps). Each lane's arithmetic is that of a point alone, so the
    # results must be the same numbers, bit for bit, whatever the grouping: one point
    # after the other (lanes=1), and the points 2, 3 and 4 at a time in two different
    # orders (every point then has other partners, and escapes end lanes at different
    # steps, so the lanes still stepping run in groups of every size).
    one = run_chunk(POINTS, lanes=1, **OPTS)
    for lanes in (2, 3, 4):
        for order in (list(range(len(POINTS))), [3, 0, 7, 1, 5, 2, 6, 4]):
            many = run_chunk([POINTS[i] for i in order], lanes=lanes, **OPTS)
            names = ("status", "escape_face", "escape_time", "x_escape", "fit", "n_fit", "steps")
            for name in (*names, "rhs_evals"):
                a, b = getattr(one, name)[order], getattr(many, name)
                assert np.array_equal(a, b, equal_nan=True), (name, lanes, order)
    # Each point that ran (x(0) inside Omega) has its share of the clock.
    ran = np.isfinite(one.c_seconds[order])
    assert ran.sum() >= 6 and np.array_equal(ran, np.isfinite(many.c_seconds))
    assert np.all(many.c_seconds[ran] > 0)
    with pytest.raises(ParameterError, match="lanes"):
        run_chunk(POINTS[:1], lanes=5, **OPTS)


def test_the_stage_functions_are_the_rhs_with_the_signal_apart():
    # The compiled stages call rhs_u(z, input(tau, p), p) instead of rhs(z, tau, p): the
    # same casadi expressions with the input as an argument. Independent truth: the
    # Sine's own formula u = A sin(omega t + phi), t = t0 + tau T, fed to rhs_u, gives
    # rhs exactly, at random states, times and parameters.
    from symhyd.numeric.rosenbrock.source import model_functions
    from symhyd.paper.experiment.chunk import _problem

    problem = _problem()
    mf = model_functions(problem)
    lay = problem.layout
    rng = np.random.default_rng(3)
    for _ in range(20):
        z = rng.uniform(0.1, 0.9, problem.n_x)
        tau = float(rng.uniform(0, 1))
        p = rng.uniform(0.5, 2.0, lay.size)
        p[lay.eps], p[lay.freeze] = 1e-9, 1.0
        a, w, phi = p[lay.signal]
        u = a * math.sin(w * (p[lay.t0] + tau * p[lay.T]) + phi)
        assert abs(float(mf.input(tau, p)) - u) <= 1e-15 * max(1.0, abs(u))
        f = np.array(mf.rhs(z, tau, p)).ravel()
        fu = np.array(mf.rhs_u(z, mf.input(tau, p), p)).ravel()
        assert np.array_equal(f, fu), (f, fu)
