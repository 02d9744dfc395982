"""The lock a running sweep holds on its output (``<out>.lock``)."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from symhyd.errors import ParameterError


def lock_path(out: str | os.PathLike) -> Path:
    """The lock file ``<out>.lock`` that a running sweep holds on ``out``."""
    out = Path(out)
    return out.with_name(out.name + ".lock")


class OutputLock:
    """An exclusive lock on a sweep's output (``<out>.lock``), held while the sweep runs.

    ``fcntl.flock``: the kernel drops the lock when the holder dies, even by SIGKILL, so
    a stale lock file never blocks a rerun. A second sweep on the same ``out`` is refused
    with a :class:`~symhyd.errors.ParameterError` naming the holder's process id.
    """

    def __init__(self, out: str | os.PathLike):
        self.path = lock_path(out)
        self._fh = None

    def acquire(self) -> OutputLock:
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        fh = open(self.path, "a+")  # noqa: SIM115 - held open for the life of the lock
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "?"
            fh.close()
            raise ParameterError(
                f"--out {str(self.path.with_suffix(''))!r} is being written by another sweep "
                f"(process {holder}, lock {str(self.path)!r}); wait for it to finish, or "
                f"choose another --out"
            ) from None
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        self._fh = fh
        return self

    def release(self) -> None:
        if self._fh is None:
            return
        import fcntl

        with contextlib.suppress(OSError):
            self.path.unlink()
        fcntl.flock(self._fh.fileno(), fcntl.LOCK_UN)
        self._fh.close()
        self._fh = None

    def __enter__(self) -> OutputLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
