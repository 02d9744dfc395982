"""Structure-preserving scalings of the port-Hamiltonian model, derived and checked.

A diagonal scaling t* = t/T, x* = X⁻¹x (X = diag(X_s, X_pm, X_p+, X_p-)), u* = u/U maps
(5) to dx*/dt* = F*∇*H* + g*u* with

    H* = H(X x*)/E,   F* = E T X⁻¹ F(X x*) X⁻¹,   g* = T U X⁻¹ g(X x*, U u*),

for an energy scale E. The scaling *preserves the parametric structure* (Theorem 1) when
a parameter vector θ_special exists with H* = H(·; θ_special), F* = F(·; θ_special) and
g* = g(·; θ_special): the same simulator then serves both representations.

How the program decides this
----------------------------
Every coefficient of the scaled model is a signed monomial in positive symbols, and the
parameters also enter through affine "atoms" (L/2 ± s, P − p±). Each atom is put in the
canonical form shift ± state, which turns shifts into parameter conditions (L' = L/X_s,
P' = P/X_p+). Then both sides are expanded into terms and compared term by term. Equating
monomials is linear in logarithms, so existence, uniqueness and the failing term all come
from exact rational linear algebra (:mod:`symhyd.symbolic.monomial`).

Main entry points: :func:`transform`, :func:`check_structure_preservation`,
:func:`derive_scaling`, :func:`proposition1`, :func:`example1`, :func:`example2`,
:func:`enumerate_unity_sets`, :func:`minimum_group_count`, :func:`perturbation_map`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from functools import cache

import numpy as np
import sympy as sp

from symhyd.models.hydraulic_cylinder.model import BRANCHES, NominalModel, nominal_model
from symhyd.models.hydraulic_cylinder.parameters import (
    FIGURE2_THETA,
    PARAMETER_NAMES,
    ParameterError,
    as_theta,
)
from symhyd.symbolic.monomial import Monomial, NotAMonomial, monomial, solve_consistent
from symhyd.symbolic.units import (
    ENERGY_DIMENSION,
    INPUT_DIMENSION,
    PARAMETER_DIMENSIONS,
    STATE_DIMENSIONS,
    TIME_DIMENSION,
    dimension_vector,
)

__all__ = [
    "Scaling",
    "StructureCheck",
    "transform",
    "check_structure_preservation",
    "derive_scaling",
    "structure_preserving_scaling",
    "proposition1",
    "example1",
    "example2",
    "enumerate_unity_sets",
    "minimum_group_count",
    "invariant_groups",
    "perturbation_map",
    "numeric_scales",
    "physical_from_groups",
    "scale_symbols",
    "EQUATION_LABELS",
]

SCALE_NAMES = ("T", "X_s", "X_pm", "X_p+", "X_p-", "U", "E")

#: Equation labels in the paper's numbering of (1): the kinematic row ds/dt = v is implicit.
EQUATION_LABELS = (
    "kinematics ds/dt = v",
    "first equation of (1) (momentum)",
    "second equation of (1) (cap pressure p+)",
    "third equation of (1) (rod pressure p-)",
)


@cache
def scale_symbols() -> tuple[sp.Symbol, ...]:
    """Positive symbols (T, X_s, X_pm, X_p+, X_p-, U, E) for unknown scales."""
    return tuple(sp.Symbol(n, positive=True) for n in SCALE_NAMES)


@cache
def primed_symbols() -> tuple[sp.Symbol, ...]:
    """Positive symbols θ' for the parameters of the target representation."""
    return tuple(sp.Symbol(f"{s.name}'", positive=True) for s in nominal_model().theta)


# --------------------------------------------------------------------------------------
# Transformation
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Transformed:
    """The scaled port-Hamiltonian pieces (states keep their symbols: x* shown as x)."""

    rhs: dict  # branch -> Matrix f*(x*, u*)
    H_unscaled: sp.Expr  # H(X x*), to be divided by E
    F: sp.Matrix  # F* without the factor E
    g: dict  # branch -> Matrix g*


