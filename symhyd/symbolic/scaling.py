"""Structure-preserving scalings of any port-Hamiltonian model, derived and checked.

A diagonal scaling t* = t/T, x* = X⁻¹x (X = diag of one scale per state), u* = U⁻¹u maps
the model to dx*/dt* = F*∇*H* + g*u* + drift* with

    H* = H(X x*)/E,   F* = E T X⁻¹ F(X x*) X⁻¹,   g* = T X⁻¹ g(X x*, U u*) U,

for an energy scale E. The scaling *preserves the parametric structure* (Theorem 1 of
the paper) when a parameter vector θ_special exists with H* = H(·; θ_special),
F* = F(·; θ_special), g* = g(·; θ_special) and drift* = drift(·; θ_special): the same
simulator then serves both representations.

Every coefficient of the scaled model is a signed monomial in positive symbols, so
existence, uniqueness and the failing term all come from exact rational linear algebra
on logarithms (:mod:`symhyd.symbolic.matching`, :mod:`symhyd.symbolic.monomial`).

Entry points (the model is always the first argument): :func:`transform`,
:func:`check_structure_preservation`, :func:`derive_scaling`. Enumeration and the rank
argument are in :mod:`symhyd.symbolic.groups`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cache

import sympy as sp

from symhyd.errors import ParameterError
from symhyd.symbolic.matching import (
    Row,
    StructureBreak,
    Transformed,
    as_input_scales,
    as_state_scales,
    comparison_rows,
    scale_symbols,
    transform,
)
from symhyd.symbolic.monomial import Monomial, solve_consistent
from symhyd.symbolic.units import ENERGY_DIMENSION, TIME_DIMENSION, full_dimension_vector

__all__ = [
    "Scaling",
    "ScalingNotFound",
    "StructureCheck",
    "Transformed",
    "transform",
    "check_structure_preservation",
    "derive_scaling",
    "general_rows",
    "primed_symbols",
    "scale_symbols",
    "unity_names",
]


def primed_symbols(model) -> tuple[sp.Symbol, ...]:
    """Positive symbols θ' for the parameters of the target representation."""
    return tuple(sp.Symbol(f"{s.name}'", positive=True) for s in model.theta)


def _log_symbols(model) -> dict:
    return {s: sp.Symbol(f"log_{s.name}") for s in model.theta}


def _prime_symbol(p):
    return sp.Symbol(f"log{p}")


_PRIME_LOG = re.compile(r"^log(\d+)$")


# --------------------------------------------------------------------------------------
# Checking a given scaling
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StructureCheck:
    """Verdict of :func:`check_structure_preservation`.

    Attributes
    ----------
    preserved : bool
        True if the scaled model equals the original at ``theta_special``.
    theta_special : dict or None
        Parameter name -> θ_special(θ) (sympy), in declaration order.
    energy_scale : sympy expression or None
        E with H* = H(X x*)/E.
    failing_equation, failing_term, reason : str or None
        Where the structure breaks: the first equation (the equations of f, then H, F,
        g, drift) and the term whose coefficient no choice of θ' can match.
    transformed : dict
        ``{"rhs": {branch label: f*}, "H*": H*}`` (H* only when preserved).
    """

    preserved: bool
    theta_special: dict | None
    energy_scale: sp.Expr | None
    failing_equation: str | None = None
    failing_term: str | None = None
    reason: str | None = None
    transformed: dict = field(default_factory=dict, compare=False)

    def as_dict(self) -> dict:
        d = {
            "preserved": self.preserved,
            "failing_equation": self.failing_equation,
            "failing_term": self.failing_term,
            "reason": self.reason,
        }
        if self.theta_special is not None:
            d["theta_special"] = {k: str(v) for k, v in self.theta_special.items()}
            d["energy_scale"] = str(self.energy_scale)
        return d


