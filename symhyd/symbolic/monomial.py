"""Log-linear bookkeeping for monomials in positive symbols (pure sympy/rational algebra).

Every coefficient in the scaled nominal model is a signed monomial k·Π zᵢ^eᵢ in positive
symbols z (parameters, scales). Equating two such monomials is a *linear* equation in the
logarithms, so scalings are found and checked with exact rational linear algebra.
Numeric factors are split into primes, so that log 2, log 3, ... are independent basis
directions and nothing is compared in floating point.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = ["Monomial", "NotAMonomial", "monomial", "solve_consistent"]


class NotAMonomial(ValueError):
    """An expression is not a signed monomial in positive symbols."""


@dataclass(frozen=True)
class Monomial:
    """sign · Π primes^c · Π symbols^e, with rational exponents."""

    sign: int
    symbols: tuple  # sorted ((Symbol, Rational), ...)
    primes: tuple  # sorted ((int, Rational), ...)

    def exponents(self) -> dict:
        return dict(self.symbols)

    def prime_exponents(self) -> dict:
        return dict(self.primes)


def _add(d: dict, k, v) -> None:
    d[k] = d.get(k, 0) + v
    if d[k] == 0:
        del d[k]


def monomial(expr) -> Monomial:
    """Decompose ``expr`` into a :class:`Monomial`; raise :class:`NotAMonomial` otherwise."""
    expr = sp.sympify(expr)
    if expr == 0:
        raise NotAMonomial("zero is not a monomial")
    sign = 1
    syms: dict = {}
    primes: dict = {}
    for base, exp in expr.as_powers_dict().items():
        if not exp.is_Rational:
            raise NotAMonomial(f"non-rational exponent in {expr}")
        if base.is_Number:
            num = sp.Rational(base)
            if num < 0:
                if exp.is_Integer and exp % 2 == 1:
                    sign = -sign
                elif not (exp.is_Integer and exp % 2 == 0):
                    raise NotAMonomial(f"root of a negative number in {expr}")
                num = -num
            for p, c in sp.factorint(num.p).items():
                _add(primes, int(p), c * exp)
            for p, c in sp.factorint(num.q).items():
                _add(primes, int(p), -c * exp)
        elif base.is_Symbol and base.is_positive:
            _add(syms, base, sp.Rational(exp))
        else:
            raise NotAMonomial(f"{base} in {expr} is not a positive symbol")
    return Monomial(
        sign,
        tuple(sorted(syms.items(), key=lambda kv: kv[0].name)),
        tuple(sorted(primes.items())),
    )


def solve_consistent(A, b):
    """Solve A z = b exactly (rational A; b may hold symbols linearly).

    Parameters
    ----------
    A : sympy.Matrix or sequence of rows
        Rational coefficients; rows as lists are cheaper (no sympy matrix of repeats).
    b : sympy.Matrix or sequence
        Right-hand side, one entry per row of ``A``.

    Returns
    -------
    (consistent, z, free) : (bool, Matrix or None, Matrix)
        ``consistent`` is False when some left-null combination of the rows gives a
        non-zero right-hand side. ``z`` is a particular solution: for a numeric
        ``b`` the Gauss-Jordan one with every free variable 0 (not minimum-norm), for a
        symbolic ``b`` the minimum-norm one (pseudo-inverse); ``free`` has the
        null-space directions of A as columns (empty when unique).
    """
    if isinstance(A, sp.MatrixBase):
        A, b, ncols = A.tolist(), list(b), A.cols
    else:
        ncols = len(A[0]) if len(A) else 0
    if not A:
        return True, sp.zeros(ncols, 1), sp.eye(ncols)
    # Many rows repeat (the same monomial equation from several terms): drop repeats
    # before building the sympy matrix (element access on a sympy matrix is slow).
    seen, rows, rhs = set(), [], []
    for row, bi in zip(A, b, strict=True):
        key = (tuple(row), bi)
        if key not in seen:
            seen.add(key)
            rows.append(row)
            rhs.append(bi)
    A, b = sp.Matrix(rows), sp.Matrix(rhs)
    if all(e.is_Number for e in b):
        try:
            sol, params = A.gauss_jordan_solve(b)
        except ValueError:
            return False, None, sp.zeros(A.cols, 0)
        null = A.nullspace()
        free = sp.Matrix.hstack(*null) if null else sp.zeros(A.cols, 0)
        return True, sol.subs(dict.fromkeys(params, 0)), free
    left = A.T.nullspace()
    for n in left:
        if sp.expand((n.T * b)[0]) != 0:
            return False, None, sp.zeros(A.cols, 0)
    null = A.nullspace()
    free = sp.Matrix.hstack(*null) if null else sp.zeros(A.cols, 0)
    z = A.pinv() * b
    return True, z.applyfunc(sp.expand), free
