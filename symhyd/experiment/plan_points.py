"""The C experiment of points on a :class:`~symhyd.experiment.card_plan.CardPlan`, no sympy.

:func:`run_on_plan` is the one C path of any card's chunk
(:func:`symhyd.experiment.generic_points.compiled_points` calls it for every point card;
:func:`plan_points` calls it for a stored plan, in a process that has not built the card):
x(0), the state scale and the start's margins, the linearization, then
:func:`~symhyd.experiment.compiled_experiment.run_prepared` (Rodas5P on the model's library,
the exact linearized response and the FIT sums in C).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields

import numpy as np

from symhyd.experiment.card_plan import mapped

__all__ = ["STATUS", "PointArrays", "plan_points", "run_on_plan"]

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


def settings_of(options: dict, amplitude: float) -> dict:
    """The experiment's settings from a chunk's ``options`` (defaults resolved)."""
    from symhyd.experiment.defaults import DEFAULT_PERIODS
    from symhyd.numeric import defaults

    amp, periods = options.get("amplitude"), options.get("periods")
    rtol, atol, tol = options.get("rtol"), options.get("atol"), options.get("boundary_tol")
    return {
        "amp": amplitude if amp is None else float(amp),
        "periods": DEFAULT_PERIODS if periods is None else float(periods),
        "rtol": defaults.DEFAULT_RTOL if rtol is None else float(rtol),
        "atol": defaults.DEFAULT_ATOL if atol is None else float(atol),
        "eps": defaults.boundary_eps(
            options.get("boundary", "closed"),
            defaults.DEFAULT_BOUNDARY_TOL if tol is None else tol,
        ),
        "step": options.get("fit_step"),
        "original": options.get("representation", "nondimensional") == "original",
    }


def _signal(u_star, T_s: float, U_s: float, original: bool):
    # u(t) = U_s u*(t / T_s) in the original representation (Theorem 1's input scaling
    # inverted), u* itself in the nondimensional one.
    return u_star.scaled(1.0 / T_s, 1.0 / U_s) if original else u_star


def run_on_plan(out: PointArrays, js, plan, lib, theta, T_s, U_s, freq, s: dict) -> bool:
    """The C experiment of the points ``js`` of ``out`` on ``plan``'s functions and ``lib``.

    ``theta`` (k, q) in the representation's units, ``T_s``/``U_s`` its time and input
    scales (1 in the nondimensional one), ``freq`` the f* of each point, ``s``
    :func:`settings_of`. False (nothing stored) where the C observer cannot take them:
    outputs not linear in x, or a linearization with an affine term.
    """
    from symhyd.experiment.compiled_experiment import LANES, messages, run_prepared
    from symhyd.numeric import defaults
    from symhyd.numeric.fit import fit_step
    from symhyd.numeric.signals import sine

    original, eps, step = s["original"], s["eps"], s["step"]
    k = len(js)
    x0_of = plan.x0
    x0 = np.array([np.asarray(x0_of(*t), dtype=float).reshape(-1) for t in theta.tolist()])
    # The error weights as simulate() takes them (a scale the rules leave 0: |x0|, else
    # 1) and the start's margins: the casadi functions mapped over the points, one call.
    xs = np.array(mapped(plan.x_scale, k)(theta.T), dtype=float).reshape(-1, k).T
    bad = np.flatnonzero(~(np.isfinite(xs) & (xs > 0)).all(axis=1))
    if len(bad):
        from symhyd.numeric.domain import scale_fallback

        for i in bad:
            xs[i] = scale_fallback(xs[i], x0[i])
    m0 = np.array(mapped(plan.margins, k)(x0.T, theta.T, xs.T, eps), dtype=float)
    m0 = m0.reshape(-1, k).T
    run = plan.inside(m0)
    T_u = s["periods"] / freq  # the test period [t*]
    # A chunk holds a few frequencies: the FIT step and the signal once per f* (and scales).
    h_of = {f: fit_step(f) if step is None else step for f in set(freq.tolist())}
    n_steps = np.array(
        [max(1, round(t / h_of[f])) for t, f in zip(T_u.tolist(), freq.tolist(), strict=True)]
    )
    T = T_s * T_u  # where the grid ends, in the representation's time unit
    sig_of: dict = {}  # one signal per (f*, scales): the C call sets up its input once
    amp = s["amp"]
    signals = []
    for key in zip(freq.tolist(), T_s.tolist(), U_s.tolist(), strict=True):
        sig = sig_of.get(key)
        if sig is None:
            f, ts, us = key
            sig = sig_of[key] = _signal(sine(amp, f), ts, us, original)
        signals.append(sig)
    A_all, B_all, c_all, Cy = plan.linear_all(theta)
    # The C observer has no affine term: c is rounding (~1e-16 at the one-sided
    # opening) for a linearization at an equilibrium; a real one runs point by point.
    # Point by point: each point's affine term against its own B and input scale.
    u_amp = amp * np.asarray(U_s, dtype=float).reshape(k)
    b_max = np.abs(np.asarray(B_all)).reshape(k, -1).max(axis=1)
    c_max = np.abs(np.asarray(c_all)).reshape(k, -1).max(axis=1)
    if Cy is None or np.any(c_max > 1e-9 * u_amp * b_max):
        return False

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
        rtol=s["rtol"],
        atol=s["atol"],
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
    names = plan.face_names
    out.escape_reason[js] = [names[f] if e else "" for f, e in zip(face, escaped, strict=True)]
    out.fit[js] = r.fit
    out.steps[js], out.rhs_evals[js] = r.counts[:, 1], r.counts[:, 2]
    out.wall_time[js] = np.nan_to_num(r.c_seconds, nan=0.0)
    status = np.where(run, r.status, 1)
    n_fit = np.where(run, r.n_fit, 1)
    h_star = (T / n_steps) / T_s if original else T / n_steps  # the grid step [t*]
    out.status[js], out.n_fit[js], out.fit_step[js] = status, n_fit, h_star
    out.message[js] = messages(
        status, run, face, out.escape_time[js], r.res[:, 0], n_fit, h_star, names, eps
    )
    return True


def plan_points(plan, points, options, problem_factory) -> PointArrays | None:
    """The nondimensional experiment of ``points`` (``(values, f*)``) on a stored plan, in
    a process that need not build the card; None where the card's own path must run them
    (the original representation, a group at 0, several inputs, an f* out of range, or
    what :func:`run_on_plan` declines).

    ``problem_factory()`` builds the scaled problem if the library's C source is not on
    disk (it builds the card).
    """
    s = settings_of(options, plan.amplitude)
    if s["original"] or plan.n_inputs != 1:
        return None
    if any(v == 0.0 for values, _ in points for v in values.values()):  # point_card's test
        return None
    freq = np.array([f for _, f in points], dtype=float)
    if not np.all((freq > 0) & np.isfinite(freq)):
        return None
    t_start = time.perf_counter()
    theta = np.array([plan.theta_of(values) for values, _ in points], dtype=float)
    out = PointArrays.empty(len(points), len(plan.fit_output_names))
    lib = plan.library(problem_factory=problem_factory)
    ones = np.ones(len(points))
    if not run_on_plan(out, np.arange(len(points)), plan, lib, theta, ones, ones, freq, s):
        return None
    share_python(out, t_start)
    return out


def share_python(out: PointArrays, t_start: float) -> None:
    """The chunk's Python (set-up, the Python points' own clocks aside) shared by all points."""
    python = time.perf_counter() - t_start - float(out.wall_time.sum())
    out.wall_time += max(python, 0.0) / max(len(out.exists), 1)
