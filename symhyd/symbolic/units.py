"""Physical dimensions of any model's variables (sympy.physics.units), and their algebra.

A unit is given as text ("N*s/m", "m**(5/2)/kg**(1/2)", "sqrt(m^5/kg)", "Pa", "1") and
parsed with :mod:`sympy.physics.units`. Dimensions are handled as exponent vectors over
the seven SI base dimensions, so that equating dimensions is exact rational algebra.
Nothing here knows a particular model.
"""

from __future__ import annotations

from functools import cache

import sympy as sp
import sympy.physics.units as spu
from sympy.parsing.sympy_parser import convert_xor, parse_expr, standard_transformations
from sympy.physics.units import Dimension
from sympy.physics.units.definitions.dimension_definitions import (
    amount_of_substance,
    current,
    energy,
    length,
    luminous_intensity,
    mass,
    temperature,
    time,
)
from sympy.physics.units.systems.si import SI, dimsys_SI

__all__ = [
    "BASE_DIMENSIONS",
    "SI_BASES",
    "TIME_DIMENSION",
    "ENERGY_DIMENSION",
    "UnitError",
    "parse_unit",
    "dimension_vector",
    "full_dimension_vector",
    "vector_of_unit",
    "format_vector",
    "monomial_vector",
]

#: The bases of the (legacy) 3-vector: mass, length, time.
BASE_DIMENSIONS = (mass, length, time)
#: All SI base dimensions, the order of :func:`full_dimension_vector`.
SI_BASES = (mass, length, time, current, temperature, amount_of_substance, luminous_intensity)
_SI_BASE_UNITS = (
    spu.kilogram,
    spu.meter,
    spu.second,
    spu.ampere,
    spu.kelvin,
    spu.mole,
    spu.candela,
)
_BASE_SYMBOLS = ("kg", "m", "s", "A", "K", "mol", "cd")
TIME_DIMENSION = time
ENERGY_DIMENSION = energy


class UnitError(ValueError):
    """A unit string cannot be parsed or is not coherent SI."""


@cache
def _namespace() -> dict:
    ns = {k: getattr(spu, k) for k in dir(spu) if isinstance(getattr(spu, k), spu.Quantity)}
    ns["sqrt"] = sp.sqrt
    return ns


def _base_key(dim) -> str:
    return str(dim.name if isinstance(dim, Dimension) else dim)


@cache
def _base_names() -> tuple[str, ...]:
    out = []
    for base in SI_BASES:
        (key,) = dimsys_SI.get_dimensional_dependencies(base)
        out.append(_base_key(key))
    return tuple(out)


@cache
def full_dimension_vector(dim: Dimension) -> tuple[sp.Rational, ...]:
    """Exponents of the 7 SI base dimensions (mass, length, time, current, ...) in ``dim``."""
    deps = {
        _base_key(k): sp.Rational(v) for k, v in dimsys_SI.get_dimensional_dependencies(dim).items()
    }
    return tuple(deps.get(n, sp.Integer(0)) for n in _base_names())


@cache
def dimension_vector(dim: Dimension) -> tuple[sp.Rational, sp.Rational, sp.Rational]:
    """Exponents of (mass, length, time) in ``dim``; other bases are an error."""
    vec = full_dimension_vector(dim)
    if any(vec[3:]):
        raise ValueError(f"dimension {dim} uses base dimensions beyond mass, length, time")
    return vec[:3]


@cache
def parse_unit(text: str) -> tuple[Dimension, tuple[sp.Rational, ...]]:
    """Parse a unit string into its dimension and its 7-vector.

    Parameters
    ----------
    text : str
        A product of powers of sympy.physics.units names, e.g. ``"N*s/m"``,
        ``"m**(5/2)/kg**(1/2)"``, ``"sqrt(m^5/kg)"``; ``""`` or ``"1"`` is dimensionless.

    Raises
    ------
    UnitError
        If the text does not parse, names no known unit, or is not coherent SI
        (a prefix or non-SI unit such as ``"mm"`` or ``"bar"``: symhyd computes in SI).
    """
    src = str(text).strip() or "1"
    try:
        q = parse_expr(
            src,
            local_dict=dict(_namespace()),
            transformations=standard_transformations + (convert_xor,),
        )
    except Exception as exc:  # sympy raises many kinds here
        raise UnitError(f"unit {text!r} cannot be parsed ({type(exc).__name__})") from None
    free = getattr(q, "free_symbols", set())
    if free:
        raise UnitError(f"unit {text!r} names unknown unit(s) {sorted(map(str, free))}")
    try:
        _, dim = SI._collect_factor_and_dimension(q)
        coherent = spu.convert_to(q, list(_SI_BASE_UNITS))
    except Exception as exc:
        raise UnitError(f"unit {text!r} is not a product of units ({exc})") from None
    factor = coherent.subs(dict.fromkeys(_SI_BASE_UNITS, 1))
    if not (factor.is_Number and sp.nsimplify(factor) == 1):
        raise UnitError(f"unit {text!r} is not coherent SI (factor {factor}); give SI units")
    return dim, full_dimension_vector(dim)


def vector_of_unit(text: str) -> tuple[sp.Rational, ...]:
    """The 7-vector of a unit string (see :func:`parse_unit`)."""
    return parse_unit(text)[1]


def format_vector(vec) -> str:
    """A 7-vector as SI base units, e.g. ``kg*m**2/s**2`` (``1`` if dimensionless)."""
    parts = []
    for sym, e in zip(_BASE_SYMBOLS, vec, strict=True):
        if e == 1:
            parts.append(sym)
        elif e != 0:
            parts.append(f"{sym}**({e})" if not sp.Integer(e) == e or e < 0 else f"{sym}**{e}")
    return "*".join(parts) or "1"


def monomial_vector(exponents: dict, vectors: dict) -> tuple:
    """Dimension vector of Π z^{e_z}: Σ e_z · vectors[z]."""
    out = [sp.Integer(0)] * 7
    for z, e in exponents.items():
        for k, c in enumerate(vectors[z]):
            out[k] += sp.Rational(e) * c
    return tuple(out)
