"""A chunk of points of a card's experiment: in one C call per point model, or one by one.

:func:`compiled_points` runs the experiment of :mod:`symhyd.experiment.generic` as the
paper cylinder's chunk does (:func:`symhyd.experiment.compiled_experiment.run_prepared`:
Rodas5P on the model's library specialised to θ_special, the exact linearized response and
the FIT sums in C); :func:`python_points` runs :func:`~symhyd.experiment.generic.run_generic_point`
per point (CVODES, or the compiled integrator through Python). A point is
``(values, f*)`` with ``values`` one value per group keyed by parameter name; both return
``(exists, escape_time, escape_reason, fit)`` arrays, ``fit`` (n, len(card.fit_output_names)).
"""

from __future__ import annotations

import math

import numpy as np

from symhyd.experiment.generic import (
    linear_rows,
    point_card,
    run_generic_point,
    theta_of,
)

__all__ = ["compiled_points", "linear_all", "python_points"]


def _empty(n: int, k: int):
    return (
        np.zeros(n, dtype=bool),
        np.full(n, np.nan),
        np.full(n, "", dtype=object),
        np.full((n, k), np.nan),
    )


def python_points(card, points, options, reduce=None):
    """The points through :func:`~symhyd.experiment.generic.run_generic_point`."""
    keys = card.fit_output_names
    exists, te, reason, fit = _empty(len(points), len(keys))
    for j, (values, f) in enumerate(points):
        r = run_generic_point(card, values, f, reduce=reduce, **options)
        exists[j] = r.exists
        te[j] = math.nan if r.escape_time is None else r.escape_time
        reason[j] = r.escape_reason or ""
        fit[j] = [r.fit[k] for k in keys]
    return exists, te, reason, fit


def _library(card):
    """The compiled Rosenbrock library of ``card``'s model, specialised to θ_special."""
    from symhyd.numeric.problem import scaled_problem
    from symhyd.numeric.rosenbrock import load_library
    from symhyd.numeric.rosenbrock.source import model_key
    from symhyd.numeric.signals import Sine

    m = card.model
    problem = scaled_problem(m, Sine)
    unity = set(card.unity_set())
    fixed = tuple(i for i, n in enumerate(m.parameter_names) if n in unity)
    lib, _ = load_library(model_key(m), Sine, None, lambda: problem, fixed)
    return problem, lib


def linear_all(card, theta: np.ndarray):
    """(A, B, c, Cy) of :func:`~symhyd.experiment.generic.linearization` and the FIT outputs'
    rows of :func:`~symhyd.numeric.functions.output_matrix` at the k rows of ``theta``, the
    casadi functions mapped over the rows (one call each instead of k). ``Cy`` is None for
    outputs that are not linear in x."""
    from symhyd.numeric.functions import output_matrix_function, rhs_function

    m = card.model
    k, n = len(theta), len(m.states)
    A_all, B_full, x_op, u_op = linear_rows(card, theta)
    f_op = np.array(rhs_function(m).map(k)(x_op.T, u_op.T, theta.T)).T
    c_all = f_op - np.einsum("kij,kj->ki", A_all, x_op) - np.einsum("kij,kj->ki", B_full, u_op)
    B_all = B_full[:, :, card.driven_input_index]
    cf = output_matrix_function(m)
    Cy = None
    if cf is not None:
        C = np.array(cf.map(k)(theta.T))
        Cy = C.reshape(C.shape[0], k, n).transpose(1, 0, 2)
        rows = [m.output_names.index(o) for o in card.fit_output_names]
        Cy = np.ascontiguousarray(Cy[:, rows, :])
    return A_all, B_all, c_all, Cy


