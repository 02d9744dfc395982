"""The D*A*P* sweep of Section IV: the experiment at every grid point and frequency.

:func:`run_sweep` runs the one-point experiment (:func:`symhyd.paper.experiment.point.run_point`:
test initial state X_s^-1 x(0), input A_u* sin(2 pi f* t*), test period 5/f*) for every
(D*, A*, P*, f*) of a :class:`~symhyd.experiment.grid.SweepGrid` and returns an
:class:`xarray.Dataset` with coordinates ``Dstar, Astar, Pstar, freq`` and the data
variables ``exists, escape_time, escape_reason, fit_p_plus, fit_p_minus, fit_force, fit_s,
steps, rhs_evals, wall_time``.

Execution
---------
* Simulations are grouped into chunks (a simulation costs milliseconds, so one task per
  simulation would be mostly overhead). Chunks run on a local process pool over all cores
  by default, in process with ``workers=1``, or on an existing Dask cluster with
  ``scheduler="tcp://host:8786"``.
* With ``out=...`` every finished chunk is checkpointed as its own file in the sidecar
  directory ``<out>.partial/`` (temp file + ``os.replace``, so a file is either complete or
  absent). The sweep is safe to kill at any moment; a rerun with the same ``out`` and the
  same settings computes only what is missing, and reuses the points of an existing
  ``out`` file too. The final NetCDF file is written atomically, then the sidecar is
  removed.

Table I
-------
:func:`table_one` compares the per-frequency computation times of two sweeps, one in the
proposed nondimensional representation and one in the original representation
(``representation="original"``: each θ* mapped to a physical θ with Figure 2's
(M, A+, L, b, C)). :func:`compare_representations` checks that both give the same
existence and FIT.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.chunks import PointFunction, _function_name, run_chunk
from symhyd.experiment.driver import (
    SweepWork,
    _expected_cost,
    check_run_options,
    default_workers,
    drive,
    earlier_work,
)
from symhyd.experiment.executors import DASK_WORKER_TIMEOUT, WorkerTimeout
from symhyd.experiment.grid import AXES, SweepGrid
from symhyd.experiment.output_lock import OutputLock
from symhyd.experiment.store import (
    DATA_VARS,
    FIT_OUTPUTS,
    INITIAL_STATE_CONVENTION,
    PAPER_LAYOUT,
    GridResults,
    UnreadableResults,
    _chunk_from_dataset,
    _jsonable,
    checkpoint_dir,
    grid_dataset,
    open_results,
    write_results,
)
from symhyd.limits import BYTES_PER_SWEEP_POINT, MAX_SWEEP_POINTS, check_samples
from symhyd.paper.experiment.compare import (
    PAPER_TABLE_I,
    _default_point_function,
    compare_representations,
    fit_excess,
    format_table_one,
    mismatched_points,
    recheck_mismatches,
    table_one,
    write_table_one,
)
from symhyd.paper.experiment.settings import REPRESENTATIONS, SweepSettings
from symhyd.paths import writable_file

__all__ = [
    "DATA_VARS",
    "FIT_OUTPUTS",
    "PAPER_TABLE_I",
    "REPRESENTATIONS",
    "SweepSettings",
    "WorkerTimeout",
    "run_sweep",
    "open_results",
    "write_results",
    "checkpoint_dir",
    "compare_representations",
    "fit_excess",
    "mismatched_points",
    "recheck_mismatches",
    "table_one",
    "format_table_one",
    "write_table_one",
]


# --------------------------------------------------------------------------------------
# The sweep
# --------------------------------------------------------------------------------------


def _integration_method(settings: SweepSettings, fn: Callable) -> str:
    """The method the points were integrated with, for the dataset attributes."""
    if settings.method is not None:
        return settings.method
    from symhyd.paper.experiment import point as experiment

    if fn is experiment.run_point:
        return experiment.default_point_method()
    return "default of " + _function_name(fn)


def _settings_key(resolved: dict, fn: Callable, name: str | None = None) -> str:
    from symhyd._version import __version__

    blob = json.dumps(
        {
            "settings": _jsonable(resolved),
            "point_function": name or _function_name(fn),
            "version": __version__,
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


#: Where the paper's experiment modules lived before they moved to symhyd.paper.experiment
#: (ac2199b): a checkpoint or file keyed with a point function's old qualified name.
_MOVED_FROM = ("symhyd.paper.experiment.", "symhyd.experiment.")


def _key_aliases(resolved: dict, fn: Callable) -> tuple[str, ...]:
    """The keys an older symhyd gave the same settings: the point function under its
    qualified name before the move, so that its checkpoints and files still resume."""
    name = _function_name(fn)
    new, old = _MOVED_FROM
    if not name.startswith(new):
        return ()
    return (_settings_key(resolved, fn, old + name[len(new) :]),)


#: A cheap point (f* = 10: t* in [0, 0.5]) run once per process and settings before any
#: timed point, so that one-time set-up (building casadi functions, about 1 s) does not
#: land in the first points' wall_time and skew Table I.
WARMUP_POINT = (1.0, 0.9, 0.035, 10.0)

#: Most points in one default chunk: past ~100 the chunk's fixed Python (~0.3 ms) is
#: paid off (measured: 62 us of Python a point in chunks of 32, 27 us in chunks of 512).
MAX_CHUNK_POINTS = 512


def _chunks(tasks: list[tuple], size: int | None, workers: int = 1) -> list[list[tuple]]:
    """The tasks in chunks, the most expensive first (the pool ends on short chunks).

    ``size``: that many tasks a chunk. ``None``: chunks of about equal expected cost
    (:func:`_expected_cost`), ~16 a worker (load balance; an interrupt loses at most
    ~2 chunks a worker), at most :data:`MAX_CHUNK_POINTS` tasks each: cheap points go in
    long chunks, whose fixed cost (a task, a checkpoint file, the chunk's set-up) is then
    shared by many.
    """
    tasks = sorted(tasks, key=_expected_cost, reverse=True)
    if size is not None:
        return [tasks[i : i + size] for i in range(0, len(tasks), size)]
    costs = [_expected_cost(t) for t in tasks]
    target = sum(costs) / (16 * max(1, workers))
    chunks, current, acc = [], [], 0.0
    for task, cost in zip(tasks, costs, strict=True):
        current.append(task)
        acc += cost
        if acc >= target or len(current) >= MAX_CHUNK_POINTS:
            chunks.append(current)
            current, acc = [], 0.0
    if current:
        chunks.append(current)
    return chunks


def run_sweep(
    grid: SweepGrid,
    settings: SweepSettings | None = None,
    *,
    out: str | os.PathLike | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = True,
    chunk_size: int | None = None,
    progress: bool = True,
    point_function: Callable | None = None,
    on_chunk: Callable[[int, int], None] | None = None,
    worker_timeout: float = DASK_WORKER_TIMEOUT,
    log: Callable[[str], None] | None = None,
):
    """Run the experiment at every (D*, A*, P*, f*) of ``grid``.

    Parameters
    ----------
    grid : SweepGrid
        Points and frequencies, e.g. :func:`symhyd.experiment.grid.paper_grid`.
    settings : SweepSettings, optional
        Representation, amplitude A_u*, periods, tolerances, boundary convention.
    out : path, optional
        NetCDF file to write (atomically). Enables checkpoints in ``<out>.partial/`` and
        resuming; without it nothing is written.
    workers : int, optional
        Local worker processes (default: all cores, ``os.cpu_count()``); ``1`` runs in
        this process. Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a running Dask distributed scheduler (``tcp://host:8786``) to send
        the chunks to instead of the local pool. The workers need symhyd installed; a
        worker process runs one chunk at a time (the numerics are not thread-safe), so
        start workers with one thread each and as many processes as cores
        (``dask worker tcp://host:8786 --nworkers N --nthreads 1``).
    resume : bool
        Reuse checkpointed chunks and the points of an existing ``out`` (made with the
        same settings). ``False`` discards them and starts afresh.
    chunk_size : int, optional
        Simulations per task (default: chunks of about equal expected cost, about 16
        per worker, at most :data:`MAX_CHUNK_POINTS` simulations each; with
        ``scheduler``: at most
        :data:`symhyd.experiment.driver.DASK_CHUNK_POINTS` each).
    progress : bool
        Show a tqdm progress bar (points done, rate, ETA) on stderr.
    point_function : callable, optional
        ``f(Dstar, Astar, Pstar, freq, **settings.point_kwargs())`` returning a
        PointResult; default :func:`symhyd.paper.experiment.point.run_point`. Must be picklable
        (a module-level function) for the process pool and Dask.
    on_chunk : callable, optional
        Called as ``on_chunk(done, total)`` after each finished chunk is checkpointed.
    worker_timeout : float
        With ``scheduler``: give up after this many seconds with no worker connected
        (default :data:`symhyd.experiment.executors.DASK_WORKER_TIMEOUT`).
    log : callable, optional
        Messages about the run (waiting for Dask workers); default: stderr.

    Returns
    -------
    xarray.Dataset
        Dims (Dstar, Astar, Pstar, freq); data variables as in :data:`DATA_VARS`
        (``escape_time`` in t*, NaN where none; FITs in %); attributes record the toolkit
        version, tolerances, boundary and initial-state conventions, representation and
        run statistics (``computed``, ``reused``, ``elapsed_s``).

    Raises
    ------
    ParameterError
        If ``out`` holds results or a checkpoint made with different settings, or points
        outside ``grid`` (which the new file would drop), and ``resume`` is true (rerun
        with ``resume=False`` or another ``out``); if ``out`` is not writable or another
        sweep holds its lock (``<out>.lock``); if the grid or one experiment's time grid
        exceeds :mod:`symhyd.limits`.
    WorkerTimeout
        With ``scheduler``, when no Dask worker is connected for ``worker_timeout`` s.
    KeyboardInterrupt
        On Ctrl-C; the finished chunks stay checkpointed, so a rerun resumes.
    """
    settings = settings or SweepSettings()
    fn = point_function or _default_point_function()
    check_sweep_inputs(
        grid,
        settings,
        out=out,
        workers=workers,
        scheduler=scheduler,
        chunk_size=chunk_size,
        worker_timeout=worker_timeout,
        point_function=fn,
    )
    # A lock on the output for the whole run: a second sweep on it is refused.
    lock = contextlib.nullcontext() if out is None else OutputLock(writable_file(out, "--out"))
    with lock:
        return _run_sweep(
            grid,
            settings,
            fn,
            None if out is None else Path(out),
            workers,
            scheduler,
            resume,
            chunk_size,
            progress,
            on_chunk,
            worker_timeout,
            log,
        )


def check_sweep_inputs(
    grid: SweepGrid,
    settings: SweepSettings,
    *,
    out=None,
    workers=None,
    scheduler=None,
    chunk_size=None,
    worker_timeout: float = DASK_WORKER_TIMEOUT,
    point_function: Callable | None = None,
) -> None:
    """Every check :func:`run_sweep` makes before it starts work (same arguments).

    The command line calls it before it prints anything, so that bad input gives one line.

    Raises
    ------
    ParameterError
        Naming the option and the allowed range.
    """
    fn = point_function or _default_point_function()
    check_run_options(workers, chunk_size, scheduler, worker_timeout)
    if out is not None:
        writable_file(out, "--out")
    # Memory is estimated before anything is allocated (symhyd/limits.py holds the limits).
    check_samples(
        grid.size,
        limit=MAX_SWEEP_POINTS,
        bytes_each=BYTES_PER_SWEEP_POINT,
        what="the sweep grid (D* x A* x P* x f*)",
        options="--dstar / --astar / --pstar / --freq",
        unit="points",
    )
    if fn is _default_point_function():
        from symhyd.numeric.fit import fit_step
        from symhyd.paper.experiment.point import check_time_grid

        f_min = min(grid.freq)
        check_time_grid(settings.periods / f_min / fit_step(f_min))


def _read_previous(out: Path, key: str, aliases=()):
    # An earlier out of the same settings, as one chunk of records (other settings: refused).
    try:
        previous = open_results(out, "--out")
    except UnreadableResults as exc:
        raise UnreadableResults(
            f"{exc}; rerun with --no-resume to overwrite it, or choose another --out"
        ) from None
    if previous.attrs.get("settings_key") not in (key, *aliases):
        raise ParameterError(
            f"{str(out)!r} holds results made with other settings "
            f"(representation, tolerances, amplitude, ...); rerun with --no-resume "
            f"to overwrite it, or choose another --out"
        )
    return previous, _chunk_from_dataset(previous)


def _plan(pending: list[tuple], size: int | None, workers: int) -> list[list[tuple]]:
    return _chunks(pending, size, workers)


def _run_sweep(
    grid,
    settings,
    fn,
    out,
    workers,
    scheduler,
    resume,
    chunk_size,
    progress,
    on_chunk,
    worker_timeout,
    log,
):
    from symhyd._version import __version__

    resolved = settings.resolved(fn)
    key = _settings_key(resolved, fn)
    aliases = _key_aliases(resolved, fn)
    n_workers = default_workers(workers)

    # ---- what is already done (an earlier out, the checkpoints) ------------------------
    ckpt, previous, done = earlier_work(
        None if out is None else Path(out),
        key,
        {"grid": grid.as_dict(), "settings": _jsonable(resolved)},
        resume,
        lambda path: _read_previous(path, key, aliases),
        grid=grid,
        labels="D*, A*, P*, f*",
        aliases=aliases,
    )

    work = SweepWork(run_chunk, _chunk_source(fn), settings.point_kwargs(), fn.__module__, _plan)
    results, stats, prefetch = drive(
        grid,
        PAPER_LAYOUT,
        work,
        earlier=done,
        ckpt=ckpt,
        workers=n_workers,
        scheduler=scheduler,
        chunk_size=chunk_size,
        progress=progress,
        desc=f"sweep {grid.name} ({settings.representation})",
        on_chunk=on_chunk,
        worker_timeout=worker_timeout,
        log=log,
        prefetch=lambda: _prefetch_dataset_imports(netcdf=out is not None),
    )

    attrs = {
        "title": "symhyd D*A*P* sweep (Section IV of the paper)",
        "toolkit": "symhyd",
        "toolkit_version": __version__,
        "grid_name": grid.name,
        "representation": settings.representation,
        "amplitude_Au_star": settings.amplitude,
        "test_periods": settings.periods,
        "test_period": "T_u* = periods / f*",
        "rtol": resolved.get("rtol"),
        "atol": resolved.get("atol"),
        "boundary_convention": resolved.get("boundary"),
        "backend": resolved.get("backend"),
        "integration_method": _integration_method(settings, fn),
        "initial_state_convention": INITIAL_STATE_CONVENTION,
        "input_signal": "u*(t*) = A_u* sin(2 pi f* t*)",
        "base_theta_MDLApAmbCP": list(settings.base_theta),
        "point_function": _function_name(fn),
        "settings_key": key,
        "executor": stats.executor,
        "computed": stats.computed,
        "reused": stats.reused,
        "elapsed_s": stats.elapsed,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    if stats.computed == 0 and previous is not None:
        # Everything reused: keep the record of the run that computed it.
        for k in ("elapsed_s", "executor", "created"):
            if k in previous.attrs:
                attrs[f"computed_by_{k}"] = previous.attrs.get(
                    f"computed_by_{k}", previous.attrs[k]
                )
    if prefetch is not None:
        prefetch.join()  # it may still be importing
    ds = _dataset(grid, results, attrs)
    if out is not None:
        # Nothing new on the same grid: leave the file (and its timestamps) as it is.
        unchanged = stats.computed == 0 and previous is not None and _same_grid(previous, grid)
        if not unchanged:
            write_results(ds, out)
        if ckpt is not None:
            ckpt.discard()
    return ds


#: Long names of the paper's axes in its file.
_AXIS_NAMES = {
    "Dstar": "D* = D sqrt(L/(M b A+)), nondimensional damping",
    "Astar": "A* = A-/A+, area ratio",
    "Pstar": "P* = P/b, nondimensional source pressure",
    "freq": "f* = T_s f_u, nondimensional test frequency",
}


def _dataset(grid: SweepGrid, results: GridResults, attrs: dict):
    """The paper's file: the one sweep file (:func:`~symhyd.experiment.store.grid_dataset`)
    on (D*, A*, P*, f*)."""
    coords = grid.coords()
    return grid_dataset(AXES, {a: (coords[a], _AXIS_NAMES[a]) for a in AXES}, results.arrays, attrs)


def _chunk_source(fn: Callable) -> PointFunction:
    # The chunks' source: fn on the paper's layout, its one-time set-up at WARMUP_POINT
    # (the local pool runs it once before its workers fork; bench_scale on each Dask
    # worker).
    return PointFunction(fn, PAPER_LAYOUT, tuple(FIT_OUTPUTS), warmup=WARMUP_POINT)


def _prefetch_dataset_imports(netcdf: bool = False):
    """Pay the one-time imports of the dataset (and of the NetCDF file) in a daemon thread.

    The first Dataset of a process imports xarray and lets it probe for duck-array
    libraries (it imports dask and pint): ~1.3 s of CPU that would otherwise follow the
    last chunk (the first run_sweep of the small grid on 2 workers, off/on/off/on:
    4.1/3.4/2.9/2.2 s). With ``netcdf``, also what the first NetCDF write imports:
    netCDF4, and distributed, which xarray's to_netcdf imports to look up a dask
    scheduler (first write_results 0.40 s, later ones 0.03 s). Imports only: HDF5 is
    not thread-safe, and the thread may outlive an interrupted sweep. Returns the thread.
    """
    import threading

    def load() -> None:
        with contextlib.suppress(Exception):  # the real dataset and file report errors
            _dataset(_ONE_POINT, GridResults(_ONE_POINT), {})
            if netcdf:
                import netCDF4  # noqa: F401
                from dask import distributed  # noqa: F401

    thread = threading.Thread(target=load, name="symhyd-prefetch-xarray", daemon=True)
    thread.start()
    return thread


_ONE_POINT = SweepGrid((1.0,), (1.0,), (1.0,), (1.0,))


def _same_grid(ds, grid: SweepGrid) -> bool:
    coords = grid.coords()
    return all(
        ds.sizes[a] == len(coords[a]) and np.allclose(ds[a].values, coords[a], rtol=1e-12)
        for a in AXES
    )
