"""Quantities with units at symhyd's boundary (pint).

Inside symhyd every number is SI. At the boundary (the API's θ mappings, ``--theta`` on
the command line) a value may carry a unit: ``"L=75 mm"``, ``"b=5300 bar"``. A bare number
means SI. A value whose unit has the wrong dimension is a :class:`ParameterError` naming
the parameter and the expected unit (the CLI prints it as one line, exit code 2).

Why pint: it knows every common engineering unit and prefix (bar, mm, cm^2, psi, L/min),
checks dimensions, and converts to SI in one call; writing that table by hand is how
unit bugs start. It is a small pure-Python dependency.

Unit strings use ``*``, ``/``, ``^`` and ``sqrt(...)`` (``"N*s/m"``, ``"m^2"``,
``"sqrt(m^5/kg)"``), the notation of the model's declared units.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache

from symhyd.errors import ParameterError

__all__ = [
    "FmiUnit",
    "fmi_unit",
    "parse_quantity",
    "parse_theta",
    "split_theta_text",
    "theta_with_units",
    "to_si",
    "unit_registry",
]


@cache
def unit_registry():
    """The process-wide pint UnitRegistry (built once; it is slow to build)."""
    from decimal import Decimal

    import pint

    # Decimal arithmetic: "5.4 cm^2" is exactly 5.4e-4 m^2 (floats give 5.400000000000001e-4).
    return pint.UnitRegistry(non_int_type=Decimal)


def _pint_text(unit: str) -> str:
    # sqrt(...) -> (...)**0.5 (innermost first), ^ -> **; pint parses the rest.
    text = unit.strip()
    while "sqrt(" in text:
        text = re.sub(r"sqrt\(([^()]*)\)", r"((\1)**0.5)", text)
    return text.replace("^", "**")


@cache
def _unit(unit: str):
    ureg = unit_registry()
    if unit in ("", "1"):
        return ureg.dimensionless
    return ureg.parse_expression(_pint_text(unit)).units


def to_si(name: str, value, unit: str) -> float:
    """``value`` in SI units of ``unit``.

    Parameters
    ----------
    name : str
        Parameter name, for the error message.
    value : float, str or pint.Quantity
        A number (SI), a string ``"75 mm"`` / ``"7e6"``, or a pint Quantity.
    unit : str
        The parameter's SI unit (``"m"``, ``"N*s/m"``); it fixes the expected dimension.

    Raises
    ------
    ParameterError
        Unparsable text, or a dimension other than ``unit``'s.
    """
    ureg = unit_registry()
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, str):
        text = value.strip()
        try:
            return float(text)
        except ValueError:
            pass
        try:
            q = ureg.parse_expression(_pint_text(text))
        except Exception:
            raise ParameterError(
                f"parameter {name} = {value!r} is not a number or a quantity with a unit "
                f"(expected a value in {unit})"
            ) from None
    else:
        q = value
    if not hasattr(q, "to"):
        if isinstance(q, (int, float)):
            return float(q)
        raise ParameterError(f"parameter {name} = {value!r} is not a number or a quantity")
    target = _unit(unit)
    want = (1 * target).dimensionality
    if str(q.dimensionality) != str(want):
        raise ParameterError(
            f"parameter {name} = {value!r} has the wrong dimension: expected a value in {unit} "
            f"({want}), got {q.dimensionality}"
        )
    # str(target): a Quantity of another registry converts too.
    return float(q.to(str(target)).magnitude)


def parse_quantity(name: str, text: str, unit: str) -> float:
    """``text`` (``"5300 bar"`` or a bare number, SI) as a float in ``unit``."""
    return to_si(name, text, unit)


def split_theta_text(text: str, count: int, names: Sequence[str]) -> dict | list:
    """``"M=14 kg,L=75 mm"`` -> ``{"M": "14 kg", "L": "75 mm"}``; ``"14,3200,..."`` -> a list.

    Raises
    ------
    ParameterError
        A name given twice, or name=value mixed with bare values.
    """
    parts = [p.strip() for p in text.split(",") if p.strip()]
    if parts and all("=" in p for p in parts):
        mapping: dict = {}
        for p in parts:
            key, val = (s.strip() for s in p.split("=", 1))
            if key in mapping:
                raise ParameterError(f"parameter {key} is given twice in theta")
            mapping[key] = val
        return mapping
    if any("=" in p for p in parts):
        raise ParameterError(
            "theta mixes name=value and bare values: give every parameter as name=value, "
            f"or {count} bare SI numbers in the order {', '.join(names)}"
        )
    return parts


def parse_theta(text_or_values, names: Sequence[str], units: Mapping[str, str]) -> tuple:
    """A parameter vector from ``"M=14 kg,L=75 mm,..."``, a comma list of numbers, a mapping
    or a sequence.

    Parameters
    ----------
    text_or_values : str, mapping or sequence
        - ``"name=value unit,..."``: every parameter named once, in any order;
        - ``"14,3200,0.075,..."``: one bare SI number per parameter, in ``names`` order
          (the old ``--theta`` form);
        - a mapping name -> number/str/Quantity, or a sequence in ``names`` order.
    names : sequence of str
        Parameter names in vector order.
    units : mapping
        SI unit of each parameter.

    Returns
    -------
    tuple of float
        SI values in ``names`` order (range checks are the model's job).

    Raises
    ------
    ParameterError
        Unknown, missing or repeated names, a wrong count, or a wrong dimension.
    """
    names = tuple(names)
    if isinstance(text_or_values, str):
        return parse_theta(split_theta_text(text_or_values, len(names), names), names, units)
    if isinstance(text_or_values, Mapping):
        unknown = sorted(set(text_or_values) - set(names))
        if unknown:
            raise ParameterError(f"unknown parameter name(s) {unknown}; expected {list(names)}")
        missing = [n for n in names if n not in text_or_values]
        if missing:
            raise ParameterError(f"missing parameter(s) {missing}")
        return tuple(to_si(n, text_or_values[n], units[n]) for n in names)
    vals = list(text_or_values)
    if len(vals) != len(names):
        raise ParameterError(
            f"theta needs exactly {len(names)} values ({', '.join(names)}), got {len(vals)}"
        )
    return tuple(to_si(n, v, units[n]) for n, v in zip(names, vals, strict=True))


def theta_with_units(value, model=None) -> tuple[float, ...]:
    """A validated parameter vector of ``model`` from text, a mapping or a sequence with units.

    Parameters
    ----------
    value : str, mapping or sequence
        See :func:`parse_theta`: ``"M=14 kg,L=75 mm,..."`` or ``"14,3200,..."`` (SI).
    model : optional
        None: the library's default model. Otherwise an object with ``parameters`` (each
        with ``name`` and ``unit``) and ``theta_values(theta)``.

    Returns
    -------
    tuple of float
        SI values, range-checked by the model (ParameterError naming the parameter).
    """
    if model is None:
        from symhyd.models import resolve

        model = resolve(None)
    names = [p.name for p in model.parameters]
    units = {p.name: p.unit for p in model.parameters}
    return tuple(model.theta_values(parse_theta(value, names, units)))


@dataclass(frozen=True)
class FmiUnit:
    """A unit as an FMI model description declares it.

    Attributes
    ----------
    name : str
        Unit name in the Modelica/FMI notation (``"N.s/m"``, ``"m2"``).
    exponents : dict
        SI base-unit exponents (``{"kg": 1, "s": -1}``); None if an exponent is not an
        integer (FMI 2 only allows integers), e.g. sqrt(m^5/kg).
    factor : float
        value_SI = factor * value.
    """

    name: str
    exponents: dict | None
    factor: float = 1.0


_BASE = {"kilogram": "kg", "meter": "m", "second": "s", "ampere": "A", "kelvin": "K",
         "mole": "mol", "candela": "cd", "radian": "rad"}  # fmt: skip


@cache
def fmi_unit(unit: str) -> FmiUnit:
    """The FMI declaration of a unit string (name, base-unit exponents, factor)."""
    if unit in ("", "1"):
        return FmiUnit("1", {}, 1.0)
    ureg = unit_registry()
    q = (1 * _unit(unit)).to_base_units()
    exps: dict | None = {}
    for base, e in q.units._units.items():
        key = _BASE.get(base)
        if key is None or not float(e).is_integer():
            exps = None
            break
        exps[key] = int(e)
    if unit == "rad":
        exps = {"rad": 1}
    del ureg
    name = _fmi_name(unit)
    return FmiUnit(name, exps, float(q.magnitude) if math.isfinite(q.magnitude) else 1.0)


def _fmi_name(unit: str) -> str:
    # "N*s/m" -> "N.s/m", "m^2" -> "m2", "(Pa)/s" -> "Pa/s"; sqrt(...) kept as written.
    text = unit.replace("(", "").replace(")", "") if "sqrt" not in unit else unit
    text = text.replace("*", ".")
    text = re.sub(r"\^\(?(-?\d+)\)?", r"\1", text)
    return text[:-4] + "/s2" if text.endswith("/s/s") else text