def check_structure_preservation(model, T, X, U, labels=None) -> StructureCheck:
    """Prove or refute that a diagonal scaling preserves the parametric structure of ``model``.

    Parameters
    ----------
    model : PortHamiltonianModel
    T, X, U : sympy expressions in the model's parameter symbols
        Time scale [s], one state scale per state, one input scale per input (a scalar
        for a single input).
    labels : sequence of str, optional
        Names of the equations of f, in state order (default ``"equation i: dx_i/dt"``).

    Returns
    -------
    StructureCheck
        Either θ_special(θ) for *this* model (with H* = H(·; θ_special)), or the first
        equation — f's rows, then H, F, g, drift — and the term whose coefficient no
        choice of θ' can match.
    """
    X = as_state_scales(model, X)
    U = as_input_scales(model, U)
    th_p = primed_symbols(model)
    E = scale_symbols(model).E
    logs = _log_symbols(model)
    unknown_syms = list(th_p) + [E]
    index = {s: i for i, s in enumerate(unknown_syms)}
    A_rows, b_rows = [], []

    def add(row: Row):
        a = [0] * len(unknown_syms)
        known = 0
        for mono, sgn in ((row.lhs, 1), (row.rhs, -1)):
            for s, k in mono.exponents().items():
                if s in index:
                    a[index[s]] += sgn * k
                elif s in logs:
                    known += sgn * k * logs[s]
                else:
                    raise StructureBreak(f"{s} is not a parameter of model {model.name}", row.term)
            for p, k in mono.prime_exponents().items():
                known += sgn * k * _prime_symbol(p)
        A_rows.append(a)
        b_rows.append(-known)

    transformed = transform(model, T, X, U)
    shown = {"rhs": dict(transformed.rhs)}
    try:
        for label, rows in comparison_rows(model, T, X, U, th_p, labels):
            for row in rows:
                add(row)
                ok, _, _ = solve_consistent(A_rows, b_rows)
                if not ok:
                    return StructureCheck(
                        False,
                        None,
                        None,
                        label,
                        row.term,
                        "no parameter vector θ' makes this coefficient equal "
                        "(it would require a relation between the physical parameters)",
                        shown,
                    )
    except StructureBreak as br:
        return StructureCheck(
            False, None, None, getattr(br, "label", None), str(br.term), br.reason, shown
        )
    ok, z, free = solve_consistent(A_rows, b_rows)
    if free.cols:
        return StructureCheck(
            False, None, None, "all", None, "θ' is not determined uniquely", shown
        )
    inv_logs = {v: k for k, v in logs.items()}
    vals = [_exp_of_log(z[i], inv_logs) for i in range(len(unknown_syms))]
    theta_sp = dict(zip(model.parameter_names, vals[:-1], strict=True))
    Ev = vals[-1]
    H_star = sp.expand(transformed.H_unscaled / Ev)
    return StructureCheck(True, theta_sp, Ev, transformed={**shown, "H*": H_star})


def _exp_of_log(expr, inv_logs):
    """exp of a linear combination of log-symbols, back to a monomial."""
    expr = sp.expand(expr)
    out = sp.Integer(1)
    for t in sp.Add.make_args(expr):
        if t == 0:
            continue
        c, s = t.as_independent(*expr.free_symbols, as_Add=False)
        if s in inv_logs:
            out *= inv_logs[s] ** c
        elif isinstance(s, sp.Symbol) and _PRIME_LOG.match(s.name):
            out *= sp.Integer(int(_PRIME_LOG.match(s.name).group(1))) ** c
        else:
            raise ValueError(f"unexpected term {t}")
    return out


# --------------------------------------------------------------------------------------
# Scalings derived from a choice of unity parameters
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Scaling:
    """A diagonal scaling of a model, with its groups.

    Attributes
    ----------
    name : str
    T : sympy expression, time scale [s]
    X : tuple, one state scale per state
    U : tuple, one input scale per input
    unity : tuple of str or None, the parameters made unity
    groups : dict, nondimensional group name (e.g. ``"D*"``) -> monomial in θ
    theta_special : dict or None, parameter name -> 1 or its group (None if not preserving)
    energy_scale : sympy expression or None
    free_directions : int, dimension of the family of scalings left undetermined
    model : PortHamiltonianModel the scaling belongs to
    labels : tuple of str or None, names of f's equations used by :meth:`check`
    """

    name: str
    T: sp.Expr
    X: tuple
    U: tuple
    unity: tuple | None = None
    groups: dict = field(default_factory=dict)
    theta_special: dict | None = None
    energy_scale: sp.Expr | None = None
    free_directions: int = 0
    model: object = field(default=None, compare=False, repr=False)
    labels: tuple | None = field(default=None, compare=False, repr=False)

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "unity": list(self.unity) if self.unity else None,
            "T": str(self.T),
            "X": [str(x) for x in self.X],
            "U": [str(u) for u in self.U],
            "groups": {k: str(v) for k, v in self.groups.items()},
            "theta_special": None
            if self.theta_special is None
            else {k: str(v) for k, v in self.theta_special.items()},
            "energy_scale": None if self.energy_scale is None else str(self.energy_scale),
        }

    def check(self) -> StructureCheck:
        """Run :func:`check_structure_preservation` on this scaling, for its model."""
        return check_structure_preservation(self.model, self.T, self.X, self.U, self.labels)


