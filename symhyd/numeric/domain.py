"""Ω and the state scales of a model, read from its declaration (the simulators' view).

* :func:`face_analysis`: each face of ``model.domain`` (name -> expression ≥ 0 inside).
  A face affine in one state x_i, e = a(θ) + c(θ) x_i with c of known sign, bounds x_i by
  −a/c. It is *open* when a denominator of the right-hand side vanishes on it (the
  cylinder's walls s = ±L/2, where a chamber volume is 0): inside means margin > 0 there.
  The other faces are *closed*: inside means margin + eps ≥ 0.
* :func:`margin_function` / :func:`margins_numpy`: normalized margins. An affine face is
  normalized by the span of its state when the state is bounded on both sides
  (e / (|c| span)), else by the state's ``x_scale``; other faces use the raw expression.
* :func:`natural_state_scale`: the simulators' error weights (span of a bounded state; an
  energy rule for the others), and :func:`operating_point`, the center of Ω's box.
* The projection onto the box of single-state faces (``clamp_function``): open faces
  are approached to within ``S_CLAMP`` of half their span.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np
import sympy as sp

from symhyd.numeric.translate import to_casadi

__all__ = [
    "S_CLAMP",
    "AffineFaces",
    "Face",
    "clamp_function",
    "face_analysis",
    "face_coefficients",
    "margin_function",
    "margins_from",
    "margins_numpy",
    "natural_state_scale",
    "operating_point",
    "scale_fallback",
    "scale_function",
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
    """The faces of Ω with their affine form and whether they are open (see module doc).

    Kept on disk (:mod:`symhyd.cache`) as the ``srepr`` text of its expressions, so a warm
    process simplifies nothing (read back, each is the same sympy expression).
    """
    from symhyd.cache import cached, model_fingerprint

    def text(e) -> str | None:
        return None if e is None else sp.srepr(e)

    def build() -> tuple | None:
        faces = _face_analysis(model)
        rows = tuple(
            (f.name, text(f.expr), f.open, f.state, text(f.offset), text(f.slope)) for f in faces
        )
        try:  # only what reads back as the same expressions (a user's own sympy classes may not)
            same = tuple(_face_of(*row) for row in rows) == faces
        except Exception:
            same = False
        return rows if same else None

    rows = cached("face_analysis", (model_fingerprint(model),), build)
    if rows is None:
        return _face_analysis(model)
    return tuple(_face_of(*row) for row in rows)


def _face_of(name, expr, is_open, state, offset, slope) -> Face:
    def parse(t):
        return None if t is None else sp.sympify(t)

    return Face(name, parse(expr), is_open, state, parse(offset), parse(slope))


def _face_analysis(model) -> tuple[Face, ...]:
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
    """``x_scale(theta) -> x_scale``: the simulators' error weights (see
    :func:`natural_state_scale`), kept on disk (:mod:`symhyd.cache`): a warm process
    derives nothing."""
    from symhyd.cache import cached, model_fingerprint

    def build() -> str:
        return _scale_function(model).serialize()

    return ca.Function.deserialize(cached("x_scale", (model_fingerprint(model),), build))


def _scale_function(model) -> ca.Function:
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
    if any(e == 0 for e in scale):
        X = _scaling_state_scales(model)
        scale = [X[i] if e == 0 and X is not None else e for i, e in enumerate(scale)]
    return _build_scale([v.symbol for v in model.parameters], scale)


def _scaling_state_scales(model) -> tuple | None:
    # A state no rule covers takes its scale X_i(θ) from a structure-preserving scaling of
    # the model: X_i is the factor that takes the state to the scaled representation, so it
    # transforms like the state (X_i(θ*) = 1 at θ_special) and the error control stays the
    # same in both representations, as with the spans. A constant 1 would not: 1 m is not
    # 1 L*. Any admitting unity set will do; the first found, in declaration order.
    from itertools import combinations

    from symhyd.symbolic.groups import minimum_group_count
    from symhyd.symbolic.scaling import ScalingNotFound, derive_scaling

    try:
        rank = minimum_group_count(model).rank
    except (ValueError, TypeError, NotImplementedError):  # no rank argument: keep the fallback
        return None
    for unity in combinations(model.parameter_names, rank):
        try:
            sc = derive_scaling(model, unity)
        except ScalingNotFound:
            continue
        return tuple(sp.sympify(x) for x in sc.X)
    return None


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
    momentum: sqrt(M L A+ P)). Where neither applies: the state's scale X_i(θ) in a
    structure-preserving scaling of the model (it transforms like the state, so both
    representations take the same steps); where the model has none, |x0_i|, else 1.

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


@cache
def face_coefficients(model) -> tuple[ca.Function, tuple]:
    """(coef(theta, x_scale) -> (const[f], den[f]), per-face (state, sign, open) or None).

    An affine face's normalized margin is (const + eps_k) + sign · (x_i / den); a
    non-affine face has None (its margin is its guarded expression + eps_k). Kept on disk
    (:mod:`symhyd.cache`).
    """
    from symhyd.cache import cached, model_fingerprint

    def build() -> tuple[str, tuple]:
        coef, info = _face_coefficients(model)
        return coef.serialize(), info

    ser, info = cached("face_coefficients", (model_fingerprint(model),), build)
    return ca.Function.deserialize(ser), info


def _face_coefficients(model) -> tuple[ca.Function, tuple]:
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
    """``margins(x, theta, x_scale, eps) -> m[f]``: normalized face margins (module doc),
    kept on disk (:mod:`symhyd.cache`)."""
    from symhyd.cache import cached, model_fingerprint

    def build() -> str:
        return _margin_function(model).serialize()

    return ca.Function.deserialize(cached("margins", (model_fingerprint(model),), build))


def _margin_function(model) -> ca.Function:
    x, th, xs, full = _sx_inputs(model)
    eps = ca.SX.sym("eps")
    full.update(_sym_map([v.symbol for v in model.states], x))
    coef, info = face_coefficients(model)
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


@dataclass(frozen=True)
class AffineFaces:
    """Index data of the affine faces (for numpy margins without a per-face loop)."""

    faces: np.ndarray  # face indices
    states: np.ndarray  # the state each one bounds
    sign: np.ndarray  # sign of its slope
    open: np.ndarray  # open faces take no tolerance
    rest: tuple  # the non-affine faces
    n_faces: int

    @classmethod
    def of(cls, info) -> AffineFaces:
        aff = [k for k, d in enumerate(info) if d is not None]
        return cls(
            np.array(aff, dtype=int),
            np.array([info[k][0] for k in aff], dtype=int),
            np.array([info[k][1] for k in aff]),
            np.array([info[k][2] for k in aff], dtype=bool),
            tuple(k for k, d in enumerate(info) if d is None),
            len(info),
        )

    def offsets(self, const: np.ndarray, eps: float) -> np.ndarray:
        """const + eps_k of the affine faces (eps_k = 0 on open faces)."""
        return const[self.faces] + np.where(self.open, 0.0, eps)


def margins_numpy(model, X: np.ndarray, theta, x_scale, eps: float) -> np.ndarray:
    """Margins (N, f) of states X (N, n): numpy for affine faces (the same operations as
    :func:`margin_function`, so the same numbers), casadi for the others."""
    coef, info = face_coefficients(model)
    const, den = (np.asarray(v, dtype=float).ravel() for v in coef(theta, x_scale))
    aff = AffineFaces.of(info)
    return margins_from(model, aff, aff.offsets(const, eps), den[aff.faces], X, theta, x_scale, eps)


def margins_from(model, aff: AffineFaces, offsets, dens, X, theta, x_scale, eps) -> np.ndarray:
    """Margins from precomputed affine-face numbers (:meth:`AffineFaces.offsets`, dens)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    out = np.empty((len(X), aff.n_faces))
    # Elementwise the operations of margin_function: (const + eps_k) + sign (x / den).
    out[:, aff.faces] = offsets + aff.sign * (X[:, aff.states] / dens)
    if aff.rest:
        f = margin_function(model) if len(X) == 1 else _margin_map(model, len(X))
        full = np.array(f(X.T, theta, x_scale, eps), dtype=float).reshape(aff.n_faces, -1).T
        out[:, aff.rest] = full[:, aff.rest]
    return out


@cache
def _margin_map(model, N: int) -> ca.Function:
    return margin_function(model).map(N)


@cache
def clamp_function(model) -> ca.Function:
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
