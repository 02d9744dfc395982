"""The sweep's one-time set-up, run once before the pool's workers fork.

A sweep's worker pays a fixed set-up before its first chunk: the model's plan, its
scaling, the linearization, the compiled library. :func:`symhyd.experiment.executors._pool`
runs it once, so every worker forks with it done (N workers pay it once, and a pool
restarted after a worker died pays nothing):

* in the sweep's own process (:func:`call`), when that process is single-threaded and
  forks the workers itself;
* else in a forkserver: the pool starts it with this module in its preload list and the
  set-up, pickled, in :data:`PREWARM_ENV`; importing the module runs it there.

Any failure is ignored: the workers then do the set-up themselves, and a real error shows
on a real chunk.
"""

from __future__ import annotations

import base64
import os
import pickle

#: One BLAS/OpenMP thread, for a sweep's workers and the command's own process: the
#: numerics multiply 4x4..6x6 matrices, where threads only add overhead (and make the
#: process unable to fork its workers: symhyd.experiment.executors._pool). Effective when
#: set before numpy's first import; a user's own settings win.
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}

#: The environment variable that carries ``pickle((warm, args))`` to the forkserver.
PREWARM_ENV = "SYMHYD_FORKSERVER_PREWARM"


def encode(warm, *args) -> str:
    """``warm(*args)`` as the text :func:`run` takes (``warm`` module-level: picklable)."""
    return base64.b64encode(pickle.dumps((warm, args))).decode("ascii")


def run(text: str | None) -> bool:
    """Run the set-up encoded by :func:`encode`; whether it ran without an error.

    Examples
    --------
    >>> run(encode(print, "warm"))
    warm
    True
    >>> run(None), run("not base64 pickle")
    (False, False)
    """
    if not text:
        return False
    try:
        warm, args = pickle.loads(base64.b64decode(text))
    except Exception:
        return False
    return call(warm, *args)


def call(warm, *args) -> bool:
    """Run ``warm(*args)``; whether it ran without an error (an error is left to a real
    chunk to show).

    Examples
    --------
    >>> call(int, "7"), call(int, "x")
    (True, False)
    """
    try:
        warm(*args)
    except Exception:
        return False
    return True


# The forkserver imports this module (its preload list): the set-up runs at that import.
# In any other process the variable is unset (the pool sets it only while the forkserver
# starts), and importing is a no-op.
if os.environ.get(PREWARM_ENV) and __name__ != "__main__":
    run(os.environ.pop(PREWARM_ENV))
