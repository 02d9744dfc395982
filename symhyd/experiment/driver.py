"""The one sweep driver: what is done already, the chunks, where they run, the checkpoints.

Both sweeps run on it: the paper's D*A*P* sweep (:func:`symhyd.paper.experiment.sweep.run_sweep`)
and the sweep of any model's groups
(:func:`symhyd.experiment.generic_sweep.run_generic_sweep`). A sweep gives

* a grid (``shape``, ``size``, ``tasks()`` yielding ``(flat, *values)``) and the
  :class:`~symhyd.experiment.store.RecordLayout` of its records;
* a chunk runner ``runner(fn, kwargs, chunk) -> ChunkRecords`` (module-level: it runs
  in worker processes and on Dask) and a ``plan`` that cuts the pending tasks in chunks;
* how to read an earlier ``out`` (refusing one of other settings).

The driver then reuses earlier points by value (an existing ``out`` and the checkpoints in
``<out>.partial/``), runs the rest in process, on the local process pool (a dead
worker's chunks rerun on a fresh pool) or on a Dask cluster, checkpoints every finished
chunk and reports progress. The sweep writes its own file from the filled
:class:`~symhyd.experiment.store.GridResults`.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from symhyd.errors import ParameterError
from symhyd.experiment.store import (
    ChunkRecords,
    GridResults,
    RecordLayout,
    _Checkpoint,
    _value_key,
    _value_keys,
)

__all__ = [
    "DASK_CHUNK_POINTS",
    "SweepStats",
    "SweepWork",
    "check_run_options",
    "drive",
    "earlier_work",
]

#: Most points in one default chunk on a Dask cluster (``scheduler=``).
DASK_CHUNK_POINTS = 128


@dataclass
class SweepStats:
    """What one sweep did; recorded in its file.

    Attributes
    ----------
    total, reused, computed, chunks : int
        Simulations on the grid, reused from earlier work, computed now; chunks run.
    elapsed : float
        Seconds spent running chunks.
    workers : int
    executor : str
        ``"serial"``, ``"process pool (N workers)"`` or ``"dask ADDRESS"``.
    """

    total: int = 0
    reused: int = 0
    computed: int = 0
    chunks: int = 0
    elapsed: float = 0.0
    workers: int = 1
    executor: str = "serial"


@dataclass
class SweepWork:
    """How a sweep's chunks run: ``runner(fn, kwargs, chunk)`` in a worker.

    Attributes
    ----------
    runner : callable
        Module-level (it is pickled to the workers); returns a ChunkRecords.
    fn, kwargs
        Its first two arguments (a point function and its options, or a model spec).
    module : str
        What a forkserver imports ahead of the first chunk (when the pool needs one).
    plan : callable
        ``plan(pending_tasks, size, workers) -> list of chunks`` (``size``: tasks a
        chunk, or None for the sweep's default).

    A ``fn`` with a ``warm_up(kwargs)`` method (a chunk source's one-time set-up of a
    process) has it run once before the local pool's workers fork (in this process, or in
    the pool's forkserver), so that they start with it done.
    """

    runner: Callable
    fn: object
    kwargs: dict
    module: str
    plan: Callable


def earlier_work(
    out: Path | None,
    key: str,
    meta: dict,
    resume: bool,
    read_previous: Callable,
    layout: RecordLayout | None = None,
    grid=None,
    labels: str = "",
    aliases=(),
):
    """The checkpoint of ``out`` and the earlier results to reuse (later ones win).

    ``read_previous(out) -> (dataset, ChunkRecords)`` reads a finished ``out`` and refuses
    one of other settings (one line). The settings key holds no grid: every earlier point
    of the same settings is reused by value, so a grid that grows or is refined runs only
    its new points. With ``grid``, an ``out`` holding points that ``grid`` lacks (the new
    file would drop them) is refused; ``labels`` names the axes in that message.
    ``aliases``: earlier spellings of ``key`` (same settings, an older symhyd's key) whose
    checkpoint is resumed too (``read_previous`` accepts them for a finished ``out``). Returns
    ``(checkpoint or None, previous dataset or None, list of ChunkRecords)``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "x.nc"
    >>> ckpt, previous, earlier = earlier_work(out, "key", {}, True, None)
    >>> ckpt.dir.name, previous, earlier
    ('x.nc.partial', None, [])

    Raises
    ------
    ParameterError
        A checkpoint made with other settings (rerun with ``--no-resume``), or whatever
        ``read_previous`` raises; an ``out`` with points outside ``grid``.
    """
    if out is None:
        return None, None, []
    decode = None
    if layout is not None:

        def decode(columns):
            return ChunkRecords.from_columns(columns, layout)

    ckpt = _Checkpoint(Path(out), key, meta, decode=decode, aliases=aliases)
    if not resume:
        ckpt.discard()
        return ckpt, None, []
    done, previous = [], None
    if Path(out).exists():
        previous, chunk = read_previous(Path(out))
        if grid is not None:
            _refuse_dropping(chunk, grid, Path(out), labels)
        done.append(chunk)
    if ckpt.exists() and ckpt.stored_key() not in ckpt.keys:
        raise ParameterError(
            f"checkpoint {str(ckpt.dir)!r} was made with other settings; rerun with "
            f"--no-resume to discard it, or choose another --out"
        )
    done.extend(ckpt.load())
    return ckpt, previous, done


def _refuse_dropping(chunk: ChunkRecords, grid, out: Path, labels: str) -> None:
    """Refuse to rewrite ``out`` on a grid that lacks some of the points it holds."""
    wanted = {_value_key(*t[1:]) for t in grid.tasks()}
    dropped = [k for k in _value_keys(chunk) if k not in wanted]
    if dropped:
        ex = ", ".join(f"{v:g}" for v in dropped[0])
        raise ParameterError(
            f"--out {str(out)!r} holds {len(dropped)} points outside this grid (e.g. "
            f"({labels or ', '.join(chunk.layout.axes)}) = ({ex})) that the new file would "
            f"drop; include them in the grid, rerun with --no-resume to replace the file, or "
            f"choose another --out"
        )


def drive(
    grid,
    layout: RecordLayout,
    work: SweepWork,
    *,
    earlier=(),
    ckpt: _Checkpoint | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    chunk_size: int | None = None,
    progress: bool = False,
    desc: str = "sweep",
    on_chunk: Callable[[int, int], None] | None = None,
    worker_timeout: float | None = None,
    log: Callable[[str], None] | None = None,
    prefetch: Callable | None = None,
):
    """Fill the grid: reuse ``earlier`` by value, run the rest, checkpoint each chunk.

    Parameters
    ----------
    grid
        ``shape``, ``size`` and ``tasks()`` (``(flat, *values)``, values in the order of
        ``layout.axes``).
    layout : RecordLayout
    work : SweepWork
    earlier : sequence of ChunkRecords
        Results to reuse where their points are on ``grid`` (later entries win).
    ckpt : checkpoint, optional
        Where every finished chunk is saved.
    workers : int
        Local processes (1: this process); ignored with ``scheduler``.
    scheduler : str, optional
        A Dask scheduler's address.
    chunk_size : int, optional
        Tasks a chunk (default: ``work.plan``'s; on Dask at most :data:`DASK_CHUNK_POINTS`).
    progress : bool
        A tqdm bar on stderr, labelled ``desc``.
    on_chunk : callable, optional
        ``on_chunk(done, total)`` after each finished chunk is checkpointed.
    worker_timeout, log
        For Dask (:func:`symhyd.experiment.executors._run_dask`).
    prefetch : callable, optional
        Started (``prefetch()``, returning a thread) when more than one chunk runs.

    Returns
    -------
    (GridResults, SweepStats, thread or None)

    Examples
    --------
    A toy experiment on two named axes, in this process (``workers=1``):

    >>> import numpy as np
    >>> from symhyd.experiment.grid import AxesGrid
    >>> from symhyd.experiment.store import ChunkRecords, RecordLayout
    >>> layout = RecordLayout(("x", "freq"), (("exists", "bool", False),))
    >>> def runner(fn, kwargs, tasks):
    ...     flat, x, f = (np.asarray(c) for c in zip(*tasks))
    ...     return ChunkRecords(flat, layout=layout, x=x, freq=f, exists=x * f < 1)
    >>> def plan(pending, size, workers):
    ...     return [pending]
    >>> grid = AxesGrid((("x", (0.5, 4.0)), ("freq", (0.1, 1.0))))
    >>> res, stats, _ = drive(grid, layout, SweepWork(runner, None, {}, "", plan))
    >>> res.arrays["exists"].tolist(), stats.computed
    ([[True, True], [True, False]], 4)
    """
    from symhyd.experiment.executors import DASK_WORKER_TIMEOUT, _pool, _run_dask, _run_pool

    results = GridResults(grid, layout)
    tasks = list(grid.tasks())
    if earlier:
        # Points are matched by value, so a changed grid reuses every point it shares.
        wanted = {_value_key(*t[1:]): t[0] for t in tasks}
        for chunk in earlier:
            results.put(results.match(chunk, wanted))
    pending = [t for t in tasks if not results.done[t[0]]]
    n_workers = int(workers)
    stats = SweepStats(total=grid.size, reused=results.count, workers=n_workers)
    size = None if chunk_size is None else int(chunk_size)
    if size is None and scheduler:
        # A cluster of unknown size: many chunks, as many workers as it has can share, of
        # up to DASK_CHUNK_POINTS points: a Dask task costs ~15 ms of the client's and the
        # scheduler's CPU (measured on a LocalCluster), ~35 % of a 32-point chunk.
        size = max(1, min(DASK_CHUNK_POINTS, math.ceil(len(pending) / 16)))
    chunks = work.plan(pending, size, n_workers)
    stats.chunks = len(chunks)
    t0 = time.perf_counter()
    thread = None
    if chunks:
        if not scheduler and n_workers > 1 and len(chunks) > 1:
            # The pool's workers fork now, before this process starts threads (the
            # prefetch, the progress bar); or its forkserver starts importing the numerics
            # and running the warm-up while this process sets up the progress bar, the
            # checkpoint and the dataset's imports.
            warm = getattr(work.fn, "warm_up", None)
            _pool(n_workers, work.module, None if warm is None else (warm, work.kwargs))
        if len(chunks) > 1 and prefetch is not None:
            thread = prefetch()
        if ckpt is not None:
            ckpt.create()
        bar = _progress(grid.size, results.count, progress, desc)

        def finish(chunk: ChunkRecords) -> None:
            results.put(chunk)
            if ckpt is not None:
                ckpt.save(chunk)
            stats.computed += len(chunk)
            bar.update(len(chunk))
            if on_chunk is not None:
                on_chunk(results.count, grid.size)

        try:
            if scheduler:
                stats.executor = f"dask {scheduler}"
                _run_dask(
                    scheduler,
                    work.fn,
                    work.kwargs,
                    chunks,
                    finish,
                    worker_timeout=DASK_WORKER_TIMEOUT
                    if worker_timeout is None
                    else worker_timeout,
                    log=log or _stderr,
                    runner=work.runner,
                )
            elif n_workers == 1 or len(chunks) == 1:
                stats.executor, stats.workers = "serial", 1
                for chunk in chunks:
                    finish(work.runner(work.fn, work.kwargs, chunk))
            else:
                stats.executor = f"process pool ({n_workers} workers)"
                _run_pool(
                    n_workers,
                    work.fn,
                    work.kwargs,
                    chunks,
                    finish,
                    runner=work.runner,
                    module=work.module,
                )
        finally:
            bar.close()
    stats.elapsed = time.perf_counter() - t0
    return results, stats, thread


def _expected_cost(task) -> float:
    # task: (flat, ..., f*), f* last. ~ the integration steps. On the paper grid the mean over (D*, A*, P*) is close to
    # 120 + 90 sqrt(5/f*) up to 5/f* ~ 2500, then flat (measured: 137 steps at f* = 10,
    # 838 at 0.1, 1663 at 0.02, 3365..3944 at 0.003..0.001): ~30x from f* = 10 to 0.001.
    return 120.0 + 90.0 * math.sqrt(min(5.0 / task[4], 2500.0))


def check_run_options(workers, chunk_size, scheduler, worker_timeout) -> float:
    """Refuse bad run options of a sweep (one line naming each); the worker timeout [s].

    ``worker_timeout`` None: :data:`symhyd.experiment.executors.DASK_WORKER_TIMEOUT`.

    Raises
    ------
    ParameterError
        ``workers`` or ``chunk_size`` < 1, a ``worker_timeout`` not > 0, a ``scheduler``
        that is not an address or that nothing listens on.

    Examples
    --------
    >>> check_run_options(2, None, None, None)
    300.0
    >>> check_run_options(0, None, None, None)
    Traceback (most recent call last):
    ...
    symhyd.errors.ParameterError: workers = 0 is out of range: allowed workers >= 1
    """
    from symhyd.experiment.executors import DASK_WORKER_TIMEOUT, check_scheduler_reachable

    if workers is not None and int(workers) < 1:
        raise ParameterError(f"workers = {workers!r} is out of range: allowed workers >= 1")
    if chunk_size is not None and int(chunk_size) < 1:
        raise ParameterError(f"chunk_size = {chunk_size!r} is out of range: allowed >= 1")
    timeout = DASK_WORKER_TIMEOUT if worker_timeout is None else float(worker_timeout)
    if not (math.isfinite(timeout) and timeout > 0):
        raise ParameterError(
            f"worker_timeout = {worker_timeout!r} is out of range: allowed > 0 [s]"
        )
    if scheduler is not None:
        check_scheduler_reachable(scheduler)
    return timeout


def default_workers(workers: int | None) -> int:
    """``workers``, or every core."""
    return int(workers or os.cpu_count() or 1)


def _progress(total: int, initial: int, enabled: bool, desc: str):
    import warnings

    # tqdm.auto's choice (a widget in Jupyter, text in a terminal) without its asyncio
    # mix-in, whose import (~0.05-0.1 s) delayed the start of the workers.
    from tqdm import TqdmExperimentalWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=TqdmExperimentalWarning)
        from tqdm.autonotebook import tqdm

    class Bar(tqdm):
        # No monitor thread (it only refreshes bars whose updates stall): it outlives the
        # bar, and a process with a second thread has to start its next pool's workers
        # from a forkserver instead of forking them (symhyd.experiment.executors._pool).
        monitor_interval = 0

    return Bar(
        total=total,
        initial=initial,
        unit="sim",
        desc=desc,
        disable=not enabled,
        dynamic_ncols=True,
        smoothing=0.05,
        mininterval=0.5,
    )


def _stderr(msg: str) -> None:
    import sys

    print(msg, file=sys.stderr, flush=True)