def transform(T, X, U, model: NominalModel | None = None) -> Transformed:
    """Apply t* = t/T, x* = X⁻¹x, u* = u/U to the model (5).

    Parameters
    ----------
    T : sympy expression
        Time scale [s].
    X : sequence of 4 sympy expressions
        Diagonal state scales for (s, p_m, p+, p-) [m, kg m/s, Pa, Pa].
    U : sympy expression
        Input scale [m].

    Returns
    -------
    Transformed
        f* = T X⁻¹ f(X x*, U u*), H(X x*), T X⁻¹ F(X x*) X⁻¹ (times E gives F*) and
        g* = T U X⁻¹ g(X x*, U u*), for both valve branches.
    """
    m = model or nominal_model()
    x = list(m.x)
    sub = {xi: Xi * xi for xi, Xi in zip(x, X, strict=True)}
    sub[m.u] = U * m.u
    Xinv = sp.diag(*[1 / Xi for Xi in X])
    rhs, g = {}, {}
    for br in BRANCHES:
        # Not expanded: the affine atoms (L/2 + s, b + p, P - p) must keep the same shape
        # as in the original form, so that both sides canonicalize alike.
        rhs[br] = T * Xinv * m.rhs(br).xreplace(sub)
        g[br] = T * U * Xinv * m.g(br).xreplace(sub)
    H = m.H.xreplace(sub)
    F = T * Xinv * m.F.xreplace(sub) * Xinv
    return Transformed(rhs=rhs, H_unscaled=H, F=F, g=g)


# --------------------------------------------------------------------------------------
# Canonical atoms and term matching
# --------------------------------------------------------------------------------------
class _Atoms:
    """Registry of affine atoms shift ± state, shared by the two sides of a comparison."""

    def __init__(self, states, others=()):
        self.states = tuple(states)
        self.others = tuple(others)  # further generators (the input u)
        self.symbols: dict = {}

    def symbol(self, state, sign):
        key = (state, sign)
        if key not in self.symbols:
            tag = "+" if sign > 0 else "-"
            self.symbols[key] = sp.Symbol(f"atom[{state.name}{tag}]", positive=True)
        return self.symbols[key]

    def atomize(self, expr, shifts: dict):
        """Replace each α + β·x (one state x, parameter-only α ≠ 0, β) by |β|·atom."""

        def rec(e):
            if not e.args:
                return e
            e2 = e.func(*[rec(a) for a in e.args])
            if not e2.is_Add:
                return e2
            present = [xi for xi in self.states if e2.has(xi)]
            if len(present) != 1:
                return e2
            xi = present[0]
            beta = e2.coeff(xi)
            alpha = sp.expand(e2 - beta * xi)
            gens = set(self.states) | set(self.others) | set(self.symbols.values())
            if beta == 0 or alpha == 0 or (alpha.free_symbols | beta.free_symbols) & gens:
                return e2
            sign = 1 if sp.sign(beta) > 0 else -1
            mag = sign * beta
            shift = sp.simplify(alpha / mag)
            key = (xi, sign)
            if key in shifts and sp.simplify(shifts[key] - shift) != 0:
                raise _StructureBreak(
                    f"two different shifts for {xi} ({shifts[key]} and {shift})", e2
                )
            shifts[key] = shift
            return mag * self.symbol(xi, sign)

        return rec(sp.sympify(expr))

    def restore(self, expr, shifts):
        back = {}
        for (xi, sign), a in self.symbols.items():
            if (xi, sign) in shifts:
                back[a] = shifts[(xi, sign)] + sign * xi
        return expr.xreplace(back)


class _StructureBreak(Exception):
    def __init__(self, reason, term):
        super().__init__(reason)
        self.reason = reason
        self.term = term


def _terms(expr, gens) -> dict:
    out: dict = {}
    for t in sp.Add.make_args(sp.expand(expr)):
        if t == 0:
            continue
        coeff, mono = t.as_independent(*gens, as_Add=False)
        out[mono] = out.get(mono, 0) + coeff
    return {k: v for k, v in out.items() if sp.simplify(v) != 0}


@dataclass(frozen=True)
class _Row:
    """lhs(θ, scales) = rhs(θ'): one monomial equation, with where it came from."""

    label: str
    term: str
    lhs: Monomial
    rhs: Monomial


