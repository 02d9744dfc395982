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

Faces (from ``model.domain``: name -> expression ≥ 0 inside)
-------------------------------------------------------------
A face that is affine in one state x_i, e = a(θ) + c(θ) x_i with c of known sign, bounds
x_i by −a/c. When x_i is bounded on both sides its margin is normalized by the span
(e / (|c| span)), else by the state's ``x_scale``; other faces use the raw expression.
A face is *open* when a denominator of the right-hand side vanishes on it (the
cylinder's walls s = ±L/2, where a chamber volume is 0): inside means margin > 0 there.
The other faces are *closed*: inside means margin + eps ≥ 0, with eps = +tol for the
``"closed"`` boundary convention and −tol for ``"open"``.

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
import sympy as sp

from symhyd.errors import ParameterError
from symhyd.numeric.functions import guarded_rhs_function
from symhyd.numeric.signals import FunctionSignal
from symhyd.numeric.translate import to_casadi

__all__ = [
    "S_CLAMP",
    "Face",
    "ParameterLayout",
    "ScaledProblem",
    "face_analysis",
    "scaled_problem",
    "natural_state_scale",
    "operating_point",
    "scale_function",
    "margin_function",
    "margins_numpy",
]

#: Open faces are approached to within S_CLAMP times half the state's span (finite volumes).
S_CLAMP = 1e-12


@dataclass(frozen=True)
class Face:
    """One face of Ω, analyzed.

    Attributes
    ----------
    name : str
        The escape reason.
    expr : sympy.Expr
        ≥ 0 inside Ω.
    open : bool
        The right-hand side is singular on the face: the state must stay strictly inside.
    state : int or None
        Index of the one state the face is affine in (e = a + c x_state), else None.
    offset, slope : sympy.Expr or None
        a(θ) and c(θ) of an affine face.
    """

    name: str
    expr: sp.Expr
    open: bool
    state: int | None = None
    offset: sp.Expr | None = None
    slope: sp.Expr | None = None

    @property
    def bound(self) -> sp.Expr | None:
        """The value −a/c of x_state on the face (None for a non-affine face)."""
        return None if self.state is None else sp.simplify(-self.offset / self.slope)

    @property
    def upper(self) -> bool:
        """An affine face that bounds its state from above (c < 0)."""
        return self.state is not None and bool(self.slope.is_negative)


def _denominators(expr) -> list:
    out = []
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Pow) and node.exp.is_negative:
            out.append(node.base)
    return out


def _singular_on(dens, sym, value) -> bool:
    for d in dens:
        if d.has(sym):
            try:
                if sp.simplify(d.subs(sym, value)) == 0:
                    return True
            except (TypeError, ValueError):  # pragma: no cover - sympy corner cases
                continue
    return False


@cache
def face_analysis(model) -> tuple[Face, ...]:
    """The faces of Ω with their affine form and whether they are open (see module doc)."""
    xs = [v.symbol for v in model.states]
    dens = [
        d
        for e in model.rhs
        for d in _denominators(sp.together(e) if not e.has(sp.Piecewise) else e)
    ]
    dens += [d for e in model.rhs for d in _denominators(e)]
    faces = []
    for name, expr in model.domain:
        expr = sp.sympify(expr)
        used = [i for i, s in enumerate(xs) if expr.has(s)]
        if len(used) == 1:
            i = used[0]
            c = sp.simplify(expr.diff(xs[i]))
            a = sp.simplify(expr.subs(xs[i], 0))
            affine = (
                not c.has(*xs)
                and c.is_zero is False
                and (c.is_positive or c.is_negative)
                and sp.simplify(sp.expand(expr - a - c * xs[i])) == 0
            )
            if affine:
                bound = sp.simplify(-a / c)
                is_open = _singular_on(dens, xs[i], bound)
                faces.append(Face(name, expr, is_open, i, a, c))
                continue
        faces.append(Face(name, expr, False))
    return tuple(faces)


@cache
def _state_bounds(model) -> tuple[tuple, ...]:
    """Per state: (lower Face or None, upper Face or None, span expression or None)."""
    out = []
    for i in range(len(model.states)):
        lo = [f for f in face_analysis(model) if f.state == i and not f.upper]
        hi = [f for f in face_analysis(model) if f.state == i and f.upper]
        lo_f = lo[0] if len(lo) == 1 else None
        hi_f = hi[0] if len(hi) == 1 else None
        span = sp.simplify(hi_f.bound - lo_f.bound) if lo_f and hi_f else None
        out.append((lo_f, hi_f, span))
    return tuple(out)


@cache
def operating_point(model) -> tuple:
    """The default linearization point: the center of Ω's box (states bounded on both
    sides by single-state faces), 0 for the other states. The cylinder: (0, 0, P/2, P/2)."""
    out = []
    for lo, hi, span in _state_bounds(model):
        out.append(sp.simplify((lo.bound + hi.bound) / 2) if span is not None else sp.Integer(0))
    return tuple(out)


