"""Translate sympy expressions into casadi SX expressions.

This is the only bridge from the symbolic layer (a model's declaration,
:mod:`symhyd.symbolic.linearization`) to the numeric layer: every casadi Function in symhyd is
built from a sympy expression by :func:`to_casadi`; no equation is retyped.

The translator walks the sympy expression tree once (memoized, so shared
subexpressions become shared SX nodes) and maps

* numbers: ``Integer``, ``Rational``, ``Float``, ``pi``, ``E`` -> float constants
  (``oo``, ``-oo``, ``nan`` -> inf, -inf, NaN);
* ``Add``, ``Mul``, ``Pow`` (``x**(1/2)`` -> ``sqrt``, ``x**(-1/2)`` -> ``1/sqrt``,
  integer powers -> ``constpow``, others -> ``power``);
* elementary functions (``sin``, ``cos``, ``exp``, ``log``, ``Abs``, ``sign``, ``Max``,
  ``Min``, ``tanh``, ``atan2``, ...) through :data:`FUNCTION_MAP`;
* ``Piecewise`` -> nested ``if_else`` (first true condition wins, as in sympy);
* relations (``<``, ``<=``, ``>``, ``>=``, ``Eq``, ``Ne``) and ``And``, ``Or``, ``Not``,
  ``true``, ``false`` -> casadi's 0/1-valued logical operations;
* ``Matrix`` -> a dense SX matrix of the same shape.

Domain guard
------------
With ``guard_sqrt=True`` every square root ``sqrt(z)`` becomes
``sqrt(fmax(z, SQRT_FLOOR))``. Inside the model's region Ω the radicand is nonnegative,
so the value changes by at most ``sqrt(SQRT_FLOOR)`` (1e-150): nothing. Outside Ω it
makes the expression and *its derivative* finite (the derivative of the guard is
exactly 0 there, never ``0 * inf``), which lets an integrator step a little past the
boundary of Ω while an event function locates the crossing.
"""

from __future__ import annotations

import operator
from collections.abc import Mapping
from functools import reduce

import casadi as ca
import sympy as sp

__all__ = ["FUNCTION_MAP", "SQRT_FLOOR", "TranslationError", "to_casadi", "sympy_function"]

#: Floor of the radicand under ``guard_sqrt=True``. Positive, so that the derivative of
#: sqrt at the floor (1/(2 sqrt(floor)) ~ 5e149) stays finite and is multiplied by an
#: exact 0 from fmax outside the domain.
SQRT_FLOOR = 1e-300

#: sympy function class -> casadi function (one or more arguments).
FUNCTION_MAP = {
    sp.sin: ca.sin,
    sp.cos: ca.cos,
    sp.tan: ca.tan,
    sp.asin: ca.asin,
    sp.acos: ca.acos,
    sp.atan: ca.atan,
    sp.atan2: ca.atan2,
    sp.sinh: ca.sinh,
    sp.cosh: ca.cosh,
    sp.tanh: ca.tanh,
    sp.exp: ca.exp,
    sp.log: ca.log,
    sp.Abs: ca.fabs,
    sp.sign: ca.sign,
    sp.floor: ca.floor,
    sp.ceiling: ca.ceil,
    sp.erf: ca.erf,
}

_RELATIONS = {
    sp.StrictGreaterThan: lambda a, b: a > b,
    sp.StrictLessThan: lambda a, b: a < b,
    sp.GreaterThan: lambda a, b: a >= b,
    sp.LessThan: lambda a, b: a <= b,
    sp.Equality: lambda a, b: a == b,
    sp.Unequality: lambda a, b: a != b,
}


#: n-ary sympy nodes -> binary casadi operation, folded over the arguments.
_NARY = {
    sp.Add: operator.add,
    sp.Mul: operator.mul,
    sp.And: ca.logic_and,
    sp.Or: ca.logic_or,
    sp.Max: ca.fmax,
    sp.Min: ca.fmin,
}


class TranslationError(ValueError):
    """A sympy construct has no casadi translation, or a symbol has no value."""


def to_casadi(
    expr,
    symbols: Mapping[sp.Symbol, ca.SX],
    *,
    guard_sqrt: bool = False,
) -> ca.SX:
    """Translate a sympy expression or Matrix into a casadi SX expression.

    Parameters
    ----------
    expr : sympy Expr, Boolean, Matrix or number
        What to translate.
    symbols : mapping
        Value of every free symbol of ``expr``, as a scalar SX (a symbol, or any SX
        expression, which substitutes it).
    guard_sqrt : bool, default False
        Replace ``sqrt(z)`` by ``sqrt(fmax(z, SQRT_FLOOR))`` (see the module docstring).

    Returns
    -------
    casadi.SX
        Same shape as ``expr`` (1x1 for a scalar).

    Raises
    ------
    TranslationError
        For a free symbol without a value or a sympy node without a translation.
    """
    tr = _Translator(symbols, guard_sqrt)
    if isinstance(expr, sp.MatrixBase):
        out = ca.SX(expr.rows, expr.cols)
        for i in range(expr.rows):
            for j in range(expr.cols):
                out[i, j] = tr(expr[i, j])
        return out
    return ca.SX(tr(sp.sympify(expr)))