def _match(label, scaled, original, atoms: _Atoms, gens) -> list[_Row]:
    """Rows that make ``scaled`` identical to ``original``; raise _StructureBreak if none can."""
    sh_s, sh_o = {}, {}
    a_s = atoms.atomize(scaled, sh_s)
    a_o = atoms.atomize(original, sh_o)
    rows = []
    for key in sorted(set(sh_s) | set(sh_o), key=lambda k: (k[0].name, k[1])):
        if key not in sh_s or key not in sh_o:
            raise _StructureBreak(f"the affine factor in {key[0]} has no counterpart", key[0])
        rows.append(
            _row(
                label,
                f"shift of ({sh_o[key]} {'+' if key[1] > 0 else '-'} {key[0]})",
                sh_s[key],
                sh_o[key],
            )
        )
    gens = tuple(gens) + tuple(atoms.symbols.values())
    t_s, t_o = _terms(a_s, gens), _terms(a_o, gens)
    for mono in sorted(set(t_s) | set(t_o), key=sp.default_sort_key):
        shown = atoms.restore(mono, sh_o if mono in t_o else sh_s)
        if mono not in t_o:
            raise _StructureBreak(
                f"term {atoms.restore(t_s[mono] * mono, sh_s)} has no "
                "counterpart in the original form",
                shown,
            )
        if mono not in t_s:
            raise _StructureBreak(
                f"term {atoms.restore(t_o[mono] * mono, sh_o)} of the original form is missing",
                shown,
            )
        rows.append(_row(label, str(shown), t_s[mono], t_o[mono]))
    return rows


def _row(label, term, lhs, rhs) -> _Row:
    try:
        ml, mr = monomial(lhs), monomial(rhs)
    except NotAMonomial as exc:
        raise _StructureBreak(f"coefficient is not a monomial ({exc})", term) from None
    if ml.sign != mr.sign:
        raise _StructureBreak(f"sign differs ({lhs} vs {rhs})", term)
    return _Row(label, term, ml, mr)


def _comparison_rows(T, X, U, target_theta, with_energy=True):
    """All rows, in the paper's order: the four equations, then H, F, g (both branches)."""
    m = nominal_model()
    tr = transform(T, X, U, m)
    sub = dict(zip(m.theta, target_theta, strict=True))
    gens = tuple(m.x) + (m.u,)
    atoms = _Atoms(m.x, (m.u,))
    E = scale_symbols()[-1]
    groups: list[tuple[str, list]] = []  # (label, [(scaled, original)]) in checking order

    for i, label in enumerate(EQUATION_LABELS):
        pairs = [(tr.rhs[br][i], m.rhs(br)[i].xreplace(sub)) for br in BRANCHES]
        groups.append((label, pairs))
    if with_energy:
        groups.append(("energy H", [(tr.H_unscaled / E, m.H.xreplace(sub))]))
        Fo = m.F.xreplace(sub)
        for i, j in itertools.product(range(4), range(4)):
            if tr.F[i, j] != 0 or Fo[i, j] != 0:
                groups.append(
                    (f"structure matrix F[{i + 1},{j + 1}]", [(E * tr.F[i, j], Fo[i, j])])
                )
        for br in BRANCHES:
            go = m.g(br).xreplace(sub)
            for i in range(4):
                if tr.g[br][i] != 0 or go[i] != 0:
                    groups.append(
                        (
                            f"input vector g[{i + 1}] (u {'>' if br == 'pos' else '<'} 0)",
                            [(tr.g[br][i], go[i])],
                        )
                    )
    for label, pairs in groups:
        rows = []
        for scaled, original in pairs:
            if scaled == 0 and original == 0:
                continue
            if scaled == 0 or original == 0:
                raise _StructureBreak("one side is identically zero", label) from None
            rows.extend(_match(label, scaled, original, atoms, gens))
        yield label, rows


# --------------------------------------------------------------------------------------
# Linear systems in logarithms
# --------------------------------------------------------------------------------------
@cache
def _log_symbols():
    th = nominal_model().theta
    return {s: sp.Symbol(f"log_{s.name}") for s in th}


def _prime_symbol(p):
    return sp.Symbol(f"log{p}")


def _known(mono_part: dict, primes: dict, logs: dict, sign=1):
    e = 0
    for s, k in mono_part.items():
        e += sign * k * logs[s]
    for p, k in primes.items():
        e += sign * k * _prime_symbol(p)
    return e


