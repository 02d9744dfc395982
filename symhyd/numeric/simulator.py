"""A prepared simulator: :func:`symhyd.numeric.simulation.simulate` with its fixed work done once.

``simulate`` itself goes through a cached instance for the compiled path; this module
imports the direct path (:mod:`symhyd.numeric.simulate_direct`), never ``simulation``.

``simulate`` validates its options, builds the scaled grid, looks up the compiled library,
packs the parameter vector, converts every ctypes argument and checks the start against
Ω on every call: about 0.13 ms of Python around a C integration that may take 0.05 ms.
:class:`Simulator` does all of that once for a model, an output grid and the options, and
keeps, per signal class, preallocated buffers whose addresses are converted once. A call
``sim(theta, x0, u)`` then checks θ and x0 (cheaply: a float array of the right length
takes the fast path), fills the buffers, makes ONE C call (``ros_simulate_many`` of
``simulate.c``, which also tests the start against Ω) and wraps the states in a
:class:`~symhyd.numeric.simulation.SimulationResult`.

:meth:`Simulator.many` runs N points (θ, x0 and, optionally, the input per point) in one C
call, four points at a time (their steps computed together), and returns a
:class:`SimulationBatch` of arrays.

Results are bit-identical to the direct path (``simulate_direct(..., method="rosenbrock")``)
with the same options:
the same library, the same parameter vector and scaled grid, the same integration
(tests/test_simulator.py). ``method="cvodes"`` is accepted and calls ``simulate`` per point
(the direct path: no prepared path for CVODES).
"""

from __future__ import annotations

import ctypes
import math

import numpy as np

from symhyd.errors import ParameterError
from symhyd.numeric.defaults import (
    DEFAULT_BOUNDARY_TOL,
    DEFAULT_ESCAPE_RTOL,
    DEFAULT_MAX_STEPS,
    DEFAULT_RTOL,
    ERROR_CONTROLS,
    METHODS,
    boundary_eps,
    check_positive,
    error_control_for,
)
from symhyd.numeric.problem import scale_fallback, scaled_problem
from symhyd.numeric.rosenbrock import FAILURES, TABLEAUS, input_breakpoints, library_for
from symhyd.numeric.rosenbrock.runner import ArgumentBlock, argument_block
from symhyd.numeric.rosenbrock.tableaus import DEFAULT_TABLEAU
from symhyd.numeric.signals import Constant
from symhyd.numeric.simulate_direct import simulate_direct
from symhyd.numeric.simulation_batch import SimulationBatch, _batch_of_results
from symhyd.numeric.simulation_checks import (
    _check_grid,
    _check_model,
    _check_x0,
    _grid_key,
    _signals,
)
from symhyd.numeric.simulation_result import SimulationResult

__all__ = ["SimulationBatch", "Simulator", "ST_START_OUTSIDE"]

#: simulate.c's status of a point whose start is not inside Ω (reported as "escaped").
ST_START_OUTSIDE = 9


