"""``symhyd codegen``: write the generated C and numpy code into ``generated/``."""

from __future__ import annotations

import sys
from pathlib import Path


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "codegen",
        help="generate C (casadi) and pure-numpy code from the sympy model",
        description=(
            "Write generated/hydcyl.c, hydcyl.h, Makefile and hydcyl_numpy.py from the sympy "
            "model and its linearization, deterministically (a rerun gives identical bytes). "
            "With --check, regenerate into a temporary folder and exit 1 if the output "
            "folder is stale. With --build, compile the C library with the system compiler."
        ),
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="output folder (default: the repository's generated/)",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 and list the stale files if DIR is not up to date",
    )
    p.add_argument(
        "--build",
        action="store_true",
        help="compile DIR/hydcyl.c into a shared library ($CC or cc; in DIR/build/)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from symhyd.codegen import default_generated_dir
    from symhyd.codegen.build import CodegenBuildError, build_library

    out = args.out if args.out is not None else default_generated_dir()
    if args.check:
        from symhyd.codegen.freshness import stale_files

        stale = stale_files(out)
        if stale:
            print(f"symhyd codegen --check: {out} is stale:", file=sys.stderr)
            for name, why in stale.items():
                print(f"  {name}: {why}", file=sys.stderr)
            print("run `symhyd codegen` and commit the result", file=sys.stderr)
            return 1
        print(f"symhyd codegen --check: {out} is up to date")
    else:
        from symhyd.codegen.files import write_generated
        from symhyd.paths import writable_dir

        writable_dir(out, "--out")
        for name, changed in write_generated(out).items():
            print(f"{'wrote    ' if changed else 'unchanged'} {out / name}")
    if args.build:
        try:
            lib = build_library(out)
        except CodegenBuildError as exc:
            print(f"symhyd codegen: error: {exc}", file=sys.stderr)
            return 1
        print(f"built     {lib}")
    return 0
