"""The paper's scalings of the cylinder: Proposition 1, Examples 1 and 2, numeric scales.

Everything here is the generic symbolic layer applied to the library cylinder
(:func:`symhyd.models.hydraulic_cylinder.model.cylinder`), with the paper's names: the
equations of (1) as labels, the groups D*, A*, P*, and the numeric helpers the
experiments use. Only Example 1 is typed in (it is the paper's printed counter-example);
Proposition 1 and Example 2 are *derived* from their unity sets.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import sympy as sp

from symhyd.models.hydraulic_cylinder.card import PROPOSITION1_UNITY
from symhyd.models.hydraulic_cylinder.model import cylinder
from symhyd.models.hydraulic_cylinder.parameters import (
    FIGURE2_THETA,
    PARAMETER_NAMES,
    as_theta,
    validate_groups,
)
from symhyd.symbolic.scaling import Scaling, derive_scaling
from symhyd.symbolic.units import dimension_vector, parse_unit

__all__ = [
    "EQUATION_LABELS",
    "PROPOSITION1_UNITY",
    "EXAMPLE2_UNITY",
    "proposition1",
    "example1",
    "example2",
    "structure_preserving_scaling",
    "numeric_scales",
    "physical_from_groups",
    "PARAMETER_DIMENSIONS",
    "STATE_DIMENSIONS",
    "INPUT_DIMENSION",
    "monomial_dimension",
]

#: Equation labels in the paper's numbering of (1): the kinematic row ds/dt = v is implicit.
EQUATION_LABELS = (
    "kinematics ds/dt = v",
    "first equation of (1) (momentum)",
    "second equation of (1) (cap pressure p+)",
    "third equation of (1) (rod pressure p-)",
)

#: Dimensions (sympy Dimension) of θ, x and u, read from the model's declared units.
PARAMETER_DIMENSIONS = {v.name: parse_unit(v.unit)[0] for v in cylinder().parameters}
STATE_DIMENSIONS = tuple(parse_unit(v.unit)[0] for v in cylinder().states)
INPUT_DIMENSION = parse_unit(cylinder().inputs[0].unit)[0]


def monomial_dimension(exponents: dict) -> tuple:
    """(mass, length, time) exponents of Π θ_j^{e_j}, ``exponents`` keyed by parameter name."""
    vec = [sp.Integer(0)] * 3
    for name, e in exponents.items():
        for k, c in enumerate(dimension_vector(PARAMETER_DIMENSIONS[name])):
            vec[k] += sp.Rational(e) * c
    return tuple(vec)


EXAMPLE2_UNITY = ("M", "L", "C", "P")


def structure_preserving_scaling(unity=PROPOSITION1_UNITY) -> Scaling:
    """The cylinder's structure-preserving scaling for a unity set (default: Proposition 1)."""
    return derive_scaling(cylinder(), unity, labels=EQUATION_LABELS)


@cache
def proposition1() -> Scaling:
    """Proposition 1, *derived* from the unity set {M, A+, L, b, C}.

    T_s = sqrt(ML/(bA+)), X_s = diag(L, sqrt(MLbA+), b, b), U_s = sqrt(A+³L/M)/C,
    groups D* = D sqrt(L/(MbA+)), A* = A-/A+, P* = P/b.
    """
    return derive_scaling(
        cylinder(), PROPOSITION1_UNITY, name="Proposition 1", labels=EQUATION_LABELS
    )


@cache
def example1() -> Scaling:
    """Example 1 as printed: Proposition 1's T, U and X but X_p- = bA+/A-. Not preserving."""
    m = cylinder()
    M, D, L, Ap, Am, b, C, P = m.theta
    T = sp.sqrt(M * L / (b * Ap))
    X = (L, sp.sqrt(M * L * b * Ap), b, b * Ap / Am)
    U = sp.sqrt(Ap**3 * L / M) / C
    groups = {"D*": D * sp.sqrt(L / (M * b * Ap)), "A*": Am / Ap, "P*": P / b}
    return Scaling("Example 1", T, X, (U,), None, groups, model=m, labels=EQUATION_LABELS)


@cache
def example2() -> Scaling:
    """Example 2, derived from the unity set {M, L, C, P}: 4 groups (D*, A+*, A-*, b*)."""
    return derive_scaling(cylinder(), EXAMPLE2_UNITY, name="Example 2", labels=EQUATION_LABELS)


@cache
def _numeric_scale_function():
    # Derived once per code version and kept on disk (symhyd.cache): a warm call needs
    # neither the derivation of Proposition 1 nor sympy's printer.
    from symhyd.cache import cached_function

    def build():
        sc = proposition1()
        exprs = [sc.T, *sc.X, sc.U[0], sc.groups["D*"], sc.groups["A*"], sc.groups["P*"]]
        return list(cylinder().theta), exprs

    return cached_function("proposition1_numeric_scales", (), build)


def numeric_scales(theta) -> dict:
    """Proposition 1's scales and groups for a physical θ.

    Parameters
    ----------
    theta : sequence of 8 floats
        (M, D, L, A+, A-, b, C, P) in SI units.

    Returns
    -------
    dict
        ``T_s`` [s], ``X_s`` (array of 4: m, kg m/s, Pa, Pa), ``U_s`` [m], ``Dstar``,
        ``Astar``, ``Pstar`` (dimensionless).
    """
    vals = _numeric_scale_function()(*as_theta(theta))
    return {
        "T_s": float(vals[0]),
        "X_s": np.array(vals[1:5], dtype=float),
        "U_s": float(vals[5]),
        "Dstar": float(vals[6]),
        "Astar": float(vals[7]),
        "Pstar": float(vals[8]),
    }


@cache
def _inverse_group_functions():
    """Solve each Proposition 1 group for its own parameter (D, A-, P), symbolically."""
    sc = proposition1()
    th = cylinder().theta
    pidx = {n: i for i, n in enumerate(PARAMETER_NAMES)}
    gsyms = sp.symbols("Dstar Astar Pstar", positive=True)
    sols = []
    for g, own, gs in zip(sc.groups.values(), ("D", "A-", "P"), gsyms, strict=True):
        sol = sp.solve(sp.Eq(g, gs), th[pidx[own]], dict=True)
        sols.append(sol[0][th[pidx[own]]])
    return sp.lambdify((gsyms, th), sols, modules="math")


def physical_from_groups(Dstar, Astar, Pstar, base_theta=FIGURE2_THETA) -> tuple:
    """A physical θ with the given (D*, A*, P*), keeping base M, A+, L, b, C.

    D, A- and P are solved from Proposition 1's groups (symbolically, once).

    Returns
    -------
    tuple of 8 floats
        (M, D, L, A+, A-, b, C, P) in SI units.
    """
    gs = validate_groups(Dstar, Astar, Pstar)
    base = list(as_theta(base_theta))
    D, Am, P = _inverse_group_functions()(gs, base)
    base[1], base[4], base[7] = float(D), float(Am), float(P)
    return as_theta(base)
