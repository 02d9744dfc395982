"""Physical dimensions of parameters, states, input and scales (sympy.physics.units).

Dimensions are handled as exponent vectors over the SI base dimensions (mass, length,
time), obtained from :mod:`sympy.physics.units` so that nothing is typed twice.
"""

from __future__ import annotations

from functools import cache

import sympy as sp
from sympy.physics.units import Dimension
from sympy.physics.units.definitions.dimension_definitions import (
    energy,
    force,
    length,
    mass,
    pressure,
    time,
    velocity,
)
from sympy.physics.units.systems.si import dimsys_SI

from symhyd.models.hydraulic_cylinder.parameters import PARAMETER_NAMES

__all__ = [
    "BASE_DIMENSIONS",
    "PARAMETER_DIMENSIONS",
    "STATE_DIMENSIONS",
    "INPUT_DIMENSION",
    "TIME_DIMENSION",
    "ENERGY_DIMENSION",
    "dimension_vector",
    "monomial_dimension",
    "is_dimensionless",
]

BASE_DIMENSIONS = (mass, length, time)

#: θ = (M, D, L, A+, A-, b, C, P): kg, N s/m, m, m², m², Pa, sqrt(m^5/kg), Pa.
PARAMETER_DIMENSIONS: dict[str, Dimension] = {
    "M": mass,
    "D": force * time / length,
    "L": length,
    "A+": length**2,
    "A-": length**2,
    "b": pressure,
    "C": Dimension(sp.sqrt(length.name**5 / mass.name)),
    "P": pressure,
}

#: x = (s, p_m, p+, p-): m, kg m/s, Pa, Pa.
STATE_DIMENSIONS: tuple[Dimension, ...] = (length, mass * velocity, pressure, pressure)
INPUT_DIMENSION = length
TIME_DIMENSION = time
ENERGY_DIMENSION = energy


@cache
def dimension_vector(dim: Dimension) -> tuple[sp.Rational, sp.Rational, sp.Rational]:
    """Exponents of (mass, length, time) in ``dim``."""
    deps = dimsys_SI.get_dimensional_dependencies(dim)
    out = []
    for base in BASE_DIMENSIONS:
        key = next(iter(dimsys_SI.get_dimensional_dependencies(base)))
        out.append(sp.Rational(deps.pop(key, 0)))
    if deps:
        raise ValueError(f"dimension {dim} uses base dimensions beyond mass, length, time")
    return tuple(out)


def parameter_dimension_matrix() -> sp.Matrix:
    """3×8 matrix: column j is the dimension vector of θ_j."""
    cols = [sp.Matrix(dimension_vector(PARAMETER_DIMENSIONS[n])) for n in PARAMETER_NAMES]
    return sp.Matrix.hstack(*cols)


def monomial_dimension(exponents: dict[str, sp.Rational]) -> tuple:
    """Dimension vector of Π θ_j^{e_j}, with ``exponents`` keyed by parameter name."""
    vec = sp.zeros(3, 1)
    for name, e in exponents.items():
        vec += sp.Rational(e) * sp.Matrix(dimension_vector(PARAMETER_DIMENSIONS[name]))
    return tuple(vec)


def is_dimensionless(exponents: dict[str, sp.Rational]) -> bool:
    """True if Π θ_j^{e_j} is dimensionless."""
    return all(c == 0 for c in monomial_dimension(exponents))
