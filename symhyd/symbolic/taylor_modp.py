"""Taylor coefficients of an ODE's outputs and of their sensitivities, exactly modulo a prime.

The generic rank test of :mod:`symhyd.symbolic.identifiability_rank` needs, at one point
(x(0), θ, u(0), u'(0), ...), the Taylor coefficients y_k = y^(k)(0)/k! of the outputs and
their derivatives with respect to the unknowns (unknown initial states, free parameters).
They are computed here without symbolic differentiation of y: the state's series
x(t) = Σ x_k t^k is built coefficient by coefficient from x_{k+1} = f_k/(k+1), and the
sensitivity S = ∂x/∂(unknowns) from S' = f_x S + f_θ, every expression evaluated in
"online" Taylor arithmetic (coefficient k of a node from coefficients ≤ k of its
arguments). All numbers are residues modulo the prime :data:`PRIME` = 2^61 − 1, so the
arithmetic is exact and fast; rational numbers of the equations are reduced mod p.

Supported expressions: +, ·, integer powers, half-integer powers (square roots: the
point must make each radicand a quadratic residue; the caller redraws it otherwise),
exp and tanh. exp(a) and tanh(a) are transcendental over the rational functions of the
unknowns, so their value at t = 0 is an independent random residue (drawn by the
caller); their higher coefficients follow from c' = a'c and c' = (1 − c²)a'. Anything
else (sin, Abs, a Piecewise left in the expression, ...) raises
:class:`UnsupportedExpression` naming it: the test does not silently approximate.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from functools import cache

import sympy as sp

from symhyd.symbolic.modp import PRIME, SingularPoint, inv, rational_mod, sqrt_mod

__all__ = ["PRIME", "UnsupportedExpression", "SingularPoint", "Program", "series_jacobian"]


class UnsupportedExpression(ValueError):
    """An expression the exact Taylor arithmetic cannot evaluate (named in the message)."""


# --------------------------------------------------------------------------------------
# Compiling sympy expressions into a straight-line program
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Op:
    kind: str  # "const", "var", "add", "mul", "div", "pow"
    args: tuple
    value: object = None  # const: residue; var: symbol; pow: sympy Rational exponent


class Program:
    """A straight-line program for several sympy expressions (common subexpressions shared).

    Parameters
    ----------
    exprs : sequence of sympy expressions
    variables : sequence of sympy symbols
        The symbols the expressions may contain; their series are given at evaluation.

    Raises
    ------
    UnsupportedExpression
        A function or construct outside +, ·, integer and half-integer powers.
    """

    def __init__(self, exprs: Sequence, variables: Sequence):
        self.variables = tuple(variables)
        self.ops: list[_Op] = []
        self._index: dict = {}
        known = set(self.variables)
        self.outputs = []
        for e in exprs:
            e = sp.sympify(e)
            extra = e.free_symbols - known
            if extra:
                raise UnsupportedExpression(f"symbol(s) {sorted(map(str, extra))} not known")
            self.outputs.append(self._node(e))

    def _add(self, op: _Op) -> int:
        key = (op.kind, op.args, op.value)
        if key not in self._index:
            self._index[key] = len(self.ops)
            self.ops.append(op)
        return self._index[key]

    def _node(self, e) -> int:
        if e.is_Symbol:
            return self._add(_Op("var", (), e))
        if e.is_Rational:
            return self._add(_Op("const", (), rational_mod(e)))
        if e.is_Add:
            return self._chain("add", [self._node(a) for a in e.args])
        if e.is_Mul:
            num, den = [], []
            for a in e.args:
                if a.is_Pow and a.exp.is_Rational and a.exp < 0:
                    den.append(self._node(a.base**-a.exp))
                else:
                    num.append(self._node(a))
            top = self._chain("mul", num) if num else self._add(_Op("const", (), 1))
            if not den:
                return top
            return self._add(_Op("div", (top, self._chain("mul", den))))
        if isinstance(e, sp.exp | sp.tanh):
            return self._add(_Op(e.func.__name__, (self._node(e.args[0]),)))
        if e.is_Pow and e.base == sp.E:
            return self._add(_Op("exp", (self._node(e.exp),)))
        if e.is_Pow and e.exp.is_Rational:
            n = e.exp
            if n < 0:
                one = self._add(_Op("const", (), 1))
                return self._add(_Op("div", (one, self._node(e.base**-n))))
            base = self._node(e.base)
            if n.q == 1:  # integer power as products (allows a zero constant term)
                return self._power(base, int(n))
            if n.q == 2:
                return self._add(_Op("pow", (base,), n))
        what = type(e).__name__ if not isinstance(e, sp.Function) else e.func.__name__
        raise UnsupportedExpression(
            f"{what} in {e}: the exact rank test handles rational and square-root terms only"
        )

    @property
    def transcendental(self) -> list[int]:
        """Nodes whose value at t = 0 the caller draws (exp, tanh)."""
        return [i for i, op in enumerate(self.ops) if op.kind in ("exp", "tanh")]

    def _chain(self, kind: str, idx: list[int]) -> int:
        idx = sorted(idx)
        out = idx[0]
        for j in idx[1:]:
            out = self._add(_Op(kind, (out, j)))
        return out

    def _power(self, base: int, n: int) -> int:
        if n == 0:
            return self._add(_Op("const", (), 1))
        result, sq = None, base
        while n:
            if n & 1:
                result = sq if result is None else self._add(_Op("mul", (result, sq)))
            n >>= 1
            if n:
                sq = self._add(_Op("mul", (sq, sq)))
        return result

    # ---- evaluation -----------------------------------------------------------------
    def start(self) -> list[list[int]]:
        """Empty coefficient lists of every node (filled by :meth:`extend`)."""
        return [[] for _ in self.ops]

    def extend(self, c: list[list[int]], k: int, series: dict) -> None:
        """Compute coefficient ``k`` of every node (coefficients < k already there);
        ``series`` maps each variable to its coefficients (grown by the caller)."""
        p = PRIME
        for i, op in enumerate(self.ops):
            kind = op.kind
            if kind == "var":
                s = series[op.value]
                v = s[k] if k < len(s) else 0
            elif kind == "const":
                v = op.value if k == 0 else 0
            elif kind == "add":
                v = (c[op.args[0]][k] + c[op.args[1]][k]) % p
            elif kind == "mul":
                a, b = c[op.args[0]], c[op.args[1]]
                v = sum(a[j] * b[k - j] for j in range(k + 1)) % p
            elif kind == "div":
                a, b = c[op.args[0]], c[op.args[1]]
                ci = c[i]
                acc = a[k] - sum(b[j] * ci[k - j] for j in range(1, k + 1))
                v = acc % p * inv(b[0]) % p
            elif kind == "exp":  # c' = a' c
                a, ci = c[op.args[0]], c[i]
                if k == 0:
                    v = series[("value", i)]
                else:
                    v = sum(j * a[j] % p * ci[k - j] for j in range(1, k + 1)) % p * inv(k) % p
            elif kind == "tanh":  # c' = (1 − c²) a'
                a, ci = c[op.args[0]], c[i]
                if k == 0:
                    v = series[("value", i)]
                else:
                    d = [
                        ((1 if m == 0 else 0) - sum(ci[r] * ci[m - r] for r in range(m + 1))) % p
                        for m in range(k)
                    ]
                    v = sum(j * a[j] % p * d[k - j] for j in range(1, k + 1)) % p * inv(k) % p
            else:  # pow, half-integer exponent α: k a0 c_k = Σ_j (α j − (k − j)) a_j c_{k−j}
                a, ci, al = c[op.args[0]], c[i], op.value
                if k == 0:
                    v = pow(sqrt_mod(a[0]), int(al.p), p)
                else:
                    alpha = rational_mod(al)
                    acc = sum(
                        (alpha * j - (k - j)) % p * a[j] % p * ci[k - j] for j in range(1, k + 1)
                    )
                    v = acc % p * inv(k * a[0]) % p
            c[i].append(v)


def series_jacobian(
    f: Sequence,
    h: Sequence,
    x: Sequence,
    params: Sequence,
    inputs: Sequence,
    columns: Sequence,
    point: dict,
    input_series: dict,
    orders: int,
    draw=None,
) -> Iterator[list[list[int]]]:
    """∂y_k/∂(columns) for k = 0, 1, ..., orders at one point, modulo :data:`PRIME`.

    Parameters
    ----------
    f : sequence of sympy expressions
        Right-hand side dx/dt = f(x, θ, u), one per state (no Piecewise).
    h : sequence of sympy expressions
        Outputs y = h(x, θ, u).
    x, params, inputs : sequences of sympy symbols
    columns : sequence of sympy symbols
        Unknowns to differentiate by: states (their initial value) and parameters.
    point : dict symbol -> residue
        x(0) and θ.
    input_series : dict symbol -> list of residues
        Taylor coefficients of each input, at least ``orders + 1`` of them.
    orders : int
        Highest Taylor order K.
    draw : callable, optional
        Returns a random residue: the value of each exp/tanh node at t = 0.

    Yields
    ------
    list
        For k = 0, 1, ...: ``J[j][c]`` = ∂(y_j)_k / ∂column_c (residues), the Taylor
        coefficient of order k (a generator, so the caller may stop early).

    Raises
    ------
    SingularPoint
        The point divides by zero or needs the root of a non-residue.
    UnsupportedExpression

    Examples
    --------
    x' = −a x, y = x: y_1 = −a x(0), so ∂y_1/∂(x(0), a) = (−a, −x(0)) = (−3, −2).

    >>> import sympy as sp
    >>> from symhyd.symbolic.modp import PRIME
    >>> x, a = sp.symbols("x a")
    >>> J = list(series_jacobian([-a * x], [x], [x], [a], [], [x, a], {x: 2, a: 3}, {}, 1))
    >>> [(v - PRIME if v > PRIME // 2 else v) for v in J[1][0]]
    [-3, -2]
    """
    x, params, columns = tuple(x), tuple(params), tuple(columns)
    n, m, ny = len(x), len(columns), len(h)
    col_par = tuple(c for c in columns if c in params)
    prog, (i_f, i_h, i_fx, i_fp, i_hx, i_hp) = _compiled(
        tuple(sp.sympify(e) for e in f),
        tuple(sp.sympify(e) for e in h),
        x,
        params,
        tuple(inputs),
        col_par,
    )
    npc = len(col_par)
    par_col = [columns.index(c) for c in col_par]

    series = {s: [point[s] % PRIME] for s in x + params}
    for s in params:
        series[s] += [0] * (orders + 1)
    series.update({u: list(input_series[u]) for u in inputs})
    for i in prog.transcendental:
        if draw is None:
            raise UnsupportedExpression("exp/tanh terms need random values (draw=...)")
        series[("value", i)] = draw()
    c = prog.start()
    # S[i][col] series of ∂x_i/∂column.
    S = [[[1 if columns[col] == x[i] else 0] for col in range(m)] for i in range(n)]
    for k in range(orders + 1):
        prog.extend(c, k, series)
        rows = []
        for j in range(ny):
            row = []
            for col in range(m):
                acc = sum(
                    c[i_hx[j * n + i]][a] * S[i][col][k - a] for i in range(n) for a in range(k + 1)
                )
                if col in par_col:
                    acc += c[i_hp[j * npc + par_col.index(col)]][k]
                row.append(acc % PRIME)
            rows.append(row)
        yield rows
        if k == orders:
            break
        inv_k1 = inv(k + 1)
        for i in range(n):
            series[x[i]].append(c[i_f[i]][k] * inv_k1 % PRIME)
        for i in range(n):
            for col in range(m):
                acc = sum(
                    c[i_fx[i * n + r]][a] * S[r][col][k - a] for r in range(n) for a in range(k + 1)
                )
                if col in par_col:
                    acc += c[i_fp[i * npc + par_col.index(col)]][k]
                S[i][col].append(acc % PRIME * inv_k1 % PRIME)


@cache
def _compiled(f: tuple, h: tuple, x: tuple, params: tuple, inputs: tuple, col_par: tuple):
    # The sympy part (Jacobians, compiling), once per model and column set.
    blocks = (
        list(f),
        list(h),
        [fi.diff(xj) for fi in f for xj in x],
        [fi.diff(c) for fi in f for c in col_par],
        [hi.diff(xj) for hi in h for xj in x],
        [hi.diff(c) for hi in h for c in col_par],
    )
    prog = Program([e for b in blocks for e in b], x + params + inputs)
    out, i = [], 0
    for b in blocks:
        out.append(prog.outputs[i : i + len(b)])
        i += len(b)
    return prog, tuple(out)
