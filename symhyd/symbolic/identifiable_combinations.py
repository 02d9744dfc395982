"""Identifiable combinations of the parameters when a direction is not a scaling.

A function q(θ) is locally identifiable when ∇q·v = 0 for every non-identifiable
direction v at every point: linear conditions on q's coefficients, collected at random
points, solved modulo p and mapped back to rationals, then checked at fresh points.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import sympy as sp

from symhyd.symbolic.modp import PRIME, nullspace, rank, rational_mod, reconstruct
from symhyd.symbolic.rank_points import jacobian_at, theta_null

__all__ = ["COMBINATION_DEGREE", "combinations"]

#: Search identifiable polynomial combinations up to this degree.
COMBINATION_DEGREE = 2


# --------------------------------------------------------------------------------------
# Identifiable combinations
# --------------------------------------------------------------------------------------
def combinations(f, h, x, theta, inputs, columns, known, sym, orders, rng, free_names, k):
    """Identifiable monomials and low-degree polynomial combinations of the free θ.

    A function q(θ) is locally identifiable when ∇q·v = 0 for every direction v at
    every point: linear conditions on q's coefficients, collected at random points,
    solved mod p and mapped back to rationals, then checked at fresh points.
    """
    n_x = len(columns) - len(free_names)
    free = columns[n_x:]
    npar = len(free)
    monos = [
        c
        for d in range(1, COMBINATION_DEGREE + 1)
        for c in itertools.combinations_with_replacement(range(npar), d)
    ]
    need_points = (len(monos) + npar) // max(k, 1) + 3
    samples = []  # (theta residues, raw directions)
    for _ in range(need_points + 2):
        J, pt = jacobian_at(f, h, x, theta, inputs, columns, known, sym, orders, rng)
        th = [pt[s] for s in free]
        logs, _ = theta_null(J, n_x, th)
        raw = [[v[j] * th[j] % PRIME for j in range(npar)] for v in logs]
        samples.append((th, logs, raw))
    check, samples = samples[-2:], samples[:-2]

    # Monomials: integer e with e·v_log = 0 at every point.
    rows = [v for _, logs, _ in samples for v in logs]
    mono_basis = _rational_basis(nullspace(rows, npar))
    monomials = []
    for vec in mono_basis:
        den = 1
        for q in vec:
            den = den * q.denominator // _gcd(den, q.denominator)
        ints = [int(q * den) for q in vec]
        g = 0
        for v in ints:
            g = _gcd(g, abs(v))
        ints = [v // g for v in ints] if g else ints
        if ints and next(v for v in ints if v) < 0:
            ints = [-v for v in ints]
        monomials.append({free_names[j]: ints[j] for j in range(npar) if ints[j]})

    # Polynomials of degree <= COMBINATION_DEGREE: coefficients c with Σ c_m ∇m·v = 0.
    def grad_dot(mono, th, v):
        acc = 0
        for pos, j in enumerate(mono):
            rest = 1
            for i2, j2 in enumerate(mono):
                if i2 != pos:
                    rest = rest * th[j2] % PRIME
            acc += rest * v[j]
        return acc % PRIME

    syms = [sp.Symbol(n) for n in free_names]
    span = [sp.Mul(*[syms[j] ** e for j, e in enumerate(_vec(m, free_names))]) for m in monomials]
    span = [q for q in span if q.is_polynomial(*syms) and _degree(q, syms) <= COMBINATION_DEGREE]
    chosen = []
    for d in range(1, COMBINATION_DEGREE + 1):
        cand = [mo for mo in monos if len(mo) <= d]
        rows = [[grad_dot(mo, th, v) for mo in cand] for th, _, raw in samples for v in raw]
        polys = [
            sp.expand(
                sum(
                    sp.Rational(c.numerator, c.denominator) * sp.Mul(*[syms[j] for j in mo])
                    for c, mo in zip(vec, cand, strict=True)
                )
            )
            for vec in _rational_basis(nullspace(rows, len(cand)))
        ]
        for q in sorted(polys, key=lambda q: (len(q.as_ordered_terms()), str(q))):
            if _independent([q], monos, syms, span):
                chosen.append(q)
                span.append(q)
        # Products of what is known are known: not new combinations of the next degree.
        span += [sp.expand(a * b) for a, b in itertools.product(span, repeat=2)]
        span = [q for q in span if _degree(q, syms) <= COMBINATION_DEGREE]
    # Check every answer at fresh points.
    for th, _, raw in check:
        for q in chosen:
            coeffs = _coeff_vec(q, monos, syms)
            for v in raw:
                val = sum(
                    rational_mod(c) * grad_dot(mo, th, v)
                    for c, mo in zip(coeffs, monos, strict=True)
                )
                if val % PRIME:
                    return (
                        tuple(monomials),
                        (),
                        "identifiable combinations failed a fresh-point check",
                    )
    return tuple(monomials), tuple(chosen), None


def _degree(q, syms) -> int:
    return sp.Poly(q, *syms).total_degree()


def _gcd(a, b):
    while b:
        a, b = b, a % b
    return a


def _vec(m, names):
    return [m.get(n, 0) for n in names]


def _rational_basis(vectors):
    out = []
    for v in vectors:
        q = [reconstruct(a) for a in v]
        if any(c is None for c in q):
            continue
        out.append([Fraction(c) for c in q])
    return out


def _coeff_vec(p_, monos, syms):
    poly = sp.Poly(p_, *syms)
    out = []
    for mo in monos:
        e = [0] * len(syms)
        for j in mo:
            e[j] += 1
        out.append(sp.Rational(poly.coeff_monomial(tuple(e))))
    return out


def _independent(cands, monos, syms, span):
    """The candidates that raise the rank of ``span`` (in order)."""
    rows = [[rational_mod(c) for c in _coeff_vec(p_, monos, syms)] for p_ in span]
    out = []
    for p_ in cands:
        row = [rational_mod(c) for c in _coeff_vec(p_, monos, syms)]
        if rank(rows + [row]) > (rank(rows) if rows else 0):
            rows.append(row)
            out.append(p_)
    return out
