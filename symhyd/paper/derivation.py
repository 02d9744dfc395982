"""The paper's derivation: what ``symhyd derive`` prints without ``--model``.

The cylinder's three scalings of Section III (Proposition 1, Example 1 as printed,
Example 2), each with T, X, U, its groups and the structure-preservation verdict; the
enumeration of the 5-parameter unity sets with the rank argument; and, for a given θ,
the numeric scales and (D*, A*, P*). ``symhyd derive --model NAME`` is the same derivation
for any model (:func:`symhyd.commands.derive.model_derivation`).
"""

from __future__ import annotations

__all__ = ["derivation_summary", "parse_theta", "summary_text"]


def parse_theta(text: str) -> tuple[float, ...]:
    """The cylinder's θ from ``M,D,L,A+,A-,b,C,P`` (SI) or ``M=14 kg,L=75 mm,...`` (units).

    Parameters
    ----------
    text : str
        Eight SI numbers in θ's order, or ``name=value`` pairs with units (via pint).

    Returns
    -------
    tuple of 8 floats
        θ = (M, D, L, A+, A-, b, C, P) in SI units.

    Raises
    ------
    ParameterError
        A value out of its range (the message names the parameter), or 0 < A- <= A+ broken.

    Examples
    --------
    >>> parse_theta("14,3200,0.075,7e-4,5.4e-4,5.3e8,1.6e-4,7e6")[2]
    0.075
    """
    from symhyd.models.hydraulic_cylinder.model import cylinder
    from symhyd.models.hydraulic_cylinder.parameters import validate_theta
    from symhyd.quantities import theta_with_units

    # The paper's derivation: the cylinder's own range checks (0 < A- <= A+) on top.
    return validate_theta(theta_with_units(text, cylinder()))


def _paper_scalings(enumeration: bool) -> dict:
    # Plain strings, ints and bools: what derive prints, kept on disk by symhyd.cache.
    from symhyd.models.hydraulic_cylinder import paper
    from symhyd.symbolic import groups

    model = paper.cylinder()
    out: dict = {"scalings": []}
    for sc in (paper.proposition1(), paper.example1(), paper.example2()):
        chk = sc.check()
        d = sc.as_dict()
        d["structure_preserving"] = chk.as_dict()
        out["scalings"].append(d)
    if enumeration:
        res = groups.enumerate_unity_sets(model)
        rank = groups.minimum_group_count(model)
        out["enumeration"] = {
            **groups.enumeration_summary(res),
            "rank": rank.rank,
            "minimum_groups": rank.min_groups,
            "invariants": [str(g) for g in groups.invariant_groups(model)],
        }
    return out


def derivation_summary(theta=None, enumeration: bool = True) -> dict:
    """Everything ``symhyd derive`` prints, as a JSON-ready dict.

    The symbolic part is derived once per code version and read back from the disk cache
    (:mod:`symhyd.cache`; ``SYMHYD_CACHE=off`` derives it every time).

    Parameters
    ----------
    theta : sequence of 8 floats, optional
        The cylinder's θ in SI units (:func:`parse_theta`): adds ``T_s``, ``U_s``, ``X_s``
        [s, m, (m, Pa, Pa, Pa)] and ``Dstar``, ``Astar``, ``Pstar`` of Proposition 1.
    enumeration : bool
        Include the enumeration of the 5-parameter unity sets (about 7 s uncached).

    Returns
    -------
    dict
        ``scalings`` (one entry per scaling), ``enumeration`` (if asked), the numeric values
        (if ``theta``).

    Examples
    --------
    >>> s = derivation_summary(enumeration=False)
    >>> [sc["structure_preserving"]["preserved"] for sc in s["scalings"]]
    [True, False, True]
    """
    from symhyd.cache import cached

    out = cached("derive_paper", (bool(enumeration),), lambda: _paper_scalings(enumeration))
    if theta is not None:
        from symhyd.models.hydraulic_cylinder import paper

        num = paper.numeric_scales(theta)
        out.update(
            {
                "theta": list(theta),
                "T_s": num["T_s"],
                "U_s": num["U_s"],
                "X_s": [float(v) for v in num["X_s"]],
                "Dstar": num["Dstar"],
                "Astar": num["Astar"],
                "Pstar": num["Pstar"],
            }
        )
    return out


def summary_text(summary: dict) -> str:
    """:func:`derivation_summary` as the text ``symhyd derive`` prints.

    Parameters
    ----------
    summary : dict
        From :func:`derivation_summary`.

    Returns
    -------
    str
        One block per scaling, then the enumeration and the numeric values if present.

    Examples
    --------
    >>> print(summary_text(derivation_summary(enumeration=False)).splitlines()[0])
    == Proposition 1  (unity M, L, A+, b, C)
    """
    lines = []
    for sc in summary["scalings"]:
        chk = sc["structure_preserving"]
        lines.append(
            f"== {sc['name']}" + (f"  (unity {', '.join(sc['unity'])})" if sc["unity"] else "")
        )
        lines.append(f"  T = {sc['T']}")
        for lab, x in zip(("s", "p_m", "p+", "p-"), sc["X"], strict=True):
            lines.append(f"  X[{lab}] = {x}")
        for lab, u in zip(("u",), sc["U"], strict=True):
            lines.append(f"  U[{lab}] = {u}")
        lines.append("  groups: " + ", ".join(f"{k} = {v}" for k, v in sc["groups"].items()))
        if chk["preserved"]:
            ts = ", ".join(f"{k}={v}" for k, v in chk["theta_special"].items())
            lines.append(f"  structure preserving: YES, theta_special = ({ts})")
            lines.append(f"  energy scale E = {chk['energy_scale']}  (H* = H(X x*)/E)")
        else:
            lines.append(f"  structure preserving: NO, fails in the {chk['failing_equation']}")
            lines.append(f"    term: {chk['failing_term']}")
            lines.append(f"    reason: {chk['reason']}")
    if "enumeration" in summary:
        e = summary["enumeration"]
        lines.append(f"== Enumeration of the {e['subsets']} unity sets of 5 parameters")
        lines.append(
            f"  {len(e['admitting'])} admit a structure-preserving scaling (3 groups each):"
        )
        for a in e["admitting"]:
            lines.append(f"    {{{', '.join(a['unity'])}}} -> {', '.join(a['groups'])}")
        lines.append(f"  {len(e['refused'])} are refused, each because it would fix an invariant.")
        lines.append(
            f"  rank of achievable parameter changes = {e['rank']}: no diagonal scaling "
            f"reaches fewer than {e['minimum_groups']} groups"
        )
        lines.append(f"  invariants: {', '.join(e['invariants'])}")
    if "T_s" in summary:
        lines.append("== Numeric values (Proposition 1)")
        lines.append(f"  T_s = {summary['T_s']:.6g} s, U_s = {summary['U_s']:.6g} m")
        lines.append("  X_s = (" + ", ".join(f"{v:.6g}" for v in summary["X_s"]) + ")")
        lines.append(
            f"  D* = {summary['Dstar']:.6g}, A* = {summary['Astar']:.6g}, "
            f"P* = {summary['Pstar']:.6g}"
        )
    return "\n".join(lines)
