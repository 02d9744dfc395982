"""Symbolic results cached on disk, so a new process does no sympy work it did before.

A value is stored under a key that is the sha256 of

* its ``kind`` (e.g. ``"initial_state"``) and the caller's ``parts`` (e.g. the model's
  :func:`model_fingerprint`, a tableau name);
* the symhyd version and the sympy and casadi versions (read from the installed
  package metadata, without importing them);
* :func:`code_fingerprint`: the bytes of every source file of the symhyd package, so an
  edit of a model declaration or of the code that derives from it invalidates
  everything derived before (coarse, but never stale).

A changed model, code or version therefore gives a new key: there is no invalidation
step and no stale read. Files are written to a temporary name and renamed into place
(atomic), so concurrent sweep workers never read half a file. A file that cannot be
read is recomputed. ``SYMHYD_CACHE=off`` disables the cache; ``SYMHYD_CACHE_DIR``
moves it (default ``~/.cache/symhyd/symbolic``, see :func:`cache_dir`).

The values are plain data (strings, numbers, tuples, numpy arrays, serialized casadi
Functions as strings, Python source of lambdified functions): never sympy objects, so
reading them back imports no sympy.

A sweep worker's chunk path reads all its derived pieces from here (a warm worker derives
nothing, ``tests/test_warm_setup_cache.py``): a card's groups (keyed by the model and its
declared unity set), the Ω faces (their ``srepr`` text), face coefficients, margins and
state scales, the Ω-box operating point, the switching states, the default symbolic
linearization and the card's x(0).
"""

from __future__ import annotations

import hashlib
import os
import pickle
from collections.abc import Callable
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import TypeVar

__all__ = [
    "cache_dir",
    "cached",
    "cached_function",
    "code_fingerprint",
    "enabled",
    "function_of_source",
    "function_source",
    "model_fingerprint",
    "versions",
]

T = TypeVar("T")

_PACKAGE_DIR = Path(__file__).resolve().parent


def enabled() -> bool:
    """False when ``$SYMHYD_CACHE`` is ``off``, ``0`` or ``no``."""
    return os.environ.get("SYMHYD_CACHE", "on").lower() not in ("off", "0", "no", "false")


def cache_dir() -> Path:
    """``$SYMHYD_CACHE_DIR``, else ``$XDG_CACHE_HOME/symhyd/symbolic`` (``~/.cache/...``)."""
    env = os.environ.get("SYMHYD_CACHE_DIR")
    if env:
        return Path(env)
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "symhyd" / "symbolic"


def _dist_version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "none"


@cache
def versions() -> tuple[str, ...]:
    """(symhyd, sympy, casadi) versions, read without importing sympy or casadi."""
    from symhyd._version import __version__

    return (__version__, _dist_version("sympy"), _dist_version("casadi"))


@cache
def code_fingerprint() -> str:
    """sha256 of every ``.py`` and ``.c`` file of the symhyd package (path and bytes)."""
    h = hashlib.sha256()
    for p in sorted(_PACKAGE_DIR.rglob("*")):
        if p.suffix in (".py", ".c") and p.is_file():
            h.update(str(p.relative_to(_PACKAGE_DIR)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def model_fingerprint(model) -> str:
    """sha256 of a model's full symbolic content (sympy ``srepr`` of its declaration).

    Stable across processes (unlike ``hash``, which is salted for strings). Works for any
    object whose dataclass fields or ``__dict__`` hold sympy objects, strings, numbers and
    tuples of them. Kept per model object for the life of the process (a warm worker asks
    for it once per cached piece).
    """
    hit = _FINGERPRINTS.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    fp = _fingerprint(model)
    _FINGERPRINTS[id(model)] = (model, fp)
    return fp


#: id(model) -> (model, fingerprint); the model is kept so that its id is not reused.
_FINGERPRINTS: dict[int, tuple[object, str]] = {}


def _fingerprint(model) -> str:
    import sympy as sp

    def rep(v) -> str:
        if isinstance(v, sp.Basic | sp.MatrixBase):
            return sp.srepr(v)
        if isinstance(v, list | tuple):
            return "(" + ",".join(rep(x) for x in v) + ")"
        if isinstance(v, dict):
            return "{" + ",".join(f"{rep(k)}:{rep(x)}" for k, x in v.items()) + "}"
        if hasattr(v, "__dataclass_fields__"):
            return type(v).__name__ + rep({f: getattr(v, f) for f in v.__dataclass_fields__})
        if isinstance(v, str | int | float | bool | type(None)):
            return repr(v)
        fields = {k: x for k, x in vars(v).items() if not k.startswith("_")}
        return type(v).__name__ + rep(fields)

    return hashlib.sha256(rep(model).encode()).hexdigest()


def _key(kind: str, parts) -> str:
    h = hashlib.sha256()
    for item in (kind, *versions(), code_fingerprint(), *map(str, parts)):
        h.update(item.encode())
        h.update(b"\0")
    return h.hexdigest()


def cached(kind: str, parts, compute: Callable[[], T]) -> T:
    """The value of ``compute()``, from disk if this key was computed before.

    Parameters
    ----------
    kind : str
        What is cached (a file-name prefix: letters, digits, ``_``).
    parts : sequence
        What else the value depends on (their ``str`` enters the key), typically the
        model's :func:`model_fingerprint` or name.
    compute : callable
        Returns a picklable value of plain data.

    Returns
    -------
    The value (computed, or read back).
    """
    if not enabled():
        return compute()
    path = cache_dir() / f"{kind}-{_key(kind, parts)[:32]}.pkl"
    try:
        with open(path, "rb") as fh:
            return pickle.load(fh)
    except FileNotFoundError:
        pass
    except Exception:  # a damaged file: recompute and overwrite
        pass
    value = compute()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        with open(tmp, "wb") as fh:
            pickle.dump(value, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except OSError:  # a read-only cache is not an error: the value is still correct
        pass
    return value


def cached_function(kind: str, parts, build: Callable[[], tuple]) -> Callable:
    """A plain-``math`` function, kept on disk as the source ``sympy.lambdify`` printed.

    ``build()`` returns ``(arguments, expressions)`` (sympy) and runs only on a cache
    miss; a warm call imports no sympy and derives nothing.
    """
    return function_of_source(function_source(kind, parts, build), kind)


def function_source(kind: str, parts, build: Callable[[], tuple]) -> str:
    """The source of :func:`cached_function` (plain text: it travels in pickles)."""
    import inspect

    def compute() -> str:
        import sympy as sp

        args, exprs = build()
        return inspect.getsource(sp.lambdify(args, list(exprs), "math"))

    return cached(kind, parts, compute)


def function_of_source(src: str, kind: str) -> Callable:
    """The function whose source :func:`function_source` gave."""
    import math

    ns = {"math": math, **{k: v for k, v in vars(math).items() if not k.startswith("_")}}
    exec(compile(src, f"<symhyd cached {kind}>", "exec"), ns)  # noqa: S102 - our own cache
    return next(v for k, v in ns.items() if k.startswith("_lambdifygenerated"))
