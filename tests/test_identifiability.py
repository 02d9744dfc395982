"""Structural identifiability of the cylinder, against a family derived by hand.

Hand derivation for the measurements (s, p+, p-), with t, u, s, p+ and p- unscaled
---------------------------------------------------------------------------------
Equations (1)(2) (branch u > 0; u < 0 gives the same conditions):

    M s''  = -D s' + A+ p+ - A- p-
    p+'    = b / (A+ (L/2 + s)) * (-A+ s' + C sqrt(P - p+) u)
    p-'    = b / (A- (L/2 - s)) * (+A- s' - C sqrt(p-) u)

Look for diagonal changes θ_j -> θ_j λ^{e_j} that leave the map u -> (s, p+, p-)
unchanged. Every coefficient of the equations, written in the measured variables, must
stay the same:

* s enters through L/2 ± s, so L cannot move: e_L = 0.
* p+ enters through P - p+, so e_P = 0.
* Divide the first equation by M: D/M, A+/M and A-/M must stay, so
  e_D = e_A+ = e_A- = e_M.
* Second equation: b s'/(L/2 + s) gives e_b = 0; (b C / A+) sqrt(P - p+) u / (L/2 + s)
  gives e_C = e_A+.
* Third equation: (b C / A-) sqrt(p-) u / (L/2 - s) gives e_C = e_A-.
* The momentum p_m = M v is not measured; it absorbs the change (p_m -> λ p_m).

So there is exactly one family: (M, D, A+, A-, C) all ∝ λ, with L, b, P fixed, i.e.
{M: 1, D: 1, A+: 1, A-: 1, C: 1}. Fixing any one of M, D, A+, A-, C removes it; fixing
L, b or P does not. The groups D* = D sqrt(L/(M b A+)), A* = A-/A+, P* = P/b and the
scales T_s = sqrt(M L/(b A+)), U_s = sqrt(A+^3 L/M)/C do not move along it
(1 - 1/2 - 1/2 = 0, 1 - 1 = 0, 0; 1/2 - 1/2 = 0; 3/2 - 1/2 - 1 = 0), the momentum
scale X_pm = sqrt(M L b A+) does (1/2 + 1/2 = 1).
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from symhyd.errors import ParameterError
from symhyd.symbolic.identifiability import monomial_exponents, structural_identifiability

HAND_FAMILY = {"M": 1, "D": 1, "A+": 1, "A-": 1, "C": 1}
THETA = (20.0, 2500.0, 0.1, 8e-4, 5e-4, 7e8, 1.4e-4, 9e6)


def test_family_for_s_and_pressures_equals_the_hand_derivation():
    r = structural_identifiability(("s", "p_plus", "p_minus"))
    assert [dict(f) for f in r.families] == [HAND_FAMILY]
    assert set(r.unidentifiable) == set(HAND_FAMILY)
    assert set(r.identifiable) == {"L", "b", "P"}
    assert sorted(r.must_fix) == sorted((n,) for n in HAND_FAMILY)


@pytest.mark.parametrize("name", ["M", "D", "A+", "A-", "C"])
def test_fixing_one_member_removes_the_family(name):
    assert structural_identifiability(("s", "p_plus", "p_minus"), (name,)).families == ()


@pytest.mark.parametrize("name", ["L", "b", "P"])
def test_fixing_a_non_member_leaves_it(name):
    r = structural_identifiability(("s", "p_plus", "p_minus"), (name,))
    assert [dict(f) for f in r.families] == [HAND_FAMILY]


def test_groups_and_scales_invariant_along_the_family():
    r = structural_identifiability()
    # Exponents typed by hand from Proposition 1 (not read from the scaling module).
    by_hand = {
        "D*": {
            "D": 1,
            "L": sp.Rational(1, 2),
            "M": -sp.Rational(1, 2),
            "b": -sp.Rational(1, 2),
            "A+": -sp.Rational(1, 2),
        },
        "A*": {"A-": 1, "A+": -1},
        "P*": {"P": 1, "b": -1},
        "T_s": {
            "M": sp.Rational(1, 2),
            "L": sp.Rational(1, 2),
            "b": -sp.Rational(1, 2),
            "A+": -sp.Rational(1, 2),
        },
        "U_s": {"A+": sp.Rational(3, 2), "L": sp.Rational(1, 2), "M": -sp.Rational(1, 2), "C": -1},
    }
    for name, e in by_hand.items():
        assert r.is_identifiable(e), name
    assert not r.is_identifiable(
        {
            "M": sp.Rational(1, 2),
            "L": sp.Rational(1, 2),
            "b": sp.Rational(1, 2),
            "A+": sp.Rational(1, 2),
        }
    )


def test_monomial_exponents_of_a_group():
    from symhyd.models.hydraulic_cylinder.paper import proposition1

    e = monomial_exponents(proposition1().groups["D*"])
    assert e == {
        "M": -sp.Rational(1, 2),
        "D": 1,
        "L": sp.Rational(1, 2),
        "A+": -sp.Rational(1, 2),
        "A-": 0,
        "b": -sp.Rational(1, 2),
        "C": 0,
        "P": 0,
    }


def test_family_leaves_the_simulated_outputs_unchanged():
    """Independent check by the simulator: θ·λ^e with p_m(0)·λ gives the same s, p+, p-."""
    from symhyd.models import get
    from symhyd.numeric.signals import sine
    from symhyd.numeric.simulation import simulate

    cyl = get("cylinder")

    lam = 1.7
    th = np.array(THETA)
    e = np.array([HAND_FAMILY.get(n, 0) for n in ("M", "D", "L", "A+", "A-", "b", "C", "P")])
    th2 = th * lam**e
    P, Ap, Am = th[7], th[3], th[4]
    x0 = np.array([0.0, 0.3, P / 2, Ap / Am * P / 2])
    t = np.linspace(0.0, 0.05, 201)
    u = sine(3e-4, 30.0)
    a = simulate(cyl, th, x0, u, t, rtol=1e-11, atol=1e-13)
    b = simulate(cyl, th2, x0 * [1, lam, 1, 1], u, t, rtol=1e-11, atol=1e-13)
    for k, scale in ((0, th[2]), (2, P), (3, P)):
        np.testing.assert_allclose(a.x[:, k], b.x[:, k], rtol=0, atol=1e-8 * scale)
    # A change that is not in the family (b alone) does change them.
    th3 = th * np.where(np.arange(8) == 5, lam, 1.0)
    c = simulate(cyl, th3, x0, u, t, rtol=1e-11, atol=1e-13)
    assert np.max(np.abs(c.x[:, 2] - a.x[:, 2])) > 1e-3 * P


def test_bad_names():
    with pytest.raises(ParameterError, match="outputs"):
        structural_identifiability(("q",))
    with pytest.raises(ParameterError, match="fix"):
        structural_identifiability(("s",), ("Z",))