# ---------------------------------------------------------------------------------------
# Natural state scales (error weights)
# ---------------------------------------------------------------------------------------


@cache
def scale_function(model) -> ca.Function:
    # A state bounded on both sides: its span. Any other state x_i: the scale at which
    # its energy H_ii x_i²/2 matches the largest energy |H_jk| s_j s_k of the bounded
    # states (for the cylinder's momentum: sqrt(M L A+ P), the momentum reached when the
    # force A+ P acts over the stroke L). Both transform like the state under a
    # structure-preserving scaling, so the error control is the same in the original
    # and the scaled representation (Theorem 1 runs take the same steps). 0 = no rule.
    syms = [v.symbol for v in model.states]
    bounds = _state_bounds(model)
    spans = [b[2] for b in bounds]
    center = {}
    for s, (lo, hi, span) in zip(syms, bounds, strict=True):
        center[s] = (lo.bound + hi.bound) / 2 if span is not None else sp.Integer(0)
    hess = sp.hessian(model.H, syms).subs(center)
    bounded = [i for i, sp_ in enumerate(spans) if sp_ is not None]
    energies = [
        sp.Abs(hess[j, k]) * spans[j] * spans[k]
        for a, j in enumerate(bounded)
        for k in bounded[a:]
        if hess[j, k] != 0
    ]
    scale = []
    for i, span in enumerate(spans):
        if span is not None:
            scale.append(span)
        elif energies and hess[i, i] != 0:
            E = energies[0] if len(energies) == 1 else sp.Max(*energies)
            scale.append(sp.sqrt(E / sp.Abs(hess[i, i])))
        else:
            scale.append(sp.Integer(0))
    return _build_scale([v.symbol for v in model.parameters], scale)


def _sym_map(syms, vec):
    return {s: vec[k] for k, s in enumerate(syms)}


def _sx_inputs(model):
    """SX x[n], theta[q], x_scale[n] and the parameter symbol -> theta[k] map."""
    n, q = len(model.states), len(model.parameters)
    x, th, xs = ca.SX.sym("x", n), ca.SX.sym("theta", q), ca.SX.sym("x_scale", n)
    return x, th, xs, _sym_map([v.symbol for v in model.parameters], th)


def _build_scale(th_syms, scale) -> ca.Function:
    th = ca.SX.sym("theta", len(th_syms))
    out = to_casadi(sp.Matrix(scale), _sym_map(th_syms, th), guard_sqrt=True)
    return ca.Function("x_scale", [th], [out], ["theta"], ["x_scale"])


def natural_state_scale(model, theta, x0=None) -> np.ndarray:
    """Per-state error scales of the simulator (units of the states).

    A state bounded on both sides by faces of Ω: the span (the cylinder: L for s, P for
    the pressures). Any other state: the energy rule of the module source (the cylinder's
    momentum: sqrt(M L A+ P)). Where neither applies: |x0_i|, else 1.

    Parameters
    ----------
    model : PortHamiltonianModel or str
        The model or a registered name.
    theta : mapping or sequence
    x0 : sequence, optional
        Initial state, for the fallback.

    Returns
    -------
    ndarray (n,)
    """
    from symhyd.models import resolve

    model = resolve(model)
    th = np.asarray(model.theta_values(theta), dtype=float)
    return scale_fallback(np.array(scale_function(model)(th), dtype=float).ravel(), x0)


def scale_fallback(xs: np.ndarray, x0=None) -> np.ndarray:
    """Scales where the rules give none (0, inf, NaN): |x0_i|, else 1."""
    bad = ~(np.isfinite(xs) & (xs > 0))
    if bad.any():
        fb = np.ones_like(xs)
        if x0 is not None:
            a = np.abs(np.asarray(x0, dtype=float).ravel())
            fb = np.where(a > 0, a, 1.0)
        xs[bad] = fb[bad]
    return xs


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
        put(self, "_coefficients", _face_coefficients(self.model))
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

    # ---- numpy --------------------------------------------------------------------
    def margins_numpy(self, X: np.ndarray, theta, x_scale, eps: float) -> np.ndarray:
        """Margins (N, f) of states X (N, n) (the same numbers as :meth:`margins`)."""
        coef, info = self._coefficients
        const, den = self._numeric("faces", coef, theta, x_scale)
        return _margins_from(self.model, info, const, den, X, theta, x_scale, eps)

    def inside_numpy(self, m: np.ndarray) -> np.ndarray:
        """Row-wise inside test of margins (N, f)."""
        m = np.atleast_2d(m)
        ok = np.ones(len(m), dtype=bool)
        for k, is_open in enumerate(self.open_faces):
            ok &= (m[:, k] > 0) if is_open else (m[:, k] >= 0)
        return ok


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


