"""Generated code for any model: C (casadi CodeGenerator) and pure numpy (sympy printers).

:func:`generate_code` (model, directory) writes ``<prefix>.c``, ``<prefix>.h``, a
``Makefile``, ``<prefix>_numpy.py`` and ``__init__.py``, where ``<prefix>`` is the model's
name. ``symhyd codegen`` does it for the library cylinder into ``generated/`` with the
historical prefix ``hydcyl``:

- ``hydcyl.c``, ``hydcyl.h``: the C library (``hydcyl_rhs``, ``hydcyl_rhs_guarded``,
  ``hydcyl_rhs_jacobian``, ``hydcyl_rhs_jacobian_guarded``, ``hydcyl_outputs``,
  ``hydcyl_port_output``, ``hydcyl_energy``, ``hydcyl_faces``, ``hydcyl_linearized_A``
  ... ``_D``, ``hydcyl_tf_gain``);
- ``hydcyl_numpy.py``: the same functions in pure numpy (``import generated.hydcyl_numpy`` in
  the repository, ``import symhyd.generated.hydcyl_numpy`` where the wheel is installed).

All of it is derived from the model's sympy declaration and
:func:`symhyd.symbolic.linearization.linearize` (see :mod:`symhyd.codegen.sources`), and
is written deterministically, so ``symhyd codegen --check`` can compare bytes.

Public API
----------
:func:`generate_code`, :func:`write_generated`, :func:`generated_files`,
:func:`stale_files`, :func:`build_library`, :func:`load_generated_function`,
:func:`load_generated_rhs`, :func:`default_generated_dir`, :func:`source_hash`,
:class:`CodegenBuildError`, :class:`CodegenStaleError`.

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
    "generate_code",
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
    """Where the library cylinder's generated code lives.

    In a source checkout that is the repository's ``generated/`` folder (``symhyd codegen``
    writes there); an installed wheel ships the same files as the package
    ``symhyd.generated``.

    Returns
    -------
    Path
        ``<repo>/generated`` in a checkout, else the installed ``symhyd/generated``, else
        ``./generated``.

    Examples
    --------
    >>> from symhyd.codegen import default_generated_dir
    >>> (default_generated_dir() / "hydcyl.c").is_file()
    True
    """
    package = Path(__file__).resolve().parents[1]
    repo = package.parent / "generated"
    if (package.parent / "pyproject.toml").is_file() and repo.is_dir():
        return repo
    installed = package / "generated"
    return installed if installed.is_dir() else Path("generated").resolve()


def __getattr__(name):
    # Lazy re-exports: `symhyd.codegen` is importable without building any expression.
    if name in ("generated_files", "write_generated", "generate_code"):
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
    model=None,
):
    """Load one compiled generated function as a casadi Function (``casadi.external``).

    The library is built on demand with :func:`build_library` (the system C compiler);
    a library that does not match ``<prefix>.c`` is never used.

    Parameters
    ----------
    name : str
        Function name without the ``<prefix>_`` prefix: ``"rhs"``, ``"rhs_guarded"``,
        ``"rhs_jacobian"``, ``"outputs"``, ``"port_output"``, ``"energy"``, ``"faces"``,
        ``"linearized_A"`` ... ``"linearized_D"``, ``"tf_gain"``.
    generated_dir : Path, optional
        Folder with ``<prefix>.c``; default :func:`default_generated_dir` (the cylinder's).
    build_dir : Path, optional
        Where the library is built; default ``<generated_dir>/build``.
    check_source : bool, default True
        Refuse (``CodegenStaleError``) a ``<prefix>.c`` whose recorded source hash is not
        the current model's :func:`source_hash` (run ``symhyd codegen`` then).
    model : PortHamiltonianModel or None
        The model the code was generated from (default: the library cylinder).

    Returns
    -------
    casadi.Function
        Same inputs and outputs (names, shapes) as the in-process Function.

    Raises
    ------
    CodegenBuildError
        If compiling fails.
    CodegenStaleError
        If ``<prefix>.c`` is stale with respect to the model.
    """
    from symhyd.codegen.build import build_library
    from symhyd.codegen.c_backend import c_name
    from symhyd.codegen.sources import as_model, c_prefix, codegen_specs, source_hash

    model = as_model(model)
    names = [s.name for s in codegen_specs(model)]
    if name not in names:
        raise ValueError(f"name must be one of {names}, got {name!r}")
    prefix = c_prefix(model)
    if generated_dir is None:
        if prefix != "hydcyl":
            raise ValueError(f"generated_dir: where generate_code wrote model {model.name!r}")
        generated_dir = default_generated_dir()
    gdir = Path(generated_dir)
    source = gdir / f"{prefix}.c"
    if check_source and source.is_file():
        recorded, current = _recorded_hash(source), source_hash(model)
        if recorded != current:
            raise CodegenStaleError(
                f"{source} was generated from other model expressions "
                f"(source hash {recorded}, current {current}); run `symhyd codegen`"
            )
    lib = build_library(gdir, build_dir, prefix=prefix)
    return _external(c_name(name, prefix), str(lib))


def load_generated_rhs(
    model=None, generated_dir: Path | None = None, build_dir: Path | None = None
):
    """The compiled guarded right-hand side ``<prefix>_rhs_guarded`` as a casadi Function.

    A drop-in for :func:`symhyd.numeric.functions.guarded_rhs_function` (model), the
    simulator's right-hand side: pass it as ``simulate(..., backend=load_generated_rhs())``.
    Inputs ``x`` (n), ``u`` (m), ``theta`` (q); output ``xdot`` (n). The library also
    exports its Jacobian and forward/reverse derivatives, so CVODES uses exact
    derivatives. See :func:`load_generated_function` for building and staleness.
    """
    return load_generated_function("rhs_guarded", generated_dir, build_dir, model=model)
