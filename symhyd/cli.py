"""Command-line interface: ``symhyd <command> [options]``.

Each command lives in :mod:`symhyd.commands` as a module with ``add_parser(subparsers)``;
heavy imports happen inside the command, so ``symhyd --help`` is fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from symhyd.errors import ParameterError

#: Command name -> module in symhyd.commands. A module that is not there yet is skipped.
COMMANDS = (
    "derive",
    "point",
    "sweep",
    "figures",
    "reproduce",
    "design",
    "codegen",
    "models",
    "tolerance",
    "design_region",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="symhyd",
        description=(
            "Symbolic modeling, structure-preserving nondimensionalization (D*, A*, P*) "
            "and code generation for the nominal hydraulic cylinder."
        ),
    )
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f"symhyd.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"symhyd.commands.{name}":
                continue
            raise
        mod.add_parser(sub)
    return parser


def _version() -> str:
    from symhyd._version import __version__

    return f"symhyd {__version__}"


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        rc = args.func(args)
    except ParameterError as exc:
        # Bad input gets one clear line, not a traceback.
        print(f"symhyd {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"symhyd {args.command}: interrupted", file=sys.stderr)
        return 130
    return int(rc or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
