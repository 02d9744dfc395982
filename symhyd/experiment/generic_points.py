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
from dataclasses import dataclass, fields

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.card_point import (
    _original_functions,
    original_base,
    physical_theta,
    run_generic_point,
)
from symhyd.experiment.generic import linear_rows, point_card, theta_of

__all__ = ["STATUS", "PointArrays", "compiled_points", "linear_all", "python_points"]

#: Status names by code (0, 1, then the integrator's failure codes).
STATUS = {0: "inside", 1: "escaped"}
_CODES = {"inside": 0, "escaped": 1}


@dataclass
class PointArrays:
    """The results of a chunk of points, one entry a point (times in t*).

    Attributes
    ----------
    exists : ndarray of bool
    escape_time : ndarray
        t*_e, NaN where none.
    escape_reason : ndarray of str
        The face of Ω crossed, "" where none.
    fit : ndarray (n, k)
        FIT [%] of the card's FIT outputs.
    steps, rhs_evals : ndarray of int
        Integrator steps and right-hand-side evaluations of the nominal model (-1: unknown).
    wall_time : ndarray
        [s] per point; in C: its experiment clocked there plus an equal share of the
        chunk's Python (set-up, result arrays), so that the chunk's time is their sum.
    status : ndarray of int
        :data:`STATUS`: 0 inside, 1 escaped, >= 2 the integrator's failure code.
    n_fit : ndarray of int
        Grid points in the FIT sums (the grid up to the escape).
    fit_step : ndarray
        The FIT grid step [t*].
    message : ndarray of str
        The simulator's message.
    """

    exists: np.ndarray
    escape_time: np.ndarray
    escape_reason: np.ndarray
    fit: np.ndarray
    steps: np.ndarray
    rhs_evals: np.ndarray
    wall_time: np.ndarray
    status: np.ndarray
    n_fit: np.ndarray
    fit_step: np.ndarray
    message: np.ndarray

    @classmethod
    def empty(cls, n: int, k: int) -> PointArrays:
        """``n`` points of ``k`` FIT outputs, none computed yet."""
        return cls(
            np.zeros(n, dtype=bool),
            np.full(n, np.nan),
            np.full(n, "", dtype=object),
            np.full((n, k), np.nan),
            np.full(n, -1, dtype=np.int64),
            np.full(n, -1, dtype=np.int64),
            np.zeros(n),
            np.full(n, -1, dtype=np.int64),
            np.zeros(n, dtype=np.int64),
            np.full(n, np.nan),
            np.full(n, "", dtype=object),
        )

    def status_name(self, i: int) -> str:
        """``"inside"``, ``"escaped"`` or ``"integrator_failure"``."""
        return STATUS.get(int(self.status[i]), "integrator_failure")

    def put(self, rows, other: PointArrays) -> None:
        """Store ``other``'s points at ``rows``."""
        rows = np.asarray(rows)
        for f in fields(self):
            getattr(self, f.name)[rows] = getattr(other, f.name)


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
    from symhyd.numeric.rosenbrock import load_library
    from symhyd.numeric.rosenbrock.source import model_key
    from symhyd.numeric.signals import Sine

    m = card.model
    problem = scaled_problem(m, Sine)
    unity = set(card.unity_set())
    fixed = () if general else tuple(i for i, n in enumerate(m.parameter_names) if n in unity)
    lib, _ = load_library(model_key(m), Sine, None, lambda: problem, fixed)
    return problem, lib


def _x0_function(card):
    """The card's x(0)(θ) (:meth:`~symhyd.models.card.ModelCard.x0`: the same ``math``
    lambdify of :meth:`~symhyd.models.card.ModelCard.initial_state_exprs`), its source
    kept on disk (:mod:`symhyd.cache`): keyed by the model and the card's declared x(0)
    (None: derived from the model alone)."""
    from symhyd.cache import cached_function, model_fingerprint

    m = card.model
    declared = None if card.initial_state is None else _srepr(tuple(card.initial_state))

    def build():
        return list(m.theta), list(card.initial_state_exprs())

    return cached_function("initial_state", (model_fingerprint(m), declared), build)


def _srepr(exprs) -> str:
    import sympy as sp

    return sp.srepr(tuple(sp.sympify(e) for e in exprs))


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


def _signal(u_star, T_s: float, U_s: float, original: bool):
    # u(t) = U_s u*(t / T_s) in the original representation (Theorem 1's input scaling
    # inverted), u* itself in the nondimensional one.
    return u_star.scaled(1.0 / T_s, 1.0 / U_s) if original else u_star


