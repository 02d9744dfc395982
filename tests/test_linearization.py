"""Linear analysis against the paper's printed formulas."""

import math

import sympy as sp

from symhyd.models.hydraulic_cylinder import linear as lin
from symhyd.models.hydraulic_cylinder.model import nominal_model

Ds, As, Ps = lin.group_symbols()


def test_linearized_model_is_12():
    m = nominal_model()
    M, D, L, Ap, Am, b, C, P = m.theta
    lm = lin.linearized_model()
    # (12) typed from the paper, state (s, p_m, p+, p-), V±(0) = A± L/2, Q± = C sqrt(P/2) u.
    A = sp.Matrix(
        [
            [0, 1 / M, 0, 0],
            [0, -D / M, Ap, -Am],
            [0, -b * Ap / (Ap * L / 2) / M, 0, 0],
            [0, b * Am / (Am * L / 2) / M, 0, 0],
        ]
    )
    B = sp.Matrix(
        [0, 0, b / (Ap * L / 2) * C * sp.sqrt(P / 2), -b / (Am * L / 2) * C * sp.sqrt(P / 2)]
    )
    assert (lm.A - A).applyfunc(sp.simplify) == sp.zeros(4, 4)
    assert (lm.B - B).applyfunc(sp.simplify) == sp.zeros(4, 1)
    assert lm.B != sp.zeros(4, 1)  # READING-NOTES §4: the input gain is not lost


def test_transfer_matrix_equals_the_printed_one():
    G = lin.transfer_matrix(nondimensional=True)
    Gp = lin.paper_transfer_matrix()
    assert (G - Gp).applyfunc(sp.simplify) == sp.zeros(4, 1)


def test_initial_state_is_derived_from_the_scaling():
    x0 = lin.test_initial_state_nondimensional()
    assert list(x0) == [0, 0, Ps / 2, Ps / (2 * As)]
    assert list(lin.paper_printed_initial_state_nondimensional()) == [0, 0, Ps / 2, As * Ps / 2]


def test_resonance_frequency_formula():
    fr = lin.resonance_frequency()
    want = sp.sqrt(2 * (1 + As) - (Ds / 2) ** 2) / (2 * sp.pi)
    assert sp.simplify(fr - want) == 0


def test_closed_loop_polynomial():
    p = lin.laplace_variable()
    Fs = sp.Symbol("F^*", positive=True)
    want = p**3 + Ds * p**2 + 2 * (1 + As) * p + sp.sqrt(8 * Ps) * Fs
    assert sp.simplify(lin.closed_loop_polynomial() - want) == 0


def test_gain_bound_at_remark3_point_and_discriminant():
    b = lin.zero_undershoot_gain_bound()
    val = float(b.subs({Ds: 4.1, As: 0.75, Ps: 0.028}))
    assert abs(val - 1.80) < 0.01
    # Independent: at F*_max the cubic has a double real root (discriminant 0).
    p = lin.laplace_variable()
    Fs = sp.Symbol("F^*", positive=True)
    poly = lin.closed_loop_polynomial().subs({Ds: 4.1, As: 0.75, Ps: 0.028, Fs: val})
    disc = sp.discriminant(sp.Poly(poly, p))
    assert abs(float(disc)) < 1e-9
    # Slightly below: three real roots; slightly above: a complex pair.
    for F, n_real in ((0.99 * val, 3), (1.01 * val, 1)):
        roots = sp.Poly(
            lin.closed_loop_polynomial().subs({Ds: 4.1, As: 0.75, Ps: 0.028, Fs: F}), p
        ).nroots()
        assert sum(abs(complex(r).imag) < 1e-9 for r in roots) == n_real
    # Printed form is not real there (garbled sign, READING-NOTES §5).
    printed = complex(lin.paper_printed_gain_bound().subs({Ds: 4.1, As: 0.75, Ps: 0.028}).evalf())
    assert abs(printed.imag) > 0.1


def test_gain_conversion_matches_reading_notes():
    F = sp.Symbol("F", positive=True)
    m = nominal_model()
    M, D, L, Ap, Am, b, C, P = m.theta
    expr = lin.gain_to_nondimensional()
    for Fv, Mv, want in ((0.0128, 100, 0.908), (0.0345, 100, 2.45), (0.0512, 25, 0.908)):
        val = float(expr.subs({F: Fv, M: Mv, L: 0.144 * Mv, Ap: 0.0021, C: 1.8e-4}))
        assert math.isclose(val, want, abs_tol=0.01)
