"""Where the chunks of a sweep run: in process, on a local process pool, or on Dask.

Each executor takes the chunks and a ``finish(chunk)`` callback (``chunk``: a
:class:`~symhyd.experiment.store.ChunkRecords`, one array per data variable) that the
sweep uses to store and checkpoint every finished chunk; the executors hold no results
of their own.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from symhyd.errors import ParameterError
from symhyd.experiment.chunks import run_chunk

#: How often a worker checks that the sweep that started it is still alive [s].
_WATCH_PERIOD = 1.0


def _worker_init(sweep_pid: int) -> None:
    # Ctrl-C is handled once, by the parent, which checkpoints and stops the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # A worker forked from the sweep's process would run its SIGTERM handler (an orderly
    # stop of the command, symhyd.termination): a worker stops at once.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    # A sweep killed outright (SIGKILL, a crash) cannot stop its pool, and its workers
    # would wait on the task queue forever (they hold both ends of its pipe): each one
    # ends itself once the sweep is gone. A daemon thread, which also runs while a chunk
    # is in C (ctypes releases the GIL).

    def watch() -> None:
        while _alive(sweep_pid):
            time.sleep(_WATCH_PERIOD)
        os._exit(1)

    threading.Thread(target=watch, name="symhyd-watch-sweep", daemon=True).start()


def _alive(pid: int) -> bool:
    # A dead process that its parent has not reaped yet is a zombie: os.kill(pid, 0) still
    # succeeds on it, /proc/<pid>/stat says Z.
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except FileNotFoundError:
        return False
    except OSError:  # pragma: no cover - no /proc (macOS): existence only
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return False  # the pid now belongs to another user
        return True


_POOLS: dict[int, ProcessPoolExecutor] = {}


def _single_threaded() -> bool:
    # fork copies only the thread that calls it: with no other thread in the process no
    # lock can be copied held (the hazard of forking a threaded process). /proc lists the
    # OS threads, native ones (BLAS, casadi) included; without /proc: unknown, not safe.
    try:
        return len(os.listdir("/proc/self/task")) == 1
    except OSError:
        return False


def _pool(n_workers: int, module: str, warm: tuple | None = None) -> ProcessPoolExecutor:
    # One pool per worker count, kept for the life of the process: the workers' caches
    # (compiled casadi functions) then serve every later sweep (e.g. both representations).
    pool = _POOLS.get(n_workers)
    if pool is not None:
        return pool
    import atexit

    from symhyd.experiment import prewarm

    # Where the workers come from. This process, when it is single-threaded: they fork
    # with its imports and caches, and with the sweep's one-time set-up (warm =
    # (function, *args): imports, the model's symbolic derivations, the compiled
    # library) run here first, so that N workers pay it once and a fresh pool costs
    # only the fork (measured: 0.5 s less per sweep than a forkserver's start). Else a
    # forkserver (this process holds threads: tqdm, dask, a GUI): a clean server that
    # imports the numerics and runs the set-up once (symhyd.experiment.prewarm), the
    # workers fork from it. '__main__' first: the server runs the main script once,
    # where each worker would run it again (multiprocessing's own preload option).
    # One BLAS/OpenMP thread per worker: the numerics multiply 4x4..6x6 matrices, where
    # threads only add overhead, and n workers x n threads oversubscribe the cores
    # (measured: a 3x3x3 sweep on 2 cores took 25 s with threaded BLAS, 6.5 s without).
    # The variables must be set when a process imports numpy; user settings win.
    if warm is not None and _single_threaded():
        prewarm.call(*warm)
    forked = _single_threaded()  # again: the set-up may have started threads
    env = dict(prewarm.SINGLE_THREAD_ENV)
    if warm is not None and not forked:
        env[prewarm.PREWARM_ENV] = prewarm.encode(*warm)
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update({k: v for k, v in env.items() if saved[k] is None})
    ctx = None
    try:
        import multiprocessing as mp

        if forked:
            ctx = mp.get_context("fork")
        else:
            ctx = mp.get_context("forkserver")
            preload = ["__main__", module, "symhyd.experiment.executors"]
            ctx.set_forkserver_preload(preload + (["symhyd.experiment.prewarm"] if warm else []))
            from multiprocessing import forkserver

            forkserver.ensure_running()
    except ValueError:  # pragma: no cover - platforms without fork or forkserver
        ctx = mp.get_context("spawn")
    try:
        pool = ProcessPoolExecutor(
            max_workers=n_workers, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),)
        )
        if forked:
            # A fork pool starts all its workers at the first submit: now, while this
            # process is still single-threaded (the pool's own manager thread, the
            # progress bar and the dataset's imports start after).
            pool.submit(int)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
    if not _POOLS:
        atexit.register(_close_pools)
    _POOLS[n_workers] = pool
    return pool


def _close_pools(wait_for_workers: bool = True) -> None:
    """Shut down the cached worker pools (also registered with atexit)."""
    while _POOLS:
        _, pool = _POOLS.popitem()
        pool.shutdown(wait=wait_for_workers, cancel_futures=True)


def _terminate_workers(pool: ProcessPoolExecutor, timeout: float = 5.0) -> None:
    # The workers ignore SIGINT and would finish their chunk first; SIGTERM ends them now.
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.terminate()
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.join(timeout)


def stop_helper_processes() -> None:
    """End every child process the pools started: workers, and the forkserver.

    Called on an interrupt (Ctrl-C, SIGTERM), so that no process outlives the sweep. A
    later pool starts them again. The resource tracker stays: it ends by itself when this
    process exits, after this process's finalizers have removed the pools' semaphores
    (stopped earlier, it removes them first, and each finalizer then prints a
    FileNotFoundError traceback at exit).
    """
    while _POOLS:
        _, pool = _POOLS.popitem()
        # Its manager thread ends once it sees the workers gone (milliseconds): waited
        # for, so that a next pool finds this process single-threaded and forks.
        manager = getattr(pool, "_executor_manager_thread", None)  # private, since 3.9
        _terminate_workers(pool)
        pool.shutdown(wait=False, cancel_futures=True)
        if manager is not None:
            manager.join(timeout=1.0)
    from multiprocessing import forkserver

    from symhyd.termination import descendants

    # A worker the forkserver was still starting is in no pool's list yet: end it too.
    server = getattr(forkserver._forkserver, "_forkserver_pid", None)
    for pid in descendants(server) if server else ():
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
    with contextlib.suppress(Exception):
        forkserver._forkserver._stop()  # private but stable since 3.8; no public stop


#: Fresh pools a local sweep starts after a worker died (killed, out of memory, a crash)
#: before it gives up; the chunks the dead pool had in flight run again on the new one.
POOL_RESTARTS = 3


class WorkerLost(RuntimeError):
    """A local worker process died more often than :data:`POOL_RESTARTS` allows."""


def _run_pool(n_workers, fn, kwargs, chunks, finish, runner=None, module=None) -> None:
    # runner(fn, kwargs, chunk) runs a chunk in a worker (default run_chunk: fn a point
    # source); module: what the forkserver imports ahead (default fn's module).
    from concurrent.futures.process import BrokenProcessPool

    runner = runner or run_chunk
    module = module or fn.__module__
    # Keep at most ~2 chunks queued per worker: an interrupt then loses little work in flight.
    todo = list(reversed(chunks))
    deaths = 0
    while True:
        pool = _pool(n_workers, module)
        running: dict = {}  # future -> its chunk
        try:
            while todo or running:
                while todo and len(running) < 2 * n_workers:
                    # Off the list once submitted (submit raises on a broken pool).
                    running[pool.submit(runner, fn, kwargs, todo[-1])] = todo[-1]
                    todo.pop()
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in finished:
                    result = fut.result()  # BrokenProcessPool: a worker died
                    del running[fut]
                    finish(result)
            return
        except KeyboardInterrupt:
            # Ctrl-C or SIGTERM (the CLI turns it into KeyboardInterrupt): the finished
            # chunks are checkpointed; end every child now rather than after its chunk.
            for fut in running:
                fut.cancel()
            stop_helper_processes()
            raise
        except BrokenProcessPool:
            # A worker died. Its pool is unusable: keep what finished, run the rest of its
            # chunks on a fresh pool.
            _POOLS.pop(n_workers, None)
            pool.shutdown(wait=False, cancel_futures=True)
            again = 0
            for fut, chunk in running.items():
                if fut.done() and not fut.cancelled() and fut.exception() is None:
                    finish(fut.result())
                else:
                    todo.append(chunk)
                    again += 1
            deaths += 1
            if deaths > POOL_RESTARTS:
                raise WorkerLost(
                    f"a worker process died {deaths} times (killed, out of memory, or a "
                    f"crash in the numerics); the finished chunks are kept, and rerunning the "
                    f"same command resumes (--workers 1 runs in this process and shows the "
                    f"error)"
                ) from None
            print(
                f"symhyd: a worker process died; restarting the pool and running its "
                f"{again} unfinished chunk(s) again ({deaths} of {POOL_RESTARTS})",
                file=sys.stderr,
                flush=True,
            )
        except BaseException:
            for fut in running:
                fut.cancel()
            _POOLS.pop(n_workers, None)
            pool.shutdown(wait=False, cancel_futures=True)
            raise


#: How long a Dask sweep waits while the scheduler has no worker before it gives up [s]
#: (``symhyd sweep --worker-timeout``). Finished chunks stay checkpointed.
DASK_WORKER_TIMEOUT = 300.0
#: How often the Dask client checks the workers while it waits for results [s].
_DASK_POLL = 1.0
#: Chunks in flight per Dask worker thread (plus two).
_DASK_IN_FLIGHT = 2
_DASK_SCHEMES = ("tcp", "tls", "inproc", "ucx", "ws", "wss")


def check_scheduler_address(address: str) -> str:
    """Refuse a ``--scheduler`` that is not ``SCHEME://HOST:PORT`` (before any connection)."""
    import re

    m = re.fullmatch(r"([a-z]+)://(\[[^\]]+\]|[^:/\s]+)(?::(\d+))?/?", str(address))
    if not m or m.group(1) not in _DASK_SCHEMES or (m.group(1) != "inproc" and not m.group(3)):
        raise ParameterError(
            f"--scheduler {address!r} is not a Dask scheduler address: allowed "
            f"SCHEME://HOST:PORT with SCHEME in {', '.join(_DASK_SCHEMES)}, "
            f"e.g. tcp://127.0.0.1:8786"
        )
    return address


