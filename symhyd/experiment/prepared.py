"""The experiment of any card prepared for its options: ``exp = PreparedExperiment(card)``,
then ``exp(values, f)``.

:func:`symhyd.experiment.generic_points.compiled_points` validates the options, builds the
casadi functions, maps them over the chunk, packs arrays and builds messages on every
call; for one point that Python costs about as much as the C experiment itself at high
f*. Here all of that is done once, and a call does, per point:

* θ_special written into the C call's parameter vector (its first entries are θ);
* x(0) from the card (the same function as ``compiled_points``);
* ONE evaluation of a fused casadi function (:func:`fused_function`) that computes the
  natural state scale, the start's margins and the inside test, the scaled x(0), the
  linearized model with the input's generator (Ā, as ``run_prepared`` forms it) and the
  scaled output matrix, each written straight into the preallocated arrays of the C call
  (casadi's FunctionBuffer: no argument conversion, no array created);
* one ``ros_experiment`` call on those arrays (``ros_experiment_args``: its arguments in
  one block, prepared once, so that ctypes converts one pointer).

The fused function is the same casadi functions as the chunk's (x_scale, margins, the
linearization, the output matrix) followed by the elementwise operations of
``run_prepared`` (A_z = A (x_s,j / x_s,i), B_z = B / x_s, C_z = C x_s, z(0) = x(0) / x_s),
expanded into one SX function: the numbers are those of the chunk, bit for bit
(tests/test_prepared_experiment.py), so a lone point and the sweep agree exactly.

:class:`PointCall` is that core (any model: the paper's
:class:`symhyd.paper.experiment.prepared.Experiment` uses it with the cylinder's cached
functions); :class:`PreparedExperiment` wraps it for a card, with the card's groups.
"""

from __future__ import annotations

import ctypes
import math
import time
from dataclasses import dataclass

import numpy as np

__all__ = ["PointCall", "PreparedExperiment", "fused_function", "may_feed_through"]

_NA_EXTRA = 4  # experiment.c: NA_MAX = NZ + 4 (compiled_experiment.NA_MAX_EXTRA)
_EPS = float(np.finfo(float).eps)


