"""``symhyd derive``: the named scalings, their verdicts and the enumeration."""

from __future__ import annotations

import argparse
import json

from symhyd.commands.model_option import add_model_option

DESCRIPTION = """\
Derive and check the scalings of the nominal model: Proposition 1 (unity M, A+, L, b, C),
Example 1 (as printed) and Example 2 (unity M, L, C, P). For each: T, X, U, the
nondimensional groups and the structure-preservation verdict (with the failing
equation and term where it fails). Then the enumeration of all 5-parameter unity sets
and the rank argument for the minimum number of groups.
"""


def add_parser(sub) -> None:
    from symhyd.cli_options import OPTIONS

    o = OPTIONS["derive"]
    p = sub.add_parser(
        "derive",
        help="derive T, X, U and the groups (D*, A*, P*); prove/refute structure preservation",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument(
        "--theta",
        type=o["--theta"],
        metavar="THETA",
        help="physical parameters, 8 SI numbers M,D,L,A+,A-,b,C,P or name=value with units "
        "(e.g. Figure 2: 14,3200,0.075,7e-4,5.4e-4,5.3e8,1.6e-4,7e6 or "
        "'M=14 kg,D=3200 N*s/m,L=75 mm,A+=7 cm^2,A-=5.4 cm^2,b=5300 bar,C=1.6e-4,P=70 bar'); "
        "adds numeric T_s, U_s, X_s, D*, A*, P*",
    )
    p.add_argument(
        "--no-enumeration", action="store_true", help="skip the 56-set enumeration (about 7 s)"
    )
    add_model_option(
        p,
        what="then --theta is NAME=VALUE,... in SI units and the enumeration (cached on disk) "
        "can take minutes for a large model",
    )
    p.add_argument(
        "--unity",
        type=o["--unity"],
        metavar="NAME,...",
        help="with --model: the parameters made unity (default Proposition 1's M,L,A+,b,C)",
    )
    p.set_defaults(func=run)


def parse_named_theta(text: str, model) -> dict[str, float]:
    """``M=14,D=3200,...`` (SI numbers) -> validated mapping by name (all parameters)."""
    from symhyd.validation import name_value_pairs

    example = ",".join(f"{n}=..." for n in model.parameter_names[:2])
    out = name_value_pairs(text, "--theta", example)
    return dict(zip(model.parameter_names, model.theta_values(out), strict=True))


def _model_symbolic(model, unity, enumeration: bool) -> dict:
    # Plain data + sympy expressions (picklable): the disk cache keeps it between runs.
    from symhyd.symbolic import groups, scaling

    out: dict = {"unity": list(unity)}
    try:
        sc = scaling.derive_scaling(model, unity)
    except scaling.ScalingNotFound as exc:
        out["structure_preserving"] = {"preserved": False, "reason": str(exc)}
        sc = None
    if sc is not None:
        out["exprs"] = {"T": sc.T, "X": tuple(sc.X), "U": tuple(sc.U), "theta": sc.theta_special}
        out["structure_preserving"] = sc.check().as_dict()
    rank = groups.minimum_group_count(model)
    out["rank"], out["minimum_groups"] = int(rank.rank), int(rank.min_groups)
    if enumeration:
        out["enumeration"] = groups.enumeration_summary(groups.enumerate_unity_sets(model))
    return out


def model_derivation(model, unity=None, theta=None, enumeration: bool = True) -> dict:
    """What ``symhyd derive --model NAME`` prints, as a JSON-ready dict.

    Parameters
    ----------
    model : PortHamiltonianModel or ModelCard
    unity : sequence of str, optional
        Parameters made unity (default: the model card's, e.g. Proposition 1's for the
        cylinder, or one derived for a model whose card gives none).
    theta : mapping name -> float, optional
        Physical values: adds a ``value`` to every scale and θ_special entry.
    enumeration : bool
        Include every unity set of the rank's size (cached on disk per model).

    Returns
    -------
    dict
        ``model``, ``unity``, ``scales`` (T, X per state, U per input: expression and value),
        ``theta_special`` (name -> expression and value), ``structure_preserving``
        (verdict, failing equation and term), ``rank``, ``minimum_groups``, ``enumeration``.
    """
    import sympy as sp

    from symhyd.cache import cached, model_fingerprint
    from symhyd.models import card_of

    card = card_of(model)
    model = card.model
    unity = tuple(card.unity_set() if unity is None else unity)
    sym = cached(
        "derive_model",
        (model_fingerprint(model), unity, enumeration),
        lambda: _model_symbolic(model, unity, enumeration),
    )
    subs = None if theta is None else {model.params[k]: v for k, v in theta.items()}

    def entry(expr):
        d = {"expression": str(expr)}
        if subs is not None:
            d["value"] = float(sp.sympify(expr).subs(subs))
        return d

    out = {"model": model.name, **{k: v for k, v in sym.items() if k != "exprs"}}
    ex = sym.get("exprs")
    if ex is not None:
        out["scales"] = {
            "T": entry(ex["T"]),
            "X": {n: entry(x) for n, x in zip(model.state_names, ex["X"], strict=True)},
            "U": {n: entry(u) for n, u in zip(model.input_names, ex["U"], strict=True)},
        }
        out["theta_special"] = {k: entry(v) for k, v in ex["theta"].items()}
    if theta is not None:
        out["theta"] = dict(theta)
    return out


def _run_model(args) -> int:
    from symhyd.models import get_card

    card = get_card(args.model)
    model = card.model
    unity = None
    if args.unity:
        unity = [u.strip() for u in args.unity.split(",") if u.strip()]
        from symhyd.symbolic.scaling import unity_names

        unity = unity_names(model, unity)  # unknown names: one clear line
        from symhyd.errors import ParameterError
        from symhyd.symbolic.groups import minimum_group_count

        need = minimum_group_count(model).rank  # as many unity parameters as the rank
        if len(unity) != need:
            raise ParameterError(
                f"--unity: model {args.model or card.model.name!r} needs exactly {need} "
                "parameters made unity "
                f"(the rank of its dimensions), got {len(unity)} ({', '.join(unity)})"
            )
    theta = parse_named_theta(args.theta, model) if args.theta else None
    out = model_derivation(card, unity, theta, enumeration=not args.no_enumeration)
    out["model"] = args.model  # the registry name the user typed
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"== {args.model}  (unity {', '.join(out['unity'])})")
    chk = out["structure_preserving"]
    print(f"  structure preserving: {'YES' if chk['preserved'] else 'NO'}")
    if not chk["preserved"]:
        print(f"    {chk.get('failing_term') or ''} {chk.get('reason') or ''}".rstrip())
    for k, v in out.get("theta_special", {}).items():
        val = f" = {v['value']:.6g}" if "value" in v else ""
        print(f"  {k}: {v['expression']}{val}")
    print(f"  minimum groups: {out['minimum_groups']} (rank {out['rank']})")
    if "enumeration" in out:
        e = out["enumeration"]
        print(f"  unity sets: {len(e['admitting'])} of {e['subsets']} admit a scaling")
    return 0


def run(args) -> int:
    from symhyd.validation import about

    # --theta is the one input without its own option name in the parsers' messages.
    with about("--theta"):
        if args.model or args.unity:
            return _run_model(args)
        # Without --model: the paper's own derivation (its three scalings, Section III).
        from symhyd.paper import derivation

        theta = derivation.parse_theta(args.theta) if args.theta else None
    summary = derivation.derivation_summary(theta, enumeration=not args.no_enumeration)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(derivation.summary_text(summary))
    return 0