def _reachable(address: str, timeout: float) -> str | None:
    # A plain socket first: a distributed.Client that cannot connect leaves a half-built
    # object whose __del__ prints "Exception ignored in Client.__del__".
    import socket
    from urllib.parse import urlsplit

    parts = urlsplit(address)
    if parts.scheme not in ("tcp", "tls"):
        return None
    try:
        with socket.create_connection((parts.hostname, parts.port), timeout=timeout):
            return None
    except OSError as exc:
        return exc.strerror or str(exc) or type(exc).__name__


def check_scheduler_reachable(address: str, timeout: float = 10.0) -> None:
    """Refuse a ``--scheduler`` that nothing listens on (one line, before any work)."""
    why = _reachable(check_scheduler_address(address), timeout)
    if why is not None:
        raise ParameterError(
            f"--scheduler {address!r}: cannot connect to the Dask scheduler ({why}); start it "
            f"(dask scheduler) or drop --scheduler to run on local processes"
        )


class WorkerTimeout(RuntimeError):
    """A Dask sweep waited longer than the timeout with no worker connected."""


def _threaded_workers(info: dict) -> list[str]:
    return [
        f"{addr} ({w.get('nthreads')} threads)"
        for addr, w in info.get("workers", {}).items()
        if int(w.get("nthreads", 1)) > 1
    ]


