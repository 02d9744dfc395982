"""The whole experiment of prepared points in one C call, for any model.

:func:`run_prepared` takes, per point, the numbers of the paper's experiment in one
representation of one model (θ, the test initial state x(0), the natural state scale,
the test period's end T and the grid's number of steps, the input signal, the linearized
model and the output matrix) and calls ``ros_experiment`` of the model's compiled
Rosenbrock library (:mod:`symhyd.numeric.rosenbrock`, ``experiment.c``) once: per point the
nominal integration with escape detection, the exact linearized response on the same grid
(Φ = expm(Ā h)), and the FIT sums. The generic chunk
(:func:`symhyd.experiment.generic_points.compiled_points`: every model's sweep, the paper's
included) and the paper's own :func:`symhyd.paper.experiment.chunk.run_chunk` (benchmarks, an
oracle in the tests) prepare their points and share this call.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["LANES", "NA_MAX_EXTRA", "CompiledRun", "run_prepared"]

NA_MAX_EXTRA = 4  # experiment.c: NA_MAX = NZ + 4 (room for the input's generator)
#: Points integrated at a time by ros_experiment (1 to 4; the results are the same).
#: 4 against 2: 0.91-0.92x the C time on the 40 bench points (benchmarks/bench_point.py).
LANES = 4


@dataclass
class CompiledRun:
    """What ``ros_experiment`` returned for a chunk, one entry a point (see experiment.c).

    ``status`` is -1 and the rest NaN / 0 for the points that did not run (``run`` False:
    the caller decides their result, e.g. a start outside Ω).
    """

    status: np.ndarray
    face: np.ndarray
    res: np.ndarray  # (n, 2 + nz): tau where it stopped, tau of the escape, x at the escape
    counts: np.ndarray  # (n, 8): as ros_integrate's counts
    n_fit: np.ndarray
    fit: np.ndarray  # (n, ny) [%]
    c_seconds: np.ndarray
    x_keep: np.ndarray | None = None
    xh_keep: np.ndarray | None = None


def run_prepared(
    lib,
    *,
    theta: np.ndarray,
    x0: np.ndarray,
    x_scale: np.ndarray,
    T: np.ndarray,
    n_steps: np.ndarray,
    signals: Sequence,
    run: np.ndarray,
    linear: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]],
    ny: int,
    boundary_eps: float,
    rtol: float,
    atol: float,
    escape_rtol: float,
    max_steps: int,
    keep_states: bool,
    lanes: int,
) -> CompiledRun:
    """Run the points with ``run`` set through ``lib.ros_experiment`` (one call).

    Parameters
    ----------
    lib : ctypes library
        The model's compiled Rosenbrock library (:func:`symhyd.numeric.rosenbrock.load_library`).
    theta, x0, x_scale : ndarray (n, ·)
        θ, x(0) and the natural state scale of each point, in the representation's units.
    T : ndarray (n,)
        End of the test period (the grid spans [0, T]) in the representation's time unit.
    n_steps : ndarray of int (n,)
        Grid intervals on [0, T].
    signals : sequence of Signal
        The input of each point (a :class:`symhyd.numeric.signals.Sine`).
    run : ndarray of bool (n,)
        Points to integrate (their start is inside Ω).
    linear : callable
        ``linear(idx) -> (A (k, nz, nz), B (k, nz), Cy (k, ny, nz))``: the linearized model
        ẋ = A x + B u and the output matrix y = Cy x at the points ``idx``.
    ny : int
        Outputs.
    boundary_eps, rtol, atol, escape_rtol, max_steps
        As :func:`symhyd.numeric.simulation.simulate`.
    keep_states : bool
        Keep the nominal and linearized states of point 0 (``x_keep``, ``xh_keep``).
    lanes : {1, 2}
        Points integrated at a time (the same numbers either way).
    """
    from symhyd.numeric.rosenbrock import input_breakpoints as breakpoints

    n, nz = x0.shape
    na_max = nz + NA_MAX_EXTRA
    out = CompiledRun(
        status=np.full(n, -1, dtype=np.int_),
        face=np.full(n, -1, dtype=np.int_),
        res=np.full((n, 2 + nz), np.nan),
        counts=np.zeros((n, 8), dtype=np.int_),
        n_fit=np.zeros(n, dtype=np.int_),
        fit=np.full((n, ny), np.nan),
        c_seconds=np.full(n, np.nan),
    )
    idx = np.flatnonzero(run)
    k = len(idx)
    if not k:
        return out
    z0s, ps, n_out, brks, zh0 = [], [], [], [], []
    per_input: dict = {}  # (signal, T) -> its parameters, breakpoints and generator
    for i in idx:
        sig = signals[i]
        key = (id(sig), float(T[i]))
        if key not in per_input:
            per_input[key] = (sig.parameters(), breakpoints(sig, 0.0, T[i]), sig.generator())
        params, brk_i, (S, w0, c) = per_input[key]
        z0s.append(x0[i] / x_scale[i])
        ps.append(np.concatenate([theta[i], x_scale[i], [0.0, T[i], boundary_eps, 1.0], params]))
        n_out.append(n_steps[i] + 1)
        brks.append(brk_i)
        zh0.append((x0[i] / x_scale[i], w0, c, S))
    A_all, B_all, Cy = linear(idx)
    # The C observer works in the scaled states z = x / x_scale: the linear model and the
    # outputs in the same coordinates (A_z = S^-1 A S, B_z = S^-1 B, C_z = C S).
    xs_run = x_scale[idx]
    # The ratio first (the prepared path's fused function computes it so, symbolically).
    A_all = A_all * (xs_run[:, None, :] / xs_run[:, :, None])
    B_all = B_all / xs_run
    Cy = np.ascontiguousarray(Cy * xs_run[:, None, :])
    Abar = np.zeros((k, na_max, na_max))
    zh = np.zeros((k, na_max))
    na = np.empty(k, dtype=np.int_)
    for j, (z0, w0, c, S) in enumerate(zh0):
        nw = len(w0)
        na[j] = nz + nw
        Ab = np.zeros((na[j], na[j]))
        Ab[:nz, :nz] = A_all[j]
        Ab[:nz, nz:] = np.outer(B_all[j], c)
        Ab[nz:, nz:] = S
        Abar[j].flat[: na[j] * na[j]] = Ab.ravel()  # experiment.c reads it as na x na
        zh[j, :nz], zh[j, nz : nz + nw] = z0, w0
    boff = np.zeros(k + 1, dtype=np.int_)
    boff[1:] = np.cumsum([len(b) for b in brks])
    brk = np.concatenate(brks) if boff[-1] else np.zeros(1)
    P = np.ascontiguousarray(np.array(ps))
    Z0 = np.ascontiguousarray(np.array(z0s))
    NO = np.array(n_out, dtype=np.int_)
    H = np.ascontiguousarray((T / n_steps)[idx])  # the grid step in the time unit of A
    st, fc = np.empty(k, dtype=np.int_), np.empty(k, dtype=np.int_)
    rs = np.empty((k, 2 + nz))
    cn = np.zeros((k, 8), dtype=np.int_)
    nf = np.zeros(k, dtype=np.int_)
    ft = np.empty((k, ny))
    sec = np.empty(k)
    x_keep = xh_keep = None
    if keep_states:
        x_keep, xh_keep = np.empty((NO[0], nz)), np.empty((NO[0], nz))
    ptr = lambda a: None if a is None else a.ctypes.data  # noqa: E731
    lib.ros_experiment(
        k,
        P.shape[1],
        ptr(Z0),
        ptr(P),
        ptr(NO),
        ptr(boff),
        ptr(brk),
        ptr(na),
        ptr(Abar),
        ptr(zh),
        ptr(H),
        ptr(Cy),
        rtol,
        atol,
        int(max_steps),
        escape_rtol,
        ptr(st),
        ptr(fc),
        ptr(rs),
        ptr(cn),
        ptr(nf),
        ptr(ft),
        ptr(x_keep),
        ptr(xh_keep),
        lanes,
        ptr(sec),
    )
    out.c_seconds[idx] = sec
    out.status[idx], out.face[idx], out.res[idx], out.counts[idx] = st, fc, rs, cn
    out.n_fit[idx], out.fit[idx] = nf, ft
    if keep_states:
        out.x_keep, out.xh_keep = x_keep[: nf[0]], xh_keep[: nf[0]] * xs_run[0]
    return out


def messages(status, run, face, te, tau, n_fit, h, names, eps) -> list[str]:
    """The simulator's message of each point, from the C experiment's results (``names``:
    the faces of Ω, ``h``: the grid step in t*, ``eps``: the signed boundary tolerance)."""
    from symhyd.numeric.rosenbrock import FAILURES, TABLEAUS
    from symhyd.numeric.rosenbrock.tableaus import DEFAULT_TABLEAU

    name = TABLEAUS[DEFAULT_TABLEAU]["name"]
    out = []
    for i, s in enumerate(status.tolist()):
        if s == 0:
            out.append("stayed inside Omega")
        elif s == 1 and not run[i]:
            out.append(
                "initial state is not inside Omega "
                f"({'closed' if eps > 0 else 'open'} boundary): {names[face[i]]}"
            )
        elif s == 1:
            out.append(f"left Omega through {names[face[i]]} at t = {te[i]:.12g}")
        else:
            out.append(
                f"{name} failed: {FAILURES.get(s, s)} at normalized time tau = "
                f"{tau[i]:.9g} (last output time reached: t = {(n_fit[i] - 1) * h[i]:.9g})"
            )
    return out