class ScalingNotFound(ValueError):
    """No structure-preserving scaling exists for the requested unity set."""


def unity_names(model, unity) -> tuple[str, ...]:
    """Parameter names (or symbols) as names in declaration order; ParameterError otherwise."""
    names = model.parameter_names
    out = []
    for n in unity:
        key = n if isinstance(n, str) else str(getattr(model.variable(n), "name", n))
        if key not in names:
            raise ParameterError(
                f"unknown parameter name(s) {[key]} in unity; allowed {list(names)}"
            )
        out.append(key)
    return tuple(sorted(set(out), key=names.index))


def group_names(nonunity) -> dict:
    """``n -> "n*"``; a lone remaining member of a ± pair drops its sign (A- -> A*)."""
    out = {}
    for n in nonunity:
        stem = n[:-1] if n[-1:] in "+-" and len(n) > 1 else None
        lone = (
            stem is not None and sum(1 for m in nonunity if m[:-1] == stem and m[-1:] in "+-") == 1
        )
        out[n] = f"{stem}*" if lone else f"{n}*"
    return out


@cache  # the model is an immutable value; every unity set asks again
def input_only_parameters(model) -> tuple[str, ...]:
    """Parameters that enter the model only as a power-law factor of g (like a valve gain C).

    Scaling such a parameter is absorbed by U alone; they are the natural tie-break.
    """
    elsewhere = model.H.free_symbols | model.J.free_symbols | model.R.free_symbols
    elsewhere |= model.drift.free_symbols
    out = []
    for v in model.parameters:
        c = v.symbol
        if c not in model.g.free_symbols or c in elsewhere:
            continue
        factor = True
        for br in model.moving_branches:
            for e in model.g_on(br):
                if e.has(c) and not sp.cancel(e.subs(c, 2 * c) / e).is_Number:
                    factor = False
        if factor:
            out.append(v.name)
    return tuple(out)


def derive_scaling(model, unity, *, name: str | None = None, labels=None) -> Scaling:
    """Derive T, X and U that make the parameters in ``unity`` equal to 1.

    The scales are sought as monomials in the unity parameters. The conditions are:
    the scaled model equals the original one at θ' (term by term, linear in logarithms),
    θ'_j = 1 for j in ``unity``, and T, X, U, E have the dimensions of time, state,
    input and energy. Where a family of scalings remains, the tie is broken by requiring
    that T, X and E do not involve the parameters that enter only through the input
    (for the cylinder the valve gain C, which recovers the paper's Example 2).

    Parameters
    ----------
    model : PortHamiltonianModel
    unity : iterable of str
        Parameter names of ``model``.

    Returns
    -------
    Scaling
        ``theta_special`` maps every parameter name to 1 (unity) or its group;
        ``groups`` holds the groups by group name; ``X`` one scale per state, ``U`` one per input.

    Raises
    ------
    ParameterError
        For unknown names.
    ScalingNotFound
        If no structure-preserving scaling makes exactly these parameters unity.
    """
    unity = unity_names(model, unity)
    sc = _derive_scaling(model, unity)
    labels = tuple(labels) if labels is not None else None
    if name is None and labels is None:
        return sc
    return Scaling(**{**sc.__dict__, "name": name or sc.name, "labels": labels})


@cache
def general_rows(model):
    """Rows of the comparison with unknown scales and a fully primed target θ' (cached)."""
    S = scale_symbols(model)
    return list(comparison_rows(model, S.T, S.X, S.U, primed_symbols(model)))


def _drop(row: Row, syms) -> Row:
    rhs = row.rhs
    kept = tuple((s, e) for s, e in rhs.symbols if s not in syms)
    return Row(row.label, row.term, row.lhs, Monomial(rhs.sign, kept, rhs.primes))


