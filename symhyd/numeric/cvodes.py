"""CVODES on the scaled problem: cached integrators and the root-found escape time.

Both pieces read a :class:`~symhyd.numeric.problem.ScaledProblem` and a parameter vector
packed by it; :func:`symhyd.numeric.simulation.simulate` is the one caller.

* :func:`runner` builds one CVODES integrator per (problem, output-grid shape,
  tolerances) and reuses it, with preallocated buffers (casadi FunctionBuffer): θ, the
  signal's numbers, the time span and the boundary convention are integrator parameters.
* :func:`simulate_cvodes` is one ``simulate(method="cvodes")`` run on the grid
  :func:`cvodes_grid` (time in units of the smallest output spacing: see there).
* :func:`locate_escape` root-finds the first crossing of the smallest face margin: from
  the last grid point inside, the *unfrozen* (continuously continued) dynamics are
  re-integrated to trial times and the crossing is located by the Illinois method to a
  relative accuracy ``escape_rtol`` in t_e − t0, within a bracket started around the
  clock's estimate of the main run.
"""

from __future__ import annotations

import re
from collections import OrderedDict
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = [
    "Runner",
    "EscapeLocation",
    "cvodes_grid",
    "runner",
    "locate_escape",
    "simulate_cvodes",
]


class Runner:
    """A cached CVODES integrator with preallocated buffers (casadi FunctionBuffer)."""

    def __init__(self, problem, grid: np.ndarray, rtol: float, atol: float, max_steps: int):
        opts = {
            "reltol": rtol,
            "abstol": atol,
            "max_num_steps": int(max_steps),
            "disable_internal_warnings": True,
        }
        n = problem.n_x + 1
        self.n_out = len(grid)
        self.integrator = ca.integrator(
            problem.model.name, "cvodes", problem.dae(), 0.0, list(grid), opts
        )
        self.x0 = np.zeros(n)
        self.p = np.zeros(self.integrator.numel_in(2))
        self.out = np.zeros((self.n_out, n))
        self.buf, self._eval = self.integrator.buffer()
        self.buf.set_arg(0, memoryview(self.x0))
        self.buf.set_arg(2, memoryview(self.p))
        self.buf.set_res(0, memoryview(self.out))
        self.u = None
        if problem.function_input:
            self.u = np.zeros((self.n_out, 3 * problem.n_u))
            self.buf.set_arg(3, memoryview(self.u))

    def run(self) -> tuple[str | None, int, int]:
        """Integrate; returns (error message or None, steps, rhs evaluations)."""
        self.out.fill(np.nan)
        err = None
        try:
            self._eval()
        except RuntimeError as exc:
            err = _clean_message(str(exc))
        try:
            st = self.buf.stats()
            steps, evals = int(st.get("nsteps", 0)), int(st.get("nfevals", 0))
            if err is not None and "tcur" in st:
                err += f" at normalized time tau = {float(st['tcur']):.9g}"
        except Exception:  # pragma: no cover - stats are best effort
            steps, evals = 0, 0
        return err, steps, evals


def _clean_message(text: str) -> str:
    m = re.search(r'CVode returned "([A-Z_]+)"', text)
    if m:
        return f"CVODES failed with {m.group(1)}"
    return text.strip().splitlines()[-1] if text.strip() else "integrator failed"


_RUNNERS: OrderedDict = OrderedDict()
_MAX_RUNNERS = 48


def runner(problem, grid_key, grid, rtol, atol, max_steps) -> Runner:
    """The cached :class:`Runner` for a problem, grid shape and tolerances (LRU of 48)."""
    key = (problem, grid_key, rtol, atol, max_steps)
    r = _RUNNERS.get(key)
    if r is None:
        r = Runner(problem, grid, rtol, atol, max_steps)
        _RUNNERS[key] = r
        if len(_RUNNERS) > _MAX_RUNNERS:
            _RUNNERS.popitem(last=False)
    else:
        _RUNNERS.move_to_end(key)
    return r


@dataclass
class EscapeLocation:
    """Result of :func:`locate_escape` (τ normalized time, x in model units)."""

    tau: float
    x: np.ndarray
    face: int
    steps: int
    rhs_evals: int
    note: str = ""


