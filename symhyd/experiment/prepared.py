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
* one ``ros_experiment`` call on those arrays (ctypes arguments converted once).

The fused function is an MX graph that CALLS the same casadi functions as the chunk
(x_scale, margins, the linearization, the output matrix), each evaluated as itself, and
forms the change of coordinates with the elementwise operations of ``run_prepared``
(A_z = A x_s,j / x_s,i, B_z = B / x_s, C_z = C x_s, z(0) = x(0) / x_s): the numbers are
those of the chunk, bit for bit (tests/test_prepared_experiment.py), so a lone point and
the sweep agree exactly.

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

from symhyd.errors import ParameterError

__all__ = ["PointCall", "PreparedExperiment", "fused_function"]

_NA_EXTRA = 4  # experiment.c: NA_MAX = NZ + 4 (compiled_experiment.NA_MAX_EXTRA)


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

    Returns
    -------
    casadi.Function
        ``(theta, x0, eps, c, S) -> (x_s, m0, inside, scale_ok, z0, z0, Ābar^T, C_z^T
        [, A, B, D])``: Ā^T and C_z^T so that casadi's column-major layout is the C
        experiment's row-major one.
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
    # run_prepared's elementwise operations, in its order.
    Az = (A * ca.repmat(xs.T, nz, 1)) / ca.repmat(xs, 1, nz)
    Bz = B / xs
    Bc = ca.repmat(Bz, 1, nw) * ca.repmat(c.T, nz, 1)
    Abar = ca.vertcat(ca.horzcat(Az, Bc), ca.horzcat(ca.DM.zeros(nw, nz), S))
    Cz = C * ca.repmat(xs.T, ny, 1)
    z0 = x0 / xs
    outs = [xs, m, inside, ok, z0, z0, ca.densify(Abar.T), ca.densify(Cz.T)]
    if raw:
        outs += [A, B, ca.densify(lin[3])]
    return ca.Function("prepared_point", [th, x0, eps, c, S], outs)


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
        fn = lib.ros_experiment
        # The C call's arguments but the breakpoints' address (per f*, slot 6), converted
        # to their C types once, for a handle on the function without argtypes (ctypes
        # then passes them as they are: 3 instead of 6 us a call).
        args = [
            1, self.n_p, *a, None, *b, float(rtol), float(atol), int(max_steps),
            float(escape_rtol), *c, None, None, int(lanes), addr(fl, 2 + nz + ny),
        ]  # fmt: skip
        self._args = [
            x if isinstance(x, ctypes._SimpleCData) else t(x)
            for x, t in zip(args, fn.argtypes, strict=True)
        ]
        raw_fn = ctypes.CDLL(lib._name, handle=lib._handle).ros_experiment
        raw_fn.restype = fn.restype
        self._raw = raw_fn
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
                raw=self._raw_outputs,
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
            for i, x in enumerate(ins):
                buf.set_arg(i, memoryview(x))
            for i, x in enumerate(outs):
                buf.set_res(i, memoryview(x))
            self._fused[nw] = (buf, ev, c_in, S_in, ins, outs)
        _, ev, c_in, S_in, _, _ = self._fused[nw]
        self._eval = ev
        self._last = fq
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
        args = self._args
        args[6] = fq.brk_address
        self._raw(*args)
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
