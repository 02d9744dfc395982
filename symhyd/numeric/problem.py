"""The scaled problem both integrators integrate, and its one parameter layout.

:func:`scaled_problem` (model, signal class, right-hand side) returns a frozen
:class:`ScaledProblem`. CVODES (:mod:`symhyd.numeric.cvodes`) and the compiled Rosenbrock
integrator (:mod:`symhyd.numeric.rosenbrock`) both read it, and nothing else, so neither
imports the other or :mod:`symhyd.numeric.simulation`.

The problem
-----------
* Scaled state z = x / x_scale and normalized time τ = (t − t0)/T.
* The model's right-hand side is evaluated at the state projected onto the closed box
  of Ω's single-state faces (an *open* face, where the right-hand side is singular, is
  approached to within ``S_CLAMP`` of its span) with guarded square roots, so nothing
  is NaN outside Ω.
* Outside Ω the right-hand side is *frozen* (zero) when the ``freeze`` parameter is 1; a
  clock state (dc/dτ = 1 inside, 0 outside) records where the freeze happened.

Faces (from ``model.domain``, analyzed in :mod:`symhyd.numeric.domain`)
-----------------------------------------------------------------------
Open faces (the right-hand side is singular there) need margin > 0; closed faces need
margin + eps ≥ 0, with eps = +tol for the ``"closed"`` boundary convention and −tol for
``"open"``.

Parameter layout
----------------
``p = [theta (q) | x_scale (n) | t0 | T | eps | freeze | signal parameters (m × n_params)]``
(:class:`ParameterLayout`); for the cylinder with one input this is the historical
16 + n_params layout.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from symhyd.errors import ParameterError
from symhyd.numeric.domain import (
    S_CLAMP,
    AffineFaces,
    Face,
    clamp_function,
    face_analysis,
    face_coefficients,
    margin_function,
    margins_from,
    margins_numpy,
    natural_state_scale,
    operating_point,
    scale_fallback,
    scale_function,
)
from symhyd.numeric.functions import guarded_rhs_function
from symhyd.numeric.signals import FunctionSignal

__all__ = [
    "S_CLAMP",
    "Face",
    "ParameterLayout",
    "ScaledProblem",
    "face_analysis",
    "margin_function",
    "margins_numpy",
    "natural_state_scale",
    "operating_point",
    "scale_fallback",
    "scale_function",
    "scaled_problem",
]

# ---------------------------------------------------------------------------------------
# Layout and problem
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ParameterLayout:
    """Where each number sits in the integrator parameter vector ``p``.

    ``p = [theta | x_scale | t0 | T | eps | freeze | signal parameters]``.
    """

    n_theta: int
    n_x: int
    n_signal: int  # signal parameters in total (all inputs)

    @property
    def theta(self) -> slice:
        return slice(0, self.n_theta)

    @property
    def x_scale(self) -> slice:
        return slice(self.n_theta, self.n_theta + self.n_x)

    @property
    def t0(self) -> int:
        return self.n_theta + self.n_x

    @property
    def T(self) -> int:
        return self.t0 + 1

    @property
    def eps(self) -> int:
        return self.t0 + 2

    @property
    def freeze(self) -> int:
        return self.t0 + 3

    @property
    def signal(self) -> slice:
        return slice(self.t0 + 4, self.t0 + 4 + self.n_signal)

    @property
    def size(self) -> int:
        return self.t0 + 4 + self.n_signal

    def pack(self, theta, x_scale, t0, T, eps, freeze, signal_params, out=None) -> np.ndarray:
        """Fill (or allocate) ``p``. ``freeze = 1`` freezes the dynamics outside Ω."""
        p = np.empty(self.size) if out is None else out
        p[self.theta], p[self.x_scale] = theta, x_scale
        p[self.t0], p[self.T], p[self.eps], p[self.freeze] = t0, T, eps, freeze
        p[self.signal] = signal_params
        return p


@dataclass(frozen=True, eq=False)
class ScaledProblem:
    """The scaled, frozen-outside-Ω problem of one model, signal class and right-hand side.

    Build it with :func:`scaled_problem` (cached). ``rhs`` is ``"casadi"`` (the in-process
    guarded Function) or a casadi Function with the signature of
    :func:`symhyd.numeric.functions.guarded_rhs_function` (for instance the compiled
    generated code, loaded by the caller).
    """

    model: object
    signal_cls: type
    rhs: object = "casadi"

    def __post_init__(self):
        # Everything a simulation reads per call, computed once (no model hashing per call).
        put = object.__setattr__
        faces = face_analysis(self.model)
        put(self, "n_x", len(self.model.states))
        put(self, "n_u", len(self.model.inputs))
        put(self, "faces", faces)
        put(self, "face_names", tuple(f.name for f in faces))
        put(self, "open_faces", tuple(f.open for f in faces))
        n_sig = 0 if self.function_input else self.signal_cls.n_params * self.n_u
        put(self, "layout", ParameterLayout(len(self.model.parameters), self.n_x, n_sig))
        coef, info = face_coefficients(self.model)
        put(self, "_coefficients", coef)
        put(self, "_affine", AffineFaces.of(info))
        put(self, "_scale", scale_function(self.model))
        put(self, "_numbers", {})

    def _numeric(self, kind: str, f, *args) -> tuple:
        # Face coefficients and scales at one θ (and x_scale), cached for the last few θ:
        # a simulation evaluates the margins many times at the same θ.
        key = (kind, *(np.asarray(a, dtype=float).tobytes() for a in args))
        hit = self._numbers.get(key)
        if hit is None:
            if len(self._numbers) > 64:
                self._numbers.clear()
            hit = tuple(np.asarray(v, dtype=float).ravel() for v in f.call(list(args)))
            self._numbers[key] = hit
        return hit

    def natural_state_scale(self, theta) -> np.ndarray:
        """:func:`natural_state_scale` for θ given as a float vector (cached per θ)."""
        return self._numeric("scale", self._scale, theta)[0].copy()

    @property
    def function_input(self) -> bool:
        """A sampled input u(t) (piecewise linear on the output grid, a control input)."""
        return self.signal_cls is FunctionSignal

    # ---- pieces -------------------------------------------------------------------
    def pack(self, theta, x_scale, t0, T, eps, freeze, signals, out=None) -> np.ndarray:
        """``p`` for θ, x_scale, the span, eps, freeze and the input signals (one per input)."""
        sig = [] if self.function_input else [np.asarray(s.parameters()) for s in signals]
        sp_ = np.concatenate(sig) if sig else np.zeros(0)
        return self.layout.pack(theta, x_scale, t0, T, eps, freeze, sp_, out)

    def margins(self, x, theta, x_scale, eps) -> list:
        """Normalized face margins (casadi SX or MX expressions, list in face order)."""
        return margin_function(self.model)(x, theta, x_scale, eps)

    def inside(self, m):
        """casadi: 1 if every margin is inside (open faces > 0, closed faces >= 0)."""
        ok = None
        for k, is_open in enumerate(self.open_faces):
            c = m[k] > 0 if is_open else m[k] >= 0
            ok = c if ok is None else ca.logic_and(ok, c)
        return ca.DM(1) if ok is None else ok

    def dae(self) -> dict:
        """casadi integrator problem ``{x: z (n + 1 clock), t: tau, p, ode[, u]}``."""
        return _dae(self)

    def scaled_functions(self) -> tuple[ca.Function, ca.Function, ca.Function]:
        """(rhs(z, tau, p) -> f, jac(z, tau, p) -> (f, dfdz dense, dfdtau), margins(z, p) -> m).

        For a fixed-step or compiled integrator: the dynamics of :meth:`dae` without the
        clock (freeze flag included), their casadi AD derivatives, and the face margins.
        """
        return _scaled_functions(self)

    def input_split_functions(self) -> tuple[ca.Function, ca.Function]:
        """(rhs_u(z, u, p) -> f, input(tau, p) -> u): :meth:`scaled_functions`'s rhs with
        the input u as an argument, and the signal apart: rhs(z, tau, p) =
        rhs_u(z, input(tau, p), p), the same operations. A compiled integrator then
        evaluates the signal at all stage times of a step up front, off the chain of
        stages."""
        return _input_split_functions(self)

    # ---- numpy --------------------------------------------------------------------
    def margins_numpy(self, X: np.ndarray, theta, x_scale, eps: float) -> np.ndarray:
        """Margins (N, f) of states X (N, n) (the same numbers as :meth:`margins`)."""
        key = (
            "offsets",
            np.asarray(theta, dtype=float).tobytes(),
            np.asarray(x_scale).tobytes(),
            eps,
        )
        hit = self._numbers.get(key)
        if hit is None:
            const, den = self._numeric("faces", self._coefficients, theta, x_scale)
            aff = self._affine
            hit = self._numbers[key] = (aff.offsets(const, eps), den[aff.faces])
        return margins_from(self.model, self._affine, *hit, X, theta, x_scale, eps)

    def inside_numpy(self, m: np.ndarray) -> np.ndarray:
        """Row-wise inside test of margins (N, f)."""
        from symhyd.numeric.defaults import inside_margins

        return inside_margins(m, self.open_faces)


_BY_IDENTITY: dict = {}


def scaled_problem(model, signal_cls: type, rhs="casadi") -> ScaledProblem:
    """The (cached) :class:`ScaledProblem` of a model for a signal class and right-hand side.

    Looked up by the identity of the model first (hashing a model hashes its sympy
    declaration), then by value.
    """
    key = (id(model), signal_cls, rhs if isinstance(rhs, str) else id(rhs))
    hit = _BY_IDENTITY.get(key)
    if hit is not None and hit[0] is model and hit[1] is rhs:
        return hit[2]
    problem = _scaled_problem(model, signal_cls, rhs)
    _BY_IDENTITY[key] = (model, rhs, problem)
    return problem


@cache
def _scaled_problem(model, signal_cls: type, rhs="casadi") -> ScaledProblem:
    if not isinstance(rhs, (str, ca.Function)) or (isinstance(rhs, str) and rhs != "casadi"):
        raise ParameterError(f"rhs must be 'casadi' or a casadi Function, got {rhs!r}")
    if isinstance(rhs, ca.Function):
        n, m, q = len(model.states), len(model.inputs), len(model.parameters)
        if (
            rhs.n_in() != 3
            or rhs.n_out() != 1
            or [rhs.numel_in(i) for i in range(3)] != [n, m, q]
            or rhs.numel_out(0) != n
        ):
            raise ParameterError(
                f"backend: the right-hand side Function must be (x[{n}], u[{m}], theta[{q}]) "
                f"-> (xdot[{n}]) for model {model.name!r}, got {rhs}"
            )
    return ScaledProblem(model, signal_cls, rhs)


def _rhs_and_sym(problem: ScaledProblem):
    if isinstance(problem.rhs, ca.Function):
        return problem.rhs, ca.MX
    return guarded_rhs_function(problem.model), ca.SX


@cache
def _dae(problem: ScaledProblem, symbolic_input: bool = False) -> dict:
    # symbolic_input: the input u stays a symbol (dae["u"]) and its signal expression is
    # dae["input"], so that a compiled integrator can evaluate the signal apart.
    F, sym = _rhs_and_sym(problem)
    n, m, lay = problem.n_x, problem.n_u, problem.layout
    z = sym.sym("z", n + 1)
    tau = sym.sym("tau")
    p = sym.sym("p", lay.size)
    th, xs = p[lay.theta], p[lay.x_scale]
    t0, T, eps, freeze = p[lay.t0], p[lay.T], p[lay.eps], p[lay.freeze]
    x = z[0:n] * xs
    inside = problem.inside(problem.margins(x, th, xs, eps))
    alive = ca.logic_or(inside, freeze == 0)
    x_c = clamp_function(problem.model)(x, th, xs)
    t = t0 + tau * T
    dae = {"x": z, "t": tau, "p": p}
    if problem.function_input:
        # Piecewise-linear input: control column k holds, per input, (u at interval start,
        # slope in τ, interval start τ) for the output interval ending at τ_k.
        uc = sym.sym("uc", 3 * m)
        u = ca.vertcat(*[uc[3 * j] + uc[3 * j + 1] * (tau - uc[3 * j + 2]) for j in range(m)])
        dae["u"] = uc
    else:
        k = problem.signal_cls.n_params
        s0 = lay.signal.start
        u = ca.vertcat(
            *[problem.signal_cls.casadi_expr(t, p[s0 + j * k : s0 + (j + 1) * k]) for j in range(m)]
        )
        if symbolic_input:
            dae["input"], u = u, sym.sym("u", m)
            dae["u"] = u
    f = F(x_c, u, th)
    rate = ca.vertcat(T * f / xs, 1.0)
    dae["ode"] = ca.if_else(alive, rate, sym.zeros(n + 1))
    return dae


@cache
def _scaled_functions(problem: ScaledProblem):
    if problem.function_input:
        raise ParameterError("the scaled functions need a named signal (sine, constant)")
    dae = _dae(problem)
    n, lay = problem.n_x, problem.layout
    z5, tau, p = dae["x"], dae["t"], dae["p"]
    sym = ca.SX if isinstance(z5, ca.SX) else ca.MX
    z = sym.sym("z", n)
    ode = ca.substitute(dae["ode"][0:n], z5, ca.vertcat(z, 0))
    jz = ca.densify(ca.jacobian(ode, z))
    jt = ca.densify(ca.jacobian(ode, tau))
    rhs = ca.Function("problem_rhs", [z, tau, p], [ode], ["z", "tau", "p"], ["f"])
    jac = ca.Function(
        "problem_jac", [z, tau, p], [ode, jz, jt], ["z", "tau", "p"], ["f", "dfdz", "dfdtau"]
    )
    th, xs, eps = p[lay.theta], p[lay.x_scale], p[lay.eps]
    m = problem.margins(z * xs, th, xs, eps)
    marg = ca.Function("problem_margins", [z, p], [m], ["z", "p"], ["m"])
    return rhs, jac, marg


@cache
def _input_split_functions(problem: ScaledProblem):
    if problem.function_input:
        raise ParameterError("the scaled functions need a named signal (sine, constant)")
    dae = _dae(problem, symbolic_input=True)
    n = problem.n_x
    z5, tau, p, u = dae["x"], dae["t"], dae["p"], dae["u"]
    z = (ca.SX if isinstance(z5, ca.SX) else ca.MX).sym("z", n)
    ode = ca.substitute(dae["ode"][0:n], z5, ca.vertcat(z, 0))
    rhs_u = ca.Function("problem_rhs_u", [z, u, p], [ode], ["z", "u", "p"], ["f"])
    inp = ca.Function("problem_input", [tau, p], [dae["input"]], ["tau", "p"], ["u"])
    return rhs_u, inp