def locate_escape(problem, run, p_main, tau, k, Z, clock, escape_rtol, input_slopes=None):
    """Root-find the first crossing of the smallest face margin in (tau[k-1], tau[k]].

    Each trial integrates the unfrozen dynamics from the latest point known to be inside
    (so trials get shorter and cheaper as the bracket shrinks).

    Parameters
    ----------
    problem : ScaledProblem
    run : (rtol, atol, max_steps)
        The main run's integrator settings.
    p_main : ndarray
        The main run's packed parameters.
    tau : ndarray
        Normalized output grid; k is the first index outside Ω (k >= 1).
    Z : ndarray (N, n + 1)
        Scaled states of the main run (clock last).
    clock : float
        τ where the main run froze (the crossing estimate).
    escape_rtol : float
    input_slopes : (u_a, slope) arrays, optional
        For a sampled input: u at tau[k-1] and its slope in τ on the interval, per input.
    """
    lay, n = problem.layout, problem.n_x
    short = runner(problem, ("short",), np.array([0.0, 1.0]), *run)
    th, xs = p_main[lay.theta], p_main[lay.x_scale]
    t0, T, eps = float(p_main[lay.t0]), float(p_main[lay.T]), float(p_main[lay.eps])
    counts = [0, 0]
    start = {"tau": float(tau[k - 1]), "z": Z[k - 1, :n].copy()}

    def margins_of(z):
        x = z * xs
        return x, problem.margins_numpy(x[None, :], th, xs, eps)[0]

    def phi(tau_b: float):
        """(min margin at tau_b, scaled state) integrated from the current start."""
        d = tau_b - start["tau"]
        if d <= 0:
            z = start["z"]
        else:
            short.x0[:n], short.x0[n] = start["z"], 0.0
            p = short.p
            p[:] = p_main
            p[lay.t0], p[lay.T], p[lay.freeze] = t0 + start["tau"] * T, d * T, 0.0
            if short.u is not None:
                u_a, slope = input_slopes
                for j in range(problem.n_u):
                    short.u[:, 3 * j] = u_a[j] + slope[j] * (start["tau"] - tau[k - 1])
                    short.u[:, 3 * j + 1] = slope[j] * d
                    short.u[:, 3 * j + 2] = 0.0
            err, s, e = short.run()
            counts[0] += s
            counts[1] += e
            z = short.out[-1, :n].copy()
            if err is not None or not np.all(np.isfinite(z)):
                return None, None
        # Continuous in the state, > 0 inside (a tie at exactly 0 counts as outside).
        return float(np.min(margins_of(z)[1])), z

    a, b_max = float(tau[k - 1]), float(tau[k])
    width = b_max - a
    # Bracket around the clock's estimate c of the crossing (the freeze of the main run).
    c = min(max(clock, a), b_max)
    delta = 1e-3 * width
    fa = phi(a)[0]
    cand_a = max(c - delta, a)
    if cand_a > a:
        f_ca, z_ca = phi(cand_a)
        if f_ca is not None and f_ca > 0:
            a, fa = cand_a, f_ca
            start["tau"], start["z"] = a, z_ca
    b = fb = z_b = None
    for cand_b in (min(c + delta, b_max), b_max):
        if cand_b <= a:
            continue
        f_cb, z_cb = phi(cand_b)
        if f_cb is None:
            continue
        if f_cb <= 0:
            b, fb, z_b = cand_b, f_cb, z_cb
            break
        a, fa = cand_b, f_cb
        start["tau"], start["z"] = a, z_cb
    if b is None:
        # The unfrozen re-integration did not leave where the main run did (a tolerance
        # effect at a tangential crossing): report the main run's discontinuity location.
        x, mm = margins_of(Z[k, :n])
        note = (
            "escape time from the integrator's discontinuity location; "
            "root refinement did not bracket"
        )
        return EscapeLocation(c, x, int(np.argmin(mm)), counts[0], counts[1], note)
    # Illinois iteration on [a, b] with fa > 0 >= fb.
    note = ""
    xtol = escape_rtol * max(b, 1e-300)
    last = 0  # +1: the previous step moved a, -1: it moved b
    for _ in range(200):
        if b - a <= xtol:
            break
        m_ = b - fb * (b - a) / (fb - fa) if fa != fb else 0.5 * (a + b)
        if not (a < m_ < b):
            m_ = 0.5 * (a + b)
        fm, z_m = phi(m_)
        if fm is None:
            note = "root refinement stopped: integrator failure"
            break
        if fm > 0:
            a, fa = m_, fm
            start["tau"], start["z"] = a, z_m
            if last == 1:
                fb *= 0.5
            last = 1
        else:
            b, fb, z_b = m_, fm, z_m
            if last == -1:
                fa *= 0.5
            last = -1
    x_e, mm = margins_of(z_b)
    return EscapeLocation(b, x_e, int(np.argmin(mm)), counts[0], counts[1], note)