def compiled_points(card, points, options, reduce=None) -> PointArrays:
    """The experiment of the points in C (:func:`~symhyd.experiment.compiled_experiment.run_prepared`).

    The same experiment as :func:`~symhyd.experiment.card_point.run_generic_point` with
    ``method="rosenbrock"``. Points whose model the C observer cannot take (several
    inputs, outputs not linear in x, a linearization with an affine term) run through
    :func:`python_points` instead.
    """
    from symhyd.experiment.compiled_experiment import LANES, messages, run_prepared
    from symhyd.experiment.defaults import DEFAULT_PERIODS
    from symhyd.numeric import defaults
    from symhyd.numeric.domain import margin_function, scale_fallback, scale_function
    from symhyd.numeric.fit import fit_step
    from symhyd.numeric.signals import sine

    t_start = time.perf_counter()
    amp = options.get("amplitude")
    periods = options.get("periods")
    amp = card.amplitude if amp is None else float(amp)
    periods = DEFAULT_PERIODS if periods is None else float(periods)
    rtol = options.get("rtol")
    atol = options.get("atol")
    tol = options.get("boundary_tol")
    eps = defaults.boundary_eps(
        options.get("boundary", "closed"), defaults.DEFAULT_BOUNDARY_TOL if tol is None else tol
    )
    step = options.get("fit_step")
    original = options.get("representation", "nondimensional") == "original"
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
        x0_of = _x0_function(c)
        x0 = np.array([np.asarray(x0_of(*t), dtype=float).reshape(-1) for t in theta.tolist()])
        # The error weights as simulate() takes them (a scale the rules leave 0: |x0|, else
        # 1) and the start's margins: the casadi functions mapped over the points, one call.
        k = len(js)
        xs = np.array(scale_function(m).map(k)(theta.T), dtype=float).reshape(-1, k).T
        for i in np.flatnonzero(~(np.isfinite(xs) & (xs > 0)).all(axis=1)):
            xs[i] = scale_fallback(xs[i], x0[i])
        m0 = np.array(margin_function(m).map(k)(x0.T, theta.T, xs.T, eps), dtype=float)
        m0 = m0.reshape(-1, k).T
        run = problem.inside_numpy(m0)
        freq = np.array([points[j][1] for j in js], dtype=float)
        T_u = periods / freq  # the test period [t*]
        n_steps = np.array(
            [
                max(1, round(T_u[i] / (fit_step(freq[i]) if step is None else step)))
                for i in range(len(js))
            ]
        )
        T = T_s * T_u  # where the grid ends, in the representation's time unit
        sig_of: dict = {}  # one signal per (f*, scales): the C call sets up its input once
        signals = [
            sig_of.setdefault((f, ts, us), _signal(sine(amp, f), ts, us, original))
            for f, ts, us in zip(freq.tolist(), T_s.tolist(), U_s.tolist(), strict=True)
        ]
        A_all, B_all, c_all, Cy = linear_all(c, theta)
        # The C observer has no affine term: c is rounding (~1e-16 at the one-sided
        # opening) for a linearization at an equilibrium; a real one runs point by point.
        # Point by point: each point's affine term against its own B and input scale.
        k = len(js)
        u_amp = amp * np.asarray(U_s, dtype=float).reshape(k)
        b_max = np.abs(np.asarray(B_all)).reshape(k, -1).max(axis=1)
        c_max = np.abs(np.asarray(c_all)).reshape(k, -1).max(axis=1)
        if Cy is None or np.any(c_max > 1e-9 * u_amp * b_max):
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
        out.exists[js] = r.status == 0
        te = r.res[:, 1] * T / T_s if original else r.res[:, 1] * T
        out.escape_time[js] = np.where(~run, 0.0, np.where(escaped, te, np.nan))
        out.escape_reason[js] = [
            problem.face_names[f] if e else "" for f, e in zip(face, escaped, strict=True)
        ]
        out.fit[js] = r.fit
        out.steps[js], out.rhs_evals[js] = r.counts[:, 1], r.counts[:, 2]
        out.wall_time[js] = np.nan_to_num(r.c_seconds, nan=0.0)
        status = np.where(run, r.status, 1)
        n_fit = np.where(run, r.n_fit, 1)
        h_star = (T / n_steps) / T_s if original else T / n_steps  # the grid step [t*]
        out.status[js], out.n_fit[js], out.fit_step[js] = status, n_fit, h_star
        out.message[js] = messages(
            status, run, face, out.escape_time[js], r.res[:, 0], n_fit, h_star,
            problem.face_names, eps,
        )  # fmt: skip
    # The chunk's Python (set-up, the Python points' own clocks aside) shared by all points.
    python = time.perf_counter() - t_start - float(out.wall_time.sum())
    out.wall_time += max(python, 0.0) / max(len(points), 1)
    return out
