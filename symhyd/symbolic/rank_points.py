"""Random points of the rank test and its probability bound.

:func:`jacobian_at` draws a point (x(0), θ, input Taylor coefficients) uniformly modulo
p and returns the Jacobian of the outputs' Taylor coefficients there;
:func:`theta_null` projects its null space on θ (log coordinates); :func:`degree_bound`
bounds the degree of the Jacobian's minors, which the Schwartz–Zippel bound needs.
"""

from __future__ import annotations

import sympy as sp

from symhyd.errors import ParameterError
from symhyd.symbolic.modp import PRIME, SingularPoint, inv, nullspace, rank, rref
from symhyd.symbolic.taylor_modp import UnsupportedExpression, series_jacobian

__all__ = ["RankTestUnavailable", "draw", "jacobian_at", "theta_null", "degree_bound"]


class RankTestUnavailable(ParameterError):
    """The model has a term the exact test cannot evaluate (named in the message)."""


def draw(rng) -> int:
    return rng.randrange(1, PRIME)


def jacobian_at(f, h, x, theta, inputs, columns, known, sym, orders, rng):
    """J (rows: order × output, columns: unknowns) at a fresh random point."""
    for _ in range(200):
        pt = {s: draw(rng) for s in theta}
        for n, s in sym.items():
            v = known.get(n)
            pt[s] = draw(rng) if v is None else v
        useries = {u: [draw(rng) for _ in range(orders + 1)] for u in inputs}
        try:
            rows = []
            jets = series_jacobian(
                f, h, x, theta, inputs, columns, pt, useries, orders, draw=lambda: draw(rng)
            )
            for block in jets:
                rows.extend(block)
                if rank(rows) == len(columns):
                    break  # full rank: no need for higher orders
            return rows, pt
        except SingularPoint:
            continue  # the point divides by zero or a radicand is not a square: redraw
        except UnsupportedExpression as exc:
            raise RankTestUnavailable(f"identifiability rank test: {exc}") from None
    raise RankTestUnavailable(
        "identifiability rank test: no admissible random point in 200 draws "
        "(a denominator or a radicand vanishes identically?)"
    )


def theta_null(J, n_x, theta_vals):
    """Basis of the θ-projection of ker J, in log coordinates (d log θ_j = dθ_j / θ_j)."""
    m = len(J[0]) if J else n_x + len(theta_vals)
    N = nullspace(J, m)
    proj = [[v[n_x + j] * inv(theta_vals[j]) % PRIME for j in range(len(theta_vals))] for v in N]
    proj = [v for v in proj if any(v)]
    # An independent basis of the projection.
    basis = rref(proj)[0] if proj else []
    return [list(v) for v in basis], theta_vals


