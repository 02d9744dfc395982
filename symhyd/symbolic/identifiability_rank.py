"""Generic local structural identifiability: the rank of the output sensitivities.

The scaling analysis of :mod:`symhyd.symbolic.identifiability` finds the diagonal
symmetries θ → θ·λ^e in closed form, but a model can have others (the two-compartment
model's is not a scaling). This module decides local identifiability for any rational or
algebraic model by the test of Sedoglavic, SIAN and StructuralIdentifiability.jl:

* the unknowns are the free parameters θ and the unknown initial states x(0);
* the Taylor coefficients y_k = y^(k)(0)/k! of the measured outputs are functions of
  the unknowns, of the known values and of the input's derivatives u^(j)(0);
* θ is locally identifiable exactly when the Jacobian J = ∂(y_0, ..., y_K)/∂(x(0), θ)
  has rank rank(∂y/∂x(0)) + dim θ over the field of rational functions; the number of
  non-identifiable directions is dim θ − (rank J − rank ∂y/∂x(0)). Orders up to
  K = dim x + dim θ suffice (the rank over (x(0), θ) grows at every order until it stops).

J is evaluated exactly, modulo p = 2^61 − 1, at random points (x(0), θ, u^(j)(0)).
A rank at a point is never above the generic rank, so **full column rank proves local
identifiability** (of θ and x(0)). Any other answer (a deficit, or θ identifiable while
x(0) is only partly determined, where the rank difference is not one-sided) is generic
unless the point is a root of a non-zero minor: by Schwartz–Zippel that probability is at
most D/p per point, D a bound on the minor's degree (:func:`degree_bound`); the test uses
several independent points.

On a switched model (Piecewise in the inputs, the cylinder's orifice) each branch with
every input non-zero is tested on its own analytic right-hand side; θ is reported
identifiable only when it is identifiable on every such branch.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import sympy as sp

from symhyd.errors import ParameterError
from symhyd.symbolic.identifiable_combinations import combinations as find_combinations
from symhyd.symbolic.modp import PRIME, rank, rational_mod
from symhyd.symbolic.rank_points import (
    RankTestUnavailable,
    degree_bound,
    jacobian_at,
    theta_null,
)
from symhyd.symbolic.taylor_modp import UnsupportedExpression

__all__ = [
    "BranchRank",
    "RankTest",
    "RankTestUnavailable",
    "rank_test",
    "degree_bound",
    "monomial_text",
]


#: Independent random points per branch.
DEFAULT_POINTS = 2
_MAX_COMBINATION_PARAMS = 8


@dataclass(frozen=True)
class BranchRank:
    """The rank test on one branch.

    Attributes
    ----------
    branch : str
        Branch label (``"all"`` for a model without switches).
    rank : int
        Rank of J over the unknowns (maximum over the points).
    rank_states : int
        Rank of the columns of the unknown initial states alone.
    directions : int
        Non-identifiable directions in θ: ``len(parameters) − (rank − rank_states)``.
    orders : int
        Highest Taylor order used.
    """

    branch: str
    rank: int
    rank_states: int
    directions: int
    orders: int


@dataclass(frozen=True)
class RankTest:
    """Result of the generic rank test (see the module docstring).

    Attributes
    ----------
    measured, fixed : tuple of str
        Outputs measured; parameters known.
    known_states : tuple of str
        States whose initial value is known (generic or given values).
    parameters : tuple of str
        The free parameters tested, in model order.
    unknown_states : tuple of str
    directions : int
        Non-identifiable directions in θ (worst branch); 0 means identifiable.
    scaling_directions : int
        How many of them the scaling families explain.
    unidentifiable : tuple of str
        Parameters that move along some direction (no interval may be given for them).
    branch : str
        The branch the directions refer to (the worst).
    branches : tuple of BranchRank
    points : int
        Random points per branch.
    degree : int
        Degree bound D of the minors in the random coordinates.
    error_bound : float
        Probability bound that the verdict is wrong (all points unlucky):
        (c·D/p)^points, c = 4^(number of square roots) for drawing points until every
        radicand is a quadratic residue (taken to pass with probability about 1/2 each:
        an assumption, not proved). 0 when ``proved``.
    null_log : tuple
        At the best point: basis of the θ-directions in log coordinates (residues,
        ``d log θ_j``), and the θ residues; used by :meth:`is_identifiable`.
    monomials : tuple of dict
        Identifiable monomials Π θ_j^{e_j} (exponents by name) spanning the lattice,
        when there are non-scaling directions.
    combinations : tuple of sympy expressions
        Identifiable combinations found (polynomials up to degree 2 in ``Symbol(name)``
        that the monomials and their products do not give), when there are non-scaling
        directions.
    notes : tuple of str
        What was not checked or could not be found.
    scaling_checked : bool
        False when the closed-form scaling analysis could not run: then
        ``scaling_directions`` is 0 but says nothing.
    proved : bool
        J has full column rank on every branch at the points: θ and x(0) are locally
        identifiable for certain (a rank at a point never exceeds the generic rank).
        Any other verdict holds except with probability ``error_bound``.
    """

    measured: tuple
    fixed: tuple
    known_states: tuple
    parameters: tuple
    unknown_states: tuple
    directions: int
    scaling_directions: int
    unidentifiable: tuple
    branch: str
    branches: tuple
    points: int
    degree: int
    error_bound: float
    null_log: tuple = field(default=(), repr=False)
    monomials: tuple = ()
    combinations: tuple = ()
    notes: tuple = ()
    scaling_checked: bool = True
    proved: bool = False

    @property
    def identifiable(self) -> bool:
        """Full rank on every branch: θ is locally identifiable (proved, not sampled)."""
        return self.directions == 0

    @property
    def nonscaling_directions(self) -> int:
        return self.directions - self.scaling_directions

    @property
    def verdict(self) -> str:
        """``"identifiable"`` or ``"not identifiable: k direction(s)"``."""
        if self.identifiable:
            return "identifiable"
        k = self.directions
        return f"not identifiable: {k} direction{'s' if k != 1 else ''}"

    def is_identifiable(self, exponents: Mapping) -> bool:
        """Whether Π θ_j^{e_j} is locally identifiable (``exponents``: name -> exponent);
        a parameter not tested (fixed) counts as known."""
        vecs = self.null_log
        if not vecs:
            return True
        e = [rational_mod(exponents.get(n, 0)) for n in self.parameters]
        return all(sum(a * b for a, b in zip(e, v, strict=True)) % PRIME == 0 for v in vecs)

    def describe(self) -> str:
        """A few plain sentences: the verdict, what explains it, the bound."""
        meas = ", ".join(self.measured)
        x0 = (
            f"x(0) known for {', '.join(self.known_states)}"
            if self.known_states
            else "x(0) unknown"
        )
        head = f"rank test ({x0}; {len(self.branches)} branch(es)): θ from {meas} is "
        if self.identifiable and self.proved:
            return head + "locally identifiable (full rank at the sample points: proved)."
        if self.identifiable:
            return head + (
                "locally identifiable (x(0) is not fully determined, so the rank difference "
                f"is sampled: P(wrong) <= {self.error_bound:.1e})."
            )
        ks = self.scaling_directions
        out = head + f"{self.verdict} (branch {self.branch})"
        if not self.scaling_checked:
            out += "; the scaling analysis did not run, so which are scalings is not known"
        else:
            out += f"; {ks} explained by the scaling families"
            if self.nonscaling_directions:
                out += f", {self.nonscaling_directions} not a scaling"
        out += f"; moving: {', '.join(self.unidentifiable)}."
        combos = [monomial_text(m) for m in self.monomials] + [str(c) for c in self.combinations]
        if combos:
            out += f" Identifiable combinations: {', '.join(combos)}."
        out += f" (P(wrong) <= {self.error_bound:.1e}.)"
        return out

    def as_dict(self) -> dict:
        return {
            "verdict": self.verdict,
            "directions": self.directions,
            "scaling_directions": self.scaling_directions,
            "nonscaling_directions": self.nonscaling_directions if self.scaling_checked else None,
            "unidentifiable_parameters": list(self.unidentifiable),
            "known_initial_states": list(self.known_states),
            "branch": self.branch,
            "branches": [
                {"branch": b.branch, "rank": b.rank, "directions": b.directions}
                for b in self.branches
            ],
            "identifiable_monomials": [monomial_text(m) for m in self.monomials],
            "identifiable_combinations": [str(c) for c in self.combinations],
            "points": self.points,
            "prime": PRIME,
            "degree_bound": self.degree,
            "error_bound": self.error_bound,
            "proved": self.proved,
            "notes": list(self.notes),
        }


def monomial_text(m: Mapping) -> str:
    """``{"k12": 1, "k21": 1}`` -> ``"k12*k21"`` (exponents other than 1 as ``^e``).

    Examples
    --------
    >>> monomial_text({"k12": 1, "k21": 1, "V": -2})
    'k12*k21*V^(-2)'
    """
    parts = []
    for n, e in m.items():
        parts.append(n if e == 1 else f"{n}^{e}" if e > 0 else f"{n}^({e})")
    return "*".join(parts)


# --------------------------------------------------------------------------------------
# The test
# --------------------------------------------------------------------------------------
def rank_test(
    model,
    measured: Iterable[str],
    fixed: Iterable[str] = (),
    known_states: Iterable[str] | Mapping | None = None,
    families: Sequence[Mapping] = (),
    *,
    points: int = DEFAULT_POINTS,
    seed: int = 0,
    combinations: bool = True,
) -> RankTest:
    """Generic local identifiability of θ by the rank of the output sensitivities.

    Parameters
    ----------
    model : PortHamiltonianModel
    measured : iterable of str
        Output names of the model.
    fixed : iterable of str
        Parameters known a priori (held at generic known values).
    known_states : iterable of str or mapping name -> value, optional
        States whose initial value is known: names (generic known values) or a mapping
        to exact values (e.g. ``{"x": 0}``). Default: every x(0) unknown.
    families : sequence of mapping
        Scaling families (name -> exponent) from the closed-form analysis, to say which
        directions they explain.
    points : int
        Independent random points per branch.
    seed : int
        Seed of the points (the verdict does not depend on it except with probability
        ``error_bound``).
    combinations : bool
        Search identifiable combinations when there are non-scaling directions.

    Returns
    -------
    RankTest

    Raises
    ------
    ParameterError
        Unknown names, or a term the exact test cannot evaluate (exp, sin, ...).

    Examples
    --------
    >>> import sympy as sp
    >>> from symhyd.symbolic.phmodel import PortHamiltonianModel
    >>> a, b = sp.symbols("a b", positive=True)
    >>> x, u = sp.symbols("x u", real=True)
    >>> m = PortHamiltonianModel(name="decay", states={x: "m"}, inputs={u: "m/s"},
    ...     parameters={a: "1/s", b: "1"}, H=sp.Integer(0), J=sp.zeros(1, 1),
    ...     R=sp.zeros(1, 1), g=sp.Matrix([b]), drift=sp.Matrix([-a * x]))
    >>> rank_test(m, ["x"]).verdict
    'identifiable'
    """
    if not isinstance(points, int) or not 1 <= points <= 20:
        raise ParameterError(f"points = {points!r} is out of range: an integer in [1, 20]")
    measured = tuple(dict.fromkeys(measured))
    fixed = tuple(dict.fromkeys(fixed))
    outs = {n: e for n, e, _ in model.outputs}
    bad = [n for n in measured if n not in outs]
    if bad or not measured:
        raise ParameterError(f"outputs: unknown or no name(s) {bad}; allowed {list(outs)}")
    names = tuple(model.parameter_names)
    bad = [n for n in fixed if n not in names]
    if bad:
        raise ParameterError(f"fix: unknown parameter name(s) {bad}; allowed {list(names)}")
    known = _known_states(model, known_states)
    x = tuple(model.x)
    sym = dict(zip(model.state_names, x, strict=True))
    theta = tuple(model.theta)
    free = tuple(s for n, s in zip(names, theta, strict=True) if n not in fixed)
    free_names = tuple(n for n in names if n not in fixed)
    unknown_x = tuple(s for n, s in sym.items() if n not in known)
    columns = unknown_x + free
    # The rank over (x(0), θ) grows at every order until it stops, so n + dim θ orders
    # suffice; with x(0) known the θ-columns are a restriction of that (same bound).
    orders = len(x) + len(free)
    rng = random.Random(seed)

    results, best_null, best_theta, n_roots, deg = [], None, None, 0, 0
    for br in model.moving_branches:
        f = _rhs(model, br)
        h = [br.apply(outs[n]) for n in measured]
        try:
            d, roots = degree_bound(f, h, x, theta, tuple(model.u), len(columns), orders)
        except UnsupportedExpression as exc:
            raise RankTestUnavailable(f"identifiability rank test: {exc}") from None
        deg, n_roots = max(deg, d), max(n_roots, roots)
        best = None
        for _ in range(points):
            J, pt = jacobian_at(f, h, x, theta, tuple(model.u), columns, known, sym, orders, rng)
            r = rank(J)
            rs = rank([row[: len(unknown_x)] for row in J]) if unknown_x else 0
            # Both ranks are lower bounds of the generic ones: keep the point where they
            # are largest together.
            if best is None or r + rs > best[0] + best[1]:
                best = (r, rs, J, pt)
        r, rs, J, pt = best
        k = len(free) - (r - rs)
        results.append((BranchRank(br.label, r, rs, k, orders), J, pt))
    worst_i = max(range(len(results)), key=lambda i: results[i][0].directions)
    worst, J, pt = results[worst_i]
    best_null, best_theta = theta_null(J, len(unknown_x), [pt[s] for s in free])
    k = worst.directions
    fam_vecs = [[rational_mod(fa.get(n, 0)) for n in free_names] for fa in families]
    in_null = [v for v in fam_vecs if rank(best_null + [v]) == rank(best_null)]
    k_scaling = rank(in_null) if in_null else 0
    notes = []
    if len(in_null) < len(fam_vecs):
        notes.append("a scaling family is not a null direction of the rank test (inconsistent)")
    moving = tuple(n for j, n in enumerate(free_names) if any(v[j] for v in best_null))
    # Full column rank everywhere is a proof; any other answer (a deficit, or θ identifiable
    # with x(0) only partly determined: rank J − rank J_x is not one-sided) has the bound.
    proved = all(b.rank == len(columns) for b, _, _ in results)
    eps = 0.0 if proved else min(1.0, (4**n_roots) * deg / PRIME) ** points
    monos, combos = (), ()
    if k and k > k_scaling and combinations:
        if len(free) > _MAX_COMBINATION_PARAMS:
            notes.append(
                f"identifiable combinations not searched ({len(free)} free parameters > "
                f"{_MAX_COMBINATION_PARAMS})"
            )
        else:
            br = model.moving_branches[worst_i]
            f = _rhs(model, br)
            h = [br.apply(outs[n]) for n in measured]
            monos, combos, note = find_combinations(
                f, h, x, theta, tuple(model.u), columns, known, sym, orders, rng, free_names, k
            )
            if note:
                notes.append(note)
    return RankTest(
        measured=measured,
        fixed=fixed,
        known_states=tuple(known),
        parameters=free_names,
        unknown_states=tuple(str(s) for s in unknown_x),
        directions=k,
        scaling_directions=k_scaling,
        unidentifiable=moving,
        branch=worst.branch,
        branches=tuple(b for b, _, _ in results),
        points=points,
        degree=deg,
        error_bound=eps,
        proved=proved,
        null_log=tuple(tuple(v) for v in best_null),
        monomials=monos,
        combinations=combos,
        notes=tuple(notes),
    )


def _rhs(model, br) -> list:
    """dx/dt on one branch (a model without inputs has no g u term)."""
    if model.inputs:
        return [br.apply(e) for e in model.rhs_on(br)]
    F = model.F.applyfunc(br.apply)
    return list(sp.ImmutableMatrix(F * model.grad_H + model.drift_on(br)))


def _known_states(model, known) -> dict:
    """name -> exact residue or None (generic)."""
    if known is None:
        return {}
    names = model.state_names
    items = known.items() if isinstance(known, Mapping) else ((n, None) for n in known)
    out = {}
    for n, v in items:
        if n not in names:
            raise ParameterError(f"known_states: unknown state {n!r}; allowed {list(names)}")
        out[n] = None if v is None else rational_mod(sp.nsimplify(v))
    return out
