"""Dimensional consistency of a declared model, with the culprit named.

Each symbol carries the 7-vector of its unit. The dimension of an expression follows
from the usual rules (sums homogeneous, products add, rational powers scale, function
arguments dimensionless); zero is compatible with everything. A declaration is
consistent when H is an energy, every term of row i of f = (J − R)∇H + g u + drift has
the dimension of x_i per second, each domain face is homogeneous and each output has
its declared unit. The first violation becomes one ParameterError line that names the
symbol whose unit is the likely culprit.
"""

from __future__ import annotations

import sympy as sp

from symhyd.errors import ParameterError
from symhyd.symbolic.units import (
    ENERGY_DIMENSION,
    TIME_DIMENSION,
    format_vector,
    full_dimension_vector,
    parse_unit,
)

__all__ = ["DimensionMismatch", "expression_dimension", "check_declaration_dimensions"]

_ZERO = (sp.Integer(0),) * 7


class DimensionMismatch(ValueError):
    """An expression is not dimensionally homogeneous; ``term`` is the offending part."""

    def __init__(self, message, term):
        super().__init__(message)
        self.term = term


def _add(a, b):
    return tuple(x + y for x, y in zip(a, b, strict=True))


def expression_dimension(expr, dims: dict):
    """7-vector of ``expr`` given ``dims`` (symbol -> vector); None for zero (any dimension).

    Raises
    ------
    DimensionMismatch
        If a sum mixes dimensions or a function gets a dimensional argument.
    """
    expr = sp.sympify(expr)
    if expr.is_Number:
        return None if expr == 0 else _ZERO
    if expr.is_Symbol:
        return dims[expr]
    if isinstance(expr, sp.NumberSymbol) or expr in (sp.pi, sp.E, sp.I):
        return _ZERO
    if expr.is_Add or isinstance(expr, sp.Piecewise | sp.Min | sp.Max):
        parts = [a for a, _ in expr.args] if isinstance(expr, sp.Piecewise) else expr.args
        if isinstance(expr, sp.Piecewise):
            for _, cond in expr.args:
                _condition(cond, dims)
        found = None
        for a in parts:
            d = expression_dimension(a, dims)
            if d is None:
                continue
            if found is None:
                found, first = d, a
            elif d != found:
                raise DimensionMismatch(
                    f"{a} has dimension {format_vector(d)} but {first} has {format_vector(found)}",
                    a,
                )
        return found
    if expr.is_Mul:
        out = _ZERO
        for a in expr.args:
            d = expression_dimension(a, dims)
            if d is None:
                return None
            out = _add(out, d)
        return out
    if expr.is_Pow:
        base, e = expr.args
        db = expression_dimension(base, dims)
        if e.is_Number:
            return None if db is None else tuple(c * e for c in db)
        de = expression_dimension(e, dims)
        for part, d in ((base, db), (e, de)):
            if d is not None and d != _ZERO:
                raise DimensionMismatch(f"{part} in {expr} must be dimensionless", part)
        return _ZERO
    if isinstance(expr, sp.Abs):
        return expression_dimension(expr.args[0], dims)
    if isinstance(expr, sp.Function):
        for a in expr.args:
            d = expression_dimension(a, dims)
            if d is not None and d != _ZERO:
                raise DimensionMismatch(
                    f"argument {a} of {expr.func} has dimension {format_vector(d)}, not 1", a
                )
        return _ZERO
    raise DimensionMismatch(f"cannot determine the dimension of {expr}", expr)


def _condition(cond, dims) -> None:
    if isinstance(cond, sp.core.relational.Relational):
        expression_dimension(cond.lhs - cond.rhs, dims)
    elif isinstance(cond, sp.logic.boolalg.BooleanFunction):
        for c in cond.args:
            _condition(c, dims)


