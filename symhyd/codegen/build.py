"""Compile a generated ``<prefix>.c`` into a shared library (through :mod:`symhyd.toolchain`).

A library is named after the sha256 of what it was built from (the C source, the
compiler and the flags): ``lib<prefix>-<hash>.so``. A library whose name matches the
current source is therefore never stale, and a stale one is never picked up: when the
source changes, the expected name changes and the library is rebuilt. A failed build
raises :class:`CodegenBuildError` with the command and the compiler's message; there
is no fallback to an older binary.
"""

from __future__ import annotations

import os
from pathlib import Path

from symhyd import toolchain
from symhyd.codegen.c_backend import C_PREFIX
from symhyd.toolchain import CFLAGS, LDLIBS, SHARED_FLAGS

__all__ = [
    "CFLAGS",
    "LDLIBS",
    "SHARED_FLAGS",
    "CodegenBuildError",
    "build_library",
    "default_build_dir",
    "default_compiler",
    "library_path",
]

default_compiler = toolchain.default_compiler


class CodegenBuildError(toolchain.BuildError):
    """The generated C code could not be compiled (or is missing)."""


def default_build_dir(generated_dir: Path) -> Path:
    """Where libraries are built: ``$SYMHYD_BUILD_DIR``, else ``<generated_dir>/build``.

    ``build/`` folders are git-ignored, so binaries never get committed.
    """
    env = os.environ.get("SYMHYD_BUILD_DIR")
    return Path(env) if env else Path(generated_dir) / "build"


def _source(generated_dir: Path, prefix: str) -> str:
    source = Path(generated_dir) / f"{prefix}.c"
    if not source.is_file():
        raise CodegenBuildError(
            f"{source} does not exist: run `symhyd codegen` (or generate_code) first"
        )
    return source.read_text()


def library_path(
    generated_dir: Path,
    build_dir: Path | None = None,
    compiler: str | None = None,
    prefix: str = C_PREFIX,
) -> Path:
    """Path of the library that matches the current ``<prefix>.c`` (it may not exist yet).

    Returns
    -------
    Path
        ``<build_dir>/lib<prefix>-<16 hex digits>.so``.
    """
    text = _source(generated_dir, prefix)
    build_dir = Path(build_dir) if build_dir is not None else default_build_dir(generated_dir)
    return build_dir / toolchain.library_name(text, prefix, compiler)


def build_library(
    generated_dir: Path,
    build_dir: Path | None = None,
    compiler: str | None = None,
    force: bool = False,
    prefix: str = C_PREFIX,
) -> Path:
    """Compile ``<prefix>.c`` into a shared library, unless the matching one exists.

    Parameters
    ----------
    generated_dir : Path
        Folder that holds ``<prefix>.c`` (the cylinder's: ``generated/``).
    build_dir : Path, optional
        Output folder; default :func:`default_build_dir`.
    compiler : str, optional
        C compiler command; default ``$CC`` or ``cc``.
    force : bool
        Rebuild even if the matching library exists.
    prefix : str
        File prefix (default the cylinder's ``hydcyl``).

    Returns
    -------
    Path
        The shared library, named after the hash of its source and build command.

    Raises
    ------
    CodegenBuildError
        If the source is missing, the compiler is not found, or compiling fails (the
        message holds the command and the compiler's output).
    """
    text = _source(generated_dir, prefix)
    build_dir = Path(build_dir) if build_dir is not None else default_build_dir(generated_dir)
    target = library_path(generated_dir, build_dir, compiler, prefix)
    if force:
        target.unlink(missing_ok=True)
    return toolchain.compile_shared(
        text,
        prefix,
        build_dir,
        compiler,
        error=CodegenBuildError,
        what=f"{Path(generated_dir) / f'{prefix}.c'}",
    )
