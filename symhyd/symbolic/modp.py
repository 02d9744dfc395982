"""Exact arithmetic and linear algebra modulo the prime p = 2^61 − 1.

Used by the generic identifiability rank test: ranks, null spaces and reduced echelon
forms of integer matrices mod p, and rational reconstruction of residues (a residue
r ≡ a/b with small |a|, |b| is mapped back to the fraction a/b).
"""

from __future__ import annotations

from fractions import Fraction
from math import isqrt

import sympy as sp

__all__ = [
    "PRIME",
    "SingularPoint",
    "inv",
    "sqrt_mod",
    "rational_mod",
    "rref",
    "rank",
    "nullspace",
    "reconstruct",
]

#: A Mersenne prime, ≡ 3 (mod 4) so that a square root is one modular power.
PRIME = 2**61 - 1


class SingularPoint(ArithmeticError):
    """The random point divides by zero or takes the root of a non-residue: draw another."""


def inv(a: int) -> int:
    """Inverse modulo :data:`PRIME` (raises :class:`SingularPoint` for 0)."""
    a %= PRIME
    if a == 0:
        raise SingularPoint("division by zero at the sample point")
    return pow(a, PRIME - 2, PRIME)


def sqrt_mod(a: int) -> int:
    """A square root modulo :data:`PRIME` (raises :class:`SingularPoint` for a non-residue)."""
    a %= PRIME
    r = pow(a, (PRIME + 1) // 4, PRIME)
    if a == 0 or r * r % PRIME != a:
        raise SingularPoint("square root of a non-residue (or of 0) at the sample point")
    return r


def rational_mod(q) -> int:
    """A rational number (sympy, Fraction, int or str) as a residue."""
    q = sp.Rational(q)
    return int(q.p) * inv(int(q.q)) % PRIME


def rref(rows: list[list[int]]) -> tuple[list[list[int]], list[int]]:
    """Reduced row echelon form mod p and the pivot columns."""
    p = PRIME
    A = [[v % p for v in r] for r in rows]
    ncols = len(A[0]) if A else 0
    pivots: list[int] = []
    r = 0
    for c in range(ncols):
        piv = next((i for i in range(r, len(A)) if A[i][c]), None)
        if piv is None:
            continue
        A[r], A[piv] = A[piv], A[r]
        iv = pow(A[r][c], p - 2, p)
        A[r] = [v * iv % p for v in A[r]]
        for i in range(len(A)):
            if i != r and A[i][c]:
                f = A[i][c]
                A[i] = [(vi - f * vr) % p for vi, vr in zip(A[i], A[r], strict=True)]
        pivots.append(c)
        r += 1
        if r == len(A):
            break
    return A[:r], pivots


def rank(rows: list[list[int]]) -> int:
    """Rank mod p."""
    return len(rref(rows)[1]) if rows else 0


def nullspace(rows: list[list[int]], ncols: int) -> list[list[int]]:
    """A basis of {v : A v ≡ 0}: one vector per free column (1 there, 0 on the other free
    columns), so the basis is canonical and its entries reconstruct to rationals.

    Parameters
    ----------
    rows : list of list of int
        The matrix A, row by row (residues or integers).
    ncols : int
        Number of columns (needed when ``rows`` is empty).

    Returns
    -------
    list of list of int

    Examples
    --------
    >>> [[int(reconstruct(a)) for a in v] for v in nullspace([[1, 2, 3]], 3)]
    [[-2, 1, 0], [-3, 0, 1]]
    """
    R, piv = rref(rows) if rows else ([], [])
    free = [c for c in range(ncols) if c not in piv]
    out = []
    for fc in free:
        v = [0] * ncols
        v[fc] = 1
        for i, pc in enumerate(piv):
            v[pc] = -R[i][fc] % PRIME
        out.append(v)
    return out


def reconstruct(a: int) -> Fraction | None:
    """The fraction n/d ≡ a (mod p) with |n|, |d| ≤ sqrt(p/2), or None (Wang's algorithm).

    Examples
    --------
    >>> reconstruct(rational_mod("-3/7"))
    Fraction(-3, 7)
    """
    a %= PRIME
    bound = isqrt(PRIME // 2)
    r0, r1, s0, s1 = PRIME, a, 0, 1
    while r1 > bound:
        q = r0 // r1
        r0, r1 = r1, r0 - q * r1
        s0, s1 = s1, s0 - q * s1
    if s1 == 0 or abs(s1) > bound:
        return None
    return Fraction(r1, s1)
