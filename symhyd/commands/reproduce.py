"""``symhyd reproduce``: the paper's Sections III-IV end to end, with a report."""

from __future__ import annotations

import argparse

from symhyd.report.steps import steps_help

DESCRIPTION = f"""\
Reproduce the paper end to end and write a report (the log numbers the same steps):

{steps_help()}

Output (in --out): report.md, figures/, results.nc, results-original.nc,
results-open-boundary.nc (the A* = 0.5 slice, open boundary), table1.{{json,md}},
findings.json, summary.json. Rerunning reuses the sweep results already there; an
unreadable (truncated) results file is moved aside to <name>.unreadable and recomputed.
"""


def add_parser(subparsers) -> argparse.ArgumentParser:
    from symhyd.cli_options import OPTIONS

    o = OPTIONS["reproduce"]
    p = subparsers.add_parser(
        "reproduce",
        help="reproduce Sections III-IV (scalings, Theorem 1, sweep, Figures 3-5, Table I) with a report",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--out",
        type=o["--out"],
        default="symhyd-output",
        help="output directory (default ./symhyd-output)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="small 3x3x3 grid instead of the paper's 11x11x11 (a first look)",
    )
    p.add_argument(
        "--workers",
        type=o["--workers"],
        help="local worker processes for the sweep and the figures (default: all cores)",
    )
    p.add_argument(
        "--resume",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="reuse sweep results already in --out (default: --resume)",
    )
    p.add_argument(
        "--no-original",
        action="store_true",
        help="skip the original-representation sweep (no Table I)",
    )
    p.add_argument(
        "--models",
        action="store_true",
        help="add the section on Remark 1's library models: groups, verdicts, small sweeps "
        "per model (variants/; a few minutes)",
    )
    p.add_argument("--no-progress", action="store_true", help="hide progress bars")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from symhyd.paths import writable_dir
    from symhyd.report.reproduce import reproduce

    args.out = writable_dir(args.out, "--out")
    path = reproduce(
        args.out,
        quick=args.quick,
        workers=args.workers,
        progress=not args.no_progress,
        resume=args.resume,
        original=not args.no_original,
        models=args.models,
    )
    print(f"report: {path}")
    print(f"explore the map in the browser: symhyd explore {args.out / 'results.nc'}")
    return 0
