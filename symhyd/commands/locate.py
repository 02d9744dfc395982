"""``symhyd locate``: where a physical design sits on its map (the paper's D*A*P*, or any
model's groups)."""

from __future__ import annotations

import argparse

from symhyd.commands.model_option import add_model_option

DESCRIPTION = """\
Place a physical cylinder on the map: its groups (D*, A*, P*) and scales (T_s, X_s, U_s);
for each test frequency f* the physical frequency f = f*/T_s, the numerical existence
and the FIT of the linearized model (12) per output at that point (the experiment of
Section IV, input A_u* sin(2 pi f* t*)); a plain verdict. With --results (a sweep file)
also the neighbouring grid points.

Any model: with --results a file of `symhyd sweep --model M --axis ...` (the model, the
experiment's options and the test frequencies come from it; --model optional), or with
--model FILE.py:NAME and --freq, the point is the card's groups and the experiment the
generic one (FIT of the card's outputs; A_u = A_u* U_s in the driven input's unit).

Example (Figure 2's cylinder):
  symhyd locate --theta M=14,D=3200,L=0.075,A+=7e-4,A-=5.4e-4,b=5.3e8,C=1.6e-4,P=7e6
Example (a user's model on its own map):
  symhyd locate --results two_springs.nc --theta m=2,c=1,k=8,L=0.1,k2=0.8
"""


def add_parser(sub) -> None:
    from symhyd.cli_options import OPTIONS
    from symhyd.experiment.defaults import DEFAULT_AMPLITUDE
    from symhyd.identification.locate import DEFAULT_FIT_THRESHOLD

    o = OPTIONS["locate"]
    p = sub.add_parser(
        "locate",
        help="place a physical theta on the D*A*P* map: groups, scales, f in Hz, FIT, verdict",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--theta", type=o["--theta"], required=True, help="all 8 parameters NAME=VALUE,... (SI)"
    )
    add_model_option(p, default=None, what="a generic sweep file (--results) names its own")
    p.add_argument(
        "--freq", default=None, help="test frequencies f*, comma-separated (default: the paper's)"
    )
    p.add_argument(
        "--amplitude",
        type=o["--amplitude"],
        default=None,
        help=f"input amplitude A_u* (default {DEFAULT_AMPLITUDE:g}; any model: the map's or "
        "the card's)",
    )
    p.add_argument(
        "--fit-threshold",
        type=o["--fit-threshold"],
        default=DEFAULT_FIT_THRESHOLD,
        help="FIT [%%] of the verdict",
    )
    p.add_argument(
        "--results",
        type=o["--results"],
        default=None,
        help="sweep NetCDF file: show neighbouring points",
    )
    p.add_argument(
        "--verdict-outputs",
        type=o["--verdict-outputs"],
        default=None,
        help="outputs the verdict is judged on, e.g. force,s (default: all four)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=run)


def run(args) -> int:
    from symhyd.commands.identify import progress_printer, split_names
    from symhyd.errors import ParameterError
    from symhyd.experiment.grid import PAPER_FREQUENCIES
    from symhyd.identification.data import parse_assignments
    from symhyd.identification.locate import locate
    from symhyd.models import DEFAULT
    from symhyd.numeric.model_access import model_access

    gmap = None
    if args.results:  # read before any work, and named by its option
        from symhyd.design.group_map import GroupMap

        gmap = GroupMap.open(args.results, "--results")
    say = progress_printer(args.quiet)
    freqs = None
    if args.freq is not None:
        try:
            freqs = [float(f) for f in args.freq.split(",") if f.strip()]
        except ValueError:
            raise ParameterError(f"--freq: {args.freq!r} is not a list of numbers") from None
    if (gmap is not None and gmap.is_generic) or _is_file(args.model):
        from symhyd.identification.locate_any import locate_any

        res = locate_any(
            parse_assignments(args.theta, "--theta"),
            results=gmap,
            model=args.model,
            frequencies=freqs,
            amplitude=args.amplitude,
            fit_threshold=args.fit_threshold,
            verdict_outputs=split_names(args.verdict_outputs),
            progress=say,
        )
        print(res.to_json() if args.json else res.text())
        return 0
    adapter = model_access(args.model or DEFAULT)
    res = locate(
        parse_assignments(args.theta, "--theta"),
        model=adapter,
        frequencies=PAPER_FREQUENCIES if freqs is None else freqs,
        amplitude=adapter.card.amplitude if args.amplitude is None else args.amplitude,
        fit_threshold=args.fit_threshold,
        results=args.results,
        verdict_outputs=split_names(args.verdict_outputs),
        progress=say,
    )
    print(res.to_json() if args.json else res.text())
    return 0


def _is_file(model) -> bool:
    from symhyd.models.card import is_file_spec

    return isinstance(model, str) and is_file_spec(model)
