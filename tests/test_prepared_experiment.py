"""The prepared Experiment gives run_chunk's results bit for bit, and run_point uses it.

The oracle is the chunk path (``run_points_compiled`` -> ``run_chunk``), which the sweep
runs and whose accuracy against CVODES and the original representation is checked in
tests/test_chunk.py and benchmarks/bench_sweep.py; the claim here is identity (the same C
experiment with the same numbers in), over inside points, escapes through pressure faces
and walls, starts on and outside the boundary, both boundary conventions and a custom
fit step and tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest

from symhyd.models.hydraulic_cylinder.parameters import ParameterError
from symhyd.paper.experiment.point import run_point, run_points_compiled, uses_compiled_experiment
from symhyd.paper.experiment.prepared import Experiment, experiment_for

pytestmark = pytest.mark.skipif(
    not uses_compiled_experiment(), reason="no C compiler: run_point runs CVODES"
)

POINTS = [
    (1.0, 0.8, 0.07, 10.0),  # inside
    (0.0006, 0.6, 1.4e-5, 0.1),  # escapes through p_plus_low
    (6.721, 0.55, 0.049, 0.001),  # escapes at the wall s_upper
    (1.0, 0.5, 0.07, 0.1),  # starts on the boundary (open convention: outside)
    (0.0006, 0.5, 0.07, 0.001),  # CASE-a: on the boundary, escapes at t* ~ 288 (closed)
    (0.0006, 0.9, 0.035, 0.02),
    (3.3606, 0.75, 0.014, 0.3),
    (8.9606, 1.0, 0.0630, 0.5),
]


def record(r) -> dict:
    d = r.as_dict()
    d.pop("wall_time")
    d.pop("timings")
    return d


@pytest.mark.parametrize(
    "options",
    [{}, {"boundary": "open"}, {"rtol": 1e-7, "atol": 1e-9, "fit_step": 0.01}],
)
def test_experiment_equals_the_chunk_path(options):
    exp = Experiment(**options)
    # All prepared calls first (nothing left in shared buffers by the chunk path), then
    # the chunk path.
    mine = [record(exp(*pt)) for pt in POINTS]
    again = [record(exp(pt)) for pt in POINTS]
    for pt, a, b in zip(POINTS, mine, again, strict=True):
        ref = record(run_points_compiled([pt], **options)[0])
        assert a == ref
        assert b == ref
    if options.get("boundary") == "open":
        assert mine[3]["escape_time"] == 0.0  # the start on the boundary is outside


def test_run_point_uses_the_prepared_experiment_and_equals_it():
    reasons = set()
    for pt in POINTS:
        r = run_point(*pt)
        assert record(r) == record(run_points_compiled([pt])[0])
        assert record(r) == record(experiment_for()(pt))
        reasons.add(r.escape_reason)
    assert {None, "p_plus_low", "s_upper"} <= reasons
    assert experiment_for() is experiment_for()


def test_numpy_floats_and_ints_give_the_same_point():
    # The fast path (floats at a prepared f*) and the checked path agree.
    exp = Experiment()
    pt = POINTS[1]
    ref = record(exp(pt))
    assert record(exp(*map(np.float64, pt))) == ref
    assert record(exp(np.array(pt))) == ref
    r = record(exp(1, 0.8, 0.07, 10))
    assert r == record(exp(1.0, 0.8, 0.07, 10.0))
    assert type(r["Dstar"]) is float and type(r["freq"]) is float


def test_bad_input_is_named():
    exp = Experiment()
    with pytest.raises(ParameterError, match="A\\*"):
        exp(1.0, 1.5, 0.07, 10.0)
    with pytest.raises(ParameterError, match="freq"):
        exp(1.0, 0.8, 0.07, -1.0)
    with pytest.raises(ParameterError, match="bool"):
        exp(True, 0.8, 0.07, 1.0)
    exp(1.0, 0.8, 0.07, 10.0)  # f* = 10 prepared: the fast path still refuses
    with pytest.raises(ParameterError, match="bool"):
        exp(1.0, 0.8, np.bool_(True), 10.0)
    with pytest.raises(ParameterError, match="A\\*"):
        exp(1.0, float("nan"), 0.07, 10.0)
    with pytest.raises(ParameterError, match="rtol"):
        Experiment(rtol=0.0)
    with pytest.raises(ParameterError, match="boundary"):
        Experiment(boundary="half")


def test_original_representation_runs_the_chunk_path():
    exp = Experiment(representation="original")
    pt = POINTS[0]
    r = exp(pt)
    assert record(r) == record(run_points_compiled([pt], representation="original")[0])
    assert r.representation == "original"
    assert np.isfinite(r.fit["s"])


# ---- the prepared experiment of any card (symhyd.experiment.prepared) -----------------


def _msd_card(load: bool = False):
    """m q'' + c q' + k q = F (- F0 with ``load``), |q| < L, declared here as a user
    would: one group c* (and F0*)."""
    import sympy as sp

    import symhyd as sh
    from symhyd.models.card import ModelCard

    m, c, k, L, F0 = sp.symbols("m c k L F0", positive=True)
    q, p, F = sp.symbols("q p F", real=True)
    parameters = {m: "kg", c: "N*s/m", k: "N/m", L: "m"} | ({F0: "N"} if load else {})
    model = sh.PortHamiltonianModel(
        name="msd_loaded" if load else "msd_prepared",
        states={q: "m", p: "kg*m/s"},
        inputs={F: "N"},
        parameters=parameters,
        H=p**2 / (2 * m) + k * q**2 / 2,
        J=sp.Matrix([[0, 1], [-1, 0]]),
        R=sp.diag(0, c),
        g=sp.Matrix([0, 1]),
        drift=sp.Matrix([0, -F0]) if load else None,
        domain={"q_upper": L - q, "q_lower": L + q},
        outputs={"q": (q, "m"), "v": (p / m, "m/s")},
    )
    return ModelCard(model, unity=("m", "k", "L"), amplitude=0.5)


def _row(a, j, keys) -> dict:
    return {
        "exists": bool(a.exists[j]),
        "escape_time": float(a.escape_time[j]),
        "escape_reason": str(a.escape_reason[j]),
        "fit": dict(zip(keys, a.fit[j].tolist(), strict=True)),
        "steps": int(a.steps[j]),
        "rhs_evals": int(a.rhs_evals[j]),
        "status": int(a.status[j]),
        "n_fit": int(a.n_fit[j]),
        "fit_step": float(a.fit_step[j]),
        "message": str(a.message[j]),
    }


def _same(r, ref: dict) -> bool:
    """Every entry exactly (NaN equal to NaN)."""
    for k, v in ref.items():
        mine = getattr(r, k)
        if k == "fit":
            if list(mine) != list(v) or not np.array_equal(
                list(mine.values()), list(v.values()), equal_nan=True
            ):
                return False
        elif k == "escape_time":
            if not np.array_equal([mine], [v], equal_nan=True):
                return False
        elif mine != v or type(mine) is not type(v):
            return False
    return True


def _check_card(card, points, **options):
    from symhyd.experiment.generic_points import compiled_points
    from symhyd.experiment.prepared import PreparedExperiment

    exp = PreparedExperiment(card, **options)
    keys = card.fit_output_names
    mine = [exp(v, f) for v, f in points]
    again = [exp(v, f) for v, f in points]
    out = []
    for (v, f), a, b in zip(points, mine, again, strict=True):
        ref = _row(compiled_points(card, [(v, f)], options), 0, keys)
        assert _same(a, ref), (v, f, a, ref)
        assert _same(b, ref), (v, f, b, ref)
        out.append(a)
    return out


def test_prepared_user_model_equals_compiled_points_and_fits_exactly():
    card = _msd_card()
    # Inside, escapes through either face at resonance, a group at 0 (compiled_points'
    # own path), another tolerance and grid step.
    pts = [({"c": 0.5}, 0.05), ({"c": 0.05}, 1 / (2 * np.pi)), ({"c": 0.3}, 0.5), ({"c": 0.0}, 0.2)]
    rs = _check_card(card, pts)
    assert rs[0].exists and not rs[1].exists
    assert rs[1].escape_reason in ("q_upper", "q_lower")
    # Independent truth: the linearization of a linear model is the model (FIT 100 %).
    for r in rs:
        assert all(abs(v - 100.0) < 1e-4 for v in r.fit.values()), r.fit
    _check_card(card, pts[:3], rtol=1e-7, atol=1e-9, fit_step=0.01, boundary="open")


def test_an_affine_linearization_is_left_to_compiled_points():
    """A constant load F0 makes the linearization affine (c = f(x_op) - A x_op = -F0 in
    p'): the fused function's bounds on max |c| put it above the test's bound, so the
    point runs compiled_points itself; without the load they put it below."""
    from symhyd.experiment.prepared import PreparedExperiment

    card, base = _msd_card(load=True), _msd_card()
    pts = [({"c": 0.5, "F0": 0.01}, 0.05), ({"c": 0.2, "F0": 0.3}, 0.5)]
    _check_card(card, pts)
    for model_card, values, exact in ((card, pts[0][0], False), (base, {"c": 0.5}, True)):
        exp = PreparedExperiment(model_card)
        exp(values, 0.05)
        core = exp._core
        hi, lo, b_max = core.affine.tolist()
        nz = core.nz
        c = core.f_op - core.A.reshape(nz, nz).T @ core.x_op
        assert lo <= np.abs(c).max() <= hi
        bound = 1e-9 * exp.amplitude * b_max
        assert (hi <= bound) if exact else (lo > bound)
        assert exp._exact(core) is exact


def test_prepared_library_cards_equal_compiled_points():
    from symhyd.models import get_card

    cyl = get_card("cylinder")
    pts = [({"D": d, "A-": a, "P": p}, f) for d, a, p, f in POINTS]
    rs = _check_card(cyl, pts)
    # The paper's Experiment gives the same numbers (its own cached functions).
    exp = Experiment()
    for r, pt in zip(rs, POINTS, strict=True):
        e = exp(pt)
        assert e.steps == r.steps and e.rhs_evals == r.rhs_evals
        assert np.array_equal(list(e.fit.values()), list(r.fit.values()), equal_nan=True)
    spring = get_card("cylinder-spring-load")
    _check_card(
        spring,
        [
            ({"D": 2.0, "A-": 0.8, "P": 0.05, "K": k}, f)
            for k, f in ((0.5, 0.3), (0.0, 0.3), (2.0, 10.0))
        ],
    )
