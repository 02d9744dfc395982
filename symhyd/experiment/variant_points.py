"""A chunk of library-variant points: in one C call per reduced model, or one by one.

:func:`compiled_points` runs the paper's experiment of variant points as the paper
cylinder's chunk does (:func:`symhyd.experiment.compiled_experiment.run_prepared`: Rodas5P on
the variant's library specialised to θ_special, the exact linearized response and the FIT
sums in C); :func:`python_points` runs :func:`symhyd.experiment.variants.run_variant_point`
per point (CVODES, or the compiled integrator through Python). A point is
``(D*, A*, P*, f*, groups)``; both return ``(exists, escape_time, escape_reason, fit)`` arrays.
"""

from __future__ import annotations

import math

import numpy as np

from symhyd.experiment.variants import run_variant_point
from symhyd.numeric.fit import FIT_KEYS

__all__ = ["compiled_points", "python_points"]


def python_points(model, points, options):
    n = len(points)
    exists = np.zeros(n, dtype=bool)
    te = np.full(n, np.nan)
    reason = np.full(n, "", dtype=object)
    fit = np.full((n, len(FIT_KEYS)), np.nan)
    for j, (D, A, P, f, g) in enumerate(points):
        r = run_variant_point(model, D, A, P, f, g, **options)
        exists[j] = r.exists
        te[j] = math.nan if r.escape_time is None else r.escape_time
        reason[j] = r.escape_reason or ""
        fit[j] = [r.fit[k] for k in FIT_KEYS]
    return exists, te, reason, fit


#: θ entries that θ_special fixes at 1 (Proposition 1's unity parameters): the compiled
#: variant libraries are specialised to them, as the paper cylinder's is.
_UNITY_NAMES = ("M", "L", "A+", "b", "C")


def _reduced(model, groups):
    from symhyd.experiment.variants import reduced_model
    from symhyd.models import resolve

    full = resolve(model)
    return reduced_model(full, tuple(k for k, v in groups.items() if v == 0.0))


def _library(m):
    """The compiled Rosenbrock library of (reduced) model ``m``, specialised to θ_special."""
    from symhyd.numeric.problem import scaled_problem
    from symhyd.numeric.rosenbrock import load_library
    from symhyd.numeric.rosenbrock.source import model_key
    from symhyd.numeric.signals import Sine

    problem = scaled_problem(m, Sine)
    unity = tuple(i for i, n in enumerate(m.parameter_names) if n in _UNITY_NAMES)
    lib, _ = load_library(model_key(m), Sine, None, lambda: problem, unity)
    return problem, lib


def _linear_all(m, theta: np.ndarray):
    """(A, B, c, Cy) of :func:`~symhyd.experiment.variants.linearization` and
    :func:`~symhyd.numeric.functions.output_matrix` at the k rows of ``theta``, their casadi
    functions mapped over the rows (one call each instead of k)."""
    from symhyd.experiment.variants import reference_point
    from symhyd.numeric.functions import (
        linearization_function,
        output_matrix_function,
        rhs_function,
    )

    k, n = len(theta), len(m.states)
    x_op, u_op = reference_point(m, theta[:, m.parameter_names.index("P")])
    A, B, _, _ = linearization_function(m).map(k)(x_op.T, u_op.T, theta.T)
    A_all = np.array(A).reshape(n, k, n).transpose(1, 0, 2)
    B_all = np.array(B).reshape(n, k).T  # one input
    f_op = np.array(rhs_function(m).map(k)(x_op.T, u_op.T, theta.T)).T
    c_all = f_op - np.einsum("kij,kj->ki", A_all, x_op) - B_all * u_op[:, :1]
    C = np.array(output_matrix_function(m).map(k)(theta.T))
    Cy = C.reshape(C.shape[0], k, n).transpose(1, 0, 2)
    return A_all, B_all, c_all, Cy


def compiled_points(model, points, options):
    """The experiment of variant points in C (:func:`~symhyd.experiment.compiled_experiment.run_prepared`).

    The same experiment as :func:`~symhyd.experiment.variants.run_variant_point` with
    ``method="rosenbrock"``: θ_special with the groups, the test state, the FIT grid of
    step ~ fit_step(f*) on [0, periods/f*], the linearization at the paper's reference
    point (AD at the one-sided opening), outputs (p+, p−, f, s) linear in x.
    """
    from symhyd.experiment.chunk import LANES
    from symhyd.experiment.compiled_experiment import run_prepared
    from symhyd.experiment.point import DEFAULT_AMPLITUDE, DEFAULT_PERIODS
    from symhyd.experiment.variants import _theta, test_state
    from symhyd.numeric import defaults
    from symhyd.numeric.domain import scale_fallback
    from symhyd.numeric.fit import fit_step
    from symhyd.numeric.signals import sine

    amp = options.get("amplitude")
    periods = options.get("periods")
    amp = DEFAULT_AMPLITUDE if amp is None else float(amp)
    periods = DEFAULT_PERIODS if periods is None else float(periods)
    rtol = options.get("rtol")
    atol = options.get("atol")
    eps = defaults.boundary_eps(options.get("boundary", "closed"), defaults.DEFAULT_BOUNDARY_TOL)
    n = len(points)
    exists = np.zeros(n, dtype=bool)
    te = np.full(n, np.nan)
    reason = np.full(n, "", dtype=object)
    fit = np.full((n, len(FIT_KEYS)), np.nan)
    by_model: dict = {}
    for j, pt in enumerate(points):
        m = _reduced(model, pt[4])
        by_model.setdefault(id(m), (m, []))[1].append(j)
    for m, js in by_model.values():
        problem, lib = _library(m)
        ths = [_theta(m, *points[j][:3], points[j][4]) for j in js]
        theta = np.array([m.theta_values(t) for t in ths], dtype=float)
        x0 = np.array([test_state(m, t) for t in ths], dtype=float)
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
        freq = np.array([points[j][3] for j in js], dtype=float)
        T = periods / freq
        n_steps = np.array([max(1, round(T[i] / fit_step(freq[i]))) for i in range(len(js))])
        sig_of: dict = {}  # one signal per f*: the C call sets up its input once
        signals = [sig_of.setdefault(f, sine(amp, f)) for f in freq.tolist()]

        # The linearized model and the output matrix at every point, by the functions of
        # linearization() and output_matrix() mapped over the chunk. The C observer has no
        # affine term: c is rounding (~1e-16 at the one-sided opening) for the library
        # models; a model with a real one runs point by point.
        A_all, B_all, c_all, Cy = _linear_all(m, theta)
        if np.any(np.abs(c_all).max(axis=1) > 1e-9 * amp * np.abs(B_all).max(axis=1)):
            sub = python_points(model, [points[j] for j in js], options)
            for dst, src in zip((exists, te, reason, fit), sub, strict=True):
                dst[np.asarray(js)] = src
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
