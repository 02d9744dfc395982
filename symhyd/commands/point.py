"""``symhyd point``: the paper's experiment at one point of D*A*P* space."""

from __future__ import annotations

import argparse

from symhyd.commands.model_option import add_model_option
from symhyd.models import DEFAULT

DESCRIPTION = """\
Run the experiment of Section IV at one point (D*, A*, P*) and input frequency f*:
test initial state X_s^-1 x(0), input A_u* sin(2 pi f* t*) with A_u* = 0.01, test
period 5/f*. Reports numerical existence (the root-found escape time t*_e and the face
of Omega crossed) and the FIT of the linearized model for p+*, p-*, f*, s*.

Example (CASE-a, Figure 4(a)):
  symhyd point --dstar 0.0006 --astar 0.5 --pstar 0.07 --freq 0.001 --json
"""


def add_parser(sub) -> None:
    from symhyd.cli_options import OPTIONS
    from symhyd.experiment import defaults as S  # model-free and light (no sympy)

    o = OPTIONS["point"]

    p = sub.add_parser(
        "point",
        help="run the experiment at one (D*, A*, P*, f*): existence, escape time, FIT",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--dstar", type=o["--dstar"], default=None, help="damping D* > 0")
    p.add_argument("--astar", type=o["--astar"], default=None, help="area ratio 0 < A* <= 1")
    p.add_argument("--pstar", type=o["--pstar"], default=None, help="source pressure P* > 0")
    p.add_argument("--freq", type=o["--freq"], required=True, help="input frequency f* > 0")
    p.add_argument(
        "--amplitude",
        type=o["--amplitude"],
        default=None,
        help=f"input amplitude A_u* (default {S.DEFAULT_AMPLITUDE:g}; a user model: its card's)",
    )
    p.add_argument(
        "--periods",
        type=o["--periods"],
        default=S.DEFAULT_PERIODS,
        help=f"test period in input periods (default {S.DEFAULT_PERIODS:g})",
    )
    p.add_argument(
        "--representation",
        choices=S.REPRESENTATIONS,
        default=S.REPRESENTATIONS[0],
        help="simulate (3)(4) at theta_special, or (1)(2) at Figure 2's M, L, A+, b, C",
    )
    p.add_argument(
        "--boundary",
        choices=("closed", "open", "paper"),
        default=S.DEFAULT_BOUNDARY,
        help=f"boundary convention of Omega (READING-NOTES section 3; default {S.DEFAULT_BOUNDARY})",
    )
    p.add_argument("--rtol", type=o["--rtol"], default=None, help="CVODES relative tolerance")
    p.add_argument("--atol", type=o["--atol"], default=None, help="CVODES absolute tolerance")
    p.add_argument(
        "--backend",
        choices=("casadi", "generated"),
        default=S.DEFAULT_BACKEND,
        help="right-hand side: in-process casadi, or the compiled generated code",
    )
    p.add_argument(
        "--method",
        choices=("cvodes", "rosenbrock"),
        default=None,
        help="integrator: casadi's CVODES, or the compiled Rosenbrock Rodas5P (default, for the "
        "paper's cylinder and the --model variants)",
    )
    add_model_option(p)
    p.add_argument(
        "--group",
        type=o["--group"],
        default=None,
        metavar="NAME=VALUE,...",
        help="extra groups of a --model variant, or every group of a --model FILE.py:NAME "
        "(e.g. c=0.1; not given: the card's nominal values); variants: " + _groups_help(),
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _groups_help() -> str:
    from symhyd.paper.experiment.variants import groups_help

    return groups_help()


def _run_variant(args) -> int:
    # A library variant (issue 10): the variants layer runs it with CVODES.
    from symhyd.paper.experiment.variants import parse_groups, run_variant_point

    r = run_variant_point(
        args.model or "cylinder",
        args.dstar,
        args.astar,
        args.pstar,
        args.freq,
        parse_groups(args.group),
        amplitude=args.amplitude,
        periods=args.periods,
        rtol=args.rtol,
        atol=args.atol,
        boundary="open" if args.boundary == "paper" else args.boundary,
        **({} if args.method is None else {"method": args.method}),
    )
    if args.json:
        print(r.to_json())
        return 0
    groups = ", ".join(f"{k}* = {v:g}" for k, v in r.groups.items())
    print(f"{r.model} at (D*, A*, P*) = ({r.Dstar:g}, {r.Astar:g}, {r.Pstar:g}), f* = {r.freq:g}")
    print(f"extra groups: {groups or 'none'}")
    if r.exists:
        print("numerical existence: yes")
    else:
        print(f"numerical existence: no; t*_e = {r.escape_time:.9g} through {r.escape_reason}")
    for k, v in r.as_dict()["fit"].items():
        print(f"  FIT {k:8s} {'undefined' if v is None else f'{v:9.3f}'} %")
    return 0


def _run_card(args) -> int:
    # A model of the user's (FILE.py:NAME): the one experiment on its card's groups.
    from symhyd.commands.model_option import group_values
    from symhyd.errors import ParameterError
    from symhyd.experiment.card_point import run_generic_point
    from symhyd.models import get_card

    given = [f"--{a}" for a in ("dstar", "astar", "pstar") if getattr(args, a) is not None]
    if given:
        raise ParameterError(
            f"{given[0]}: a --model FILE.py:NAME takes its groups by --group NAME=VALUE "
            "(symhyd models FILE.py:NAME lists them)"
        )
    values = group_values(args.group)
    card = get_card(args.model)
    r = run_generic_point(
        card,
        values,
        args.freq,
        periods=args.periods,
        rtol=args.rtol,
        atol=args.atol,
        boundary="open" if args.boundary == "paper" else args.boundary,
        representation=args.representation,
        **({} if args.amplitude is None else {"amplitude": args.amplitude}),
        **({} if args.method is None else {"method": args.method}),
    )
    if args.json:
        print(r.to_json())
        return 0
    groups = ", ".join(f"{k} = {v:g}" for k, v in r.groups.items())
    print(f"{r.model} at {groups or 'no groups'}, f* = {r.freq:g}")
    if r.exists:
        print(f"numerical existence: yes (stays in Omega on [0, {args.periods:g}/f*])")
    elif r.escape_reason is None:
        print(f"numerical existence: no; the integrator failed: {r.message}")
    else:
        print(f"numerical existence: no; t*_e = {r.escape_time:.9g} through {r.escape_reason}")
    print("FIT [%] on [0, T_e]:")
    for k, v in r.as_dict()["fit"].items():
        print(f"  {k:8s} {'undefined' if v is None else f'{v:9.3f}'}")
    print(f"steps {r.steps}, rhs evaluations {r.rhs_evals}")
    return 0


def _require_paper_groups(args) -> None:
    from symhyd.errors import ParameterError

    for a in ("dstar", "astar", "pstar"):
        if getattr(args, a) is None:
            raise ParameterError(
                f"--{a} is required for the paper's cylinder and its variants "
                "(D* > 0, 0 < A* <= 1, P* > 0)"
            )


def run(args) -> int:
    import sys

    from symhyd.experiment import defaults as S
    from symhyd.models.spec import is_file_spec

    if args.model is not None and is_file_spec(args.model):
        return _run_card(args)
    _require_paper_groups(args)
    if args.amplitude is None:
        args.amplitude = S.DEFAULT_AMPLITUDE
    if args.model not in (None, DEFAULT) or args.group:
        return _run_variant(args)
    from symhyd.paper.experiment.point import run_point
    from symhyd.toolchain import BuildError  # also codegen's CodegenBuildError

    try:
        r = run_point(
            args.dstar,
            args.astar,
            args.pstar,
            args.freq,
            amplitude=args.amplitude,
            periods=args.periods,
            representation=args.representation,
            rtol=args.rtol,
            atol=args.atol,
            boundary=args.boundary,
            backend=args.backend,
            method=args.method,
        )
    except BuildError as exc:
        # No compiler or a failed build (generated backend, compiled integrator).
        print(f"symhyd point: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(r.to_json())
        return 0
    print(f"point (D*, A*, P*) = ({r.Dstar:g}, {r.Astar:g}, {r.Pstar:g}), f* = {r.freq:g}")
    if r.exists:
        print(f"numerical existence: yes (stays in Omega on [0, {args.periods:g}/f*])")
    else:
        print(f"numerical existence: no; t*_e = {r.escape_time:.9g} through {r.escape_reason}")
    if r.status == "integrator_failure":
        print(f"integrator failure: {r.message}")
    print("FIT [%] on [0, T_e]:")
    for k, v in r.as_dict()["fit"].items():
        print(f"  {k:8s} {'undefined' if v is None else f'{v:9.3f}'}")
    print(f"steps {r.steps}, rhs evaluations {r.rhs_evals}, wall time {r.wall_time * 1e3:.2f} ms")
    return 0
