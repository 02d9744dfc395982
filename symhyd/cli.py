"""Command-line interface: ``symhyd <command> [options]``.

Each command lives in :mod:`symhyd.commands` as a module with ``add_parser(subparsers)``;
heavy imports happen inside the command, so ``symhyd --help`` is fast.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import signal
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
    "identify",
    "locate",
    "fmu",
    "tolerance",
    "design_region",
    "explore",
)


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


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that it unwinds like Ctrl-C (checkpoints kept,
    child processes ended)."""


#: Seconds a command has after SIGTERM to unwind (checkpoints, child processes) before the
#: process exits regardless: C code (IPOPT, CVODES) can swallow the KeyboardInterrupt and
#: carry on, as ``design --starts 300`` did for minutes.
TERMINATE_GRACE_S = 3.0


def _hard_exit_later(command: str) -> None:
    import threading

    def stop():
        print(
            f"symhyd {command}: terminated (SIGTERM; did not unwind within "
            f"{TERMINATE_GRACE_S:g} s)",
            file=sys.stderr,
            flush=True,
        )
        os._exit(128 + signal.SIGTERM)

    t = threading.Timer(TERMINATE_GRACE_S, stop)
    t.daemon = True
    t.start()


def _terminator(command: str):
    def _raise_terminated(signum, frame):
        if not getattr(_raise_terminated, "armed", False):
            _raise_terminated.armed = True
            _hard_exit_later(command)
        raise Terminated()

    return _raise_terminated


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
    # The command's module name: "design-region" lives in design_region.py.
    parser = build_parser(argv[0].replace("-", "_") if argv else None)
    if prog is not None and argv:
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        if argv[0] in sub.choices:
            sub.choices[argv[0]].prog = prog
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:
            # Said by the command's parser (``symhyd sweep: error: ...``), not the top one.
            sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
            sub.choices[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as exc:
        # A refused option value (its line is printed): the exit code, as for every other
        # bad input; --help and --version still exit.
        if exc.code == 2:
            return 2
        raise
    # SIGTERM (kill, a batch system, a container stop) behaves like Ctrl-C.
    terminator = _terminator(args.command)
    previous = signal.signal(signal.SIGTERM, terminator)
    try:
        rc = args.func(args)
    except ParameterError as exc:
        # Bad input gets one clear line, not a traceback.
        print(f"symhyd {args.command}: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"symhyd {args.command}: terminated (SIGTERM)", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print(f"symhyd {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`symhyd derive --json | head`): stop quietly, as a
        # pipeline's writer does, and keep the interpreter's final flush from failing.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except OSError as exc:
        # The file system refused (disk full, permissions changed mid-run): one line.
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        print(
            f"symhyd {args.command}: error:{where} {exc.strerror or one_line(exc)}",
            file=sys.stderr,
        )
        return 2
    except Exception as exc:
        if getattr(terminator, "armed", False):
            # SIGTERM came, and C code (casadi's callbacks) or a library turned the
            # interrupt into another exception on its way out: still a termination.
            print(f"symhyd {args.command}: terminated (SIGTERM)", file=sys.stderr)
            return 128 + signal.SIGTERM
        from symhyd.experiment.executors import WorkerLost, WorkerTimeout

        if not isinstance(exc, WorkerTimeout | WorkerLost):
            raise
        print(f"symhyd {args.command}: error: {one_line(exc)}", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)
    return int(rc or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