@dataclass(frozen=True)
class StructureCheck:
    """Verdict of :func:`check_structure_preservation`.

    Attributes
    ----------
    preserved : bool
        True if the scaled model equals the original at ``theta_special``.
    theta_special : tuple of sympy expressions or None
        θ_special(θ) in the order (M, D, L, A+, A-, b, C, P).
    energy_scale : sympy expression or None
        E with H* = H(X x*)/E.
    failing_equation, failing_term, reason : str or None
        Where the structure breaks (the first equation, in the paper's order).
    transformed : dict
        The transformed equations f*_i (u > 0 branch) and H* (when preserved).
    """

    preserved: bool
    theta_special: tuple | None
    energy_scale: sp.Expr | None
    failing_equation: str | None = None
    failing_term: str | None = None
    reason: str | None = None
    transformed: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        d = {
            "preserved": self.preserved,
            "failing_equation": self.failing_equation,
            "failing_term": self.failing_term,
            "reason": self.reason,
        }
        if self.theta_special is not None:
            d["theta_special"] = dict(
                zip(PARAMETER_NAMES, map(str, self.theta_special), strict=True)
            )
            d["energy_scale"] = str(self.energy_scale)
        return d


def check_structure_preservation(T, X, U) -> StructureCheck:
    """Prove or refute that a diagonal scaling preserves the parametric structure.

    Parameters
    ----------
    T, X, U : sympy expressions in the parameter symbols of :func:`symhyd.models.hydraulic_cylinder.model.nominal_model`
        Time scale [s], the 4 diagonal state scales [m, kg m/s, Pa, Pa], input scale [m].

    Returns
    -------
    StructureCheck
        Either θ_special(θ) (with H* = H(·; θ_special)), or the first equation — in the
        paper's order: the three equations of (1), then H, F, g — and the term whose
        coefficient no choice of θ' can match.
    """
    m = nominal_model()
    th_p = primed_symbols()
    E = scale_symbols()[-1]
    logs = _log_symbols()
    unknown_syms = list(th_p) + [E]
    index = {s: i for i, s in enumerate(unknown_syms)}
    A_rows, b_rows = [], []

    def add(row: _Row):
        a = [0] * len(unknown_syms)
        known = 0
        for mono, sgn in ((row.lhs, 1), (row.rhs, -1)):
            ex = mono.exponents()
            for s, k in ex.items():
                if s in index:
                    a[index[s]] += sgn * k
                else:
                    known += sgn * k * logs[s]
            known += _known({}, mono.prime_exponents(), logs, sgn)
        A_rows.append(a)
        b_rows.append(-known)

    transformed = transform(T, X, U, m)
    try:
        for label, rows in _comparison_rows(T, X, U, th_p):
            for row in rows:
                add(row)
                ok, _, _ = solve_consistent(sp.Matrix(A_rows), sp.Matrix(b_rows))
                if not ok:
                    return StructureCheck(
                        False,
                        None,
                        None,
                        label,
                        row.term,
                        "no parameter vector θ' makes this coefficient equal "
                        "(it would require a relation between the physical parameters)",
                        {"rhs": transformed.rhs["pos"]},
                    )
    except _StructureBreak as br:
        return StructureCheck(
            False, None, None, label, str(br.term), br.reason, {"rhs": transformed.rhs["pos"]}
        )
    ok, z, free = solve_consistent(sp.Matrix(A_rows), sp.Matrix(b_rows))
    if free.cols:
        return StructureCheck(
            False,
            None,
            None,
            "all",
            None,
            "θ' is not determined uniquely",
            {"rhs": transformed.rhs["pos"]},
        )
    inv_logs = {v: k for k, v in logs.items()}
    vals = [_exp_of_log(z[i], inv_logs) for i in range(len(unknown_syms))]
    theta_sp = tuple(vals[:8])
    Ev = vals[8]
    H_star = sp.expand(transformed.H_unscaled / Ev)
    return StructureCheck(
        True,
        theta_sp,
        Ev,
        transformed={"rhs": {br: transformed.rhs[br] for br in BRANCHES}, "H*": H_star},
    )