def cvodes_grid(t: np.ndarray) -> tuple[tuple, np.ndarray, float]:
    """(cache key, CVODES grid s = (t − t0)/T_unit, T_unit) with every spacing >= 1.

    casadi's CVODES interface does not call CVode for an output time within an absolute
    1e-9 of the previous one (a hard-coded ``ttol`` in ``CvodesInterface::advance``): it
    copies the previous output. On τ = (t − t0)/(t_N − t0) ∈ [0, 1], the first 328
    outputs of the grid (0, logspace(-6, 5, 1000)) are closer than that and were
    returned as x(0) (ROBER). The time unit is therefore the smallest grid spacing (a uniform
    grid: s = 0, 1, ..., n exactly), so no output can be skipped; CVODES itself is
    invariant under the time unit (no minimum or maximum step is set).
    """
    n = len(t) - 1
    tau = (t - t[0]) / (t[-1] - t[0])
    if np.max(np.abs(tau - np.arange(n + 1) / n)) <= 1e-12:
        return ("uniform", n), np.arange(n + 1, dtype=float), float(t[-1] - t[0]) / n
    unit = float(np.min(np.diff(t)))
    s = (t - t[0]) / unit
    return ("grid", n, hash(s.tobytes())), s, unit


def simulate_cvodes(problem, th, xs, x0v, sigs, t, eps, result, rtol, atol, max_steps, escape_rtol):
    """``simulate(method="cvodes")``: one run on the output grid, the escape root-found.

    ``result(X, n_in, status, **fields)`` makes the caller's result (so that this module
    does not import :mod:`symhyd.numeric.simulation`); the other arguments are the
    checked inputs of :func:`~symhyd.numeric.simulation.simulate` (θ, x_scale, x0,
    signals, grid, signed boundary tolerance, tolerances).
    """
    n = x0v.size
    names = problem.face_names
    grid_key, tau, T = cvodes_grid(t)
    run_ = runner(problem, grid_key, tau, rtol, atol, max_steps)
    run_.x0[:n] = x0v / xs
    run_.x0[n] = 0.0
    # freeze = 1: stages beyond a face see zero, not the singular dynamics at the wall.
    p = problem.pack(th, xs, t[0], T, eps, 1.0, sigs, out=run_.p)
    slopes = None
    if run_.u is not None:
        uu = np.stack([np.asarray(s(t), dtype=float) for s in sigs])
        for j in range(len(sigs)):
            run_.u[1:, 3 * j] = uu[j, :-1]
            run_.u[1:, 3 * j + 1] = np.diff(uu[j]) / np.diff(tau)
            run_.u[1:, 3 * j + 2] = tau[:-1]
            run_.u[0, 3 * j : 3 * j + 3] = (uu[j, 0], 0.0, 0.0)
    err, steps, evals = run_.run()
    Z = run_.out
    X = Z[:, :n] * xs
    # Outputs a failed run did not reach are NaN (the buffer is NaN-filled first).
    n_ok = len(t) if err is None else int(np.argmax(~np.isfinite(X[:, 0]))) or len(t)
    inside = problem.inside_numpy(problem.margins_numpy(X[:n_ok], th, xs, eps))
    if inside.all():
        if err is not None:
            return result(
                X,
                n_ok,
                "integrator_failure",
                message=f"{err} (last output time reached: t = {t[n_ok - 1]:.9g})",
                steps=steps,
                rhs_evals=evals,
            )
        return result(
            X, len(t), "inside", message="stayed inside Omega", steps=steps, rhs_evals=evals
        )

    k = int(np.argmin(inside))  # first grid index outside (k >= 1: x0 is inside)
    clock = float(Z[k, n]) if np.isfinite(Z[k, n]) else float(tau[k])
    if run_.u is not None:
        slopes = (uu[:, k - 1], (uu[:, k] - uu[:, k - 1]) / (tau[k] - tau[k - 1]))
    esc = locate_escape(
        problem, (rtol, atol, max_steps), p.copy(), tau, k, Z, clock, escape_rtol, slopes
    )
    reason = names[esc.face]
    te = float(t[0] + esc.tau * T)
    msg = f"left Omega through {reason} at t = {te:.12g}"
    if esc.note:
        msg += f" ({esc.note})"
    if err is not None:
        msg += f"; the integrator later reported: {err}"
    return result(
        X,
        k,
        "escaped",
        escape_time=te,
        escape_reason=reason,
        x_escape=esc.x,
        message=msg,
        steps=steps + esc.steps,
        rhs_evals=evals + esc.rhs_evals,
    )