def fused_function(
    *,
    x_scale,
    margins,
    linearized,
    output_matrix,
    rows,
    input_index: int,
    open_faces,
    nw: int,
    raw: bool = False,
    rhs=None,
):
    """The per-point numbers of the C experiment in one casadi Function.

    Parameters
    ----------
    x_scale, margins, linearized, output_matrix : casadi.Function
        θ -> x_s; (x, θ, x_s, eps) -> margins; θ -> (A, B, C, D); θ -> C (all outputs).
    rows : sequence of int
        The FIT outputs' rows of ``output_matrix``.
    input_index : int
        The driven input's column of B.
    open_faces : sequence of bool
        Faces whose margin must be > 0 inside (else >= 0).
    nw : int
        Size of the input's linear generator.
    raw : bool
        Also return the unscaled A and B (the caller's affine-term check) and D.
    rhs : casadi.Function, optional
        (x, u, θ) -> f: then two more inputs (x_op, u_op) and one more output, f at them
        (the affine term's test).

    Returns
    -------
    casadi.Function
        ``(theta, x0, eps, c, S [, x_op, u_op]) -> (x_s, m0, inside, scale_ok, z0, z0,
        Ābar^T, C_z^T [, A, B, D] [, f_op, affine])``: Ā^T and C_z^T so that casadi's
        column-major layout is the C experiment's row-major one.
    """
    import casadi as ca

    nz = x_scale.numel_out(0)
    th = ca.MX.sym("theta", x_scale.numel_in(0))
    x0 = ca.MX.sym("x0", nz)
    eps = ca.MX.sym("eps")
    c = ca.MX.sym("c", nw)
    S = ca.MX.sym("S", nw, nw)
    xs = ca.densify(x_scale(th))
    m = ca.densify(margins(x0, th, xs, eps))
    lin = linearized.call([th])
    A = ca.densify(lin[0])
    B = ca.densify(lin[1])[:, input_index]
    C = ca.densify(output_matrix(th))[list(rows), :]
    ny = C.shape[0]
    inside = ca.MX(1.0)
    for k, is_open in enumerate(open_faces):
        inside = inside * ((m[k] > 0) if is_open else (m[k] >= 0))
    ok = ca.MX(1.0)
    for i in range(nz):
        ok = ok * (xs[i] > 0) * (xs[i] < math.inf)
    # run_prepared's elementwise operations, in its order. The function is expanded to
    # one SX function (0.5 instead of 2.7 us a call: MX dispatches each node). A_z takes
    # the ratio x_s,j / x_s,i first, as run_prepared does: SX rewrites (a x) / x as a,
    # which the rounded operations are not, but x / x as 1, which they are.
    Az = A * (ca.repmat(xs.T, nz, 1) / ca.repmat(xs, 1, nz))
    Bz = B / xs
    Bc = ca.repmat(Bz, 1, nw) * ca.repmat(c.T, nz, 1)
    Abar = ca.vertcat(ca.horzcat(Az, Bc), ca.horzcat(ca.DM.zeros(nw, nz), S))
    Cz = C * ca.repmat(xs.T, ny, 1)
    z0 = x0 / xs
    outs = [xs, m, inside, ok, z0, z0, ca.densify(Abar.T), ca.densify(Cz.T)]
    ins = [th, x0, eps, c, S]
    if raw:
        outs += [A, B, ca.densify(lin[3])]
    if rhs is not None:
        x_op, u_op = ca.MX.sym("x_op", nz), ca.MX.sym("u_op", rhs.numel_in(1))
        ins += [x_op, u_op]
        f_op = ca.densify(rhs(x_op, u_op, th))
        # The affine term c = f_op - A x_op, summed in casadi's order: max |c| + its spread
        # and max |c| - its spread, where the spread (8 (n + 1) eps (|f_op| + |A| |x_op|))
        # bounds the difference from the same sums in any other order; and max |B|.
        c_op = f_op - ca.mtimes(A, x_op)
        spread = 8 * (nz + 1) * _EPS * (ca.fabs(f_op) + ca.mtimes(ca.fabs(A), ca.fabs(x_op)))
        affine = ca.vertcat(
            ca.mmax(ca.fabs(c_op) + spread), ca.mmax(ca.fabs(c_op) - spread), ca.mmax(ca.fabs(B))
        )
        outs += [f_op, affine]
    return ca.Function("prepared_point", ins, outs).expand()


def may_feed_through(linearized) -> bool:
    """Whether D of ``linearized`` (θ -> (A, B, C, D)) can be nonzero at some θ.

    False where every entry of D is identically zero: casadi keeps such entries as
    numeric zeros, which its sparsity counts as nonzeros.

    Examples
    --------
    >>> import casadi as ca
    >>> th = ca.SX.sym("th", 2)
    >>> lin = ca.Function("lin", [th], [th, th, th, ca.SX.zeros(2, 1) * th[0]])
    >>> lin.sparsity_out(3).nnz(), may_feed_through(lin)
    (2, False)
    """
    import casadi as ca

    if linearized.is_a("SXFunction"):
        th = ca.SX.sym("theta", linearized.sparsity_in(0))
        return not ca.SX(linearized.call([th])[3]).is_zero()
    return linearized.sparsity_out(3).nnz() > 0


