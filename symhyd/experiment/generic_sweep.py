"""Sweeps of any model's groups: the experiment of :mod:`symhyd.experiment.generic` on a grid.

The axes are groups of the card's scaling (by parameter, label or coordinate name: ``K``,
``K*``, ``Kstar``) and the test frequency ``freq``; the groups not on an axis are held
(given, or the card's nominal groups). It runs on the paper sweep's driver
(:mod:`symhyd.experiment.driver`):

* chunks of points, the most expensive (lowest f*) first, on the process pool of
  :mod:`symhyd.experiment.executors` (``workers``; a dead worker's chunks rerun on a fresh
  pool), or in this process; a chunk's experiment in one C call per point model
  (:func:`~symhyd.experiment.generic_points.compiled_points`) with ``method="rosenbrock"``;
* with ``out``: each finished chunk written atomically to ``<out>.partial/`` so that an
  interrupted sweep loses no finished chunk and a rerun computes only what is missing; the
  output locked while it runs, written atomically with CF attributes. The file records the
  card (``card`` attribute, JSON), how to load it again (``model_spec``) and the group
  formulas (``groups``), so later commands need no ``--model``.

The settings key (model declaration, the axes' names, held groups, options, symhyd
version) decides what may be reused: a checkpoint or an ``out`` of other settings is
refused, not mixed in. The axes' values are not in it: as the paper's sweep, a rerun
reuses every point it shares with earlier work by value, so a grid that grows or is
refined runs only its new points (an ``out`` holding points the new grid lacks is refused).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.chunks import CardPoints, _card, run_chunk
from symhyd.experiment.driver import (
    SweepWork,
    _expected_cost,
    check_run_options,
    drive,
    earlier_work,
)
from symhyd.experiment.generic import (
    check_group_value,
    experiment_groups,
    group_of,
    resolve_values,
)
from symhyd.experiment.generic_results import (
    DIAGNOSTICS,
    FREQ,
    GenericSweep,
    fit_variables,
    parse_axis,
    read_previous,
)
from symhyd.experiment.grid import AxesGrid

__all__ = ["FREQ", "GenericSweep", "run_generic_sweep", "parse_axis"]

#: Integration method of a sweep (the chunk's whole experiment in C).
DEFAULT_METHOD = "rosenbrock"
#: Most points in one default chunk, by method (as the variant and paper sweeps).
MAX_CHUNK = {"cvodes": 16, "rosenbrock": 512}
_CHUNKS_PER_WORKER = {"cvodes": 8, "rosenbrock": 16}


def _card_and_spec(model):
    from symhyd.models import card_of
    from symhyd.models.card import ModelCard

    if isinstance(model, str):
        from symhyd.models import get_card
        from symhyd.models.card import is_file_spec

        card = get_card(model)
        if is_file_spec(model):
            # An absolute path: the workers and a later command find the file from anywhere.
            file, _, name = model.rpartition(":") if not model.endswith(".py") else (model, "", "")
            model = str(Path(file).expanduser().resolve()) + (f":{name}" if name else "")
        return card, model
    card = model if isinstance(model, ModelCard) else card_of(model)
    return card, _library_name(card)


def _plan_key(card, options: dict) -> str:
    # The card's plan stored for the workers (a compiled sweep of a one-input model);
    # "" leaves them to build the card.
    if options.get("method") != "rosenbrock" or len(card.model.inputs) != 1:
        return ""
    from symhyd.experiment.generic import store_plan

    return store_plan(card)


def _library_name(card) -> str:
    from symhyd.models import get_card, names

    # The whole card must match: a library model with another amplitude or unity set goes
    # to the workers by value.
    for n in names():
        if get_card(n) == card:
            return n
    return ""


def _settings_key(card, axes: dict, held: dict, options: dict, values: bool = False) -> str:
    # values: the key symhyd gave before earlier points were reused by value (axis
    # values in it), accepted as an alias so that its checkpoints still resume.
    from symhyd._version import __version__
    from symhyd.cache import model_fingerprint
    from symhyd.experiment.store import _jsonable

    blob = json.dumps(
        {
            "model": model_fingerprint(card.model),
            "card": _jsonable(card.as_dict()),
            # The axes by name only: the points of an earlier grid are reused by value.
            "axes": _jsonable(axes) if values else list(axes),
            "held": _jsonable(held),
            "options": _jsonable(options),
            "version": __version__,
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _plan(freq_index: int, method: str):
    """The generic sweep's chunks: the lowest f* first, of a size set by ``method``."""

    def plan(pending, size, workers) -> list[list[int]]:
        def cost(task) -> float:
            return _expected_cost((0, 0, 0, 0, task[1 + freq_index]))

        tasks = sorted(pending, key=cost, reverse=True)
        if size is None:
            per = _CHUNKS_PER_WORKER[method] * max(1, workers)
            size = max(1, min(MAX_CHUNK[method], math.ceil(len(tasks) / per)))
        return [tasks[i : i + size] for i in range(0, len(tasks), size)]

    return plan