def _exp_of_log(expr, inv_logs):
    """exp of a linear combination of log-symbols, back to a monomial."""
    expr = sp.expand(expr)
    out = sp.Integer(1)
    for t in sp.Add.make_args(expr):
        if t == 0:
            continue
        c, s = t.as_independent(*list(inv_logs) + [sp.Symbol(f"log{p}") for p in _PRIMES])
        if s in inv_logs:
            out *= inv_logs[s] ** c
        elif s.name.startswith("log"):
            out *= sp.Integer(int(s.name[3:])) ** c
        else:
            raise ValueError(f"unexpected term {t}")
    return out


_PRIMES = (2, 3, 5, 7, 11, 13)


# --------------------------------------------------------------------------------------
# Scalings derived from a choice of unity parameters
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Scaling:
    """A diagonal scaling with its groups.

    Attributes
    ----------
    name : str
    T : sympy expression, time scale [s]
    X : tuple of 4 sympy expressions, state scales for (s, p_m, p+, p-)
    U : sympy expression, input scale [m]
    unity : tuple of str or None, the parameters made unity
    groups : dict, nondimensional group name -> monomial in θ (e.g. "D*")
    theta_special : tuple or None, θ_special(θ) (None if not structure preserving)
    energy_scale : sympy expression or None
    free_directions : int, dimension of the family of scalings left undetermined
    """

    name: str
    T: sp.Expr
    X: tuple
    U: sp.Expr
    unity: tuple | None = None
    groups: dict = field(default_factory=dict)
    theta_special: tuple | None = None
    energy_scale: sp.Expr | None = None
    free_directions: int = 0

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "unity": list(self.unity) if self.unity else None,
            "T": str(self.T),
            "X": [str(x) for x in self.X],
            "U": str(self.U),
            "groups": {k: str(v) for k, v in self.groups.items()},
            "theta_special": None
            if self.theta_special is None
            else [str(v) for v in self.theta_special],
            "energy_scale": None if self.energy_scale is None else str(self.energy_scale),
        }

    def check(self) -> StructureCheck:
        """Run :func:`check_structure_preservation` on this scaling."""
        return check_structure_preservation(self.T, self.X, self.U)


class ScalingNotFound(ValueError):
    """No structure-preserving scaling exists for the requested unity set."""


def _group_names(nonunity):
    names = {}
    areas = [n for n in nonunity if n in ("A+", "A-")]
    for n in nonunity:
        # The paper calls the single remaining area group A* (= A-/A+ in Proposition 1).
        names[n] = "A*" if (n in areas and len(areas) == 1) else f"{n}*"
    return names


def derive_scaling(unity, *, name: str | None = None) -> Scaling:
    """Derive T, X and U that make the parameters in ``unity`` equal to 1.

    The scales are sought as monomials in the unity parameters. The conditions are:
    the scaled model equals the original one at θ' (term by term, linear in logarithms),
    θ'_j = 1 for j in ``unity``, and T, X, U, E have the dimensions of time, state,
    input and energy. Where a family of scalings remains (fewer than 5 unity parameters),
    the tie is broken by requiring that T, X and E do not involve the valve gain C
    (it enters only through the input), which recovers the paper's Example 2.

    Parameters
    ----------
    unity : iterable of str
        Parameter names from (M, D, L, A+, A-, b, C, P).

    Returns
    -------
    Scaling
        With ``groups`` (the remaining θ'_j as monomials in θ) and ``theta_special``.

    Raises
    ------
    ParameterError
        For unknown names.
    ScalingNotFound
        If no structure-preserving scaling makes exactly these parameters unity.
    """
    unity = tuple(unity)
    bad = [n for n in unity if n not in PARAMETER_NAMES]
    if bad:
        raise ParameterError(
            f"unknown parameter name(s) {bad} in unity; allowed {list(PARAMETER_NAMES)}"
        )
    return _derive_scaling(tuple(sorted(set(unity), key=PARAMETER_NAMES.index)), name)


