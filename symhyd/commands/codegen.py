"""``symhyd codegen``: write a model's generated C and numpy code (the cylinder: ``generated/``)."""

from __future__ import annotations

import sys
from pathlib import Path

from symhyd.commands.model_option import add_model_option


def add_parser(subparsers) -> None:
    from symhyd.cli_options import OPTIONS

    p = subparsers.add_parser(
        "codegen",
        help="generate C (casadi) and pure-numpy code from a sympy model",
        description=(
            "Write <prefix>.c, <prefix>.h, Makefile and <prefix>_numpy.py from the sympy model "
            "and its linearization, deterministically (a rerun gives identical bytes). The "
            "library cylinder (default) writes generated/hydcyl.*. With --check, regenerate "
            "into a temporary folder and exit 1 if the output folder is stale. With --build, "
            "compile the C library with the system compiler."
        ),
    )
    add_model_option(p)
    p.add_argument(
        "--out",
        type=OPTIONS["codegen"]["--out"],
        default=None,
        metavar="DIR",
        help="output folder (default: the repository's generated/ for the cylinder; "
        "required for other models)",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 and list the stale files if DIR is not up to date",
    )
    p.add_argument(
        "--build",
        action="store_true",
        help="compile DIR/<prefix>.c into a shared library ($CC or cc; in DIR/build/)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from symhyd.codegen import default_generated_dir
    from symhyd.codegen.build import CodegenBuildError, build_library
    from symhyd.codegen.sources import c_prefix
    from symhyd.errors import ParameterError
    from symhyd.models import DEFAULT, resolve

    model = resolve(args.model)
    prefix = c_prefix(model)
    if args.out is None and args.model not in (None, DEFAULT):
        raise ParameterError(f"--out: give the output folder for model {model.name!r}")
    out = Path(args.out) if args.out is not None else default_generated_dir()
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out {out} is not a folder")
    if args.check:
        from symhyd.codegen.freshness import stale_files

        stale = stale_files(out, model)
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
        try:
            changed = write_generated(out, model)
        except OSError as exc:
            raise ParameterError(f"--out {out} cannot be written: {exc.strerror or exc}") from None
        for name, was_written in changed.items():
            print(f"{'wrote    ' if was_written else 'unchanged'} {out / name}")
    if args.build:
        try:
            lib = build_library(out, prefix=prefix)
        except CodegenBuildError as exc:
            print(f"symhyd codegen: error: {exc}", file=sys.stderr)
            return 1
        print(f"built     {lib}")
    return 0