def _run_dask(
    address,
    fn,
    kwargs,
    chunks,
    finish,
    *,
    worker_timeout=DASK_WORKER_TIMEOUT,
    log=None,
    runner=None,
) -> None:
    """Run the chunks on a Dask cluster; ``finish`` checkpoints each result as it arrives.

    ``runner(fn, kwargs, chunk)`` runs a chunk on a worker (default
    :func:`symhyd.experiment.chunks.run_chunk`: ``fn`` a point source).

    A finished future is released at once: if the worker that holds it dies, the
    scheduler then has nothing to recompute (the client already saved it). With no worker
    connected, ``log`` reports the wait; after ``worker_timeout`` s :class:`WorkerTimeout`.
    """
    import warnings

    check_scheduler_address(address)
    try:
        from distributed import Client
        from distributed import wait as dask_wait
    except ImportError as exc:  # pragma: no cover - dask[distributed] is a dependency
        raise ParameterError(f"--scheduler needs dask.distributed: {exc}") from None
    log = log or (lambda msg: None)
    check_scheduler_reachable(address)
    try:
        client = Client(address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ParameterError(
            f"--scheduler {address!r}: cannot connect to the Dask scheduler: {exc}"
        ) from None
    warned: set = set()
    # Chunks are submitted a few per worker thread at a time, not all at once: the
    # scheduler and this client then hold O(workers) tasks, not O(grid), and a poll waits
    # on the few futures in flight (waiting on all of them made every poll O(chunks), so
    # the cost per experiment grew with the grid).
    todo = list(reversed(chunks))
    running: dict = {}  # future -> its chunk
    threads = 1
    checked = -math.inf
    idle_since = None
    try:
        while todo or running:
            now = time.monotonic()
            if now - checked >= _DASK_POLL or not threads:
                checked = now
                info = client.scheduler_info()
                workers = info.get("workers", {})
                threads = sum(int(w.get("nthreads", 1)) for w in workers.values())
                threaded = [w for w in _threaded_workers(info) if w not in warned]
                if threaded:
                    warned.update(threaded)
                    warnings.warn(
                        f"Dask worker(s) {', '.join(threaded)}: a worker process runs one chunk "
                        f"at a time (the numerics are not thread-safe), so extra threads idle; "
                        f"start workers with --nthreads 1 and --nworkers N",
                        RuntimeWarning,
                        stacklevel=2,
                    )
                if not workers:
                    if idle_since is None:
                        idle_since = now
                        log(
                            f"waiting for a Dask worker at {address} "
                            f"({len(todo) + len(running)} chunks to go; giving up after "
                            f"{worker_timeout:g} s)"
                        )
                    elif now - idle_since > worker_timeout:
                        raise WorkerTimeout(
                            f"no Dask worker connected to --scheduler {address} for "
                            f"{worker_timeout:g} s; start one (dask worker {address} --nthreads 1) "
                            f"and rerun the same command to resume, or drop --scheduler"
                        )
                elif idle_since is not None:
                    idle_since = None
                    log(f"a Dask worker joined {address}; continuing")
            # Two chunks a thread keep every worker busy while a result travels back.
            while todo and len(running) < _DASK_IN_FLIGHT * max(1, threads) + 2:
                running[client.submit(runner or run_chunk, fn, kwargs, todo[-1], pure=False)] = (
                    todo[-1]
                )
                todo.pop()
            try:
                with client.as_current():  # dask's wait looks up the current client
                    done, _ = dask_wait(
                        list(running), timeout=_DASK_POLL, return_when="FIRST_COMPLETED"
                    )
            except TimeoutError:  # nothing finished within the poll interval
                continue
            for fut in done:
                running.pop(fut)
                result = fut.result()
                fut.release()  # the client has it now: never recompute it
                finish(result)
    except BaseException:
        client.cancel(list(running))
        raise
    finally:
        client.close()
