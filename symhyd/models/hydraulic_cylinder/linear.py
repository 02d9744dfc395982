"""The paper's linear analysis of the cylinder: the linearized model (12), its transfer
matrix in (D*, A*, P*), the test initial state, the resonance and the gain bound of Remark 3.

The linearized model is the generic :func:`symhyd.symbolic.linearization.linearize`
applied to the library cylinder at s = 0, v = 0, p± = P/2 and u → 0. The valve term
needs care (READING-NOTES §4): B(r, 0) = 0 by definition, so dQ/du = B + u dB/du taken
*at* u = 0 is 0 and loses the input. The input gain is the one-sided limit
lim_{u→0±} Q(P/2, u)/u = C sqrt(P/2), the same on both sides at r = P/2, which is what
(12) uses.

Because the momentum equation is linear and the pressure equations are linear in
(v, Q) at s = 0, the linearized model is exact in absolute coordinates:
d x̂/dt = A x̂ + B u, with no offset term.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from symhyd.models.hydraulic_cylinder.model import cylinder
from symhyd.models.hydraulic_cylinder.paper import proposition1
from symhyd.symbolic.linearization import LinearModel, laplace_variable, linearize
from symhyd.symbolic.linearization import transfer_matrix as _transfer_matrix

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
def linearized_model() -> LinearModel:
    """Derive (12) from the sympy model.

    A = ∂f/∂x at (s, v, p+, p-) = (0, 0, P/2, P/2) with u = 0, and B from the one-sided
    limits of f(x_op, u)/u as u → 0±; the two limits are checked to agree. The outputs
    are y0 = (p+, p-, f, s).
    """
    m = cylinder()
    P = m.params["P"]
    return linearize(m, [0, 0, P / 2, P / 2])


def _special_substitution() -> dict:
    m = cylinder()
    Ds, As, Ps = group_symbols()
    sc = proposition1()
    to_groups = {"D*": Ds, "A*": As, "P*": Ps}
    inv = {}
    for name, expr in sc.theta_special.items():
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
    return LinearModel(*(getattr(lm, k).subs(sub) for k in ("A", "B", "C", "D", "x_op", "u_op")))


@cache
def transfer_matrix(nondimensional: bool = True) -> sp.Matrix:
    """G(p) = C (pI − A)⁻¹ B + D from u (u*) to (p+, p-, f, s) ((p+*, p-*, f*, s*)).

    Returns
    -------
    Matrix (4×1)
        Simplified rational functions of the Laplace variable p.
    """
    lm = nondimensional_linearized_model() if nondimensional else linearized_model()
    return _transfer_matrix(lm, laplace_variable())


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
    m = cylinder()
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
    m = cylinder()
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
    return sp.simplify(F * sc.X[0] / sc.U[0])