@cache
def _derive_scaling(model, unity: tuple) -> Scaling:
    names = model.parameter_names
    th = model.theta
    pidx = {n: i for i, n in enumerate(names)}
    S = scale_symbols(model)
    scales = S.all
    th_p = primed_symbols(model)
    nonunity = [n for n in names if n not in unity]
    # Unknown exponents: e[σ][i] for scale σ over unity params i; g[j][k] for groups j.
    cols = [(s, n) for s in scales for n in unity] + [(n, k) for n in nonunity for k in names]
    col = {c: i for i, c in enumerate(cols)}
    A_rows, b_rows = [], []
    scale_pos = set(scales)
    thp_name = dict(zip(th_p, names, strict=True))
    th_name = dict(zip(th, names, strict=True))

    def add_identity(row: Row):
        # lhs(θ, σ) = rhs(θ') identically in log θ: one equation per θ_k, plus primes.
        per_k = {n: [0] * len(cols) for n in names}
        rhs_k = dict.fromkeys(names, 0)
        for mono, sgn in ((row.lhs, 1), (row.rhs, -1)):
            for s, kexp in mono.exponents().items():
                if s in scale_pos:
                    for n in unity:
                        per_k[n][col[(s, n)]] += sgn * kexp
                elif s in thp_name:
                    j = thp_name[s]
                    for n in names:
                        per_k[n][col[(j, n)]] += sgn * kexp
                else:
                    rhs_k[th_name[s]] -= sgn * kexp
        pl, pr = row.lhs.prime_exponents(), row.rhs.prime_exponents()
        if pl != pr:
            raise StructureBreak(f"numeric factors differ ({pl} vs {pr})", row.term)
        for n in names:
            A_rows.append(per_k[n])
            b_rows.append(rhs_k[n])

    try:
        # θ'_j = 1 for j in unity simply drops θ'_j from the general rows (computed once).
        unity_syms = {th_p[pidx[n]] for n in unity}
        for _label, rows in general_rows(model):
            for row in rows:
                add_identity(_drop(row, unity_syms))
    except StructureBreak as br:
        raise ScalingNotFound(f"unity set {list(unity)}: {br.reason} at {br.term}") from None

    # Dimensions: T time, X state, U input, E energy (every SI base).
    targets = [full_dimension_vector(TIME_DIMENSION)]
    targets += [v.dimension for v in model.states] + [v.dimension for v in model.inputs]
    targets.append(full_dimension_vector(ENERGY_DIMENSION))
    pdim = {v.name: v.dimension for v in model.parameters}
    used = [d for d in range(7) if any(t[d] for t in targets) or any(pdim[n][d] for n in names)]
    for s, want in zip(scales, targets, strict=True):
        for d in used:
            r = [0] * len(cols)
            for n in unity:
                r[col[(s, n)]] = pdim[n][d]
            A_rows.append(r)
            b_rows.append(want[d])
    ok, z, free = solve_consistent(A_rows, b_rows)
    input_only = [n for n in input_only_parameters(model) if n in unity]
    if ok and free.cols and input_only:
        # Tie-break: T, X and E independent of the input-only parameters (see docstring).
        for s in (S.T, *S.X, S.E):
            for n in input_only:
                r = [0] * len(cols)
                r[col[(s, n)]] = 1
                A_rows.append(r)
                b_rows.append(0)
        ok, z, free = solve_consistent(A_rows, b_rows)
    if not ok:
        raise ScalingNotFound(f"no structure-preserving diagonal scaling makes {list(unity)} unity")

    def mono_of(pairs):
        e = sp.Integer(1)
        for key, n in pairs:
            e *= th[pidx[n]] ** z[col[(key, n)]]
        return e

    vals = {s: mono_of([(s, n) for n in unity]) for s in scales}
    groups_raw = {n: mono_of([(n, k) for k in names]) for n in nonunity}
    gnames = group_names(nonunity)
    return Scaling(
        name=f"unity {{{', '.join(unity)}}}",
        T=vals[S.T],
        X=tuple(vals[s] for s in S.X),
        U=tuple(vals[s] for s in S.U),
        unity=unity,
        groups={gnames[n]: groups_raw[n] for n in nonunity},
        theta_special={n: (sp.Integer(1) if n in unity else groups_raw[n]) for n in names},
        energy_scale=vals[S.E],
        free_directions=free.cols,
        model=model,
    )
