"""``symhyd locate``: where a physical cylinder sits on the (D*, A*, P*) map."""

from __future__ import annotations

import argparse

from symhyd.commands.model_option import add_model_option
from symhyd.models import DEFAULT

DESCRIPTION = """\
Place a physical cylinder on the map: its groups (D*, A*, P*) and scales (T_s, X_s, U_s);
for each test frequency f* the physical frequency f = f*/T_s, the numerical existence
and the FIT of the linearized model (12) per output at that point (the experiment of
Section IV, input A_u* sin(2 pi f* t*)); a plain verdict. With --results (a sweep file)
also the neighbouring grid points.

Example (Figure 2's cylinder):
  symhyd locate --theta M=14,D=3200,L=0.075,A+=7e-4,A-=5.4e-4,b=5.3e8,C=1.6e-4,P=7e6
"""


def add_parser(sub) -> None:
    from symhyd.cli_options import OPTIONS
    from symhyd.experiment.point import DEFAULT_AMPLITUDE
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
    add_model_option(p, default=DEFAULT)
    p.add_argument(
        "--freq", default=None, help="test frequencies f*, comma-separated (default: the paper's)"
    )
    p.add_argument(
        "--amplitude", type=o["--amplitude"], default=DEFAULT_AMPLITUDE, help="input amplitude A_u*"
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
    from symhyd.identification.adapter import adapter_for
    from symhyd.identification.data import parse_assignments
    from symhyd.identification.locate import locate

    if args.results:  # read before any work, and named by its option
        from symhyd.experiment.store import open_results

        open_results(args.results, "--results").close()
    say = progress_printer(args.quiet)
    adapter = adapter_for(args.model)
    freqs = PAPER_FREQUENCIES
    if args.freq is not None:
        try:
            freqs = [float(f) for f in args.freq.split(",") if f.strip()]
        except ValueError:
            raise ParameterError(f"--freq: {args.freq!r} is not a list of numbers") from None
    res = locate(
        parse_assignments(args.theta, "--theta"),
        model=adapter,
        frequencies=freqs,
        amplitude=args.amplitude,
        fit_threshold=args.fit_threshold,
        results=args.results,
        verdict_outputs=split_names(args.verdict_outputs),
        progress=say,
    )
    print(res.to_json() if args.json else res.text())
    return 0
