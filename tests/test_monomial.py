"""solve_consistent: exact rational solutions, worked out by hand (rows repeat on purpose)."""

import sympy as sp

from symhyd.symbolic.monomial import solve_consistent


def test_repeated_rows_as_lists_or_matrix():
    # z1 = 1 (three times), z2 = 2: unique solution (1, 2), no free direction.
    A = [[1, 0], [1, 0], [0, 1], [1, 0]]
    b = [1, 1, 2, 1]
    for args in ((A, b), (sp.Matrix(A), sp.Matrix(b))):
        ok, z, free = solve_consistent(*args)
        assert ok and list(z) == [1, 2] and free.cols == 0


def test_inconsistent_and_underdetermined():
    ok, z, _ = solve_consistent([[1, 1], [1, 1]], [1, 2])  # z1 + z2 = 1 and = 2
    assert not ok and z is None
    ok, z, free = solve_consistent([[1, 1]], [sp.Rational(1, 2)])
    # One equation, two unknowns: a particular solution and the null direction (-1, 1).
    assert ok and z[0] + z[1] == sp.Rational(1, 2)
    assert free.cols == 1 and free[0] == -free[1] != 0
    a, c = sp.symbols("a c", positive=True)
    ok, z, _ = solve_consistent([[2, 0], [0, 1], [0, 1]], [a, c, c])  # symbolic rhs
    assert ok and list(z) == [a / 2, c]