class _Kernel:
    """The library of one signal class and buffers for ``cap`` points (addresses once)."""

    def __init__(self, sim: Simulator, signal_cls: type, cap: int):
        self.problem = problem = scaled_problem(sim.model, signal_cls)
        if problem.function_input:
            raise ParameterError(
                "method = 'rosenbrock' needs a named signal (sine, constant) or a number for u; "
                "use method = 'cvodes' for a callable u(t)"
            )
        self.lib, _ = library_for(problem, sim.tableau)
        lay = problem.layout
        self.np_ = lay.size
        self.sl_theta, self.sl_xs, self.sl_sig = lay.theta, lay.x_scale, lay.signal
        self.i_t0 = lay.t0
        # The constant part of every point's p: t0, T, eps, freeze = 1 (stages beyond a
        # face see zero, not the singular dynamics at a wall), written once per buffer.
        self.fixed = np.array([sim.t[0], sim.T, sim.eps, 1.0])
        self.cap = 0
        self.reserve(cap, sim)
        self.n = sim.n_x

    def reserve(self, cap: int, sim: Simulator) -> None:
        if cap <= self.cap:
            return
        n, nt = sim.n_x, len(sim.tau)
        self.cap = cap
        self.z0 = np.zeros((cap, n))
        self.p = np.zeros((cap, self.np_))
        self.p[:, self.i_t0 : self.i_t0 + 4] = self.fixed
        # The input (signal numbers, breakpoints) that row 0 holds: a loop of single
        # calls with one u writes it once (many() overwrites row 0).
        self.row0_input = None
        self.status = np.zeros(cap, dtype=np.int_)
        self.x = np.empty((cap, nt, n))
        self.res = np.empty((cap, 2 + n))
        self.counts = np.zeros((cap, 8), dtype=np.int_)
        self.boff = np.zeros(cap + 1, dtype=np.int_)
        self.brk = np.zeros(max(16, cap))
        self.block = None  # the C call's argument block on these buffers, made on the next call

    def new_block(self, sim: Simulator) -> ArgumentBlock:
        """ros_simulate_many_w's arguments on these buffers (npts and lanes: per call)."""
        z0, p, tau, boff, brk, st, x, res, cn = (
            ctypes.c_void_p(a.ctypes.data)
            for a in (self.z0, self.p, sim.tau, self.boff, self.brk, self.status, self.x,
                      self.res, self.counts)
        )  # fmt: skip
        return argument_block(self.lib, "ros_simulate_many_w", [
            0, self.np_, len(sim.tau), z0, p, tau, boff, brk, sim.rtol, sim.atol_run,
            sim.max_steps, sim.escape_rtol, st, x, res, cn, 1,
            ERROR_CONTROLS.index(sim.error_control),
        ])  # fmt: skip