@cache
def _derive_scaling(unity: tuple, name) -> Scaling:
    m = nominal_model()
    th = m.theta
    pidx = {n: i for i, n in enumerate(PARAMETER_NAMES)}
    scales = scale_symbols()
    th_p = primed_symbols()
    nonunity = [n for n in PARAMETER_NAMES if n not in unity]
    # Unknown exponents: e[σ][i] for scale σ over unity params i; g[j][i] for groups j.
    ecols = [(s, n) for s in scales for n in unity]
    gcols = [(n, k) for n in nonunity for k in PARAMETER_NAMES]
    cols = ecols + gcols
    col = {c: i for i, c in enumerate(cols)}
    A_rows, b_rows = [], []
    scale_pos = {s: k for k, s in enumerate(scales)}
    thp_name = {th_p[i]: n for i, n in enumerate(PARAMETER_NAMES)}
    th_name = {th[i]: n for i, n in enumerate(PARAMETER_NAMES)}

    def add_identity(row: _Row):
        # lhs(θ, σ) = rhs(θ') identically in log θ: one equation per θ_k, plus primes.
        per_k = {n: [0] * len(cols) for n in PARAMETER_NAMES}
        rhs_k = dict.fromkeys(PARAMETER_NAMES, 0)
        for mono, sgn in ((row.lhs, 1), (row.rhs, -1)):
            for s, kexp in mono.exponents().items():
                if s in scale_pos:
                    for n in unity:
                        per_k[n][col[(s, n)]] += sgn * kexp
                elif s in thp_name:
                    j = thp_name[s]
                    for n in PARAMETER_NAMES:
                        per_k[n][col[(j, n)]] += sgn * kexp
                else:
                    rhs_k[th_name[s]] -= sgn * kexp
        pl, pr = row.lhs.prime_exponents(), row.rhs.prime_exponents()
        if pl != pr:
            raise _StructureBreak(f"numeric factors differ ({pl} vs {pr})", row.term)
        for n in PARAMETER_NAMES:
            A_rows.append(per_k[n])
            b_rows.append(rhs_k[n])

    try:
        # θ'_j = 1 for j in unity simply drops θ'_j from the general rows (computed once).
        unity_syms = {th_p[PARAMETER_NAMES.index(n)] for n in unity}
        for _label, rows in _general_rows():
            for row in rows:
                add_identity(_drop(row, unity_syms))
    except _StructureBreak as br:
        raise ScalingNotFound(f"unity set {list(unity)}: {br.reason} at {br.term}") from None

    # Dimensions: T time, X state, U input, E energy.
    targets = [TIME_DIMENSION, *STATE_DIMENSIONS, INPUT_DIMENSION, ENERGY_DIMENSION]
    for s, dim in zip(scales, targets, strict=True):
        want = dimension_vector(dim)
        for d in range(3):
            r = [0] * len(cols)
            for n in unity:
                r[col[(s, n)]] = dimension_vector(PARAMETER_DIMENSIONS[n])[d]
            A_rows.append(r)
            b_rows.append(want[d])
    A = sp.Matrix(A_rows)
    b = sp.Matrix(b_rows)
    ok, z, free = solve_consistent(A, b)
    if ok and free.cols and "C" in unity:
        # Tie-break: T, X and E independent of the valve gain C (see docstring).
        for s in scales[:-2] + (scales[-1],):
            r = [0] * len(cols)
            r[col[(s, "C")]] = 1
            A_rows.append(r)
            b_rows.append(0)
        A = sp.Matrix(A_rows)
        b = sp.Matrix(b_rows)
        ok, z, free = solve_consistent(A, b)
    if not ok:
        raise ScalingNotFound(f"no structure-preserving diagonal scaling makes {list(unity)} unity")
    # Only free directions that move the scales matter (group exponent columns are fixed
    # by the scales).
    nfree = free.cols

    def mono_of(prefix_pairs):
        e = sp.Integer(1)
        for key, n in prefix_pairs:
            e *= th[pidx[n]] ** z[col[(key, n)]]
        return e

    vals = {s: mono_of([(s, n) for n in unity]) for s in scales}
    groups_raw = {n: mono_of([(n, k) for k in PARAMETER_NAMES]) for n in nonunity}
    names = _group_names(nonunity)
    theta_sp = tuple(1 if n in unity else groups_raw[n] for n in PARAMETER_NAMES)
    return Scaling(
        name=name or f"unity {{{', '.join(unity)}}}",
        T=vals[scales[0]],
        X=tuple(vals[s] for s in scales[1:5]),
        U=vals[scales[5]],
        unity=unity,
        groups={names[n]: groups_raw[n] for n in nonunity},
        theta_special=theta_sp,
        energy_scale=vals[scales[6]],
        free_directions=nfree,
    )


