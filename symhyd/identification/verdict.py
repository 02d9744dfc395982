"""What ``identify`` says about what the data cannot determine.

For a parameter without an interval, :func:`why_unidentifiable` says why (the scaling
family it moves in, or the rank test's direction that is not a scaling);
:func:`combination_estimates` estimates the rank test's identifiable combinations
(k01 + k21, k12 k21, ... for the two-compartment model) with delta-method intervals.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from symhyd.identification.results import ESTIMATED, Z95, Estimate
from symhyd.symbolic.identifiability_rank import monomial_text

__all__ = ["combination_estimates", "why_unidentifiable"]


def combination_estimates(ident, names, logth, cov_th) -> dict:
    """The rank test's identifiable combinations (non-scaling case) at θ̂, with standard
    errors by the delta method in log θ (a pinned parameter's gauge does not change them:
    they are constant along the direction)."""
    rt = ident.rank
    if rt is None or not (rt.combinations or rt.monomials):
        return {}
    syms = {n: sp.Symbol(n) for n in names}
    exprs = [sp.Mul(*[syms[n] ** e for n, e in mo.items()]) for mo in rt.monomials]
    exprs += list(rt.combinations)  # sympy expressions in Symbol(name)
    th = np.exp(logth)
    at = dict(zip(syms.values(), th, strict=True))
    out = {}
    for q in exprs:
        val = float(q.subs(at))
        grad = np.array([float((sp.diff(q, syms[n]) * syms[n]).subs(at)) for n in names])
        se = math.sqrt(max(float(grad @ cov_th @ grad), 0.0))
        if val > 0:
            est = Estimate.from_log(str(q), "", math.log(val), se / val, ESTIMATED)
        else:
            est = Estimate(str(q), "", val, se, (val - Z95 * se, val + Z95 * se), ESTIMATED)
        out[str(q)] = est
    return out


def why_unidentifiable(ident, name: str) -> str:
    """Why ``name`` gets no interval: the scaling family it moves in, or the rank test's
    non-scaling direction (with the identifiable combinations when found)."""
    fams = [f for f in ident.families if f.get(name, 0) != 0]
    if fams:
        terms = " ".join(f"{n}^{e}" for n, e in fams[0].items())
        return f"no interval: moves in the scaling family θ·λ^e, e = ({terms})"
    rt = ident.rank
    text = "no interval: moves along a non-identifiable direction that is not a scaling"
    if rt is not None and (rt.combinations or rt.monomials):
        combos = [monomial_text(m) for m in rt.monomials] + [str(c) for c in rt.combinations]
        text += f" (identifiable: {', '.join(combos)})"
    return text
