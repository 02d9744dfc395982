"""Scalings derived from unity sets; Theorem 1's structure preservation, proved by the program."""

import itertools

import pytest
import sympy as sp

from symhyd.models.hydraulic_cylinder import paper as cylpaper
from symhyd.models.hydraulic_cylinder.model import cylinder, nominal_model
from symhyd.models.hydraulic_cylinder.paper import (
    INPUT_DIMENSION,
    STATE_DIMENSIONS,
    monomial_dimension,
)
from symhyd.models.hydraulic_cylinder.parameters import PARAMETER_NAMES, ParameterError
from symhyd.symbolic import groups, scaling
from symhyd.symbolic.monomial import monomial
from symhyd.symbolic.units import TIME_DIMENSION, dimension_vector

CYL = cylinder()
M, D, L, Ap, Am, b, C, P = nominal_model().theta


def _eq(a, b_):
    return sp.simplify(a - b_) == 0


def test_proposition1_is_recovered_from_the_unity_set_alone():
    sc = scaling.derive_scaling(CYL, {"M", "A+", "L", "b", "C"})
    # Proposition 1 as printed in the paper:
    assert _eq(sc.T, sp.sqrt(M * L / (b * Ap)))
    want_X = (L, sp.sqrt(M * L * b * Ap), b, b)
    assert all(_eq(x, w) for x, w in zip(sc.X, want_X, strict=True))
    assert _eq(sc.U[0], sp.sqrt(Ap**3 * L / M) / C)
    assert set(sc.groups) == {"D*", "A*", "P*"}
    assert _eq(sc.groups["D*"], D * sp.sqrt(L / (M * b * Ap)))
    assert _eq(sc.groups["A*"], Am / Ap)
    assert _eq(sc.groups["P*"], P / b)
    assert sc.free_directions == 0


def test_proposition1_theta_special_and_energy():
    chk = cylpaper.proposition1().check()
    assert chk.preserved
    want = (1, D * sp.sqrt(L / (M * b * Ap)), 1, 1, Am / Ap, 1, 1, P / b)
    assert all(_eq(a, w) for a, w in zip(chk.theta_special.values(), want, strict=True))
    # Paper: H* = v*^2/2 - (1/2 + s*)(1 + p+*) - (1/2 - s*)(1 + p-*) A*
    s, pm, pp, pn = nominal_model().x
    H_paper = (
        pm**2 / 2
        - (sp.Rational(1, 2) + s) * (1 + pp)
        - (sp.Rational(1, 2) - s) * (1 + pn) * Am / Ap
    )
    assert sp.expand(chk.transformed["H*"] - H_paper) == 0


def test_proposition1_transformed_equations_are_3_4():
    # The transformed right-hand side equals (3)(4) typed from the paper.
    chk = cylpaper.proposition1().check()
    s, v, pp, pn = nominal_model().x
    u = nominal_model().u
    Ds, As, Ps = D * sp.sqrt(L / (M * b * Ap)), Am / Ap, P / b
    f = chk.transformed["rhs"]["u > 0"]
    half = sp.Rational(1, 2)
    paper = [
        v,
        -Ds * v + pp - As * pn,
        (-v + sp.sqrt(Ps - pp) * u) / (half + s),
        (v - sp.sqrt(pn) * u / As) / (half - s),
    ]
    for fi, wi in zip(f, paper, strict=True):
        assert sp.simplify(fi - wi) == 0


def test_example1_is_refuted_in_the_third_equation():
    chk = cylpaper.example1().check()
    assert not chk.preserved
    assert chk.failing_equation.startswith("third equation of (1)")
    assert "p_m" in chk.failing_term


def test_example2_is_derived_and_accepted_with_four_groups():
    sc = cylpaper.example2()
    assert sc.unity == ("M", "L", "C", "P")
    assert _eq(sc.T, sp.sqrt(M / (P * L)))
    want_X = (L, sp.sqrt(M * P * L**3), P, P)
    assert all(_eq(x, w) for x, w in zip(sc.X, want_X, strict=True))
    assert _eq(sc.U[0], sp.sqrt(L**7 / M) / C)
    assert set(sc.groups) == {"D*", "A+*", "A-*", "b*"}
    assert _eq(sc.groups["D*"], D / sp.sqrt(M * P * L))
    assert _eq(sc.groups["b*"], b / P)
    assert sc.check().preserved


def test_enumeration_minimum_is_three_groups():
    res = groups.enumerate_unity_sets(CYL)
    assert len(res) == 56
    admitting = [r for r in res if r.admits]
    assert all(len(r.groups) == 3 for r in admitting)
    assert any(set(r.unity) == {"M", "A+", "L", "b", "C"} for r in admitting)
    # {b, P} both unity is impossible: P/b is invariant (it is P*).
    assert all(not r.admits for r in res if {"b", "P"} <= set(r.unity))
    assert all(not r.admits for r in res if {"A+", "A-"} <= set(r.unity))
    rank = groups.minimum_group_count(CYL)
    assert rank.rank == 5 and rank.min_groups == 3