@cache
def _general_rows():
    """Rows of the comparison with unknown scales and a fully primed target θ'."""
    return list(_comparison_rows(*_scale_placeholders(), primed_symbols()))


def _drop(row: _Row, syms) -> _Row:
    rhs = row.rhs
    kept = tuple((s, e) for s, e in rhs.symbols if s not in syms)
    return _Row(row.label, row.term, row.lhs, Monomial(rhs.sign, kept, rhs.primes))


def _scale_placeholders():
    T, X1, X2, X3, X4, U, _E = scale_symbols()
    return T, (X1, X2, X3, X4), U


def structure_preserving_scaling(unity=("M", "A+", "L", "b", "C")) -> Scaling:
    """The structure-preserving scaling for a unity set (default: Proposition 1)."""
    return derive_scaling(unity)


@cache
def proposition1() -> Scaling:
    """Proposition 1, *derived* from the unity set {M, A+, L, b, C}.

    T_s = sqrt(ML/(bA+)), X_s = diag(L, sqrt(MLbA+), b, b), U_s = sqrt(A+³L/M)/C,
    groups D* = D sqrt(L/(MbA+)), A* = A-/A+, P* = P/b.
    """
    s = derive_scaling(("M", "A+", "L", "b", "C"))
    return Scaling(**{**s.__dict__, "name": "Proposition 1"})


@cache
def example1() -> Scaling:
    """Example 1 as printed: Proposition 1's T, U and X but X_p- = bA+/A-. Not preserving."""
    M, D, L, Ap, Am, b, C, P = nominal_model().theta
    T = sp.sqrt(M * L / (b * Ap))
    X = (L, sp.sqrt(M * L * b * Ap), b, b * Ap / Am)
    U = sp.sqrt(Ap**3 * L / M) / C
    groups = {"D*": D * sp.sqrt(L / (M * b * Ap)), "A*": Am / Ap, "P*": P / b}
    return Scaling("Example 1", T, X, U, None, groups)


@cache
def example2() -> Scaling:
    """Example 2, derived from the unity set {M, L, C, P}: 4 groups (D*, A+*, A-*, b*)."""
    s = derive_scaling(("M", "L", "C", "P"))
    return Scaling(**{**s.__dict__, "name": "Example 2"})


# --------------------------------------------------------------------------------------
# Enumeration and the rank argument
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class UnitySetResult:
    unity: tuple
    admits: bool
    groups: tuple
    reason: str | None = None


def enumerate_unity_sets(size: int = 5) -> list[UnitySetResult]:
    """For every ``size``-subset of θ made unity, whether a structure-preserving scaling exists.

    Returns
    -------
    list of UnitySetResult
        ``groups`` names the remaining nondimensional groups when one exists.
    """
    out = []
    for unity in itertools.combinations(PARAMETER_NAMES, size):
        try:
            s = derive_scaling(unity)
            out.append(UnitySetResult(unity, True, tuple(s.groups)))
        except ScalingNotFound as exc:
            inv = _blocking_invariant(unity)
            reason = (
                (
                    f"{inv} is invariant under every structure-preserving scaling, so its "
                    "factors cannot all be made 1"
                )
                if inv is not None
                else str(exc)
            )
            out.append(UnitySetResult(unity, False, (), reason))
    return out


def invariant_groups() -> list[sp.Expr]:
    """A basis of monomials in θ left unchanged by every structure-preserving scaling."""
    th = nominal_model().theta
    W = minimum_group_count().basis.T.nullspace()
    out = []
    for w in W:
        w = w / sp.gcd(list(w)) if all(e.is_Integer for e in w) else w
        out.append(sp.Mul(*[s**e for s, e in zip(th, w, strict=True)]))
    return out


def _blocking_invariant(unity):
    """An invariant monomial whose parameters all lie in ``unity`` (why it fails), or None."""
    th = nominal_model().theta
    W = minimum_group_count().basis.T.nullspace()
    if not W:
        return None
    Wm = sp.Matrix.hstack(*W)
    outside = [i for i, n in enumerate(PARAMETER_NAMES) if n not in unity]
    sel = Wm.extract(outside, list(range(Wm.cols))) if outside else sp.zeros(0, Wm.cols)
    for c in sel.nullspace() if sel.rows else [sp.eye(Wm.cols)[:, 0]]:
        w = Wm * c
        if any(e != 0 for e in w):
            den = sp.ilcm(*[sp.Rational(e).q for e in w])
            w = w * den
            return sp.Mul(*[s**e for s, e in zip(th, w, strict=True)])
    return None


