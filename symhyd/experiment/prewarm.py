"""The sweep's one-time set-up, run once in the pool's forkserver (imported there only).

A sweep's worker pays a fixed set-up before its first chunk: sympy, the model card, its
scaling, the linearization, the compiled library (about 3 s of CPU for the paper's
cylinder). :func:`symhyd.experiment.executors._pool` starts the forkserver with this
module in its preload list and the set-up, pickled, in :data:`PREWARM_ENV`; importing
the module runs it there, so every worker forks with it done (N workers pay it once, and
a pool restarted after a worker died pays nothing). Any failure is ignored: the workers
then do the set-up themselves, and a real error shows on a real chunk.
"""

from __future__ import annotations

import base64
import os
import pickle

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
        warm(*args)
    except Exception:
        return False
    return True


# The forkserver imports this module (its preload list): the set-up runs at that import.
# In any other process the variable is unset (the pool sets it only while the forkserver
# starts), and importing is a no-op.
if os.environ.get(PREWARM_ENV) and __name__ != "__main__":
    run(os.environ.pop(PREWARM_ENV))
