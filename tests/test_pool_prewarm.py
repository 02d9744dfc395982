"""The local pool runs a sweep's one-time set-up once, in its forkserver, before the workers fork.

The truth checked: a state that only the set-up changes (the file-creation mask, set in
the forkserver and never in this process; a worker inherits it by fork, and
multiprocessing's start-up of a worker does not reset it, as it does the working
directory) is what a worker that ran nothing else sees, and a failing set-up leaves a
pool that works. The set-up is a function the forkserver can import (it does not get this
process's ``sys.path``): ``os.umask``.
"""

from __future__ import annotations

import os

import pytest

from symhyd.experiment import executors
from symhyd.experiment.prewarm import PREWARM_ENV


@pytest.fixture
def fresh_forkserver():
    # The forkserver runs the set-up when it starts: stop any earlier one (and its pools).
    executors.stop_helper_processes()
    yield
    executors.stop_helper_processes()


def _mask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def test_workers_fork_with_the_set_up_done(fresh_forkserver):
    here = _mask()
    mine = 0o077 if here != 0o077 else 0o027
    pool = executors._pool(2, "symhyd.experiment.executors", (os.umask, mine))
    seen = {pool.submit(_mask).result(timeout=120) for _ in range(4)}
    assert seen == {mine}
    assert _mask() == here  # this process never ran it
    assert PREWARM_ENV not in os.environ  # set only while the forkserver started


def test_a_failing_set_up_leaves_a_working_pool(fresh_forkserver):
    pool = executors._pool(2, "symhyd.experiment.executors", (os.umask, "not a mask"))
    assert pool.submit(_mask).result(timeout=120) == _mask()
    assert pool.submit(pow, 2, 10).result(timeout=120) == 1024