class Simulator:
    """``simulate`` prepared for one model, output grid and set of options.

    Parameters
    ----------
    model : PortHamiltonianModel
        The model (e.g. ``symhyd.models.get("cylinder")`` or a user model).
    t_grid : 1-D array
        Strictly increasing output times [s] (t* for a nondimensional model).
    method : {"rosenbrock", "cvodes"}
        ``"rosenbrock"`` (default): the compiled Rodas5P, prepared. ``"cvodes"``: each call
        is :func:`~symhyd.numeric.simulation.simulate` (no prepared path).
    rtol, atol, x_scale, boundary, boundary_tol, max_steps, escape_rtol, error_control
        As :func:`~symhyd.numeric.simulation.simulate` (``x_scale`` None: the natural
        state scale at each θ; ``atol`` and ``error_control`` None: the running-max
        error weights for Rodas5P, the mixed test at atol = 1e-11 for CVODES).
    tableau : str, optional
        The Rosenbrock method (default Rodas5P, :data:`symhyd.numeric.rosenbrock.DEFAULT_TABLEAU`).

    Raises
    ------
    ParameterError
        A bad grid, tolerance, boundary, method or x_scale (the message names it).
    symhyd.toolchain.BuildError
        The compiled library cannot be built (on the first call of a signal class).

    Notes
    -----
    One instance per thread: a call fills the instance's own buffers.

    Examples
    --------
    >>> import numpy as np
    >>> from symhyd.models import get
    >>> from symhyd.paper import theta_special
    >>> from symhyd.numeric.signals import sine
    >>> from symhyd.numeric.simulator import Simulator
    >>> sim = Simulator(get("cylinder"), np.linspace(0.0, 50.0, 501))
    >>> r = sim(theta_special(1.0, 0.8, 0.07), (0, 0, 0.035, 0.04375), sine(0.01, 0.1))
    >>> r.status
    'inside'
    >>> batch = sim.many([theta_special(1.0, A, 0.07) for A in (0.8, 0.9)],
    ...                  [(0, 0, 0.035, 0.035 / A) for A in (0.8, 0.9)], sine(0.01, 0.1))
    >>> batch.status
    ('inside', 'inside')
    """

    def __init__(
        self,
        model,
        t_grid,
        *,
        method: str = "rosenbrock",
        rtol: float = DEFAULT_RTOL,
        atol: float | None = None,
        x_scale=None,
        boundary: str = "closed",
        boundary_tol: float = DEFAULT_BOUNDARY_TOL,
        max_steps: int = DEFAULT_MAX_STEPS,
        escape_rtol: float = DEFAULT_ESCAPE_RTOL,
        tableau: str | None = None,
        error_control: str | None = None,
    ):
        self.model = _check_model(model)
        self.t = _check_grid(t_grid)
        self.rtol = check_positive("rtol", rtol, 1.0)
        self.atol = None if atol is None else check_positive("atol", atol)
        self.boundary_tol = check_positive("boundary_tol", boundary_tol, 0.5)
        self.escape_rtol = check_positive("escape_rtol", escape_rtol, 1.0)
        if not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
            raise ParameterError(f"max_steps = {max_steps!r} is out of range: an integer >= 1")
        self.max_steps = int(max_steps)
        if method not in METHODS:
            raise ParameterError(f"method = {method!r} is not known: allowed {list(METHODS)}")
        self.method = method
        # CVODES calls simulate() with the options as given (it resolves them the same way).
        self.error_control, atol_run = error_control_for(method, self.atol, error_control)
        self._error_control_arg = error_control
        self.atol_run = atol_run
        self.boundary = boundary
        self.eps = boundary_eps(boundary, self.boundary_tol)
        self.n_x = n = len(model.states)
        self.n_theta = len(model.parameters)
        if x_scale is not None:
            xs = np.asarray(x_scale, dtype=float).ravel()
            if xs.shape != (n,) or not np.all(np.isfinite(xs)) or np.any(xs <= 0):
                raise ParameterError(f"x_scale must be {n} positive numbers, got {x_scale!r}")
            x_scale = xs
        self.x_scale = x_scale
        self.tableau = tableau
        _, tau = _grid_key(self.t)
        self.tau = np.ascontiguousarray(tau, dtype=float)
        self.T = float(self.t[-1] - self.t[0])
        self._kernels: dict = {}
        self._scales: dict = {}
        self._fallbacks: dict = {}
        self._last_u: tuple = (None, None)

    # ---- per call ------------------------------------------------------------------
    def _theta(self, theta) -> np.ndarray:
        if isinstance(theta, np.ndarray) and theta.shape == (self.n_theta,):
            # Copied into p and the result's tuple, so not copied here. A few numbers
            # are checked faster as Python floats than by numpy's reductions.
            th = theta if theta.dtype == float else theta.astype(float)
            if all(0.0 < v < math.inf for v in th.tolist()):
                return th
        return np.asarray(self.model.theta_values(theta), dtype=float)

    def _x0(self, x0) -> np.ndarray:
        if isinstance(x0, np.ndarray) and x0.shape == (self.n_x,) and x0.dtype == float:
            if all(map(math.isfinite, x0.tolist())):
                return x0
        return _check_x0(self.model, x0)

    def _inputs(self, u) -> tuple:
        # The signals, their class and their breakpoints, for the last u passed (a loop
        # over θ with one input pays this once).
        last, cached = self._last_u
        if u is last and last is not None:
            return cached
        sigs = _signals(self.model, u)
        # No input: the constant signal class with no numbers (as the direct path).
        cls = type(sigs[0]) if sigs else Constant
        if cls.kind == "function":
            return sigs, cls, None, None
        params = np.concatenate([np.zeros(0)] + [np.asarray(s.parameters(), float) for s in sigs])
        t0 = float(self.t[0])
        brk = np.unique(
            np.concatenate([np.zeros(0)] + [input_breakpoints(s, t0, self.T) for s in sigs])
        )
        out = (sigs, cls, params, brk)
        self._last_u = (u, out)
        return out

    def _signals(self, u) -> tuple:
        out = self._inputs(u)
        if out[1].kind == "function":
            raise ParameterError(
                "method = 'rosenbrock' needs a named signal (sine, constant) or a number for u; "
                "use method = 'cvodes' for a callable u(t)"
            )
        return out

    def _kernel(self, cls: type, cap: int) -> _Kernel:
        k = self._kernels.get(cls)
        if k is None:
            k = self._kernels[cls] = _Kernel(self, cls, cap)
        k.reserve(cap, self)
        return k

    def _scale(self, k: _Kernel, th: np.ndarray, x0v: np.ndarray) -> np.ndarray:
        if self.x_scale is not None:
            return self.x_scale
        xs, ok = self._scales.get(th.tobytes()) or self._natural(k, th)
        if ok:
            return xs
        # The rules give no scale for some state: |x0_i| (else 1), remembered per x0.
        key = (xs.tobytes(), x0v.tobytes())
        hit = self._fallbacks.get(key)
        if hit is None:
            if len(self._fallbacks) > 256:
                self._fallbacks.clear()
            hit = self._fallbacks[key] = scale_fallback(xs.copy(), x0v)
        return hit

    def _natural(self, k: _Kernel, th: np.ndarray) -> tuple[np.ndarray, bool]:
        # The natural state scale at θ and whether it is a scale for every state (finite,
        # > 0), remembered for the last few hundred θ.
        if len(self._scales) > 256:
            self._scales.clear()
        xs = k.problem.natural_state_scale(th)
        hit = self._scales[th.tobytes()] = (xs, bool(xs.min() > 0 and xs.max() < np.inf))
        return hit

    def __call__(self, theta, x0, u):
        """Simulate one point: the :class:`~symhyd.numeric.simulation.SimulationResult` of
        ``simulate(model, theta, x0, u, t_grid, **options)``.

        Parameters
        ----------
        theta : mapping by parameter name, or sequence in declaration order
            A float ndarray of the parameters' count takes the fast path.
        x0 : sequence or mapping by state name
            Initial state at ``t_grid[0]``.
        u : Signal, float, or a sequence of them (one per input)
            Named signals (sine, constant) or numbers.
        """
        if self.method != "rosenbrock":
            return self._simulate(theta, x0, u)
        return self._checked(self._theta(theta), self._x0(x0), u)

    def _checked(self, th: np.ndarray, x0v: np.ndarray, u):
        # __call__ with θ and x0 checked (simulate's prepared path checks them itself).
        sigs, cls, params, brk = self._signals(u)
        k = self._kernel(cls, 1)
        xs = self._scale(k, th, x0v)
        p = k.p[0]
        p[k.sl_theta] = th
        p[k.sl_xs] = xs
        np.divide(x0v, xs, out=k.z0[0])
        if k.row0_input is not params:
            p[k.sl_sig] = params
            nb = len(brk)
            if nb > len(k.brk):
                k.brk = np.zeros(2 * nb)
                k.block = None
            k.brk[:nb] = brk
            k.boff[1] = nb
            k.row0_input = params
        self._call(k, 1)
        return self._result(k, 0, th, sigs)

    def many(self, thetas, x0s, u=None, *, us=None, lanes: int = 4) -> SimulationBatch:
        """Simulate N points in one C call.

        Parameters
        ----------
        thetas : array (N, q), or a sequence of N θ (mappings or sequences)
        x0s : array (N, n), or one initial state (n,) for every point
        u : input for every point (as :meth:`__call__`), or None with ``us``
        us : sequence of N inputs, optional
            One input per point (all of one signal class).
        lanes : {1, 2, 3, 4}
            Points integrated at a time, their steps computed together (the same
            numbers either way).

        Returns
        -------
        SimulationBatch
        """
        if lanes not in (1, 2, 3, 4):
            raise ParameterError(f"lanes must be 1, 2, 3 or 4, got {lanes!r}")
        ths = self._thetas(thetas)
        N = len(ths)
        X0 = self._x0s(x0s, N)
        if (u is None) == (us is None):
            raise ParameterError("give either u (one input for every point) or us (one per point)")
        if us is not None and len(us) != N:
            raise ParameterError(f"us must give {N} inputs (one per θ), got {len(us)}")
        if self.method != "rosenbrock":
            res = [self._simulate(ths[i], X0[i], u if us is None else us[i]) for i in range(N)]
            return self._batch_of(res)
        per_point = [self._signals(u)] if us is None else [self._signals(v) for v in us]
        if len({pp[1] for pp in per_point}) > 1:
            raise ParameterError("us must all be of one signal class (sine, constant, ...)")
        k = self._kernel(per_point[0][1], N)
        k.row0_input = None
        if us is None:
            params, brk = per_point[0][2], per_point[0][3]
            brks = np.tile(brk, N)
            k.p[:N, k.sl_sig] = params
            k.boff[: N + 1] = np.arange(N + 1) * len(brk)
        else:
            k.p[:N, k.sl_sig] = np.array([pp[2] for pp in per_point])
            brks = np.concatenate([pp[3] for pp in per_point])
            k.boff[0] = 0
            k.boff[1 : N + 1] = np.cumsum([len(pp[3]) for pp in per_point])
        if len(brks) > len(k.brk):
            k.brk = np.zeros(2 * len(brks))
            k.block = None
        k.brk[: len(brks)] = brks
        XS = self._scales_of(k, ths, X0)
        k.p[:N, k.sl_theta] = ths
        k.p[:N, k.sl_xs] = XS
        np.divide(X0, XS, out=k.z0[:N])
        self._call(k, N, lanes)
        sigs = [pp[0] for pp in per_point] if us is not None else None
        return self._batch(k, N, ths, per_point[0][0], sigs)

    def _thetas(self, thetas) -> np.ndarray:
        try:
            ths = np.asarray(thetas, dtype=float)
        except (TypeError, ValueError):
            ths = None
        if ths is None or ths.ndim != 2 or ths.shape[1] != self.n_theta:
            ths = np.array([self.model.theta_values(th) for th in thetas], dtype=float)
        elif not (ths.min() > 0 and ths.max() < np.inf):
            for th in ths:  # the first bad one's own message
                self.model.theta_values(th)
        if ths.ndim != 2 or len(ths) == 0:
            raise ParameterError("thetas must hold at least one parameter vector")
        return np.ascontiguousarray(ths)

    def _x0s(self, x0s, N: int) -> np.ndarray:
        try:
            X0 = np.asarray(x0s, dtype=float)
        except (TypeError, ValueError):
            X0 = None
        if X0 is not None and X0.shape == (self.n_x,):
            X0 = np.broadcast_to(X0, (N, self.n_x))
        if X0 is None or X0.shape != (N, self.n_x) or not np.isfinite(X0).all():
            if len(x0s) != N:
                raise ParameterError(
                    f"x0s must give {N} initial states (one per θ), got {len(x0s)}"
                )
            X0 = np.array([_check_x0(self.model, x) for x in x0s])
        return X0

    def _scales_of(self, k: _Kernel, ths: np.ndarray, X0: np.ndarray) -> np.ndarray:
        if self.x_scale is not None:
            return np.broadcast_to(self.x_scale, X0.shape)
        XS = np.empty(X0.shape)
        get = self._scales.get
        for i, th in enumerate(ths):
            XS[i] = (get(th.tobytes()) or self._natural(k, th))[0]
        bad = ~(np.isfinite(XS) & (XS > 0))
        if bad.any():
            a = np.abs(X0)
            XS[bad] = np.where(a > 0, a, 1.0)[bad]
        return XS

    # ---- internals -----------------------------------------------------------------
    def _call(self, k: _Kernel, npts: int, lanes: int = 2) -> None:
        if k.block is None:
            k.block = k.new_block(self)
        b = k.block
        b.values.a0, b.values.a16 = npts, lanes
        b.call(b.ref)

    def _result(self, k: _Kernel, i: int, th: np.ndarray, sigs: tuple):
        n_in = int(k.counts[i, 3])
        return self._result_of(
            int(k.status[i]),
            k.counts[i],
            k.res[i],
            k.x[i, :n_in].copy(),
            th,
            sigs,
            k.problem.face_names,
        )

    def _result_of(self, status, cn, res, x, th, sigs, names):
        n_in = int(cn[3])
        t = self.t
        common = {
            "t": t[:n_in],
            "x": x[:n_in],
            "theta": tuple(th),
            "boundary": self.boundary,
            "model": self.model,
            "inputs": sigs,
            "method": "rosenbrock",
            "error_control": self.error_control,
        }
        if status == 0:
            return SimulationResult(
                status="inside",
                message="stayed inside Omega",
                steps=int(cn[1]),
                rhs_evals=int(cn[2]),
                **common,
            )
        if status == ST_START_OUTSIDE:
            reason = names[int(cn[6])]
            return SimulationResult(
                status="escaped",
                escape_time=float(t[0]),
                escape_reason=reason,
                x_escape=res[2:].copy(),
                message=f"initial state is not inside Omega ({self.boundary} boundary): {reason}",
                **common,
            )
        steps = {"steps": int(cn[1]), "rhs_evals": int(cn[2])}
        if status == 1:
            reason = names[int(cn[6])]
            te = float(t[0] + res[1] * self.T)
            return SimulationResult(
                status="escaped",
                escape_time=te,
                escape_reason=reason,
                x_escape=res[2:].copy(),
                message=f"left Omega through {reason} at t = {te:.12g}",
                **steps,
                **common,
            )
        name = TABLEAUS[self.tableau or DEFAULT_TABLEAU]["name"]
        msg = f"{name} failed: {FAILURES.get(status, status)} at normalized time tau = {res[0]:.9g}"
        return SimulationResult(
            status="integrator_failure",
            message=f"{msg} (last output time reached: t = {t[n_in - 1]:.9g})",
            **steps,
            **common,
        )

    def _simulate(self, theta, x0, u):
        return simulate_direct(
            self.model,
            theta,
            x0,
            u,
            self.t,
            rtol=self.rtol,
            atol=self.atol,
            x_scale=self.x_scale,
            boundary=self.boundary,
            boundary_tol=self.boundary_tol,
            max_steps=self.max_steps,
            escape_rtol=self.escape_rtol,
            method=self.method,
            error_control=self._error_control_arg,
        )

    def _batch(self, k: _Kernel, N: int, ths: np.ndarray, sigs, per_sigs) -> SimulationBatch:
        st = k.status[:N].copy()
        cn = k.counts[:N].copy()
        res = k.res[:N].copy()
        n_in = cn[:, 3].copy()
        x = k.x[:N].copy()
        x[np.arange(x.shape[1])[None, :] >= n_in[:, None]] = np.nan
        esc = (st == 1) | (st == ST_START_OUTSIDE)
        te = np.where(st == 1, self.t[0] + res[:, 1] * self.T, np.nan)
        te[st == ST_START_OUTSIDE] = self.t[0]
        names = {0: "inside", 1: "escaped", ST_START_OUTSIDE: "escaped"}
        status = tuple(names.get(int(s), "integrator_failure") for s in st)

        def one(i):
            # The single call's result, from the batch's copies of the buffers.
            return self._result_of(
                int(st[i]),
                cn[i],
                res[i],
                x[i],
                ths[i],
                sigs if per_sigs is None else per_sigs[i],
                k.problem.face_names,
            )

        return SimulationBatch(
            t=self.t,
            x=x,
            n_in=n_in,
            status=status,
            escape_time=te,
            escape_face=np.where(esc, cn[:, 6], -1),
            x_escape=np.where(esc[:, None], res[:, 2:], np.nan),
            steps=cn[:, 1],
            rhs_evals=cn[:, 2],
            face_names=tuple(k.problem.face_names),
            _one=one,
        )

    def _batch_of(self, res: list) -> SimulationBatch:
        # method="cvodes": the batch of N simulate() results.
        return _batch_of_results(res, self.t, self.n_x, self.model)