@cache
def _face_coefficients(model) -> tuple[ca.Function, tuple]:
    """(coef(theta, x_scale) -> (const[f], den[f]), per-face (state, sign, open) or None).

    An affine face's normalized margin is (const + eps_k) + sign · (x_i / den); a
    non-affine face has None (its margin is its guarded expression + eps_k).
    """
    _, th, xs, tmap = _sx_inputs(model)
    spans = [b[2] for b in _state_bounds(model)]
    consts, dens, info = [], [], []
    for f in face_analysis(model):
        if f.state is None:
            consts.append(ca.SX(0.0))
            dens.append(ca.SX(1.0))
            info.append(None)
            continue
        i, span = f.state, spans[f.state]
        if span is not None:
            # a/(|c| span) simplified symbolically (the cylinder: 1/2, 0, 1), so that the
            # margins are exactly 0.5 − s/L, p/P + eps and 1 + eps − p/P.
            const = to_casadi(sp.simplify(f.offset / (sp.Abs(f.slope) * span)), tmap)
            den = to_casadi(span, tmap)
        else:
            den = to_casadi(sp.Abs(f.slope), tmap) * xs[i]
            const = to_casadi(f.offset, tmap) / den
        consts.append(const)
        dens.append(den)
        info.append((i, 1.0 if f.slope.is_positive else -1.0, f.open))
    empty = ca.SX(0, 1)
    coef = ca.Function(
        "face_coefficients",
        [th, xs],
        [ca.vertcat(*consts) if consts else empty, ca.vertcat(*dens) if dens else empty],
        ["theta", "x_scale"],
        ["const", "den"],
    )
    return coef, tuple(info)


@cache
def margin_function(model) -> ca.Function:
    """``margins(x, theta, x_scale, eps) -> m[f]``: normalized face margins (module doc)."""
    x, th, xs, full = _sx_inputs(model)
    eps = ca.SX.sym("eps")
    full.update(_sym_map([v.symbol for v in model.states], x))
    coef, info = _face_coefficients(model)
    const, den = coef(th, xs)
    out = []
    for k, (f, data) in enumerate(zip(face_analysis(model), info, strict=True)):
        e_k = 0.0 if f.open else eps
        if data is None:
            out.append(to_casadi(f.expr, full, guard_sqrt=True) + e_k)
        else:
            i, sign, _ = data
            out.append((const[k] + e_k) + sign * (x[i] / den[k]))
    m = ca.vertcat(*out) if out else ca.SX(0, 1)
    return ca.Function("margins", [x, th, xs, eps], [m], ["x", "theta", "x_scale", "eps"], ["m"])


def margins_numpy(model, X: np.ndarray, theta, x_scale, eps: float) -> np.ndarray:
    """Margins (N, f) of states X (N, n): numpy for affine faces (the same operations as
    :func:`margin_function`, so the same numbers), casadi for the others."""
    coef, info = _face_coefficients(model)
    const, den = (np.asarray(v, dtype=float).ravel() for v in coef(theta, x_scale))
    return _margins_from(model, info, const, den, X, theta, x_scale, eps)


def _margins_from(model, info, const, den, X, theta, x_scale, eps) -> np.ndarray:
    X = np.atleast_2d(np.asarray(X, dtype=float))
    aff = [k for k, d in enumerate(info) if d is not None]
    out = np.empty((len(X), len(info)))
    if aff:
        idx = [info[k][0] for k in aff]
        sign = np.array([info[k][1] for k in aff])
        tol = np.array([0.0 if info[k][2] else eps for k in aff])
        # Elementwise the operations of margin_function: (const + eps_k) + sign (x / den).
        out[:, aff] = (const[aff] + tol) + sign * (X[:, idx] / den[aff])
    if len(aff) < len(info):
        f = margin_function(model) if len(X) == 1 else _margin_map(model, len(X))
        full = np.array(f(X.T, theta, x_scale, eps), dtype=float).reshape(len(info), -1).T
        rest = [k for k, d in enumerate(info) if d is None]
        out[:, rest] = full[:, rest]
    return out


@cache
def _margin_map(model, N: int) -> ca.Function:
    return margin_function(model).map(N)


@cache
def _clamp_function(model) -> ca.Function:
    # Projection onto the box of single-state faces; open faces stay S_CLAMP inside.
    x, th, xs, tmap = _sx_inputs(model)
    out = []
    for i, (lo, hi, span) in enumerate(_state_bounds(model)):
        v = x[i]
        shift = S_CLAMP * (0.5 * to_casadi(span, tmap) if span is not None else xs[i])
        if lo is not None:
            b = to_casadi(lo.bound, tmap)
            v = ca.fmax(v, b + shift if lo.open else b)
        if hi is not None:
            b = to_casadi(hi.bound, tmap)
            v = ca.fmin(v, b - shift if hi.open else b)
        out.append(v)
    return ca.Function("clamp", [x, th, xs], [ca.vertcat(*out)], ["x", "theta", "x_scale"], ["x_c"])


def _rhs_and_sym(problem: ScaledProblem):
    if isinstance(problem.rhs, ca.Function):
        return problem.rhs, ca.MX
    return guarded_rhs_function(problem.model), ca.SX


@cache
def _dae(problem: ScaledProblem) -> dict:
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
    x_c = _clamp_function(problem.model)(x, th, xs)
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