def test_invariants_are_functions_of_the_groups():
    # Each invariant is a monomial in D*, A*, P* (Buckingham-like check, independent).
    for g in groups.invariant_groups(CYL):
        ex = {
            n: monomial(g).exponents().get(s, 0)
            for n, s in zip(PARAMETER_NAMES, nominal_model().theta, strict=True)
        }
        assert all(c == 0 for c in monomial_dimension(ex))


def test_every_group_is_dimensionless_and_scales_have_their_dimensions():
    th = nominal_model().theta
    names = dict(zip(th, PARAMETER_NAMES, strict=True))
    for sc in (cylpaper.proposition1(), cylpaper.example2()):
        for g in sc.groups.values():
            ex = {names[s]: e for s, e in monomial(g).exponents().items()}
            assert all(c == 0 for c in monomial_dimension(ex)), g
        for expr, dim in [
            (sc.T, TIME_DIMENSION),
            (sc.U[0], INPUT_DIMENSION),
            *zip(sc.X, STATE_DIMENSIONS, strict=True),
        ]:
            ex = {names[s]: e for s, e in monomial(expr).exponents().items()}
            assert monomial_dimension(ex) == dimension_vector(dim)


def test_remark2_perturbation_of_b():
    pm = groups.perturbation_map(CYL, cylpaper.proposition1())
    d = dict(zip(PARAMETER_NAMES, pm.deltas, strict=True))
    # b -> b(1+δb): D* -> D*(1+δb)^(-1/2), P* -> P*/(1+δb); A* unchanged (paper, Remark 2).
    zero = {x: 0 for x in pm.deltas if x != d["b"]}
    assert sp.simplify(pm.exact["D*"].subs(zero) - ((1 + d["b"]) ** sp.Rational(-1, 2) - 1)) == 0
    assert sp.simplify(pm.exact["P*"].subs(zero) - (1 / (1 + d["b"]) - 1)) == 0
    assert pm.exact["A*"].subs(zero) == 0


def test_numeric_scales_figure2_against_printed_formulas():
    import math

    th = (14, 3200, 0.075, 7.0e-4, 5.4e-4, 5.3e8, 1.6e-4, 7e6)
    n = cylpaper.numeric_scales(th)
    Mv, Dv, Lv, Apv, Amv, bv, Cv, Pv = th
    assert math.isclose(n["T_s"], math.sqrt(Mv * Lv / (bv * Apv)), rel_tol=1e-14)
    assert math.isclose(n["U_s"], math.sqrt(Apv**3 * Lv / Mv) / Cv, rel_tol=1e-14)
    assert math.isclose(n["Dstar"], Dv * math.sqrt(Lv / (Mv * bv * Apv)), rel_tol=1e-14)
    assert math.isclose(n["Astar"], Amv / Apv) and math.isclose(n["Pstar"], Pv / bv)


def test_physical_from_groups_round_trip():
    th = cylpaper.physical_from_groups(4.1, 0.75, 0.028)
    n = cylpaper.numeric_scales(th)
    assert abs(n["Dstar"] - 4.1) < 1e-12 and abs(n["Astar"] - 0.75) < 1e-12
    assert abs(n["Pstar"] - 0.028) < 1e-12


def test_unknown_unity_name_is_a_clear_error():
    with pytest.raises(ParameterError, match="Q"):
        scaling.derive_scaling(CYL, {"M", "Q"})


def test_theta_special_helper_matches_derivation():
    from symhyd.models.hydraulic_cylinder.parameters import theta_special

    sc = cylpaper.proposition1()
    sub = {M: 2.0, D: 3.0, L: 0.5, Ap: 1.5, Am: 0.9, b: 7.0, C: 0.3, P: 0.2}
    n = {k: float(v.subs(sub)) for k, v in sc.groups.items()}
    want = [float(sp.sympify(e).subs(sub)) for e in sc.theta_special.values()]
    got = theta_special(n["D*"], n["A*"], n["P*"])
    assert all(abs(a - w) < 1e-12 for a, w in zip(got, want, strict=True))


@pytest.mark.parametrize(
    "unity", list(itertools.islice(itertools.combinations(PARAMETER_NAMES, 5), 0, 56, 11))
)
def test_derived_scalings_pass_the_independent_checker(unity):
    try:
        sc = scaling.derive_scaling(CYL, unity)
    except scaling.ScalingNotFound:
        return
    assert sc.check().preserved