# --------------------------------------------------------------------------------------
# The degree bound
# --------------------------------------------------------------------------------------
def degree_bound(f, h, x, theta, inputs, n_columns: int, orders: int) -> tuple[int, int]:
    """A bound D on the degree of the minors of J, and the number of square roots.

    Each square root √b becomes a state w (w' = ḃ/(2w)), each exp(a) or tanh(a) a state
    v (v' = v ȧ, v' = (1 − v²) ȧ), so the system is rational,
    f = F/G and h = H/G over one denominator G. Then y^(k) = N_k/G^(2k+1) with
    deg N_k ≤ deg H + k·δ, δ = max(deg G + deg F − 1, 2 deg G), each Jacobian entry has a
    numerator of degree ≤ deg N_k + deg G − 1, and an r×r minor one of degree
    ≤ r·(deg H + deg G − 1 + K δ). Returns (that bound with r = n_columns, #roots).

    Parameters
    ----------
    f, h : sequences of sympy expressions
        Right-hand side and outputs (one branch, no Piecewise).
    x, theta, inputs : sequences of sympy symbols
    n_columns : int
        Number of unknowns (the largest minor's size).
    orders : int
        Highest Taylor order K.

    Returns
    -------
    (int, int)
        D and the number of square roots.

    Raises
    ------
    UnsupportedExpression
        A term outside rational, square-root, exp and tanh terms.

    Examples
    --------
    x' = −a x, y = x: G = 1 (degree 0), deg F = 2, deg H = 1, δ = 1, so with two unknowns
    and K = 2, D = 2 (1 + 0 − 1 + 2·1) = 4.

    >>> import sympy as sp
    >>> x, a = sp.symbols("x a")
    >>> degree_bound([-a * x], [x], [x], [a], [], 2, 2)
    (4, 0)
    """
    roots: dict = {}
    u1 = {u: sp.Symbol(f"_{u}_dot") for u in inputs}

    def lift(e):
        e = sp.sympify(e)
        for p in sorted(e.atoms(sp.Pow), key=sp.count_ops):
            if p.exp.is_Rational and p.exp.q == 2:
                b = p.base
                if b not in roots:
                    roots[b] = sp.Dummy("w")
        return e.replace(
            lambda a: a.is_Pow and a.exp.is_Rational and a.exp.q == 2 and a.base in roots,
            lambda a: roots[a.base] ** int(2 * a.exp),
        )

    trans: dict = {}

    def lift_t(e):
        # exp(a) -> w (w' = w ȧ), tanh(a) -> w (w' = (1 − w²) ȧ): a rational system again.
        e = sp.sympify(e)
        for a in sorted(e.atoms(sp.exp, sp.tanh), key=sp.count_ops):
            trans.setdefault(a, sp.Dummy("v"))
        return e.xreplace(trans) if trans else e

    F = [lift(lift_t(e)) for e in f]
    H = [lift(lift_t(e)) for e in h]
    for e in F + H:
        for a in sp.preorder_traversal(e):
            if isinstance(a, sp.Function) or (a.is_Pow and not a.exp.is_Rational):
                raise UnsupportedExpression(
                    f"{a}: the exact rank test handles rational and square-root terms only"
                )
    sub = dict(zip(x, F, strict=True))
    for a, w in list(trans.items()):
        arg = lift(lift_t(a.args[0]))
        adot = sum(sp.diff(arg, xi) * sub[xi] for xi in x)
        adot += sum(sp.diff(arg, u) * u1[u] for u in inputs)
        F.append(w * adot if isinstance(a, sp.exp) else (1 - w**2) * adot)
    for b, w in list(roots.items()):
        bl = lift(b)
        bdot = sum(sp.diff(bl, xi) * sub[xi] for xi in x)
        bdot += sum(sp.diff(bl, u) * u1[u] for u in inputs)
        F.append(bdot / (2 * w))
    gens = (
        list(x)
        + list(roots.values())
        + list(trans.values())
        + list(theta)
        + list(inputs)
        + list(u1.values())
    )
    nums, dens = [], []
    for e in F + H:
        nmr, dnm = sp.fraction(sp.together(e))
        nums.append(nmr)
        dens.append(dnm)
    G = sp.Integer(1)
    for dnm in dens:
        G = sp.lcm(G, dnm)

    def deg(e):
        e = sp.expand(e)
        return 0 if e == 0 else sp.Poly(e, *gens).total_degree()

    dG = deg(G)
    scaled = [sp.cancel(nm * G / dn) for nm, dn in zip(nums, dens, strict=True)]
    dF = max((deg(e) for e in scaled[: len(F)]), default=0)
    dH = max((deg(e) for e in scaled[len(F) :]), default=0)
    delta = max(dG + dF - 1, 2 * dG, 1)
    dB = max((deg(b) for b in roots), default=0)
    D = n_columns * (dH + dG - 1 + orders * delta)
    # √b → w: the norm over the 2^r sign choices has degree ≤ 2^r D max(1, deg b / 2).
    D = max(D, 1) * (2 ** len(roots)) * max(1, (dB + 1) // 2)
    return int(D), len(roots)
