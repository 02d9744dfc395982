"""Linear analysis, symbolically: the linearized model (12), transfer functions, bounds.

The linearized model is derived from :func:`symhyd.models.hydraulic_cylinder.model.nominal_model` at s = 0, v = 0,
p± = P/2 and u → 0. The valve term needs care (READING-NOTES §4): B(r, 0) = 0 by
definition, so dQ/du = B + u dB/du taken *at* u = 0 is 0 and loses the input. The input
gain is the one-sided limit lim_{u→0±} Q(P/2, u)/u = C sqrt(P/2), the same on both sides
at r = P/2, which is what (12) uses.

Because the momentum equation is linear and the pressure equations are linear in
(v, Q) at s = 0, the linearized model is exact in absolute coordinates:
d x̂/dt = A x̂ + B u, with no offset term.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from symhyd.models.hydraulic_cylinder.model import BRANCHES, nominal_model
from symhyd.symbolic.scaling import proposition1

__all__ = [
    "LinearModel",
    "linearized_model",
    "nondimensional_linearized_model",
    "transfer_matrix",
    "paper_transfer_matrix",
    "group_symbols",
    "laplace_variable",
    "test_initial_state",
    "test_initial_state_nondimensional",
    "paper_printed_initial_state_nondimensional",
    "resonance_frequency",
    "closed_loop_polynomial",
    "zero_undershoot_gain_bound",
    "paper_printed_gain_bound",
    "gain_to_nondimensional",
]


@cache
def group_symbols() -> tuple[sp.Symbol, sp.Symbol, sp.Symbol]:
    """Positive symbols (D*, A*, P*)."""
    return sp.symbols("D^* A^* P^*", positive=True)


@cache
def laplace_variable() -> sp.Symbol:
    """The Laplace variable p (the paper's notation), with respect to t (or t*)."""
    return sp.Symbol("p")


@dataclass(frozen=True)
class LinearModel:
    """d x̂/dt = A x̂ + B u, y0 = C x̂ + D u with y0 = (p+, p-, f, s).

    Attributes
    ----------
    A : Matrix (4×4), B : Matrix (4×1), C : Matrix (4×4), D : Matrix (4×1)
        In the parameter symbols of the model (or θ_special for the nondimensional one).
    x_op : Matrix
        The linearization point (0, 0, P/2, P/2).
    """

    A: sp.Matrix
    B: sp.Matrix
    C: sp.Matrix
    D: sp.Matrix
    x_op: sp.Matrix


@cache
def linearized_model() -> LinearModel:
    """Derive (12) from the sympy model.

    A = ∂f/∂x at (s, v, p+, p-) = (0, 0, P/2, P/2) with u = 0, and B from the one-sided
    limits of f(x_op, u)/u as u → 0±; the two limits are checked to agree.
    """
    m = nominal_model()
    M, D, L, Ap, Am, b, C, P = m.theta
    x_op = sp.Matrix([0, 0, P / 2, P / 2])
    at = dict(zip(m.x, x_op, strict=True))
    u = m.u
    f0 = m.rhs("pos").subs(u, 0)
    A = f0.jacobian(m.x).subs(at).applyfunc(sp.simplify)
    limits = []
    for br in BRANCHES:
        direction = "+" if br == "pos" else "-"
        fb = m.rhs(br).subs(at) - f0.subs(at)
        limits.append(fb.applyfunc(lambda e, d=direction: sp.limit(e / u, u, 0, d)))
    if (limits[0] - limits[1]).applyfunc(sp.simplify) != sp.zeros(4, 1):
        raise AssertionError("one-sided input gains differ at p = P/2")
    B = limits[0].applyfunc(sp.simplify)
    Cy = m.measured_outputs().jacobian(m.x)
    Dy = sp.zeros(4, 1)
    # Exactness of the affine model: f(x, 0) - A x must vanish at s = v = 0 to first order.
    return LinearModel(A=A, B=B, C=Cy, D=Dy, x_op=x_op)


def _special_substitution() -> dict:
    m = nominal_model()
    Ds, As, Ps = group_symbols()
    sc = proposition1()
    names = ("M", "D", "L", "A+", "A-", "b", "C", "P")
    to_groups = {"D*": Ds, "A*": As, "P*": Ps}
    inv = {}
    for name, expr in zip(names, sc.theta_special, strict=True):
        if expr == 1:
            inv[m.params[name]] = 1
    for gname in sc.groups:
        own = {"D*": "D", "A*": "A-", "P*": "P"}[gname]
        inv[m.params[own]] = to_groups[gname]
    return inv


@cache
def nondimensional_linearized_model() -> LinearModel:
    """(12) in the nondimensional version: the same model at θ_special(θ*)."""
    lm = linearized_model()
    sub = _special_substitution()
    return LinearModel(*(getattr(lm, k).subs(sub) for k in ("A", "B", "C", "D", "x_op")))


@cache
def transfer_matrix(nondimensional: bool = True) -> sp.Matrix:
    """G(p) = C (pI − A)⁻¹ B + D from u (u*) to (p+, p-, f, s) ((p+*, p-*, f*, s*)).

    Returns
    -------
    Matrix (4×1)
        Simplified rational functions of the Laplace variable p.
    """
    lm = nondimensional_linearized_model() if nondimensional else linearized_model()
    p = laplace_variable()
    G = lm.C * (p * sp.eye(4) - lm.A).LUsolve(lm.B) + lm.D
    return G.applyfunc(lambda e: sp.factor(sp.cancel(e)))


def paper_transfer_matrix() -> sp.Matrix:
    """The nondimensional transfer-function matrix *as printed* in Section IV-C.

    Typed in from the paper as an independent reference for the tests and the docs.
    """
    Ds, As, Ps = group_symbols()
    p = laplace_variable()
    den = p**2 + Ds * p + 2 * (1 + As)
    k = sp.sqrt(8 * Ps) / den
    return sp.Matrix(
        [
            k * (p**2 + Ds * p - 2 * (1 - As)) / (2 * p),
            k * (-(p**2) - Ds * p - 2 * (1 - As)) / (2 * As * p),
            k * (p + Ds),
            k / p,
        ]
    )


def test_initial_state() -> sp.Matrix:
    """Section IV-A's x(0) = (0, 0, P/2, (A+/A-) P/2): f(0) = 0, in θ symbols."""
    m = nominal_model()
    P, Ap, Am = m.params["P"], m.params["A+"], m.params["A-"]
    return sp.Matrix([0, 0, P / 2, Ap / Am * P / 2])


test_initial_state.__test__ = False  # not a pytest test


def test_initial_state_nondimensional() -> sp.Matrix:
    """X_s⁻¹ x(0) from Proposition 1, in (D*, A*, P*): (0, 0, P*/2, P*/(2A*)).

    Derived from the scaling (READING-NOTES §1), not typed in.
    """
    sc = proposition1()
    x0 = test_initial_state()
    xs = sp.Matrix([x0[i] / sc.X[i] for i in range(4)])
    return xs.applyfunc(lambda e: _to_groups(sp.simplify(e)))


test_initial_state_nondimensional.__test__ = False


def paper_printed_initial_state_nondimensional() -> sp.Matrix:
    """Section IV-B's printed x*(0) = (0, 0, P*/2, A* P*/2) (kept as an option; see README)."""
    Ds, As, Ps = group_symbols()
    return sp.Matrix([0, 0, Ps / 2, As * Ps / 2])


def _to_groups(expr):
    """Rewrite an expression in θ that depends on θ only through (D*, A*, P*)."""
    m = nominal_model()
    sub = _special_substitution()
    # Replace the own parameters by the groups, then set the unity ones to 1; valid only
    # if expr is invariant, which we verify.
    sc = proposition1()
    Ds, As, Ps = group_symbols()
    own = {m.params["D"]: None, m.params["A-"]: None, m.params["P"]: None}
    solved = {}
    for (gname, g), gs in zip(sc.groups.items(), (Ds, As, Ps), strict=True):
        var = {"D*": m.params["D"], "A*": m.params["A-"], "P*": m.params["P"]}[gname]
        solved[var] = sp.solve(sp.Eq(g, gs), var)[0]
    out = sp.simplify(expr.subs(solved))
    if out.free_symbols - {Ds, As, Ps}:
        raise ValueError(f"{expr} is not a function of (D*, A*, P*) alone")
    del own, sub
    return out


def resonance_frequency(nondimensional: bool = True) -> sp.Expr:
    """Damped resonance frequency of the linearized model, from its characteristic polynomial.

    For the nondimensional model this is f_r* = sqrt(2(1+A*) − (D*/2)²)/(2π) [1/t*];
    real only when underdamped, D* < 2 sqrt(2(1+A*)).
    """
    G = transfer_matrix(nondimensional)
    p = laplace_variable()
    den = sp.denom(sp.together(G[3]))
    quad = sp.Poly(sp.cancel(den / p), p)  # remove the integrator pole at p = 0
    a2, a1, a0 = (quad.coeff_monomial(p**k) for k in (2, 1, 0))
    omega_d = sp.sqrt(a0 / a2 - (a1 / (2 * a2)) ** 2)
    return sp.simplify(omega_d / (2 * sp.pi))


def closed_loop_polynomial() -> sp.Expr:
    """Characteristic polynomial of the nondimensional linearized loop u* = −F* s*.

    p³ + D* p² + 2(1+A*) p + sqrt(8P*) F* (monic), derived from 1 + F* G_s(p) = 0.
    """
    p = laplace_variable()
    Fs = sp.Symbol("F^*", positive=True)
    Gs = transfer_matrix(True)[3]
    num, den = sp.fraction(sp.together(1 + Fs * Gs))
    poly = sp.Poly(sp.expand(num), p)
    return sp.expand(poly.as_expr() / poly.LC())


def zero_undershoot_gain_bound() -> sp.Expr:
    """F*_max(D*, A*, P*): all closed-loop roots real (no undershoot) for F* below it.

    With q(p) = p³ + D* p² + 2(1+A*) p, the roots of q(p) + sqrt(8P*) F* are all real
    iff sqrt(8P*) F* ≤ max_{p<0, local} −q(p) (READING-NOTES §5). The local maximum sits
    at p_c = (−D* + sqrt(D*² − 6(1+A*)))/3 and exists only for D*² > 6(1+A*); otherwise
    the bound is 0 (no positive gain avoids complex roots).
    """
    Ds, As, Ps = group_symbols()
    p = laplace_variable()
    Fs = sp.Symbol("F^*", positive=True)
    char = closed_loop_polynomial()
    q = sp.expand(char - char.coeff(p, 0))
    gain = sp.simplify(char.coeff(p, 0) / Fs)  # sqrt(8 P*)
    crit = sp.solve(sp.diff(q, p), p)
    # The local maximum of −q on p < 0 is at the larger critical point (−q'' < 0 there).
    pc = max(crit, key=lambda r: r.subs({Ds: 4, As: sp.Rational(1, 2)}).evalf())
    bound = sp.simplify(-q.subs(p, pc) / gain)
    return sp.Piecewise((bound, Ds**2 > 6 * (1 + As)), (0, True))


def paper_printed_gain_bound() -> sp.Expr:
    """The closed form printed in Remark 3 (its sign is garbled; READING-NOTES §5)."""
    Ds, As, Ps = group_symbols()
    return (
        -(2 * (Ds - 6 * (1 + As)) ** sp.Rational(3, 2)) / 27
        + 2 * Ds**3 / 27
        - 2 * Ds * (1 + As) / 3
    ) / sp.sqrt(8 * Ps)


def gain_to_nondimensional() -> sp.Expr:
    """F* as a function of the physical gain F of u = −F s: F* = F X_s / U_s = F L/U_s.

    Derived from u* = u/U_s and s = X_s[0] s*; depends on L/M, not on M alone.
    """
    sc = proposition1()
    F = sp.Symbol("F", positive=True)
    return sp.simplify(F * sc.X[0] / sc.U)