class _Frequency:
    """What the experiment at one f* needs, whatever the point (set up once per f*)."""

    def __init__(self, core: PointCall, T: float, n_steps: int, signal, T_s: float = 1.0):
        from symhyd.numeric.rosenbrock import input_breakpoints

        self.T, self.m, self.T_s = float(T), int(n_steps), float(T_s)
        self.h = self.T / self.m
        self.params = np.asarray(signal.parameters(), dtype=float)
        brk = input_breakpoints(signal, 0.0, self.T)
        self.nb = len(brk)
        self.brk = np.ascontiguousarray(brk if len(brk) else np.zeros(1))
        S, w0, c = signal.generator()
        self.S = np.asarray(S, dtype=float)
        self.w0, self.c = np.asarray(w0, dtype=float), np.asarray(c, dtype=float)
        self.nw = len(self.w0)
        # p's entries after theta and x_scale: t0, T, eps, freeze = 1, the signal's numbers.
        self.tail = np.concatenate([[0.0, self.T, core.eps, 1.0], self.params])
        self.brk_address = ctypes.c_void_p(self.brk.ctypes.data)


class PointCall:
    """One point of a model's C experiment, prepared: buffers, fused function, C call.

    Parameters
    ----------
    lib : ctypes library
        The model's Rosenbrock library (:func:`symhyd.numeric.rosenbrock.load_library`).
    functions : dict
        ``x_scale``, ``margins``, ``linearized``, ``output_matrix`` (casadi Functions, as
        :func:`fused_function`), ``rows``, ``input_index``, ``open_faces``.
    n_params : int
        Entries of the integrator's parameter vector p after θ and x_s (t0, T, eps,
        freeze, the signal's parameters).
    eps, rtol, atol, escape_rtol, max_steps
        As :func:`~symhyd.experiment.compiled_experiment.run_prepared`.
    lanes : int
        ``ros_experiment``'s lanes (one point: the one-lane step either way).
    raw : bool
        Also compute the unscaled A, B, D (:attr:`A`, :attr:`B`, :attr:`D`).

    Notes
    -----
    One instance per thread. The caller writes θ into :attr:`theta` and x(0) into
    :attr:`x0`, then calls :meth:`run`.
    """

    def __init__(
        self, lib, functions, *, n_params, eps, rtol, atol, escape_rtol, max_steps, lanes,
        raw=False,
    ):  # fmt: skip
        from symhyd.numeric.rosenbrock.runner import argument_block

        self._functions = functions
        self._raw_outputs = raw
        xs_f = functions["x_scale"]
        self.n_theta, self.nz = q, nz = xs_f.numel_in(0), xs_f.numel_out(0)
        self.ny = ny = len(functions["rows"])
        self.eps = float(eps)
        na_max = nz + _NA_EXTRA
        self.na_max = na_max
        self.n_p = q + nz + n_params
        # The C call's arrays (one point), filled in place; their addresses once.
        self.z0 = np.zeros((1, nz))
        self.p = np.zeros((1, self.n_p))
        self.n_out = np.zeros(1, dtype=np.int_)
        self.boff = np.zeros(2, dtype=np.int_)
        self.na = np.zeros(1, dtype=np.int_)
        self.Abar = np.zeros((1, na_max, na_max))
        self.zh = np.zeros((1, na_max))
        self.H = np.zeros(1)
        self.Cy = np.zeros((1, ny, nz))
        # Integer results packed (status, face, counts[8], n_fit) and float results
        # (res[2 + nz], fit[ny], seconds): two reads a call.
        self.ints = np.zeros(11, dtype=np.int_)
        self.floats = np.zeros(2 + nz + ny + 1)
        self.sec = self.floats[-1:]
        self.theta = self.p[0, :q]  # θ lives where the C call reads it
        self.x0 = np.zeros(nz)
        self.m0 = np.zeros(len(functions["open_faces"]))
        self.flags = np.zeros(2)  # inside, scale_ok
        self._eps_in = np.array([self.eps])
        self._c_in = np.zeros(0)
        self._S_in = np.zeros(0)
        if raw:
            self.A, self.B, self.D = np.zeros(nz * nz), np.zeros(nz), np.zeros(0)
        rhs = functions.get("rhs")
        if rhs is not None:  # the affine term's test: f(x_op, u_op, θ)
            self.x_op, self.u_op = np.zeros(nz), np.zeros(rhs.numel_in(1))
            self.f_op = np.zeros(nz)
            self.affine = np.zeros(3)  # fused_function's affine-term bounds
        self._fused: dict = {}
        self._last = None  # the _Frequency whose numbers the arrays hold
        self._eval = None
        vp = ctypes.c_void_p
        ints, fl = self.ints, self.floats
        addr = lambda a, k=0: vp(a.ctypes.data + k * a.itemsize)  # noqa: E731
        a = [vp(x.ctypes.data) for x in (self.z0, self.p, self.n_out, self.boff)]
        b = [vp(x.ctypes.data) for x in (self.na, self.Abar, self.zh, self.H, self.Cy)]
        c = [addr(ints, 0), addr(ints, 1), addr(fl, 0), addr(ints, 2), addr(ints, 10)]
        c.append(addr(fl, 2 + nz))
        # ros_experiment's arguments in one block, the breakpoints' address (per f*, entry
        # 6) set by _bind.
        self._block = argument_block(lib, "ros_experiment", [
            1, self.n_p, *a, None, *b, float(rtol), float(atol), int(max_steps),
            float(escape_rtol), *c, None, None, int(lanes), addr(fl, 2 + nz + ny),
        ])  # fmt: skip
        self._lib = lib

    def frequency(self, T: float, n_steps: int, signal, T_s: float = 1.0) -> _Frequency:
        """The per-f* record of a grid [0, T] of ``n_steps`` intervals and ``signal``."""
        return _Frequency(self, T, n_steps, signal, T_s)

    def _bind(self, fq: _Frequency) -> None:
        # The fused function of this generator size, its buffers on the C call's arrays.
        nz, nw = self.nz, fq.nw
        na = nz + nw
        if nw not in self._fused:
            fs = self._functions
            F = fused_function(
                x_scale=fs["x_scale"], margins=fs["margins"], linearized=fs["linearized"],
                output_matrix=fs["output_matrix"], rows=fs["rows"],
                input_index=fs["input_index"], open_faces=fs["open_faces"], nw=nw,
                raw=self._raw_outputs, rhs=fs.get("rhs"),
            )  # fmt: skip
            c_in, S_in = np.zeros(nw), np.zeros(nw * nw)
            buf, ev = F.buffer()
            ins = [self.theta, self.x0, self._eps_in, c_in, S_in]
            outs = [
                self.p[0, self.n_theta : self.n_theta + nz], self.m0, self.flags[0:1],
                self.flags[1:2], self.z0[0], self.zh[0, :nz],
                self.Abar[0].reshape(-1)[: na * na], self.Cy[0].reshape(-1),
            ]  # fmt: skip
            if self._raw_outputs:
                self.D = np.zeros(F.numel_out(10))
                outs += [self.A, self.B, self.D]
            if fs.get("rhs") is not None:
                ins += [self.x_op, self.u_op]
                outs += [self.f_op, self.affine]
            for i, x in enumerate(ins):
                buf.set_arg(i, memoryview(x))
            for i, x in enumerate(outs):
                buf.set_res(i, memoryview(x))
            self._fused[nw] = (buf, ev, c_in, S_in, ins, outs)
        _, ev, c_in, S_in, _, _ = self._fused[nw]
        self._eval = ev
        self._last = fq
        self._block.values.a6 = fq.brk_address.value
        c_in[:] = fq.c
        S_in[:] = fq.S.T.ravel()  # casadi's column-major
        p = self.p[0]
        p[self.n_theta + nz :] = fq.tail
        self.na[0] = na
        self.n_out[0] = fq.m + 1
        self.boff[1] = fq.nb
        self.H[0] = fq.T / fq.m
        self.zh[0, nz:na] = fq.w0

    def evaluate(self, fq: _Frequency) -> bool:
        """The fused function at :attr:`theta`, :attr:`x0`: True if the start is inside."""
        if fq is not self._last:
            self._bind(fq)
        self._eval()
        return self.flags[0] == 1.0

    def run(self, fq: _Frequency) -> tuple:
        """The C experiment on the arrays :meth:`evaluate` filled: (status, face, steps,
        rhs evals, n_fit, fit list, tau of the escape, tau where it stopped)."""
        block = self._block
        block.call(block.ref)
        st, fc, _, steps, evals, *_, nf = self.ints.tolist()
        f = self.floats.tolist()
        nz = self.nz
        return st, fc, steps, evals, nf, f[2 + nz : 2 + nz + self.ny], f[1], f[0]


