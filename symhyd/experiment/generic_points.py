"""A chunk of points of a card's experiment: in one C call per point model, or one by one.

:func:`compiled_points` runs the experiment of :mod:`symhyd.experiment.generic` as the
paper cylinder's chunk does (:func:`symhyd.experiment.compiled_experiment.run_prepared`:
Rodas5P on the model's library specialised to θ_special, the exact linearized response and
the FIT sums in C); :func:`python_points` runs :func:`~symhyd.experiment.card_point.run_generic_point`
per point (CVODES, or the compiled integrator through Python). A point is
``(values, f*)`` with ``values`` one value per group keyed by parameter name; both return
:class:`PointArrays` (``fit`` (n, len(card.fit_output_names)), and the per-point diagnostics:
integrator steps, right-hand-side evaluations, wall-clock time).
"""

from __future__ import annotations

import math
import time

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.card_point import (
    _original_functions,
    original_base,
    physical_theta,
    run_generic_point,
)
from symhyd.experiment.generic import card_plan, point_card, theta_of
from symhyd.experiment.plan_points import (
    _CODES,
    STATUS,
    PointArrays,
    run_on_plan,
    settings_of,
    share_python,
)

__all__ = ["STATUS", "PointArrays", "compiled_points", "linear_all", "python_points"]


def python_points(card, points, options, reduce=None) -> PointArrays:
    """The points through :func:`~symhyd.experiment.card_point.run_generic_point` (either
    representation)."""
    keys = card.fit_output_names
    out = PointArrays.empty(len(points), len(keys))
    for j, (values, f) in enumerate(points):
        t0 = time.perf_counter()
        r = run_generic_point(card, values, f, reduce=reduce, **options)
        out.wall_time[j] = time.perf_counter() - t0
        out.exists[j] = r.exists
        out.escape_time[j] = math.nan if r.escape_time is None else r.escape_time
        out.escape_reason[j] = r.escape_reason or ""
        out.fit[j] = [r.fit[k] for k in keys]
        out.steps[j], out.rhs_evals[j] = r.steps, r.rhs_evals
        out.status[j] = _CODES.get(r.status, 2)
        out.n_fit[j], out.fit_step[j], out.message[j] = r.n_fit, r.fit_step, r.message
    return out


def _library(card, general: bool = False):
    """The compiled Rosenbrock library of ``card``'s model, specialised to θ_special (with
    ``general``: nothing specialised, for the original representation)."""
    from symhyd.numeric.problem import scaled_problem
    from symhyd.numeric.signals import Sine

    problem = scaled_problem(card.model, Sine)
    return problem, card_plan(card).library(general, lambda: problem)


def linear_all(card, theta: np.ndarray):
    """(A, B, c, Cy) of :func:`~symhyd.experiment.generic.linearization` and the FIT outputs'
    rows of :func:`~symhyd.numeric.functions.output_matrix` at the k rows of ``theta``, the
    casadi functions mapped over the rows (one call each instead of k). ``Cy`` is None for
    outputs that are not linear in x."""
    return card_plan(card).linear_all(np.asarray(theta, dtype=float))


def compiled_points(card, points, options, reduce=None) -> PointArrays:
    """The experiment of the points in C (:func:`~symhyd.experiment.compiled_experiment.run_prepared`).

    The same experiment as :func:`~symhyd.experiment.card_point.run_generic_point` with
    ``method="rosenbrock"``. Points whose model the C observer cannot take (several
    inputs, outputs not linear in x, a linearization with an affine term) run through
    :func:`python_points` instead.
    """
    t_start = time.perf_counter()
    st = settings_of(options, card.amplitude)
    original = st["original"]
    if original:
        # The unity parameters at base_theta (default the card's nominal values).
        base = original_base(card, options.get("base_theta"))
        scales_of = _original_functions(card)[1]
    out = PointArrays.empty(len(points), len(card.fit_output_names))
    by_card: dict = {}
    for j, (values, _) in enumerate(points):
        c = point_card(card, values, reduce)
        by_card.setdefault(id(c), (c, []))[1].append(j)

    def by_python(js):
        out.put(js, python_points(card, [points[j] for j in js], options, reduce))

    for c, js in by_card.values():
        m = c.model
        if len(m.inputs) != 1:
            by_python(js)
            continue
        problem, lib = _library(c, general=original)
        if original:
            if c is not card:
                raise ParameterError(
                    "representation = 'original' needs every group > 0 (a group at 0 has no "
                    "physical parameter value)"
                )
            theta = np.array([physical_theta(c, points[j][0], base) for j in js], dtype=float)
            scales = np.array([scales_of(*t) for t in theta], dtype=float)
            T_s, U_s = scales[:, 0], scales[:, 1 + len(m.states) + c.driven_input_index]
        else:
            theta = np.array([theta_of(c, points[j][0]) for j in js], dtype=float)
            T_s = U_s = np.ones(len(js))
        freq = np.array([points[j][1] for j in js], dtype=float)
        if not run_on_plan(out, js, card_plan(c), lib, theta, T_s, U_s, freq, st):
            by_python(js)
    share_python(out, t_start)
    return out
