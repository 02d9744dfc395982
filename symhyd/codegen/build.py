"""Compile ``generated/hydcyl.c`` into a shared library with the system C compiler.

A library is named after the sha256 of what it was built from (the C source, the
compiler and the flags): ``libhydcyl-<hash>.so``. A library whose name matches the
current source is therefore never stale, and a stale one is never picked up: when the
source changes, the expected name changes and the library is rebuilt. A failed build
raises :class:`CodegenBuildError` with the command and the compiler's message; there
is no fallback to an older binary.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
from pathlib import Path

from symhyd.codegen.c_backend import C_PREFIX, C_SOURCE_NAME

__all__ = [
    "CFLAGS",
    "LDLIBS",
    "CodegenBuildError",
    "build_library",
    "default_build_dir",
    "default_compiler",
    "library_path",
]

#: Compiler flags of the Python build step and of the generated Makefile. No
#: -march=native: the library must give the same numbers on every machine.
CFLAGS: tuple[str, ...] = ("-O2", "-fPIC")
#: Flags that make a shared library, and the libraries to link.
SHARED_FLAGS: tuple[str, ...] = ("-shared",)
LDLIBS: tuple[str, ...] = ("-lm",)


class CodegenBuildError(RuntimeError):
    """The generated C code could not be compiled (or is missing)."""


def default_compiler() -> str:
    """The C compiler: ``$CC`` if set, else ``cc``."""
    return os.environ.get("CC") or "cc"


def default_build_dir(generated_dir: Path) -> Path:
    """Where libraries are built: ``$SYMHYD_BUILD_DIR``, else ``<generated_dir>/build``.

    ``build/`` folders are git-ignored, so binaries never get committed.
    """
    env = os.environ.get("SYMHYD_BUILD_DIR")
    return Path(env) if env else Path(generated_dir) / "build"


def _command(compiler: str, source: Path, target: Path) -> list[str]:
    return [compiler, *CFLAGS, *SHARED_FLAGS, "-o", str(target), str(source), *LDLIBS]


def library_path(
    generated_dir: Path, build_dir: Path | None = None, compiler: str | None = None
) -> Path:
    """Path of the library that matches the current ``hydcyl.c`` (it may not exist yet).

    Parameters
    ----------
    generated_dir : Path
        Folder that holds ``hydcyl.c``.
    build_dir : Path, optional
        Default :func:`default_build_dir`.
    compiler : str, optional
        Default :func:`default_compiler`.

    Returns
    -------
    Path
        ``<build_dir>/libhydcyl-<16 hex digits>.so``.
    """
    generated_dir = Path(generated_dir)
    source = generated_dir / C_SOURCE_NAME
    if not source.is_file():
        raise CodegenBuildError(
            f"{source} does not exist: run `symhyd codegen` to generate the C code first"
        )
    compiler = compiler or default_compiler()
    h = hashlib.sha256(source.read_bytes())
    # The command (minus paths) is part of the identity: other flags, other binary.
    h.update(" ".join(_command(compiler, Path("SRC"), Path("LIB"))).encode())
    build_dir = Path(build_dir) if build_dir is not None else default_build_dir(generated_dir)
    return build_dir / f"lib{C_PREFIX}-{h.hexdigest()[:16]}.so"


def build_library(
    generated_dir: Path,
    build_dir: Path | None = None,
    compiler: str | None = None,
    force: bool = False,
) -> Path:
    """Compile ``hydcyl.c`` into a shared library, unless the matching one exists.

    Parameters
    ----------
    generated_dir : Path
        Folder that holds ``hydcyl.c`` (normally ``generated/``).
    build_dir : Path, optional
        Output folder; default :func:`default_build_dir`.
    compiler : str, optional
        C compiler command; default ``$CC`` or ``cc``.
    force : bool
        Rebuild even if the matching library exists.

    Returns
    -------
    Path
        The shared library, named after the hash of its source and build command.

    Raises
    ------
    CodegenBuildError
        If ``hydcyl.c`` is missing, the compiler is not found, or compiling fails
        (the message holds the command and the compiler's output).
    """
    generated_dir = Path(generated_dir)
    compiler = compiler or default_compiler()
    target = library_path(generated_dir, build_dir, compiler)
    if target.is_file() and not force:
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    # Build next to the target and rename: concurrent builds never see a half-written file.
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    cmd = _command(compiler, generated_dir / C_SOURCE_NAME, tmp)
    if shutil.which(compiler) is None:
        raise CodegenBuildError(
            f"C compiler {compiler!r} not found: install a C compiler or set $CC"
        )
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except (OSError, subprocess.SubprocessError) as exc:
        tmp.unlink(missing_ok=True)
        raise CodegenBuildError(f"could not run the C compiler: {' '.join(cmd)}: {exc}") from None
    if proc.returncode != 0 or not tmp.is_file():
        tmp.unlink(missing_ok=True)
        msg = (proc.stderr or proc.stdout or "").strip()
        raise CodegenBuildError(
            f"compiling {generated_dir / C_SOURCE_NAME} failed (exit code {proc.returncode}); "
            f"no library was built and none is used.\ncommand: {' '.join(cmd)}"
            + (f"\n{msg}" if msg else "")
        )
    os.replace(tmp, target)
    for old in target.parent.glob(f"lib{C_PREFIX}-*.so"):
        if old != target:
            old.unlink(missing_ok=True)
    return target
