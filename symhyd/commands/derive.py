"""``symhyd derive``: the named scalings, their verdicts and the enumeration."""

from __future__ import annotations

import argparse
import json

DESCRIPTION = """\
Derive and check the scalings of the nominal model: Proposition 1 (unity M, A+, L, b, C),
Example 1 (as printed) and Example 2 (unity M, L, C, P). For each: T, X, U, the
nondimensional groups and the structure-preservation verdict (with the failing
equation and term where it fails). Then the enumeration of all 5-parameter unity sets
and the rank argument for the minimum number of groups.
"""


def add_parser(sub) -> None:
    p = sub.add_parser(
        "derive",
        help="derive T, X, U and the groups (D*, A*, P*); prove/refute structure preservation",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument(
        "--theta",
        metavar="THETA",
        help="physical parameters, 8 SI numbers M,D,L,A+,A-,b,C,P or name=value with units "
        "(e.g. Figure 2: 14,3200,0.075,7e-4,5.4e-4,5.3e8,1.6e-4,7e6 or "
        "'M=14 kg,D=3200 N*s/m,L=75 mm,A+=7 cm^2,A-=5.4 cm^2,b=5300 bar,C=1.6e-4,P=70 bar'); "
        "adds numeric T_s, U_s, X_s, D*, A*, P*",
    )
    p.add_argument(
        "--no-enumeration", action="store_true", help="skip the 56-set enumeration (about 7 s)"
    )
    p.set_defaults(func=run)


def parse_theta(text: str) -> tuple[float, ...]:
    """Parse ``M,D,L,A+,A-,b,C,P`` (SI) or ``M=14 kg,L=75 mm,...`` (units, via pint);
    errors name the offending parameter."""
    from symhyd.quantities import theta_with_units

    return theta_with_units(text)


def derivation_summary(theta=None, enumeration: bool = True) -> dict:
    """Everything ``symhyd derive`` prints, as a JSON-ready dict."""
    from symhyd.symbolic import scaling

    out: dict = {"scalings": []}
    for sc in (scaling.proposition1(), scaling.example1(), scaling.example2()):
        chk = sc.check()
        d = sc.as_dict()
        d["structure_preserving"] = chk.as_dict()
        out["scalings"].append(d)
    if enumeration:
        res = scaling.enumerate_unity_sets()
        rank = scaling.minimum_group_count()
        out["enumeration"] = {
            "subsets": len(res),
            "admitting": [
                {"unity": list(r.unity), "groups": list(r.groups)} for r in res if r.admits
            ],
            "refused": [{"unity": list(r.unity), "reason": r.reason} for r in res if not r.admits],
            "rank": rank.rank,
            "minimum_groups": rank.min_groups,
            "invariants": [str(g) for g in scaling.invariant_groups()],
        }
    if theta is not None:
        num = scaling.numeric_scales(theta)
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


def _print_text(summary: dict) -> None:
    for sc in summary["scalings"]:
        chk = sc["structure_preserving"]
        print(f"== {sc['name']}" + (f"  (unity {', '.join(sc['unity'])})" if sc["unity"] else ""))
        print(f"  T = {sc['T']}")
        for lab, x in zip(("s", "p_m", "p+", "p-"), sc["X"], strict=True):
            print(f"  X[{lab}] = {x}")
        print(f"  U = {sc['U']}")
        print("  groups: " + ", ".join(f"{k} = {v}" for k, v in sc["groups"].items()))
        if chk["preserved"]:
            ts = ", ".join(f"{k}={v}" for k, v in chk["theta_special"].items())
            print(f"  structure preserving: YES, theta_special = ({ts})")
            print(f"  energy scale E = {chk['energy_scale']}  (H* = H(X x*)/E)")
        else:
            print(f"  structure preserving: NO, fails in the {chk['failing_equation']}")
            print(f"    term: {chk['failing_term']}")
            print(f"    reason: {chk['reason']}")
    if "enumeration" in summary:
        e = summary["enumeration"]
        print(f"== Enumeration of the {e['subsets']} unity sets of 5 parameters")
        print(f"  {len(e['admitting'])} admit a structure-preserving scaling (3 groups each):")
        for a in e["admitting"]:
            print(f"    {{{', '.join(a['unity'])}}} -> {', '.join(a['groups'])}")
        print(f"  {len(e['refused'])} are refused, each because it would fix an invariant.")
        print(
            f"  rank of achievable parameter changes = {e['rank']}: no diagonal scaling "
            f"reaches fewer than {e['minimum_groups']} groups"
        )
        print(f"  invariants: {', '.join(e['invariants'])}")
    if "T_s" in summary:
        print("== Numeric values (Proposition 1)")
        print(f"  T_s = {summary['T_s']:.6g} s, U_s = {summary['U_s']:.6g} m")
        print("  X_s = (" + ", ".join(f"{v:.6g}" for v in summary["X_s"]) + ")")
        print(
            f"  D* = {summary['Dstar']:.6g}, A* = {summary['Astar']:.6g}, "
            f"P* = {summary['Pstar']:.6g}"
        )


def run(args) -> int:
    theta = parse_theta(args.theta) if args.theta else None
    summary = derivation_summary(theta, enumeration=not args.no_enumeration)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        _print_text(summary)
    return 0
