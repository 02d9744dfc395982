"""Output paths checked before any work starts.

A command that would run for minutes and then fail to write its result (a read-only
folder, a parent that is a file, an output that is a folder) is refused up front with one
line naming the option (a :class:`~symhyd.errors.ParameterError`: exit code 2).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from symhyd.errors import ParameterError

__all__ = ["writable_dir", "writable_file"]


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def writable_dir(path: str | os.PathLike, option: str) -> Path:
    """Create folder ``path`` (and its parents) and check that a file can be written in it.

    Parameters
    ----------
    path : path
        The output folder.
    option : str
        The option that named it, e.g. ``"--out"``, for the message.

    Raises
    ------
    ParameterError
        If ``path`` is a file, cannot be created, or is not writable.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ParameterError(f"{option} {str(path)!r} is a file, not a folder: choose a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(
            f"{option} {str(path)!r}: cannot create the folder ({_reason(exc)}); "
            f"choose a writable location"
        ) from None
    try:
        # The only reliable test of writability (ACLs, read-only mounts, root): write.
        with tempfile.NamedTemporaryFile(dir=path, prefix=".symhyd-probe-"):
            pass
    except OSError as exc:
        raise ParameterError(
            f"{option} {str(path)!r} is not writable ({_reason(exc)}); choose a writable folder"
        ) from None
    return path


def writable_file(path: str | os.PathLike, option: str) -> Path:
    """Check that file ``path`` can be written: not a folder, its folder writable.

    Raises
    ------
    ParameterError
        If ``path`` is a folder or its folder cannot be created or written.
    """
    path = Path(path)
    if path.is_dir():
        raise ParameterError(f"{option} {str(path)!r} is a folder: give a file name")
    writable_dir(path.parent if str(path.parent) else Path("."), option)
    return path
