"""The lock a running sweep holds on its output (``<out>.lock``)."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from symhyd.errors import ParameterError

#: The locks this process holds (a forked child closes its copies: _close_in_child).
_HELD: set[OutputLock] = set()


def _close_in_child() -> None:
    # A child forked while a lock is held (the sweep's pool: its workers fork from the
    # sweep's process) would hold a copy of the lock's descriptor, and flock releases a
    # lock only when every copy is closed: a sweep killed outright would leave its output
    # locked until its last worker ended. Closing the copy (no LOCK_UN, which would
    # release the parent's lock too) leaves the lock to the parent alone.
    for lock in list(_HELD):
        lock._fh.close()
        lock._fh = None
    _HELD.clear()


os.register_at_fork(after_in_child=_close_in_child)


def lock_path(out: str | os.PathLike) -> Path:
    """The lock file ``<out>.lock`` that a running sweep holds on ``out``."""
    out = Path(out)
    return out.with_name(out.name + ".lock")


class OutputLock:
    """An exclusive lock on a sweep's output (``<out>.lock``), held while the sweep runs.

    ``fcntl.flock``: the kernel drops the lock when the holder dies, even by SIGKILL, so
    a stale lock file never blocks a rerun; a process forked while it is held (a pool's
    worker) does not keep it. A second sweep on the same ``out`` is refused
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
        _HELD.add(self)
        return self

    def release(self) -> None:
        if self._fh is None:
            return
        import fcntl

        _HELD.discard(self)
        with contextlib.suppress(OSError):
            self.path.unlink()
        fcntl.flock(self._fh.fileno(), fcntl.LOCK_UN)
        self._fh.close()
        self._fh = None

    def __enter__(self) -> OutputLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
