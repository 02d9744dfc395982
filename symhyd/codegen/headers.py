"""The 'this file is generated' header that starts every file in ``generated/``."""

from __future__ import annotations

from symhyd._version import __version__

__all__ = ["GENERATOR_COMMAND", "file_header"]

#: The command that writes ``generated/``.
GENERATOR_COMMAND = "symhyd codegen"


def file_header(comment: str, source_hash: str, tool: str, what: str, sources: tuple) -> str:
    """Return the header block for one generated file.

    Parameters
    ----------
    comment : {"#", "/*"}
        Comment syntax of the file (Python/Makefile or C).
    source_hash : str
        :func:`symhyd.codegen.sources.source_hash` of the expressions.
    tool : str
        What printed the file, with its version (e.g. ``"sympy 1.14.0 NumPyPrinter"``).
    what : str
        One line saying what the file holds.
    sources : tuple of str
        What the file was generated from (:func:`symhyd.codegen.sources.source_lines`).

    Returns
    -------
    str
        Comment lines ending in a newline. They hold no timestamp, so that a rerun
        writes byte-identical files.
    """
    lines = [
        f"GENERATED FILE -- do not edit. Written by `{GENERATOR_COMMAND}` (symhyd {__version__}).",
        what,
        "Generated from " + sources[0],
        *sources[1:],
        f"Source-expression sha256: {source_hash}",
        f"Printed by: {tool}.",
        f"Regenerate with `{GENERATOR_COMMAND}`; `{GENERATOR_COMMAND} --check` fails when stale.",
    ]
    if comment == "#":
        return "".join(f"# {ln}\n" for ln in lines)
    if comment == "/*":
        body = "".join(f" * {ln}\n" for ln in lines)
        return "/*\n" + body + " */\n"
    raise ValueError(f"comment must be '#' or '/*', got {comment!r}")
