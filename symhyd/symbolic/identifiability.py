"""Structural identifiability as a log-linear problem (sympy only, no casadi).

Which diagonal changes of the parameters θ → θ' = θ·exp(δ) leave the map from the input
u(t) to the measured outputs y(t) unchanged? If the model at θ' with the state x* has
the same input-output map as the model at θ with x = X x*, then t and u are not rescaled
(they are measured: T = 1, U = 1) and every measured output must come out the same
(X = 1 on the measured states). That is exactly the log-linear problem
:func:`symhyd.symbolic.scaling.derive_scaling` solves, with those scales pinned:

* the equations of the scaled model must equal the model at θ' term by term
  (the rows of :mod:`symhyd.symbolic.scaling`, linear in log θ, log X, δ);
* T = 1, U = 1;
* every measured output expression y(X x*; θ) equals y(x*; θ') term by term
  (for a state output s this is X_s = 1; for the force A+p+ − A−p− it ties the areas
  to the pressure scales);
* δ_j = 0 for every parameter fixed by the user.

Each direction of the solution space, projected on δ, is an *unidentifiable family*:
moving θ along exp(λ·δ) changes nothing that is measured. Only the equations (not the
energy) take part: the input-output map is the ODE's. Diagonal symmetries are what the
monomial structure can express; a model can have others (the two-compartment model's
symmetry is not a scaling). So the verdict comes from the generic rank test of
:mod:`symhyd.symbolic.identifiability_rank` (the rank of the output sensitivities at random
points, exact mod a prime): "identifiable" only at full rank, otherwise the number of
non-identifiable directions, how many the scaling families explain, and identifiable
combinations for the others.

A monomial g = Π θ_j^{e_j} (a group such as D*, a scale such as T_s) is identifiable
exactly when e·δ = 0 for every family.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cache

import sympy as sp

from symhyd.errors import ParameterError
from symhyd.symbolic.identifiability_rank import RankTest, RankTestUnavailable, rank_test
from symhyd.symbolic.monomial import monomial

__all__ = [
    "Identifiability",
    "structural_identifiability",
    "output_expressions",
    "monomial_exponents",
    "fix_candidates",
]


# --------------------------------------------------------------------------------------
# The one place that reads the model (symbolic side)
# --------------------------------------------------------------------------------------
def _model(model):
    """The model value (default: the library cylinder; a registered name is looked up)."""
    if model is None or isinstance(model, str):
        from symhyd.models import DEFAULT, get

        return get(model or DEFAULT)
    return model


def output_expressions(model=None) -> dict[str, sp.Expr]:
    """Measurable outputs of the model as sympy expressions of (x, θ), by name
    (the cylinder: p_plus, p_minus, f = A+p+ − A−p−, s)."""
    return {name: expr for name, expr, *_ in _model(model).outputs}


@cache
def _equation_rows(model):
    # Rows of the scaled equations with unknown scales and a fully primed θ': the same
    # rows derive_scaling solves (only the equations, not H, F, g; see module docstring).
    from symhyd.symbolic.matching import comparison_rows, scale_symbols
    from symhyd.symbolic.scaling import primed_symbols

    S = scale_symbols(model)
    return list(comparison_rows(model, S.T, S.X, S.U, primed_symbols(model), with_energy=False))


def _output_rows(model, names: Sequence[str]):
    from symhyd.symbolic.matching import _Atoms, _match, scale_symbols
    from symhyd.symbolic.scaling import primed_symbols

    exprs = output_expressions(model)
    X = scale_symbols(model).X
    sub_x = {xi: Xi * xi for xi, Xi in zip(model.x, X, strict=True)}
    sub_th = dict(zip(model.theta, primed_symbols(model), strict=True))
    atoms = _Atoms(model.x, tuple(model.u))
    rows = []
    for n in names:
        y = exprs[n]
        rows.extend(
            _match(f"output {n}", y.xreplace(sub_x), y.xreplace(sub_th), atoms, tuple(model.x))
        )
    return rows


# --------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Identifiability:
    """Structural answer for one set of measured outputs and fixed parameters.

    Attributes
    ----------
    measured : tuple of str
        Output names measured.
    fixed : tuple of str
        Parameters held at known values.
    families : tuple of dict
        One mapping parameter name -> rational exponent per unidentifiable family:
        θ_j → θ_j λ^{e_j} leaves the measured input-output map unchanged for every λ > 0.
        Empty when θ is identifiable.
    unidentifiable : tuple of str
        Parameters that move in some family (no interval may be reported for them).
    identifiable : tuple of str
        The others.
    must_fix : tuple of tuple of str
        Minimal sets of parameters whose fixing makes θ identifiable (one parameter per
        non-identifiable direction); empty when nothing needs fixing.
    parameter_names : tuple of str
    rank : RankTest or None
        The generic rank test (None when not run): it decides the verdict and finds the
        directions that are not scalings.
    known_states : tuple of str
        States whose initial value is known.
    not_checked : str
        Why the rank test did not run ("" when it did): then only scalings were looked
        for, and the verdict says so.
    """

    measured: tuple
    fixed: tuple
    families: tuple
    unidentifiable: tuple
    identifiable: tuple
    must_fix: tuple
    parameter_names: tuple = field(default=())
    rank: RankTest | None = None
    known_states: tuple = ()
    not_checked: str = ""

    @property
    def identifiable_theta(self) -> bool:
        """θ locally identifiable: no scaling family and full rank (False when the rank
        test did not run: then nothing beyond scalings is known)."""
        return not self.families and self.rank is not None and self.rank.identifiable

    @property
    def verdict(self) -> str:
        """``"identifiable"``, ``"not identifiable: k direction(s)"``, or, without the
        rank test, what the scalings alone say and that the rest was not checked."""
        if self.rank is not None:
            return self.rank.verdict
        k = len(self.families)
        why = f" ({self.not_checked})" if self.not_checked else ""
        if not k:
            return "no scaling symmetry; other symmetries not checked" + why
        return f"not identifiable: at least {k} direction(s) (scalings; others not checked)" + why

    @property
    def nonscaling_parameters(self) -> tuple:
        """Parameters that move along a direction no scaling family explains (only the
        rank test sees them)."""
        if self.rank is None or not self.rank.nonscaling_directions:
            return ()
        return tuple(n for n in self.unidentifiable if n in self.rank.unidentifiable)

    def family_vectors(self) -> list[list[sp.Rational]]:
        """Families as exponent vectors in the order of ``parameter_names``."""
        return [[f.get(n, sp.Integer(0)) for n in self.parameter_names] for f in self.families]

    def is_identifiable(self, exponents: dict) -> bool:
        """Whether Π θ_j^{e_j} (``exponents``: name -> exponent) is identifiable: invariant
        along every scaling family and along every direction of the rank test."""
        scal = all(
            sum(sp.Rational(e) * f.get(n, 0) for n, e in exponents.items()) == 0
            for f in self.families
        )
        if not scal or self.rank is None:
            return scal
        known = {n: e for n, e in exponents.items() if n in self.rank.parameters}
        return self.rank.is_identifiable({n: sp.nsimplify(e) for n, e in known.items()})

    def as_dict(self) -> dict:
        return {
            "measured": list(self.measured),
            "fixed": list(self.fixed),
            "unidentifiable": [{n: _num(e) for n, e in f.items()} for f in self.families],
            "unidentifiable_parameters": list(self.unidentifiable),
            "must_fix_one_of": [list(s) for s in self.must_fix],
            "verdict": self.verdict,
            "rank_test": None if self.rank is None else self.rank.as_dict(),
            "not_checked": self.not_checked,
        }

    def describe(self) -> str:
        """The verdict, one plain sentence per scaling family, and the rank test."""
        meas = ", ".join(self.measured)
        rank_text = "" if self.rank is None else " " + self.rank.describe()
        if self.rank is None:
            rank_text = f" Only scalings were looked for: {self.not_checked or 'no rank test'}."
        if self.identifiable_theta:
            return f"θ is locally structurally identifiable from {meas}.{rank_text}"
        head = f"θ from {meas}: {self.verdict}."
        fix = "; or ".join("fix " + " and ".join(s) for s in self.must_fix[:6])
        fix_text = f" To determine the rest: {fix}." if fix else ""
        if not self.families:
            return head + rank_text + fix_text
        out = []
        for f in self.families:
            terms = " ".join(f"{n}^{_fmt(e)}" for n, e in f.items())
            out.append(f"θ → θ·λ^e with ({terms}) leaves {meas} unchanged")
        return head + " " + "; ".join(out) + "." + rank_text + fix_text


def _num(e):
    e = sp.Rational(e)
    return int(e) if e.q == 1 else float(e)


def _fmt(e):
    e = sp.Rational(e)
    return str(e) if e.q == 1 else f"({e})"


# --------------------------------------------------------------------------------------
# The solver
# --------------------------------------------------------------------------------------
def structural_identifiability(
    measured: Iterable[str] = ("s", "p_plus", "p_minus"),
    fixed: Iterable[str] = (),
    model=None,
    *,
    known_states: Iterable[str] | Mapping | None = None,
    rank: bool = True,
) -> Identifiability:
    """Structural identifiability of θ from the measured outputs: the scaling families in
    closed form and the verdict of the generic rank test.

    Parameters
    ----------
    measured : iterable of str
        Output names of the model (default s, p_plus, p_minus).
    fixed : iterable of str
        Parameter names held at known values (e.g. ``("A+",)`` from the drawing).
    model : optional
        The model (default: the paper's cylinder).
    known_states : iterable of str or mapping name -> value, optional
        States whose initial value is known (generic values, or the given exact values);
        default: every initial state unknown (estimated, as ``symhyd identify`` does).
    rank : bool
        Run the generic rank test (default). Without it only scalings are looked for
        and the verdict says nothing about other symmetries.

    Returns
    -------
    Identifiability

    Raises
    ------
    ParameterError
        Unknown output, parameter or state names, no output at all, or a term the exact
        rank test cannot evaluate.

    Examples
    --------
    >>> r = structural_identifiability(("s", "p_plus", "p_minus"))
    >>> r.verdict, r.must_fix[0]
    ('not identifiable: 1 direction', ('M',))
    """
    model = _model(model)
    measured = tuple(dict.fromkeys(measured))
    fixed = tuple(dict.fromkeys(fixed))
    names = tuple(model.parameter_names)
    outs = output_expressions(model)
    if not measured:
        raise ParameterError(f"outputs: at least one of {list(outs)} must be measured")
    bad = [n for n in measured if n not in outs]
    if bad:
        raise ParameterError(f"outputs: unknown name(s) {bad}; allowed {list(outs)}")
    bad = [n for n in fixed if n not in names]
    if bad:
        raise ParameterError(f"fix: unknown parameter name(s) {bad}; allowed {list(names)}")
    known = _known_key(model, known_states)
    # A known non-zero x(0) pins that state's scale; a known zero does not.
    pinned = tuple(sorted(n for n, v in known if v is None or v != 0))
    try:
        families = _families(model, tuple(sorted(measured)), tuple(sorted(fixed)), pinned)
        scaling_ok = True
    except sp.ShapeError:
        # The scaled equations cannot be formed for this model (a model without inputs,
        # issue 22 item 3): no closed-form families; the rank test still decides.
        families, scaling_ok = (), False
    moving = [n for n in names if any(f.get(n, 0) != 0 for f in families)]
    must_fix = fix_candidates(families, names) if families else ()
    rt, not_checked = None, "" if rank else "rank test not requested"
    if rank:
        fam_key = tuple(tuple(sorted(f.items())) for f in families)
        try:
            rt = _rank(model, tuple(sorted(measured)), tuple(sorted(fixed)), known, fam_key)
        except RankTestUnavailable as exc:
            rt, not_checked = None, str(exc)
    if rt is not None:
        if not scaling_ok:
            rt = replace(rt, scaling_checked=False)
        rt = replace(rt, measured=measured)
        moving += [n for n in rt.unidentifiable if n not in moving]
        moving = [n for n in names if n in moving]
        if rt.nonscaling_directions:
            must_fix = _rank_fix(model, measured, fixed, known, rt)
    return Identifiability(
        measured=measured,
        fixed=fixed,
        families=families,
        unidentifiable=tuple(moving),
        identifiable=tuple(n for n in names if n not in moving),
        must_fix=must_fix,
        parameter_names=names,
        rank=rt,
        known_states=tuple(n for n, _ in known),
        not_checked=not_checked,
    )


def _known_key(model, known) -> tuple:
    if known is None:
        return ()
    items = known.items() if isinstance(known, Mapping) else ((n, None) for n in known)
    out = []
    for n, v in items:
        if n not in model.state_names:
            raise ParameterError(
                f"known_states: unknown state {n!r}; allowed {list(model.state_names)}"
            )
        out.append((n, None if v is None else sp.nsimplify(v)))
    return tuple(sorted(out, key=lambda t: t[0]))


@cache
def _rank(model, measured: tuple, fixed: tuple, known: tuple, families: tuple) -> RankTest:
    kn = {n: v for n, v in known}
    return rank_test(model, measured, fixed, kn, [dict(f) for f in families])


#: Largest number of fixing sets tried by the rank test when a direction is not a scaling.
_MAX_FIX_TRIALS = 40


def _rank_fix(model, measured, fixed, known, rt: RankTest) -> tuple:
    """Minimal sets of moving parameters whose fixing gives full rank (rank test)."""
    import itertools

    k = rt.directions
    out = []
    combos = itertools.combinations(rt.unidentifiable, k)
    for combo in itertools.islice(combos, _MAX_FIX_TRIALS):
        kn = {n: v for n, v in known}
        r = rank_test(model, measured, tuple(fixed) + combo, kn, combinations=False)
        if r.identifiable:
            out.append(combo)
    return tuple(out)


@cache
def _families(model, measured: tuple, fixed: tuple, known: tuple = ()) -> tuple:
    from symhyd.symbolic.matching import scale_symbols
    from symhyd.symbolic.scaling import primed_symbols

    names = tuple(model.parameter_names)
    th_p = primed_symbols(model)
    S = scale_symbols(model)
    scales = tuple(S.all)
    # Unknowns: log σ for the scales (T, X per state, U per input, E), then
    # δ = log θ' − log θ.
    unknown = list(scales) + list(th_p)
    index = {s: i for i, s in enumerate(unknown)}
    rows = []

    def add(row):
        a = [0] * len(unknown)
        for mono, sgn in ((row.lhs, 1), (row.rhs, -1)):
            for s, k in mono.exponents().items():
                if s in index:
                    a[index[s]] += sgn * k
            # θ itself cancels against θ' = θ e^δ (the rows are homogeneous in log θ).
        if row.lhs.prime_exponents() != row.rhs.prime_exponents():
            raise AssertionError(f"numeric factors differ in {row}")
        rows.append(a)

    for _label, rs in _equation_rows(model):
        for row in rs:
            add(row)
    for row in _output_rows(model, measured):
        add(row)
    n = len(unknown)
    for s in (S.T, *S.U):  # T = 1 (time measured), U = 1 (inputs measured)
        rows.append([1 if i == index[s] else 0 for i in range(n)])
    for name in fixed:
        j = names.index(name)
        rows.append([1 if i == index[th_p[j]] else 0 for i in range(n)])
    for name in known:  # a known x(0) ≠ 0 cannot be rescaled: X = 1
        Xs = S.X[model.state_names.index(name)]
        rows.append([1 if i == index[Xs] else 0 for i in range(n)])
    K = sp.Matrix(rows)
    null = K.nullspace()
    if not null:
        return ()
    delta = sp.Matrix.hstack(*null)[len(scales) :, :]
    # Column space of the δ-projection, in reduced echelon form: a canonical basis.
    basis = delta.T.rref()[0]
    fams = []
    for i in range(basis.rows):
        v = list(basis.row(i))
        if all(e == 0 for e in v):
            continue
        den = sp.ilcm(*[sp.Rational(e).q for e in v])
        v = [sp.Rational(e) * den for e in v]
        g = math.gcd(*[int(e) for e in v if e != 0])
        v = [e / g for e in v]
        fams.append({names[j]: v[j] for j in range(len(v)) if v[j] != 0})
    return tuple(fams)


def fix_candidates(families: Sequence[dict], names: Sequence[str]) -> tuple:
    """Minimal parameter sets whose fixing removes every family (sorted by size, then order).

    A set S works when the families' exponent matrix restricted to S has full rank.
    """
    k = len(families)
    if k == 0:
        return ()
    import itertools

    out = []
    for combo in itertools.combinations(names, k):
        M = sp.Matrix([[f.get(n, 0) for n in combo] for f in families])
        if M.rank() == k:
            out.append(combo)
    return tuple(out)


def monomial_exponents(expr, model=None) -> dict[str, sp.Rational]:
    """Exponents of a monomial in θ (a group or a scale), by parameter name."""
    m = _model(model)
    ex = monomial(expr).exponents()
    return {n: sp.Rational(ex.get(s, 0)) for n, s in zip(m.parameter_names, m.theta, strict=True)}