@dataclass(frozen=True)
class RankArgument:
    """Rank of the map from log-scales to log-parameter changes, over all preserving scalings."""

    rank: int
    min_groups: int
    scale_dimension: int
    basis: sp.Matrix  # columns: independent achievable changes δ = log θ' − log θ


@cache
def minimum_group_count() -> RankArgument:
    """Prove the minimum number of groups reachable by any diagonal scaling.

    With ℓ = log θ and ℓ' = ℓ + δ, structure preservation requires K [log σ; δ] = 0 for the
    scales σ = (T, X, U, E). The achievable parameter changes δ span a space of rank r,
    so at most r parameters can be made unity and at least 8 − r groups remain.
    """
    th = nominal_model().theta
    th_p = primed_symbols()
    scales = scale_symbols()
    unknown = list(scales) + list(th_p)  # θ' enters as δ since ℓ' = ℓ + δ
    index = {s: i for i, s in enumerate(unknown)}
    rows = []
    for _label, rs in _general_rows():
        for row in rs:
            a = [0] * len(unknown)
            resid = {}
            for mono, sgn in ((row.lhs, 1), (row.rhs, -1)):
                for s, k in mono.exponents().items():
                    if s in index:
                        a[index[s]] += sgn * k
                        if s in th_p:
                            base = th[list(th_p).index(s)]
                            resid[base] = resid.get(base, 0) + sgn * k
                    else:
                        resid[s] = resid.get(s, 0) + sgn * k
            if any(v != 0 for v in resid.values()):
                raise AssertionError(f"row {row} is not homogeneous in log θ")
            rows.append(a)
    K = sp.Matrix(rows)
    null = K.nullspace()
    basis = sp.Matrix.hstack(*null) if null else sp.zeros(len(unknown), 0)
    delta = basis[len(scales) :, :]
    r = delta.rank()
    return RankArgument(
        rank=int(r), min_groups=8 - int(r), scale_dimension=len(scales), basis=delta
    )


# --------------------------------------------------------------------------------------
# Remark 2 and numeric helpers
# --------------------------------------------------------------------------------------
def perturbation_map(scaling: Scaling | None = None) -> dict:
    """Remark 2: a relative perturbation θ_j → θ_j(1 + δ_j) as a perturbation of the groups.

    Returns
    -------
    dict
        ``{"exact": {group: expr}, "sensitivity": Matrix}``: the exact relative change
        Π(1 + δ_j)^{e_j} − 1 of each group (sympy, in symbols δ_M, ...), and the matrix of
        exponents e = ∂ log(group)/∂ log θ_j (rows: groups, columns: θ), which is the
        first-order map.
    """
    sc = scaling or proposition1()
    th = nominal_model().theta
    deltas = [sp.Symbol(f"delta_{n}") for n in PARAMETER_NAMES]
    exact, sens = {}, []
    for gname, g in sc.groups.items():
        ex = monomial(g).exponents()
        row = [ex.get(s, 0) for s in th]
        sens.append(row)
        exact[gname] = sp.Mul(*[(1 + d) ** e for d, e in zip(deltas, row, strict=True)]) - 1
    return {"exact": exact, "sensitivity": sp.Matrix(sens), "deltas": tuple(deltas)}


@cache
def _numeric_scale_function():
    sc = proposition1()
    th = nominal_model().theta
    exprs = [sc.T, *sc.X, sc.U, sc.groups["D*"], sc.groups["A*"], sc.groups["P*"]]
    return sp.lambdify(th, exprs, modules="math")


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
    th = nominal_model().theta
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
    from symhyd.models.hydraulic_cylinder.parameters import validate_groups

    gs = validate_groups(Dstar, Astar, Pstar)
    base = list(as_theta(base_theta))
    D, Am, P = _inverse_group_functions()(gs, base)
    base[1], base[4], base[7] = float(D), float(Am), float(P)
    return as_theta(base)
