"""Generated code: C (casadi CodeGenerator) and pure numpy (sympy printers).

``symhyd codegen`` writes into ``generated/``:

- ``hydcyl.c``, ``hydcyl.h``: the C library (``hydcyl_rhs``, ``hydcyl_rhs_jacobian``,
  ``hydcyl_outputs``, ``hydcyl_port_output``, ``hydcyl_linearized_A`` ... ``_D``,
  ``hydcyl_tf_gain``), and a ``Makefile``;
- ``hydcyl_numpy.py``: the same functions in pure numpy (``import generated.hydcyl_numpy``);
- ``__init__.py``: makes ``generated`` a package.

All of it is derived from :func:`symhyd.models.hydraulic_cylinder.model.nominal_model` and
:func:`symhyd.symbolic.linearization.linearized_model` (see :mod:`symhyd.codegen.sources`), and
is written deterministically, so ``symhyd codegen --check`` can compare bytes.

Public API
----------
:func:`write_generated`, :func:`generated_files`, :func:`stale_files`,
:func:`build_library`, :func:`load_generated_function`, :func:`load_generated_rhs`,
:func:`default_generated_dir`, :func:`source_hash`, :class:`CodegenBuildError`,
:class:`CodegenStaleError`.

Submodules import sympy and casadi lazily where they can; importing this package is cheap.
"""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path

__all__ = [
    "CodegenBuildError",
    "CodegenStaleError",
    "build_library",
    "default_generated_dir",
    "generated_files",
    "load_generated_function",
    "load_generated_rhs",
    "source_hash",
    "stale_files",
    "write_generated",
]


class CodegenStaleError(RuntimeError):
    """The generated code was generated from other model expressions than the current ones."""


def default_generated_dir() -> Path:
    """The ``generated/`` folder next to the ``symhyd`` package (the repository's one).

    Returns
    -------
    Path
        ``<repo>/generated`` if it exists, else ``./generated``.
    """
    repo = Path(__file__).resolve().parents[2] / "generated"
    return repo if repo.is_dir() else Path("generated").resolve()


def __getattr__(name):
    # Lazy re-exports: `symhyd.codegen` is importable without building any expression.
    if name in ("generated_files", "write_generated"):
        from symhyd.codegen import files

        return getattr(files, name)
    if name == "stale_files":
        from symhyd.codegen.freshness import stale_files

        return stale_files
    if name in ("build_library", "CodegenBuildError"):
        from symhyd.codegen import build

        return getattr(build, name)
    if name == "source_hash":
        from symhyd.codegen.sources import source_hash

        return source_hash
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_HASH_RE = re.compile(rb"Source-expression sha256: ([0-9a-f]{64})")


def _recorded_hash(path: Path) -> str | None:
    m = _HASH_RE.search(path.read_bytes()[:4096])
    return m.group(1).decode() if m else None


@cache
def _external(c_symbol: str, library: str):
    import casadi as ca

    return ca.external(c_symbol, library)


def load_generated_function(
    name: str = "rhs",
    generated_dir: Path | None = None,
    build_dir: Path | None = None,
    check_source: bool = True,
):
    """Load one compiled generated function as a casadi Function (``casadi.external``).

    The library is built on demand with :func:`build_library` (the system C compiler);
    a library that does not match ``hydcyl.c`` is never used.

    Parameters
    ----------
    name : str
        Function name without the ``hydcyl_`` prefix: ``"rhs"``, ``"rhs_jacobian"``,
        ``"outputs"``, ``"port_output"``, ``"linearized_A"`` ... ``"linearized_D"``,
        ``"tf_gain"``.
    generated_dir : Path, optional
        Folder with ``hydcyl.c``; default :func:`default_generated_dir`.
    build_dir : Path, optional
        Where the library is built; default ``<generated_dir>/build``.
    check_source : bool, default True
        Refuse (``CodegenStaleError``) a ``hydcyl.c`` whose recorded source hash is not
        the current model's :func:`source_hash` (run ``symhyd codegen`` then).

    Returns
    -------
    casadi.Function
        Same inputs and outputs (names, shapes) as the in-process Function.

    Raises
    ------
    CodegenBuildError
        If compiling fails.
    CodegenStaleError
        If ``hydcyl.c`` is stale with respect to the model.
    """
    from symhyd.codegen.build import build_library
    from symhyd.codegen.c_backend import C_SOURCE_NAME, c_name
    from symhyd.codegen.sources import codegen_specs, source_hash

    names = [s.name for s in codegen_specs()]
    if name not in names:
        raise ValueError(f"name must be one of {names}, got {name!r}")
    gdir = Path(generated_dir) if generated_dir is not None else default_generated_dir()
    source = gdir / C_SOURCE_NAME
    if check_source and source.is_file():
        recorded, current = _recorded_hash(source), source_hash()
        if recorded != current:
            raise CodegenStaleError(
                f"{source} was generated from other model expressions "
                f"(source hash {recorded}, current {current}); run `symhyd codegen`"
            )
    lib = build_library(gdir, build_dir)
    return _external(c_name(name), str(lib))


def load_generated_rhs(generated_dir: Path | None = None, build_dir: Path | None = None):
    """The compiled generated right-hand side as a casadi Function.

    Drop-in for the in-process rhs Function of :mod:`symhyd.numeric.functions`: inputs
    ``x`` (4), ``u`` (1), ``theta`` (8); output ``xdot`` (4). The library also exports
    its Jacobian and forward/reverse derivatives, so CVODES uses exact derivatives.
    See :func:`load_generated_function` for building and staleness.
    """
    return load_generated_function("rhs", generated_dir, build_dir)