def run_generic_sweep(
    model,
    axes: Mapping[str, Sequence[float]],
    groups: Mapping[str, float] | None = None,
    *,
    out: str | os.PathLike | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    resume: bool = True,
    chunk_size: int | None = None,
    progress=None,
    reduce=None,
    long_names: Mapping[str, str] | None = None,
    worker_timeout: float | None = None,
    log=None,
    **options,
) -> GenericSweep:
    """The experiment of :mod:`symhyd.experiment.generic` on the full grid of ``axes``.

    Parameters
    ----------
    model : ModelCard, PortHamiltonianModel or str
        A card, a model (its card), a library name or ``FILE.py:NAME``.
    axes : mapping
        Axis name -> values, in array order: groups (``"K*"``, ``"K"``, ``"Kstar"``) and
        ``"freq"`` (f* > 0, required).
    groups : mapping, optional
        Groups held fixed; the others not on an axis take the card's nominal groups (a
        group without one is an error naming it).
    out : path, optional
        NetCDF file to write (atomically). Enables checkpoints in ``<out>.partial/`` and
        resuming; without it nothing is written.
    workers : int
        Local worker processes (default 1: this process). A card given by value is sent to
        the workers by value (it must pickle); a name or ``FILE.py:NAME`` by its text.
        Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a running Dask distributed scheduler (``tcp://host:8786``) to send the
        chunks to instead (workers need symhyd, one thread each: ``dask worker ADDRESS
        --nworkers N --nthreads 1``; the file of a ``FILE.py:NAME`` model must be readable
        at the same path there).
    resume : bool
        Reuse the checkpointed chunks, or an ``out`` of the same settings.
    chunk_size : int, optional
        Points per task (default by method: :data:`MAX_CHUNK`).
    progress : callable(done, total), optional
        Called after each finished chunk.
    reduce : callable, optional
        ``reduce(card, zero) -> card`` for groups at 0 (module-level, so that it pickles;
        default :func:`symhyd.experiment.generic.zero_card`).
    long_names : mapping, optional
        Axis -> ``long_name`` of its coordinate (default ``"K* = <formula>"``).
    worker_timeout : float, optional
        With ``scheduler``: give up after this many seconds without a connected worker
        (default :data:`symhyd.experiment.executors.DASK_WORKER_TIMEOUT`).
    log : callable, optional
        With ``scheduler``: messages about waiting for workers (default: stderr).
    **options
        amplitude, periods, rtol, atol, boundary, method (as
        :func:`~symhyd.experiment.card_point.run_generic_point`); ``representation="original"``
        (compiled method only) runs every point at a physical θ: the unity parameters at
        ``base_theta`` (θ [SI] in parameter order; default the card's nominal values), each
        group solved for its own parameter, results in scaled units (Theorem 1: the same
        numbers as the default ``"nondimensional"``, to the integrator's tolerance).

    Returns
    -------
    GenericSweep

    Raises
    ------
    ParameterError
        Bad axes, groups, workers, chunk_size or out; a grid too large; an ``out`` or a
        checkpoint of other settings; another sweep writing ``out``; an unreachable
        ``scheduler``.
    WorkerTimeout
        With ``scheduler``, when no Dask worker is connected for ``worker_timeout`` s.
    KeyboardInterrupt
        On Ctrl-C or SIGTERM; the finished chunks stay checkpointed, so a rerun resumes.

    Examples
    --------
    >>> from symhyd.experiment.generic_sweep import run_generic_sweep
    >>> sw = run_generic_sweep("cylinder-spring-load",
    ...     {"K*": [0.0, 0.5], "freq": [0.3]}, {"D*": 2.0, "A*": 0.8, "P*": 0.05})
    >>> sw.exists.shape
    (2, 1)
    """
    from symhyd.experiment.output_lock import OutputLock
    from symhyd.limits import BYTES_PER_SWEEP_POINT, MAX_SWEEP_POINTS, check_samples
    from symhyd.paths import writable_file

    card, spec_text = _card_and_spec(model)
    group_list = experiment_groups(card)
    if not group_list:
        raise ParameterError(f"model {card.name!r}: its scaling leaves no group to sweep")
    norm: dict[str, list[float]] = {}
    for raw, values in axes.items():
        if raw in (FREQ, "f*", "freq*"):
            name = FREQ
            vals = [float(v) for v in values]
            for v in vals:
                if not (math.isfinite(v) and v > 0):
                    raise ParameterError(f"freq = {v!r} is out of range: allowed f* > 0")
        else:
            g = group_of(card, raw)
            name = g.parameter
            vals = [check_group_value(g, v) for v in values]
        if name in norm:
            raise ParameterError(f"--axis {raw}: that axis is given twice")
        if not vals:
            raise ParameterError(f"--axis {raw}: no values")
        norm[name] = vals
    if FREQ not in norm:
        raise ParameterError("--freq: the sweep needs at least one test frequency f* > 0")
    swept = [a for a in norm if a != FREQ]
    held = resolve_values(card, groups, free=swept)
    for k in swept:
        held.pop(k, None)
    total = int(np.prod([len(v) for v in norm.values()]))
    timeout = check_run_options(workers, chunk_size, scheduler, worker_timeout)
    dask = None if scheduler is None else (scheduler, timeout, log)
    check_samples(
        total,
        limit=MAX_SWEEP_POINTS,
        bytes_each=BYTES_PER_SWEEP_POINT,
        what="the sweep grid (groups x f*)",
        options="--axis / --freq",
        unit="points",
    )
    options = {**options, "method": options.get("method") or DEFAULT_METHOD}
    if options["method"] not in MAX_CHUNK:
        raise ParameterError(
            f"method = {options['method']!r} is not known: allowed {sorted(MAX_CHUNK)}"
        )
    key = _settings_key(card, norm, held, options)
    out = None if out is None else writable_file(out, "--out")
    lock = contextlib.nullcontext() if out is None else OutputLock(out)
    target = spec_text or card
    meta = {
        "model": spec_text or card.name,
        "card": card.as_dict(),
        "groups": group_list,
        "long_names": dict(long_names or {}),
        # The file's dimension of each axis (K -> Kstar), to read an earlier out.
        "coords": tuple(
            FREQ if a == FREQ else next(g.coord for g in group_list if g.parameter == a)
            for a in norm
        ),
        "labels": tuple(
            "f*" if a == FREQ else next(g.label for g in group_list if g.parameter == a)
            for a in norm
        ),
    }
    with lock:
        return _sweep(
            CardPoints(target, tuple(norm), held, reduce, plan_key=_plan_key(card, options)),
            norm,
            meta,
            options,
            key,
            out,
            int(workers),
            resume,
            chunk_size,
            progress,
            dask,
        )


