"""Command-line interface: ``symhyd <command> [options]``.

Each command lives in :mod:`symhyd.commands` as a module with ``add_parser(subparsers)``;
heavy imports happen inside the command, so ``symhyd --help`` is fast.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import os
import re
import signal
import sys

from symhyd.errors import ParameterError
from symhyd.experiment.prewarm import SINGLE_THREAD_ENV
from symhyd.termination import (
    EXIT_TERMINATED,
    Terminated,
    Termination,
    end_descendants,
    quiet_shutdown,
)

__all__ = ["COMMANDS", "Terminated", "build_parser", "main", "one_line"]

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
    "identify",
    "locate",
    "fmu",
    "tolerance",
    "design_region",
    "explore",
)


def command_names() -> list[str]:
    """The commands as typed (``design-region``), in :data:`COMMANDS` order."""
    return [name.replace("_", "-") for name in COMMANDS]


def _suggest(word: str, choices) -> str:
    # Compared without the dashes: "--bogus" is not close to "--out" for sharing them.
    names = {c.lstrip("-"): c for c in choices}
    close = difflib.get_close_matches(word.lstrip("-"), list(names), n=1, cutoff=0.7)
    return f" (did you mean {names[close[0]]}?)" if close else ""


def _first_word_error(argv: list[str]) -> str | None:
    """The one-line error for what comes before the command, or None when it is fine.

    ``symhyd`` takes ``-h``/``--help``/``--version`` (argparse answers those) or a command
    first; anything else gets one line naming it and the allowed commands.
    """
    allowed = ", ".join(command_names())
    if not argv:
        return f"no command given; allowed commands: {allowed}"
    first = argv[0]
    if first == "--version" and len(argv) > 1:
        return f"--version takes nothing after it, got {argv[1]!r}"
    if first in ("-h", "--help", "--version"):
        return None
    if first.startswith("-") and first != "-":
        return (
            f"unknown option {first!r} before the command (options go after it); "
            f"allowed commands: {allowed}"
        )
    if first not in command_names():
        hint = _suggest(first, command_names())
        return f"unknown command {first!r}{hint}; allowed commands: {allowed}"
    return None


class _Parser(argparse.ArgumentParser):
    """argparse with bad input on one line (no usage block), exit code 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The ``symhyd`` parser; ``only``: register that one command (a known name) alone.

    Building one command's parser imports one command module: ``symhyd point`` then pays
    no other command's imports (some import sympy for their defaults).
    """
    parser = _Parser(
        prog="symhyd",
        description=(
            "Symbolic modeling, structure-preserving nondimensionalization (D*, A*, P*) "
            "and code generation of port-Hamiltonian models: the paper's hydraulic cylinder "
            "and any model you declare (--model FILE.py:NAME)."
        ),
    )
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in (only,) if only in COMMANDS else COMMANDS:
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


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line, numbers as users type them (no np.float64(...))."""
    text = " ".join(str(exc).split())
    return re.sub(r"np\.(?:float|int)\d*\(([^()]*)\)", r"\1", text)


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """Run ``symhyd`` with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    ``prog`` renames the command's parser in usage and errors, for scripts that wrap one
    command (``scripts/design_optimization.py``).
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    for var, value in SINGLE_THREAD_ENV.items():
        os.environ.setdefault(var, value)
    bad = _first_word_error(argv)
    if bad is not None:
        print(f"symhyd: error: {bad} (see symhyd --help)", file=sys.stderr)
        return 2
    # The command's module name: "design-region" lives in design_region.py.
    command = argv[0] if argv[0] in command_names() else None
    parser = build_parser(command.replace("-", "_") if command else None)
    if prog is not None and argv:
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        if argv[0] in sub.choices:
            sub.choices[argv[0]].prog = prog
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:
            # Said by the command's parser (``symhyd sweep: error: ...``), not the top one.
            sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
            cmd_parser = sub.choices[args.command]
            cmd_parser.error(_unknown_arguments(extra, cmd_parser))
    except SystemExit as exc:
        # A refused option value (its line is printed): the exit code, as for every other
        # bad input; --help and --version still exit.
        if exc.code == 2:
            return 2
        raise
    # SIGTERM (kill, a batch system, a container stop) behaves like Ctrl-C.
    with Termination(args.command) as termination:
        rc = _run(args, termination)
    if termination.armed:
        # What the unwinding did not end (a figure pool's forkserver, a worker that was
        # being started) ends now: no process outlives a stopped command.
        executors = sys.modules.get("symhyd.experiment.executors")
        if executors is not None:
            try:
                executors.stop_helper_processes()
            except Exception:  # noqa: S110 - what it could not stop ends below
                pass
        end_descendants()
        # Its last line is printed: what the interpreter's shutdown prints after it
        # (a multiprocessing finalizer meeting an ended pool) is teardown, not news.
        quiet_shutdown()
    return rc


def _run(args, termination: Termination) -> int:
    try:
        rc = args.func(args)
    except ParameterError as exc:
        if termination.armed:
            # A check that failed because the run was being stopped (a half-read file).
            return _terminated(args.command)
        # Bad input gets one clear line, not a traceback.
        print(f"symhyd {args.command}: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except Terminated:
        return _terminated(args.command)
    except KeyboardInterrupt:
        if termination.armed:
            return _terminated(args.command)
        print(f"symhyd {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`symhyd derive --json | head`): stop quietly, as a
        # pipeline's writer does, and keep the interpreter's final flush from failing.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except OSError as exc:
        if termination.armed:
            return _terminated(args.command)
        # The file system refused (disk full, permissions changed mid-run): one line.
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        print(
            f"symhyd {args.command}: error:{where} {exc.strerror or one_line(exc)}",
            file=sys.stderr,
        )
        return 2
    except Exception as exc:
        if termination.armed:
            # SIGTERM came, and C code (casadi's callbacks) or a library turned the
            # interrupt into another exception on its way out: still a termination.
            return _terminated(args.command)
        from symhyd.experiment.executors import WorkerLost, WorkerTimeout

        if not isinstance(exc, WorkerTimeout | WorkerLost):
            raise
        print(f"symhyd {args.command}: error: {one_line(exc)}", file=sys.stderr)
        return 1
    if termination.armed:
        # SIGTERM came and a library swallowed it (the command finished anyway): the run
        # was still asked to stop, and says so.
        return _terminated(args.command)
    return int(rc or 0)


def _terminated(command: str) -> int:
    print(f"symhyd {command}: terminated (SIGTERM)", file=sys.stderr, flush=True)
    return EXIT_TERMINATED


def _unknown_arguments(extra: list[str], parser: argparse.ArgumentParser) -> str:
    """One line naming what the command's parser did not take (and the option meant)."""
    first = next((a for a in extra if a.startswith("-") and a not in ("-", "--")), None)
    if first is None:
        return f"unexpected arguments: {' '.join(extra)}"
    flag = first.split("=", 1)[0]
    return f"unknown option {flag!r}{_suggest(flag, parser._option_string_actions)}" + (
        f"; unexpected arguments: {' '.join(extra)}" if len(extra) > 1 else ""
    )


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