# ---------------------------------------------------------------------------------------
# Any card
# ---------------------------------------------------------------------------------------


@dataclass
class PreparedPoint:
    """One point of :class:`PreparedExperiment`: the entries of
    :class:`~symhyd.experiment.generic_points.PointArrays` for that point.

    Attributes
    ----------
    exists : bool
    escape_time : float
        t*_e, NaN where none.
    escape_reason : str
        The face crossed, "" where none.
    fit : dict
        FIT [%] by the card's FIT output names.
    steps, rhs_evals : int
    wall_time : float
        [s] of this call.
    status : int
        0 inside, 1 escaped, >= 2 the integrator's failure code.
    n_fit : int
    fit_step : float
        [t*].
    message : str
    """

    exists: bool
    escape_time: float
    escape_reason: str
    fit: dict
    steps: int
    rhs_evals: int
    wall_time: float
    status: int
    n_fit: int
    fit_step: float
    message: str


class PreparedExperiment:
    """:func:`~symhyd.experiment.generic_points.compiled_points` of one point, prepared for
    a card and one set of options.

    Parameters
    ----------
    card : ModelCard
        The model and its experiment (groups, x(0), driven input, FIT outputs).
    amplitude, periods, rtol, atol, boundary, boundary_tol, fit_step
        As the ``options`` of :func:`~symhyd.experiment.generic_points.compiled_points`
        (nondimensional representation; defaults the same).
    reduce : callable, optional
        As :func:`~symhyd.experiment.generic_points.compiled_points`.

    Raises
    ------
    ParameterError
        A bad option (named), or a card without an experiment (no groups).
    symhyd.toolchain.BuildError
        The compiled library cannot be built.

    Notes
    -----
    A point whose model the prepared C path cannot take (a group at 0, several inputs,
    outputs not linear in x, no symbolic linearization, an affine linearization term, a
    state scale that needs its fallback) runs through ``compiled_points`` itself: the
    result is the same either way. One instance per thread.

    Examples
    --------
    >>> from symhyd.models import get_card
    >>> from symhyd.experiment.prepared import PreparedExperiment
    >>> exp = PreparedExperiment(get_card("cylinder"))
    >>> r = exp({"D": 1.0, "A-": 0.8, "P": 0.07}, 10.0)
    >>> r.exists, sorted(r.fit)
    (True, ['f', 'p_minus', 'p_plus', 's'])
    """

    def __init__(
        self, card, *, amplitude=None, periods=None, rtol=None, atol=None, boundary="closed",
        boundary_tol=None, fit_step=None, reduce=None,
    ):  # fmt: skip
        from symhyd.experiment.defaults import DEFAULT_PERIODS
        from symhyd.experiment.generic import experiment_groups
        from symhyd.numeric import defaults

        self.card = card
        self.reduce = reduce
        self.options = {
            "amplitude": amplitude, "periods": periods, "rtol": rtol, "atol": atol,
            "boundary": boundary, "boundary_tol": boundary_tol, "fit_step": fit_step,
        }  # fmt: skip
        # compiled_points' own readings of the options, once.
        self.amplitude = card.amplitude if amplitude is None else float(amplitude)
        self.periods = DEFAULT_PERIODS if periods is None else float(periods)
        tol = defaults.DEFAULT_BOUNDARY_TOL if boundary_tol is None else boundary_tol
        self.eps = defaults.boundary_eps(boundary, tol)
        self.rtol = defaults.DEFAULT_RTOL if rtol is None else float(rtol)
        self.atol = defaults.DEFAULT_ATOL if atol is None else float(atol)
        self.step = fit_step
        self.groups = tuple(g.parameter for g in experiment_groups(card))
        self.keys = tuple(card.fit_output_names)
        self._core = None  # None: not prepared yet; False: every point by compiled_points
        self._freqs: dict = {}

    def _prepare(self) -> None:
        from symhyd.experiment.compiled_experiment import LANES
        from symhyd.experiment.generic import _operating_function, symbolic_linearization
        from symhyd.experiment.generic_points import _library
        from symhyd.models.card import _x0_function
        from symhyd.numeric import defaults
        from symhyd.numeric.domain import margin_function, scale_function
        from symhyd.numeric.functions import output_matrix_function, rhs_function
        from symhyd.numeric.rosenbrock import FAILURES, TABLEAUS
        from symhyd.numeric.rosenbrock.tableaus import DEFAULT_TABLEAU
        from symhyd.numeric.signals import Sine

        card = self.card
        m = card.model
        lin = symbolic_linearization(m) if len(m.inputs) == 1 else None
        cf = output_matrix_function(m) if lin is not None else None
        if cf is None:
            self._core = False
            return
        problem, lib = _library(card)
        self.problem = problem
        self.face_names = tuple(problem.face_names)
        self.failures = FAILURES
        self.method_name = TABLEAUS[DEFAULT_TABLEAU]["name"]
        names = m.parameter_names
        unity = set(card.unity_set())
        functions = {
            "x_scale": scale_function(m),
            "margins": margin_function(m),
            "linearized": lin,
            "output_matrix": cf,
            "rows": [m.output_names.index(o) for o in self.keys],
            "input_index": card.driven_input_index,
            "open_faces": tuple(problem.open_faces),
            "rhs": rhs_function(m),
        }
        self._core = core = PointCall(
            lib, functions, n_params=4 + Sine.n_params, eps=self.eps, rtol=self.rtol,
            atol=self.atol, escape_rtol=defaults.DEFAULT_ESCAPE_RTOL,
            max_steps=defaults.DEFAULT_MAX_STEPS, lanes=LANES, raw=True,
        )  # fmt: skip
        self.sec = core.sec
        core.theta[:] = [1.0 if n in unity else 0.0 for n in names]
        self._slots = tuple((names.index(g), g) for g in self.groups)
        # card.x0's function and reference_point's (opening 0: the center of Ω's box),
        # looked up once (their caches hash the model on every call).
        self._x0_of = _x0_function(m, card.initial_state_exprs())
        self._op = _operating_function(m)

    def _frequency(self, f: float) -> _Frequency:
        fq = self._freqs.get(f)
        if fq is None:
            from symhyd.numeric import fit as _fit
            from symhyd.numeric.signals import sine

            T_u = self.periods / f
            n = max(1, round(T_u / (_fit.fit_step(f) if self.step is None else self.step)))
            if len(self._freqs) > 64:
                self._freqs.clear()
            fq = self._freqs[f] = self._core.frequency(T_u, n, sine(self.amplitude, f))
        return fq

    def _by_chunk(self, values, f) -> PreparedPoint:
        from symhyd.experiment.generic_points import compiled_points

        t0 = time.perf_counter()
        a = compiled_points(self.card, [(values, f)], self.options, self.reduce)
        return PreparedPoint(
            exists=bool(a.exists[0]),
            escape_time=float(a.escape_time[0]),
            escape_reason=str(a.escape_reason[0]),
            fit=dict(zip(self.keys, a.fit[0].tolist(), strict=True)),
            steps=int(a.steps[0]),
            rhs_evals=int(a.rhs_evals[0]),
            wall_time=time.perf_counter() - t0,
            status=int(a.status[0]),
            n_fit=int(a.n_fit[0]),
            fit_step=float(a.fit_step[0]),
            message=str(a.message[0]),
        )

    def __call__(self, values, freq) -> PreparedPoint:
        """The experiment at the groups ``values`` (keyed by parameter name, as
        ``compiled_points`` takes them) and f* = ``freq``.

        Returns
        -------
        PreparedPoint
            ``compiled_points``'s entries for that point; ``wall_time`` is this call's.
        """
        t_start = time.perf_counter()
        if self._core is None:
            self._prepare()
        core = self._core
        if core is False or any(v == 0.0 for v in values.values()):  # point_card's test
            return self._by_chunk(values, freq)
        th = core.theta
        try:
            for i, g in self._slots:
                th[i] = float(values[g])
        except KeyError:
            from symhyd.experiment.generic import theta_of

            theta_of(self.card, values)  # its error, naming the missing groups
            raise
        f = float(freq)
        if not (0.0 < f < math.inf):  # compiled_points' own answer to such an f*
            return self._by_chunk(values, freq)
        fq = self._frequency(f)
        x0 = self._x0_of(*th.tolist())
        try:
            core.x0[:] = x0
        except ValueError:  # a column (nested lists)
            core.x0[:] = np.asarray(x0, dtype=float).reshape(-1)
        core.x_op[:] = self._op(th)
        inside = core.evaluate(fq)
        if not self._exact(core):
            return self._by_chunk(values, freq)
        if inside:
            status, face, steps, evals, n_fit, fit, tau_e, res0 = core.run(fq)
            te = tau_e * fq.T if status == 1 else math.nan
        else:
            status, face, steps, evals, n_fit = 1, int(np.argmin(core.m0)), -1, -1, 1
            fit, te, res0 = [math.nan] * len(self.keys), 0.0, math.nan
            # compiled_points' counts of a point that did not run.
            steps = evals = 0
        names = self.face_names
        if status == 0:
            message, reason = "stayed inside Omega", ""
        elif status == 1:
            reason = names[face]
            message = (
                f"left Omega through {reason} at t = {te:.12g}"
                if inside
                else "initial state is not inside Omega "
                f"({'closed' if self.eps > 0 else 'open'} boundary): {reason}"
            )
        else:
            reason = ""
            message = (
                f"{self.method_name} failed: {self.failures.get(status, status)} at normalized "
                f"time tau = {res0:.9g} (last output time reached: t = {(n_fit - 1) * fq.h:.9g})"
            )
        return PreparedPoint(
            exists=status == 0,
            escape_time=te,
            escape_reason=reason,
            fit=dict(zip(self.keys, fit, strict=True)),
            steps=steps,
            rhs_evals=evals,
            wall_time=time.perf_counter() - t_start,
            status=status,
            n_fit=n_fit,
            fit_step=fq.h,
            message=message,
        )

    def _exact(self, core: PointCall) -> bool:
        """Whether the prepared numbers are compiled_points' (else it runs the point): the
        state scale needed no fallback and the linearization has no affine term
        (linear_all's c = f(x_op, 0) - A x_op, in its operations, and its test).

        The fused function's bounds on max |c| decide it, unless the bound of the test
        lies between them: then c is formed in linear_all's operations."""
        if core.flags[1] != 1.0:
            return False
        hi, lo, b_max = core.affine.tolist()
        # b_max = max |B| but where B holds a NaN, which casadi's max skips (numpy's bound
        # below is NaN there, and the test passes; the bounds may not: a degenerate B).
        bound = 1e-9 * self.amplitude * b_max
        if hi <= bound:
            return True
        if lo > bound:
            return False
        nz = core.nz
        A = core.A.reshape(nz, nz).T[None]
        c_all = core.f_op[None] - np.einsum("kij,kj->ki", A, core.x_op[None])
        return not np.abs(c_all).max() > 1e-9 * self.amplitude * np.abs(core.B).max()
