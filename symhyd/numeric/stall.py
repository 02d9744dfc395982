"""The consistency guard of :func:`symhyd.numeric.simulation.simulate`: no stalled output.

An integrator that does not advance returns its initial state: casadi's CVODES
interface, for instance, skips an output time within 1e-9 (absolute, in its own time
unit) of the previous one and copies the previous output. An output row at t > t0 that
equals x(0) bit for bit while the right-hand side at x(0) moves the state by more than
its rounding over t − t0 cannot be a solution of the model: :func:`first_stalled_row`
finds it, and the simulator reports an ``"integrator_failure"`` instead of a result.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from symhyd.numeric.functions import guarded_rhs_function

__all__ = ["first_stalled_row"]

# A change below a few units in the last place of x0 is invisible in floating point: a
# row equal to x0 is then legitimate (a very slow state), not a stall.
_ULPS = 4.0


def first_stalled_row(problem, X: np.ndarray, t: np.ndarray, x0, theta, u0) -> int | None:
    """Index of the first output row (t > t0) equal to x(0) although f(x(0)) moves it.

    Parameters
    ----------
    problem : ScaledProblem
        Its right-hand side (the casadi backend or the Function passed as ``backend``)
        is evaluated once, at x(0), and only when some row equals x(0).
    X : ndarray (N, n)
        Output states at the times ``t`` (row 0 at t0).
    t : ndarray (N,)
    x0 : ndarray (n,)
    theta : ndarray (q,)
    u0 : ndarray (m,)
        The input at t0.

    Returns
    -------
    int or None
        The row index, or None when no row is stalled.

    Examples
    --------
    >>> import numpy as np, sympy as sp
    >>> from symhyd.symbolic.phmodel import PortHamiltonianModel
    >>> from symhyd.numeric.problem import scaled_problem
    >>> from symhyd.numeric.signals import Constant
    >>> x, k = sp.Symbol("x", real=True), sp.Symbol("k", positive=True)
    >>> m = PortHamiltonianModel("decay", {x: "1"}, {}, {k: "1/s"}, sp.Integer(0),
    ...     sp.zeros(1, 1), sp.zeros(1, 1), sp.zeros(1, 0), drift=sp.Matrix([-k * x]))
    >>> p = scaled_problem(m, Constant)
    >>> first_stalled_row(p, np.array([[1.0], [1.0]]), np.array([0.0, 1.0]), [1.0], [2.0], [])
    1
    >>> first_stalled_row(p, np.array([[1.0], [0.1]]), np.array([0.0, 1.0]), [1.0], [2.0], [])
    """
    X = np.asarray(X, dtype=float)
    x0 = np.asarray(x0, dtype=float)
    if len(X) < 2:
        return None
    same = np.all(X[1:] == x0, axis=1)
    if not same.any():
        return None
    rhs = (
        problem.rhs if isinstance(problem.rhs, ca.Function) else guarded_rhs_function(problem.model)
    )
    f = np.asarray(rhs(x0, np.asarray(u0, dtype=float), np.asarray(theta, dtype=float)))
    f = np.abs(f.ravel())
    if not np.all(np.isfinite(f)):
        return None
    floor = _ULPS * np.spacing(np.abs(x0))
    for k in np.flatnonzero(same) + 1:
        if np.any(f * (t[k] - t[0]) > floor):
            return int(k)
    return None