def sympy_function(
    name: str,
    inputs: list[tuple[str, list[sp.Symbol]]],
    outputs: list[tuple[str, object]],
    *,
    guard_sqrt: bool = False,
) -> ca.Function:
    """Build a casadi Function from sympy inputs and outputs.

    Parameters
    ----------
    name : str
        Function name.
    inputs : list of (str, list of Symbol)
        Each input is a named dense column vector made of the listed sympy symbols.
    outputs : list of (str, sympy Expr or Matrix)
        Named outputs.
    guard_sqrt : bool
        Passed to :func:`to_casadi`.

    Returns
    -------
    casadi.Function
    """
    sym_map: dict[sp.Symbol, ca.SX] = {}
    in_sx = []
    for in_name, syms in inputs:
        v = ca.SX.sym(in_name, len(syms))
        for k, s in enumerate(syms):
            sym_map[s] = v[k]
        in_sx.append(v)
    out_sx = [to_casadi(e, sym_map, guard_sqrt=guard_sqrt) for _, e in outputs]
    return ca.Function(name, in_sx, out_sx, [n for n, _ in inputs], [n for n, _ in outputs])


class _Translator:
    def __init__(self, symbols, guard_sqrt):
        self.symbols = dict(symbols)
        self.guard_sqrt = guard_sqrt
        self.memo: dict = {}

    def __call__(self, e):
        try:
            return self.memo[e]
        except KeyError:
            pass
        out = self._translate(e)
        self.memo[e] = out
        return out

    def _sqrt(self, z):
        if self.guard_sqrt:
            z = ca.fmax(z, SQRT_FLOOR)
        return ca.sqrt(z)

    def _translate(self, e):
        if isinstance(e, sp.Symbol):
            try:
                return self.symbols[e]
            except KeyError:
                raise TranslationError(f"no value given for the symbol {e}") from None
        if e is sp.true or isinstance(e, sp.logic.boolalg.BooleanTrue):
            return ca.SX(1.0)
        if e is sp.false or isinstance(e, sp.logic.boolalg.BooleanFalse):
            return ca.SX(0.0)
        if e is sp.oo or e is sp.S.NegativeInfinity or e is sp.nan:
            # Documented limit values (e.g. an infinite DC gain), not model arithmetic.
            return ca.SX(float(e))
        if e.is_Number or e.is_NumberSymbol:
            if e.is_real is False:
                raise TranslationError(f"complex constant {e} has no real casadi value")
            return ca.SX(float(e))
        fold = _NARY.get(type(e))
        if fold is not None:
            # Left fold over the arguments: a + b + c -> (a + b) + c, and likewise.
            return reduce(fold, [self(a) for a in e.args])
        if isinstance(e, sp.Pow):
            base, ex = e.args
            b = self(base)
            if ex == sp.Rational(1, 2):
                return self._sqrt(b)
            if ex == sp.Rational(-1, 2):
                return 1 / self._sqrt(b)
            if ex == -1:
                return 1 / b
            if ex.is_Integer:
                return ca.constpow(b, int(ex))
            if ex.is_Rational and ex.q == 2:
                # x**(k/2) = sqrt(x)**k: keeps the square-root guard.
                return ca.constpow(self._sqrt(b), int(ex.p))
            return ca.power(b, self(ex))
        if isinstance(e, sp.Piecewise):
            # Build from the last branch backwards: first true condition wins.
            out = None
            for val, cond in reversed(e.args):
                v = self(val)
                if out is None:
                    if cond is not sp.true and cond != sp.true:
                        # No catch-all branch: sympy is undefined there; use NaN.
                        out = ca.if_else(self(cond), v, ca.SX(float("nan")))
                    else:
                        out = v
                else:
                    out = ca.if_else(self(cond), v, out)
            return out
        if type(e) in _RELATIONS:
            return _RELATIONS[type(e)](self(e.lhs), self(e.rhs))
        if isinstance(e, sp.Not):
            return ca.logic_not(self(e.args[0]))
        if isinstance(e, sp.Function):
            f = FUNCTION_MAP.get(e.func)
            if f is None:
                raise TranslationError(
                    f"sympy function {e.func.__name__} has no casadi translation; "
                    f"add it to symhyd.numeric.translate.FUNCTION_MAP"
                )
            return f(*[self(a) for a in e.args])
        raise TranslationError(f"cannot translate sympy node {type(e).__name__}: {e}")