def _sweep(source, axes, meta, options, key, out, workers, resume, chunk_size, progress, dask):
    """The generic sweep on the one driver (:mod:`symhyd.experiment.driver`)."""
    from symhyd.models.card import is_file_spec

    target, held = source.target, source.held
    card = _card(target)
    aliases = (_settings_key(card, axes, held, options, values=True),)
    keys = tuple(card.fit_output_names)
    variables = fit_variables(card)
    layout = source.layout
    grid = AxesGrid(tuple((a, tuple(v)) for a, v in axes.items()))
    ckpt, previous, earlier = earlier_work(
        out,
        key,
        {"model": meta["model"], "axes": axes, "held": held, "options": options},
        resume,
        lambda path: read_previous(path, (key, *aliases), layout, meta["coords"]),
        layout,
        grid=grid,
        labels=", ".join(meta["labels"]),
        aliases=aliases,
    )
    address, timeout, log = dask or (None, None, None)
    work = SweepWork(
        run_chunk, source, options, __name__, _plan(list(axes).index(FREQ), options["method"])
    )
    results, stats, _ = drive(
        grid,
        layout,
        work,
        earlier=earlier,
        ckpt=ckpt,
        workers=workers,
        scheduler=address,
        chunk_size=chunk_size,
        on_chunk=progress,
        worker_timeout=timeout,
        log=log,
    )
    if progress is not None and stats.computed == 0:
        progress(grid.size, grid.size)
    arrays = results.arrays
    spec_text = target if isinstance(target, str) else ""
    sw = GenericSweep(
        model=spec_text if spec_text and not is_file_spec(spec_text) else card.name,
        model_spec=spec_text,
        card=meta["card"],
        groups=meta["groups"],
        axes=axes,
        held=held,
        fit_outputs=keys,
        exists=arrays["exists"],
        escape_time=arrays["escape_time"],
        escape_reason=np.where(arrays["escape_reason"] == "", None, arrays["escape_reason"]),
        fit=np.stack([arrays[v] for v in variables], axis=-1),
        settings_key=key,
        long_names=meta["long_names"],
        diagnostics={k: arrays[k] for k in DIAGNOSTICS},
        fit_variables=variables,
        representation=options.get("representation") or "nondimensional",
        options=options,
        computed=stats.computed,
        reused=stats.reused,
        elapsed_s=stats.elapsed,
        executor=stats.executor,
    )
    if out is not None:
        if stats.computed or previous is None:
            sw.to_netcdf(out)
        ckpt.discard()
    return sw