def compiled_points(card, points, options, reduce=None):
    """The experiment of the points in C (:func:`~symhyd.experiment.compiled_experiment.run_prepared`).

    The same experiment as :func:`~symhyd.experiment.generic.run_generic_point` with
    ``method="rosenbrock"``. Points whose model the C observer cannot take (several
    inputs, outputs not linear in x, a linearization with an affine term) run through
    :func:`python_points` instead.
    """
    from symhyd.experiment.chunk import LANES
    from symhyd.experiment.compiled_experiment import run_prepared
    from symhyd.experiment.settings import DEFAULT_PERIODS
    from symhyd.numeric import defaults
    from symhyd.numeric.domain import scale_fallback
    from symhyd.numeric.fit import fit_step
    from symhyd.numeric.signals import sine

    amp = options.get("amplitude")
    periods = options.get("periods")
    amp = card.amplitude if amp is None else float(amp)
    periods = DEFAULT_PERIODS if periods is None else float(periods)
    rtol = options.get("rtol")
    atol = options.get("atol")
    eps = defaults.boundary_eps(options.get("boundary", "closed"), defaults.DEFAULT_BOUNDARY_TOL)
    exists, te, reason, fit = _empty(len(points), len(card.fit_output_names))
    by_card: dict = {}
    for j, (values, _) in enumerate(points):
        c = point_card(card, values, reduce)
        by_card.setdefault(id(c), (c, []))[1].append(j)

    def by_python(js):
        sub = python_points(card, [points[j] for j in js], options, reduce)
        for dst, src in zip((exists, te, reason, fit), sub, strict=True):
            dst[np.asarray(js)] = src

    for c, js in by_card.values():
        m = c.model
        if len(m.inputs) != 1:
            by_python(js)
            continue
        problem, lib = _library(c)
        theta = np.array([theta_of(c, points[j][0]) for j in js], dtype=float)
        x0 = np.array([c.x0(t) for t in theta], dtype=float)
        # The error weights as simulate() takes them (a scale the rules leave 0: |x0|, else 1).
        xs = np.array(
            [
                scale_fallback(problem.natural_state_scale(t), x)
                for t, x in zip(theta, x0, strict=True)
            ]
        )
        m0 = np.array(
            [problem.margins_numpy(x0[i][None], theta[i], xs[i], eps)[0] for i in range(len(js))]
        )
        run = problem.inside_numpy(m0)
        freq = np.array([points[j][1] for j in js], dtype=float)
        T = periods / freq
        n_steps = np.array([max(1, round(T[i] / fit_step(freq[i]))) for i in range(len(js))])
        sig_of: dict = {}  # one signal per f*: the C call sets up its input once
        signals = [sig_of.setdefault(f, sine(amp, f)) for f in freq.tolist()]
        A_all, B_all, c_all, Cy = linear_all(c, theta)
        # The C observer has no affine term: c is rounding (~1e-16 at the one-sided
        # opening) for a linearization at an equilibrium; a real one runs point by point.
        if Cy is None or np.any(np.abs(c_all).max(axis=1) > 1e-9 * amp * np.abs(B_all).max(axis=1)):
            by_python(js)
            continue

        def linear(idx, A_all=A_all, B_all=B_all, Cy=Cy):
            return A_all[idx], B_all[idx], Cy[idx]

        r = run_prepared(
            lib,
            theta=theta,
            x0=x0,
            x_scale=xs,
            T=T,
            n_steps=n_steps,
            signals=signals,
            run=run,
            linear=linear,
            ny=Cy.shape[1],
            boundary_eps=eps,
            rtol=defaults.DEFAULT_RTOL if rtol is None else float(rtol),
            atol=defaults.DEFAULT_ATOL if atol is None else float(atol),
            escape_rtol=defaults.DEFAULT_ESCAPE_RTOL,
            max_steps=defaults.DEFAULT_MAX_STEPS,
            keep_states=False,
            lanes=LANES,
        )
        face = r.face.copy()
        face[~run] = np.argmin(m0[~run], axis=1) if (~run).any() else face[~run]
        escaped = (r.status == 1) | ~run
        js = np.asarray(js)
        exists[js] = r.status == 0
        te[js] = np.where(~run, 0.0, np.where(escaped, r.res[:, 1] * T, np.nan))
        reason[js] = [
            problem.face_names[f] if e else "" for f, e in zip(face, escaped, strict=True)
        ]
        fit[js] = r.fit
    return exists, te, reason, fit
