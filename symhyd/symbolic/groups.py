"""How few groups a model can have: the rank argument, invariants, the enumeration, Remark 2.

With ℓ = log θ and ℓ' = ℓ + δ, structure preservation requires K [log σ; δ] = 0 for the
scales σ = (T, X, U, E) (one row per matched term, :func:`symhyd.symbolic.scaling.general_rows`).
The achievable parameter changes δ span a space of rank r, so at most r parameters can
be made unity and at least q − r groups remain (q parameters). Monomials orthogonal to
that space are invariant under every structure-preserving scaling; a unity set that
contains all the factors of one is refused. Everything takes the model first.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cache

import sympy as sp

from symhyd.symbolic.monomial import monomial
from symhyd.symbolic.scaling import (
    Scaling,
    ScalingNotFound,
    derive_scaling,
    general_rows,
    primed_symbols,
    scale_symbols,
)

__all__ = [
    "RankArgument",
    "UnitySetResult",
    "PerturbationMap",
    "minimum_group_count",
    "invariant_groups",
    "enumerate_unity_sets",
    "enumeration_summary",
    "perturbation_map",
]


@dataclass(frozen=True)
class RankArgument:
    """Rank of the map from log-scales to log-parameter changes, over all preserving scalings.

    Attributes
    ----------
    rank : int
        r: at most r parameters can be made unity at once.
    min_groups : int
        q − r: no diagonal structure-preserving scaling leaves fewer groups.
    scale_dimension : int
        Number of scales (T, one X per state, one U per input, E).
    basis : Matrix
        Columns: independent achievable changes δ = log θ' − log θ.
    """

    rank: int
    min_groups: int
    scale_dimension: int
    basis: sp.Matrix

    def __int__(self) -> int:
        return self.min_groups


@cache
def minimum_group_count(model) -> RankArgument:
    """Prove the minimum number of groups reachable by any diagonal scaling of ``model``."""
    th = model.theta
    th_p = primed_symbols(model)
    scales = scale_symbols(model).all
    unknown = list(scales) + list(th_p)  # θ' enters as δ since ℓ' = ℓ + δ
    index = {s: i for i, s in enumerate(unknown)}
    base_of = dict(zip(th_p, th, strict=True))
    rows = []
    for _label, rs in general_rows(model):
        for row in rs:
            a = [0] * len(unknown)
            resid: dict = {}
            for mono, sgn in ((row.lhs, 1), (row.rhs, -1)):
                for s, k in mono.exponents().items():
                    if s in index:
                        a[index[s]] += sgn * k
                        if s in base_of:
                            resid[base_of[s]] = resid.get(base_of[s], 0) + sgn * k
                    else:
                        resid[s] = resid.get(s, 0) + sgn * k
            if any(v != 0 for v in resid.values()):
                raise AssertionError(f"row {row} is not homogeneous in log θ")
            rows.append(a)
    K = sp.Matrix(rows) if rows else sp.zeros(0, len(unknown))
    null = K.nullspace()
    basis = sp.Matrix.hstack(*null) if null else sp.zeros(len(unknown), 0)
    delta = basis[len(scales) :, :]
    r = int(delta.rank()) if delta.cols else 0
    return RankArgument(rank=r, min_groups=len(th) - r, scale_dimension=len(scales), basis=delta)


def _invariant_directions(model):
    return minimum_group_count(model).basis.T.nullspace()


def invariant_groups(model) -> list[sp.Expr]:
    """A basis of monomials in θ left unchanged by every structure-preserving scaling."""
    out = []
    for w in _invariant_directions(model):
        w = w / sp.gcd(list(w)) if all(e.is_Integer for e in w) else w
        out.append(sp.Mul(*[s**e for s, e in zip(model.theta, w, strict=True)]))
    return out


def _blocking_invariant(model, unity):
    """An invariant monomial whose parameters all lie in ``unity`` (why it fails), or None."""
    W = _invariant_directions(model)
    if not W:
        return None
    Wm = sp.Matrix.hstack(*W)
    outside = [i for i, n in enumerate(model.parameter_names) if n not in unity]
    sel = Wm.extract(outside, list(range(Wm.cols))) if outside else sp.zeros(0, Wm.cols)
    for c in sel.nullspace() if sel.rows else [sp.eye(Wm.cols)[:, 0]]:
        w = Wm * c
        if any(e != 0 for e in w):
            den = sp.ilcm(*[sp.Rational(e).q for e in w])
            w = w * den
            return sp.Mul(*[s**e for s, e in zip(model.theta, w, strict=True)])
    return None


@dataclass(frozen=True)
class UnitySetResult:
    """Whether one unity set admits a structure-preserving scaling, and its groups or why not."""

    unity: tuple
    admits: bool
    groups: tuple
    reason: str | None = None


def enumerate_unity_sets(model, size: int | None = None) -> list[UnitySetResult]:
    """For every ``size``-subset of θ made unity, whether a structure-preserving scaling exists.

    Parameters
    ----------
    size : int, optional
        Default: the rank r of :func:`minimum_group_count` (5 for the paper's cylinder).
    """
    if size is None:
        size = minimum_group_count(model).rank
    out = []
    for unity in itertools.combinations(model.parameter_names, size):
        try:
            s = derive_scaling(model, unity)
            out.append(UnitySetResult(unity, True, tuple(s.groups)))
        except ScalingNotFound as exc:
            inv = _blocking_invariant(model, unity)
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


def enumeration_summary(results) -> dict:
    """The unity-set enumeration as JSON-ready data (what ``symhyd derive`` prints).

    Parameters
    ----------
    results : sequence of UnitySetResult
        From :func:`enumerate_unity_sets`.

    Returns
    -------
    dict
        ``subsets`` (how many), ``admitting`` (``unity`` and ``groups`` of each set that
        admits a scaling) and ``refused`` (``unity`` and ``reason`` of each that does not).

    Examples
    --------
    >>> r = [UnitySetResult(("M",), True, ("D*",)), UnitySetResult(("L",), False, (), "no")]
    >>> enumeration_summary(r)["refused"]
    [{'unity': ['L'], 'reason': 'no'}]
    """
    return {
        "subsets": len(results),
        "admitting": [
            {"unity": list(r.unity), "groups": list(r.groups)} for r in results if r.admits
        ],
        "refused": [{"unity": list(r.unity), "reason": r.reason} for r in results if not r.admits],
    }


@dataclass(frozen=True)
class PerturbationMap:
    """Remark 2: relative parameter perturbations θ_j → θ_j(1 + δ_j) as group perturbations.

    Attributes
    ----------
    exact : dict
        Group name -> exact relative change Π(1 + δ_j)^{e_j} − 1 (sympy, in the δ symbols).
    sensitivity : Matrix
        e = ∂ log(group)/∂ log θ_j (rows: groups, columns: θ): the first-order map.
    deltas : tuple of Symbol
        δ_<name> for each parameter, in declaration order.
    """

    exact: dict
    sensitivity: sp.Matrix
    deltas: tuple


def perturbation_map(model, scaling: Scaling) -> PerturbationMap:
    """Remark 2 for ``scaling`` of ``model``."""
    th = model.theta
    deltas = tuple(sp.Symbol(f"delta_{n}") for n in model.parameter_names)
    exact, sens = {}, []
    for gname, g in scaling.groups.items():
        ex = monomial(g).exponents()
        row = [ex.get(s, 0) for s in th]
        sens.append(row)
        exact[gname] = sp.Mul(*[(1 + d) ** e for d, e in zip(deltas, row, strict=True)]) - 1
    sens_m = sp.Matrix(sens) if sens else sp.zeros(0, len(th))
    return PerturbationMap(exact, sens_m, deltas)
