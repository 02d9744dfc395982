"""The local pool runs a sweep's one-time set-up once, before the workers fork.

Two ways, chosen by whether the sweep's process holds threads (forking a threaded process
can copy a lock another thread holds):

- single-threaded: the set-up runs in this process, and the workers fork from it;
- threaded: it runs in a forkserver and never in this process, and the workers fork
  from the server.

The truth checked: a state that only the set-up changes (the file-creation mask; a worker
inherits it by fork, and multiprocessing's start-up of a worker does not reset it, as it
does the working directory) is what a worker that ran nothing else sees; the workers'
parent is this process or the server; and a failing set-up leaves a pool that works. The
set-up is a function the forkserver can import (it does not get this process's
``sys.path``): ``os.umask``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from symhyd.experiment import executors
from symhyd.experiment.prewarm import PREWARM_ENV

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def threaded_process():
    # A second thread for the pool's start (the forkserver way), and a fresh forkserver:
    # it runs the set-up when it starts.
    executors.stop_helper_processes()
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait, daemon=True)
    thread.start()
    yield
    stop.set()
    thread.join()
    executors.stop_helper_processes()


def _mask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _parent() -> int:
    return os.getppid()


def test_a_threaded_process_runs_the_set_up_in_a_forkserver(threaded_process):
    here = _mask()
    mine = 0o077 if here != 0o077 else 0o027
    pool = executors._pool(2, "symhyd.experiment.executors", (os.umask, mine))
    seen = {pool.submit(_mask).result(timeout=120) for _ in range(4)}
    assert seen == {mine}
    assert _mask() == here  # this process never ran it
    assert PREWARM_ENV not in os.environ  # set only while the forkserver started
    assert pool.submit(_parent).result(timeout=120) != os.getpid()


def test_a_failing_set_up_leaves_a_working_pool(threaded_process):
    pool = executors._pool(2, "symhyd.experiment.executors", (os.umask, "not a mask"))
    assert pool.submit(_mask).result(timeout=120) == _mask()
    assert pool.submit(pow, 2, 10).result(timeout=120) == 1024


# A fresh interpreter with one BLAS thread is single-threaded (pytest's process may hold
# threads of earlier tests). Its own SIGTERM handler (the CLI's orderly stop) must not reach the workers.
SINGLE = """
import os, signal, sys
from symhyd.experiment.prewarm import SINGLE_THREAD_ENV
os.environ.update(SINGLE_THREAD_ENV)  # as the command line does, before numpy's import
from symhyd.experiment import executors
from test_pool_prewarm import _mask, _parent
signal.signal(signal.SIGTERM, lambda *a: None)
mine = int(sys.argv[1], 8)
assert len(os.listdir("/proc/self/task")) == 1
pool = executors._pool(2, "symhyd.experiment.executors", (os.umask, mine))
seen = {pool.submit(_mask).result(timeout=120) for _ in range(4)}
parents = {pool.submit(_parent).result(timeout=120) for _ in range(4)}
dispositions = {pool.submit(signal.getsignal, signal.SIGTERM).result(timeout=120) for _ in range(4)}
bad = executors._POOLS.pop(2)
bad.shutdown()
failing = executors._pool(2, "symhyd.experiment.executors", (os.umask, "not a mask"))
works = failing.submit(pow, 2, 10).result(timeout=120)
import time
busy = [failing.submit(time.sleep, 30) for _ in range(2)]
time.sleep(0.3)  # the workers are in their tasks
executors.stop_helper_processes()  # an interrupt's stop: single-threaded again after it
alone = len(os.listdir("/proc/self/task")) == 1
again = executors._pool(2, "symhyd.experiment.executors")
forked_again = again.submit(_parent).result(timeout=120) == os.getpid()
print(oct(_mask()), sorted(oct(m) for m in seen), parents == {os.getpid()},
      dispositions == {signal.SIG_DFL}, works, alone, forked_again)
"""


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs /proc")
def test_a_single_threaded_process_runs_the_set_up_itself_and_forks_the_workers():
    here = _mask()
    mine = 0o077 if here != 0o077 else 0o027
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "tests")])}
    out = subprocess.run(
        [sys.executable, "-c", SINGLE, oct(mine)],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [
        oct(mine),
        f"['{oct(mine)}']",
        "True",
        "True",
        "1024",
        "True",
        "True",
    ]
