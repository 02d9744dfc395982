"""The paper's experiment at many points in one C call: :func:`run_points_compiled`.

The chunk is the experiment of any model (:func:`symhyd.experiment.generic_points.compiled_points`)
on the cylinder's card; each point's result is the one :func:`symhyd.paper.experiment.point.run_point`
gives alone.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from symhyd.experiment.point_result import PointResult
from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA, validate_groups
from symhyd.numeric.defaults import (
    DEFAULT_ATOL,
    DEFAULT_BOUNDARY_TOL,
    DEFAULT_RTOL,
    boundary_eps,
)
from symhyd.numeric.defaults import check_positive as _check_positive
from symhyd.paper.experiment.settings import DEFAULT_AMPLITUDE, DEFAULT_PERIODS
from symhyd.paper.experiment.setup import _reject_bools, check_time_grid

__all__ = ["CompiledChunk", "compiled_chunk", "run_points_compiled"]


def run_points_compiled(points, **options) -> list[PointResult]:
    """:func:`run_point` (compiled path) at every (D*, A*, P*, f*) of ``points``, in one C call.

    The generic chunk on the cylinder's card runs the points; each point's result is
    the one :func:`run_point` gives alone (the C loop runs the points independently).
    ``wall_time`` of a point: its experiment clocked in C plus an equal share of the
    call's Python (validation, set-up, result objects), so the chunk's wall time is
    the sum over its points. Options (``amplitude``, ``periods``, ``rtol``, ``atol``,
    ``boundary``, ``boundary_tol``, ``fit_step``, ``representation``, ``base_theta``)
    as :func:`run_point`; :func:`compiled_chunk` holds their defaults.
    """
    run = compiled_chunk(points, **options)
    r, walls = run.result, run.wall_time
    reasons = r.escape_reasons()
    out = []
    for i, (D, A, P, f) in enumerate(r.points.tolist()):
        te = r.escape_time[i]
        wall = float(walls[i])
        out.append(
            PointResult(
                Dstar=float(D),
                Astar=float(A),
                Pstar=float(P),
                freq=float(f),
                exists=bool(r.exists[i]),
                escape_time=None if math.isnan(te) else float(te),
                escape_reason=reasons[i] or None,
                fit=r.fit_dict(i),
                steps=int(r.steps[i]),
                rhs_evals=int(r.rhs_evals[i]),
                wall_time=wall,
                status=r.status_name(i),
                message=r.messages[i],
                representation=run.representation,
                boundary=run.boundary,
                n_fit=int(r.n_fit[i]),
                fit_step=float(r.fit_step[i]),
                timings={"experiment": wall},
            )
        )
    return out


@dataclass(frozen=True)
class CompiledChunk:
    """The result of :func:`compiled_chunk`.

    Attributes
    ----------
    result : ChunkResult
        :func:`symhyd.paper.experiment.chunk.run_chunk`'s arrays, one entry a point.
    wall_time : ndarray
        [s] per point: its experiment clocked in C plus an equal share of the call's
        Python (validation, set-up).
    boundary, representation : str
        The conventions the chunk ran with (defaults resolved).
    """

    result: object
    wall_time: np.ndarray
    boundary: str
    representation: str


def check_points(points, amplitude, periods, fit_step):
    """The paper's points (D*, A*, P*, f*) and options checked (one line naming a value out
    of range): ``(points, amplitude, periods, fit_step)``."""
    from symhyd.numeric import fit as _fit  # (the parameter fit_step shadows the function)

    amp = _check_positive("amplitude", amplitude)
    per = _check_positive("periods", periods)
    h = None if fit_step is None else _check_positive("fit_step", fit_step)
    pts = []
    for Dstar, Astar, Pstar, freq in points:
        _reject_bools(Dstar=Dstar, Astar=Astar, Pstar=Pstar, freq=freq)
        D, A, P = validate_groups(Dstar, Astar, Pstar)
        f = _check_positive("freq (f*)", freq)
        # The C loop streams the grid, but its length still bounds the run time: same limit.
        check_time_grid(per / f / (_fit.fit_step(f) if h is None else h))
        pts.append((D, A, P, f))
    return pts, amp, per, h


def check_options(boundary, boundary_tol, rtol, atol):
    """The simulator's options checked, defaults resolved: ``(boundary, boundary_tol,
    rtol, atol)``."""
    boundary = "closed" if boundary is None else boundary
    tol = _check_positive(
        "boundary_tol", DEFAULT_BOUNDARY_TOL if boundary_tol is None else boundary_tol, 0.5
    )
    rtol = _check_positive("rtol", DEFAULT_RTOL if rtol is None else rtol, 1.0)
    atol = _check_positive("atol", DEFAULT_ATOL if atol is None else atol)
    boundary_eps(boundary, tol)  # an unknown convention: its one-line error
    return boundary, tol, rtol, atol


def compiled_chunk(
    points,
    *,
    amplitude=DEFAULT_AMPLITUDE,
    periods=DEFAULT_PERIODS,
    rtol=None,
    atol=None,
    boundary=None,
    boundary_tol=None,
    fit_step=None,
    representation="nondimensional",
    base_theta=FIGURE2_THETA,
):
    """The chunk of :func:`run_points_compiled` as arrays: no result object per point.

    Returns
    -------
    CompiledChunk
    """
    t_start = time.perf_counter()
    pts, amp, per, h = check_points(points, amplitude, periods, fit_step)
    boundary, tol, rtol, atol = check_options(boundary, boundary_tol, rtol, atol)
    t_checked = time.perf_counter()
    # The experiment of any card, on the cylinder's: one chunk path for the paper's sweep
    # and every other model's (the same numbers: tests/test_paper_sweep_reference.py).
    r, wall = _generic_chunk(
        pts, amplitude=amp, periods=per, rtol=rtol, atol=atol, boundary=boundary,
        boundary_tol=tol, fit_step=h, representation=representation, base_theta=base_theta,
    )  # fmt: skip
    # The checks above, shared by the points as the chunk's own Python is.
    return CompiledChunk(
        r, wall + (t_checked - t_start) / max(len(pts), 1), boundary, representation
    )


def _generic_chunk(pts, **options):
    """The points (D*, A*, P*, f*) through the generic experiment on the cylinder's card, as a
    :class:`~symhyd.paper.experiment.chunk.ChunkResult` (``x_escape`` not kept: NaN) and the
    wall time [s] of each point.

    The card's stored plan (:func:`~symhyd.experiment.card_plan.library_plan`) runs them
    where it can, so that a warm worker builds no card and imports no sympy; the card's
    own path (the same numbers) runs the rest.
    """
    from symhyd.experiment.card_plan import library_plan
    from symhyd.experiment.plan_points import plan_points
    from symhyd.paper.experiment.chunk import ChunkResult
    from symhyd.paper.experiment.setup import MODEL

    plan = library_plan(MODEL, _card_plan)
    # The paper's point is (D*, A*, P*): the card's groups in their order.
    points = [(dict(zip(plan.groups, p[:3], strict=True)), p[3]) for p in pts]
    a = plan_points(plan, points, options, _problem)
    if a is None:
        from symhyd.experiment.generic_points import compiled_points
        from symhyd.models import get_card

        a = compiled_points(get_card(MODEL), points, options)
    names = plan.face_names
    face = np.array([names.index(r) if r else -1 for r in a.escape_reason], dtype=np.int_)
    return (
        ChunkResult(
            points=np.asarray(pts, dtype=float),
            status=a.status,
            escape_time=a.escape_time,
            escape_face=face,
            x_escape=np.full((len(pts), plan.n_states), np.nan),
            fit=a.fit,
            n_fit=a.n_fit,
            steps=a.steps,
            rhs_evals=a.rhs_evals,
            fit_step=a.fit_step,
            messages=tuple(a.message),
            face_names=names,
        ),
        a.wall_time,
    )


def _card_plan():
    from symhyd.experiment.generic import card_plan
    from symhyd.models import get_card
    from symhyd.paper.experiment.setup import MODEL

    return card_plan(get_card(MODEL))


def _problem():
    # The scaled problem of the cylinder's card, for a library whose C source is not on
    # disk yet.
    from symhyd.models import get_card
    from symhyd.numeric.problem import scaled_problem
    from symhyd.numeric.signals import Sine
    from symhyd.paper.experiment.setup import MODEL

    return scaled_problem(get_card(MODEL).model, Sine)