def _pieces(model, dims):
    """(what, label, piece, wanted vector or None) in checking order."""
    energy = full_dimension_vector(ENERGY_DIMENSION)
    t = full_dimension_vector(TIME_DIMENSION)
    for a in sp.Add.make_args(model.H):
        yield "H (an energy)", f"term {a} of H", a, energy
    gradH = [sp.diff(model.H, xi) for xi in model.x]
    for i, v in enumerate(model.states):
        rate = tuple(a - b for a, b in zip(dims[v.symbol], t, strict=True))
        what = f"d{v.name}/dt ({format_vector(rate)})"
        for j, w in enumerate(model.states):
            for mat, tag in ((model.J, "J"), (model.R, "R")):
                if mat[i, j] != 0 and gradH[j] != 0:
                    yield what, f"{tag}[{i + 1},{j + 1}]*dH/d{w.name}", mat[i, j] * gradH[j], rate
        for k, w in enumerate(model.inputs):
            if model.g[i, k] != 0:
                yield what, f"g[{i + 1},{k + 1}]*{w.name}", model.g[i, k] * w.symbol, rate
        if model.drift[i] != 0:
            yield what, f"drift[{i + 1}]", model.drift[i], rate
    for face, e in model.domain:
        for a in sp.Add.make_args(e):
            yield f"domain face {face!r}", f"term {a} of face {face!r}", a, "face:" + face


def _first_mismatch(model, dims):
    """None, or (message, offending piece, its dimension, the wanted one)."""
    faces: dict = {}
    for what, label, piece, want in _pieces(model, dims):
        try:
            d = expression_dimension(piece, dims)
        except DimensionMismatch as exc:
            return f"in {what}, {exc}", exc.term, None, None
        if d is None:
            continue
        if isinstance(want, str):  # a face: its terms agree with each other
            want = faces.setdefault(want, d)
        if d != want:
            return (
                f"{label} has dimension {format_vector(d)}, but {what} needs {format_vector(want)}",
                piece,
                d,
                want,
            )
    return None


def _culprit(model, dims, piece, d, want):
    """The one symbol whose unit, changed, makes the whole model consistent: (var, fix)."""
    if d is None:
        return None
    order = list(model.parameters) + list(model.states) + list(model.inputs)
    unit_e = (sp.Integer(1),) + _ZERO[1:]
    for v in order:
        if v.symbol not in sp.sympify(piece).free_symbols:
            continue
        try:
            d0 = expression_dimension(piece, {**dims, v.symbol: _ZERO})
            d1 = expression_dimension(piece, {**dims, v.symbol: unit_e})
        except DimensionMismatch:
            continue
        if d0 is None or d1 is None or d1[0] == d0[0]:
            continue
        e = d1[0] - d0[0]
        fix = tuple(c - (a - b) / e for c, a, b in zip(dims[v.symbol], d, want, strict=True))
        try:
            if _first_mismatch(model, {**dims, v.symbol: fix}) is None:
                return v, fix
        except DimensionMismatch:
            continue
    return None


def check_declaration_dimensions(model, outputs) -> list:
    """Check the model's dimensions; return ``outputs`` with each unit filled in.

    Raises
    ------
    ParameterError
        On the first inconsistency, naming the symbol whose unit would repair the whole
        declaration (with the unit it would need), or the symbols of the offending term.
    """
    dims = {v.symbol: v.dimension for v in model.states + model.inputs + model.parameters}
    bad = _first_mismatch(model, dims)
    if bad is not None:
        message, piece, d, want = bad
        found = _culprit(model, dims, piece, d, want)
        if found is not None:
            v, fix = found
            raise ParameterError(
                f"unit of {v.name} ('{v.unit}') is not dimensionally consistent: {message}; "
                f"{v.name} would need {format_vector(fix)}"
            )
        names = ", ".join(
            f"{model.variable(s).name} ('{model.variable(s).unit}')"
            for s in sorted(sp.sympify(piece).free_symbols, key=str)
        )
        raise ParameterError(f"units of {names} are not dimensionally consistent: {message}")
    out = []
    for name, e, unit in outputs:
        want = None
        if unit is not None:
            try:
                want = parse_unit(unit)[1]
            except ValueError as exc:
                raise ParameterError(f"output {name}: {exc}") from None
        try:
            d = expression_dimension(e, dims)
        except DimensionMismatch as exc:
            raise ParameterError(
                f"output {name!r} is not dimensionally consistent: {exc}"
            ) from None
        if want is not None and d is not None and d != want:
            raise ParameterError(
                f"output {name!r} = {e} has dimension {format_vector(d)}, not its unit {unit!r}"
            )
        out.append((name, e, unit if unit is not None else format_vector(d or _ZERO)))
    return out
