"""Sweeps of a library variant: its experiment on a grid of (D*, A*, P*, f*) and extra groups.

A point is :func:`symhyd.experiment.variants.run_variant_point` (CVODES or the compiled
Rosenbrock method through Python, ~10-300 ms each). The machinery is the paper sweep's
(:mod:`symhyd.experiment.sweep`):

* chunks of points, the most expensive (lowest f*) first, on the forkserver pool of
  :mod:`symhyd.experiment.executors` (``workers``), or in this process;
* with ``out``: each finished chunk written atomically to ``<out>.partial/`` (one JSON
  file), so that an interrupted sweep (Ctrl-C, SIGTERM, SIGKILL, a dead worker) loses no
  finished chunk, and rerunning the same sweep computes only what is missing; the output
  locked against a second sweep while it runs, and written atomically with CF attributes.

The settings key (model declaration, axes, held groups, options, symhyd version) decides
what may be reused: a checkpoint or an ``out`` of other settings is refused, not mixed in.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.variant_points import compiled_points, python_points
from symhyd.experiment.variants import (
    DEFAULT_VARIANT_METHOD,
    GROUP_FORMULAS,
    group_key,
    registry_name,
    resolve_groups,
)

__all__ = ["AXES", "VariantChunk", "VariantSweep", "run_variant_sweep"]

AXES = ("Dstar", "Astar", "Pstar", "freq")

#: Most points in one default chunk, by method: a point through Python (CVODES) costs
#: ~10-300 ms, so small chunks balance the workers and an interrupt loses little; in C
#: (~0.5-3 ms a point) a chunk pays a task, a checkpoint file and its set-up, so chunks are
#: as long as the paper sweep's (about 16 a worker, at most 512 points).
MAX_VARIANT_CHUNK = {"cvodes": 16, "rosenbrock": 512}
_CHUNKS_PER_WORKER = {"cvodes": 8, "rosenbrock": 16}


@dataclass
class VariantChunk:
    """Results of one chunk of variant points (one entry a point).

    Attributes
    ----------
    flat : ndarray of int64
        Flat indices of the points in the sweep's array (C order over its axes).
    exists : ndarray of bool
    escape_time : ndarray of float
        t*_e [-], NaN where the state stayed in Ω.
    escape_reason : ndarray of str
        Face of Ω crossed, ``""`` where none.
    fit : ndarray (n, 4) of float
        FIT [%] of p_plus, p_minus, force, s.
    """

    flat: np.ndarray
    exists: np.ndarray
    escape_time: np.ndarray
    escape_reason: np.ndarray
    fit: np.ndarray

    def columns(self) -> dict[str, list]:
        """Plain lists by field name (JSON; NaN as JSON's NaN)."""
        return {
            "flat": self.flat.tolist(),
            "exists": self.exists.tolist(),
            "escape_time": self.escape_time.tolist(),
            "escape_reason": [str(r) for r in self.escape_reason],
            "fit": self.fit.tolist(),
        }

    @classmethod
    def from_columns(cls, columns: Mapping[str, Sequence]) -> VariantChunk:
        """Inverse of :meth:`columns`."""
        return cls(
            flat=np.asarray(columns["flat"], dtype=np.int64),
            exists=np.asarray(columns["exists"], dtype=bool),
            escape_time=np.asarray(columns["escape_time"], dtype=float),
            escape_reason=np.asarray(columns["escape_reason"], dtype=object),
            fit=np.asarray(columns["fit"], dtype=float).reshape(-1, 4),
        )


@dataclass
class VariantSweep:
    """A grid over (D*, A*, P*, f*) and extra-group axes of one variant.

    Attributes
    ----------
    model : str
    axes : dict
        Axis name -> values, in array order: ``Dstar, Astar, Pstar, freq`` then the extra
        group axes (group name without the star).
    held : dict
        Extra groups not swept, at their values.
    exists : ndarray of bool
    escape_time : ndarray of float (NaN: no escape)
    escape_reason : ndarray of object (str or None)
    fit : ndarray (..., 4) of float
        FIT [%] of p_plus, p_minus, force, s.
    computed, reused : int
        Points computed by this run, and taken from a checkpoint or an earlier ``out``.
    elapsed_s : float
        Wall time of the run [s].
    executor : str
        Where the points ran (``"serial"``, ``"process pool (N workers)"``).
    settings_key : str
        Hash of what the results depend on (model, axes, groups, options, version).
    """

    model: str
    axes: dict
    held: dict
    exists: np.ndarray
    escape_time: np.ndarray
    escape_reason: np.ndarray
    fit: np.ndarray
    computed: int = 0
    reused: int = 0
    elapsed_s: float = 0.0
    executor: str = "serial"
    settings_key: str = ""

    def to_dataset(self):
        """An :class:`xarray.Dataset` with the axes as coordinates (units "1")."""
        import xarray as xr

        from symhyd.numeric.fit import FIT_KEYS

        dims = tuple(_coord(a) for a in self.axes)
        coords = {
            _coord(a): (
                _coord(a),
                np.asarray(v, dtype=float),
                {"long_name": GROUP_FORMULAS.get(a, a), "units": "1"},
            )
            for a, v in self.axes.items()
        }
        data = {
            "exists": (
                dims,
                self.exists.astype(np.int8),
                {"units": "1", "long_name": "numerical existence"},
            ),
            "escape_time": (
                dims,
                self.escape_time,
                {"units": "1", "long_name": "t*_e (NaN: none)"},
            ),
            "escape_reason": (
                dims,
                np.where(self.escape_reason == None, "", self.escape_reason).astype(str),  # noqa: E711
                {"long_name": "face of Omega crossed"},
            ),
        }
        for i, k in enumerate(FIT_KEYS):
            data[f"fit_{k}"] = (dims, self.fit[..., i], {"units": "%", "long_name": f"FIT of {k}"})
        attrs = {
            "model": self.model,
            **{f"held_{_coord(k)}": v for k, v in self.held.items()},
            "computed": self.computed,
            "reused": self.reused,
            "elapsed_s": self.elapsed_s,
            "executor": self.executor,
            "settings_key": self.settings_key,
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def to_netcdf(self, path) -> Path:
        """Write :meth:`to_dataset` to ``path`` (NetCDF4, atomically, CF attributes)."""
        from symhyd.experiment.store import write_netcdf

        ds = self.to_dataset()
        return write_netcdf(ds, path, compressed=[v for v in ds.data_vars if v != "escape_reason"])


def _coord(axis: str) -> str:
    return axis if axis in AXES else f"{axis}star"


def _settings_key(model, axes: dict, held: dict, options: dict) -> str:
    from symhyd._version import __version__
    from symhyd.cache import model_fingerprint
    from symhyd.experiment.store import _jsonable

    blob = json.dumps(
        {
            "model": model_fingerprint(model),
            "axes": _jsonable(axes),
            "held": _jsonable(held),
            "options": _jsonable(options),
            "version": __version__,
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _variant_chunk(spec, options: dict, flats) -> VariantChunk:
    """Run the points ``flats`` of a sweep (in a worker or in this process).

    With ``method="rosenbrock"`` the whole experiment of the chunk runs in C (one call per
    reduced model, :func:`~symhyd.experiment.variant_points.compiled_points`); otherwise point by point through
    :func:`~symhyd.experiment.variants.run_variant_point`.
    """
    model, axes, swept, held = spec
    shape = tuple(len(v) for v in axes.values())
    points = []
    for flat in flats:
        idx = np.unravel_index(int(flat), shape)
        vals = {a: axes[a][i] for a, i in zip(axes, idx, strict=True)}
        g = {**held, **{k: vals[k] for k in swept}}
        points.append((vals["Dstar"], vals["Astar"], vals["Pstar"], vals["freq"], g))
    if options["method"] == "rosenbrock":
        out = compiled_points(model, points, options)
    else:
        out = python_points(model, points, options)
    return VariantChunk(np.asarray(flats, dtype=np.int64), *out)


def _chunks(
    pending: list[int], freq_of, size: int | None, workers: int, method: str
) -> list[list[int]]:
    # The most expensive points first (the pool then ends on short chunks), by the paper
    # sweep's cost model in f*.
    from symhyd.experiment.sweep import _expected_cost

    pending = sorted(pending, key=lambda i: _expected_cost((i, 0, 0, 0, freq_of(i))), reverse=True)
    if size is None:
        per = _CHUNKS_PER_WORKER[method] * max(1, workers)
        size = max(1, min(MAX_VARIANT_CHUNK[method], math.ceil(len(pending) / per)))
    return [pending[i : i + size] for i in range(0, len(pending), size)]


def _previous(out: Path, key: str, shape: tuple[int, ...]):
    """The arrays of a finished ``out``; refused (one line) if it holds other settings."""
    import xarray as xr

    try:
        with xr.open_dataset(out, engine="netcdf4") as ds:
            ds.load()
    except Exception:  # noqa: BLE001 - any unreadable file: refuse with one line
        raise ParameterError(
            f"--out {str(out)!r} exists but is not a readable variant sweep; rerun with "
            f"--no-resume to overwrite it, or choose another --out"
        ) from None
    if ds.attrs.get("settings_key") != key or ds["exists"].shape != shape:
        raise ParameterError(
            f"--out {str(out)!r} holds results of other settings (model, axes, groups, "
            f"tolerances, ...); rerun with --no-resume to overwrite it, or choose another --out"
        )
    from symhyd.numeric.fit import FIT_KEYS

    reason = ds["escape_reason"].values.astype(object)
    reason[reason == ""] = None
    fit = np.stack([ds[f"fit_{k}"].values for k in FIT_KEYS], axis=-1)
    return ds["exists"].values.astype(bool), ds["escape_time"].values, reason, fit


def run_variant_sweep(
    model,
    Dstar: Sequence[float],
    Astar: Sequence[float],
    Pstar: Sequence[float],
    freq: Sequence[float],
    group_axes: Mapping[str, Sequence[float]] | None = None,
    groups: Mapping[str, float] | None = None,
    *,
    out: str | os.PathLike | None = None,
    workers: int = 1,
    resume: bool = True,
    chunk_size: int | None = None,
    progress=None,
    **options,
) -> VariantSweep:
    """:func:`~symhyd.experiment.variants.run_variant_point` on the full grid of the axes.

    Parameters
    ----------
    model : PortHamiltonianModel or str
    Dstar, Astar, Pstar, freq : sequences of float
    group_axes : mapping group name -> values, optional
        Swept extra groups (``{"K*": [0, 0.5, 5]}``).
    groups : mapping, optional
        Extra groups held fixed (others at :data:`~symhyd.experiment.variants.GROUP_DEFAULTS`).
    out : path, optional
        NetCDF file to write (atomically). Enables checkpoints in ``<out>.partial/`` and
        resuming; without it nothing is written.
    workers : int
        Local worker processes (default 1: this process). A model that is not in the
        library is sent to the workers by value (it must pickle).
    resume : bool
        Reuse the checkpointed chunks, or an ``out`` of the same settings (then nothing
        is computed). ``False`` discards them.
    chunk_size : int, optional
        Points per task (default by method: :data:`MAX_VARIANT_CHUNK`).
    progress : callable(done, total), optional
        Called after each finished chunk (``done`` counts reused points too).
    **options
        Passed to :func:`~symhyd.experiment.variants.run_variant_point` (amplitude,
        periods, rtol, atol, boundary, method). With ``method="rosenbrock"`` (the default)
        a chunk's experiment runs in one C call per reduced model (:func:`~symhyd.experiment.variant_points.compiled_points`),
        the same experiment as run_variant_point's with that method.

    Returns
    -------
    VariantSweep

    Raises
    ------
    ParameterError
        Bad workers, chunk_size or out, a grid too large for memory, an ``out`` or a
        checkpoint of other settings, or another sweep writing ``out``.
    KeyboardInterrupt
        On Ctrl-C or SIGTERM; the finished chunks stay checkpointed, so a rerun resumes.
    """
    from symhyd.experiment.store import OutputLock
    from symhyd.limits import BYTES_PER_SWEEP_POINT, MAX_SWEEP_POINTS, check_samples
    from symhyd.models import get, names, resolve
    from symhyd.paths import writable_file

    full = resolve(model)
    name = registry_name(full)
    swept = {group_key(k): [float(v) for v in vs] for k, vs in (group_axes or {}).items()}
    held = resolve_groups(full, groups)
    resolve_groups(full, {k: v[0] for k, v in swept.items()})  # names checked up front
    for k in swept:
        held.pop(k, None)
    axes = {"Dstar": list(Dstar), "Astar": list(Astar), "Pstar": list(Pstar), "freq": list(freq)}
    axes = {k: [float(v) for v in vs] for k, vs in axes.items()}
    axes.update(swept)
    total = int(np.prod([len(v) for v in axes.values()]))
    if int(workers) < 1:
        raise ParameterError(f"workers = {workers!r} is out of range: allowed workers >= 1")
    if chunk_size is not None and int(chunk_size) < 1:
        raise ParameterError(f"chunk_size = {chunk_size!r} is out of range: allowed >= 1")
    check_samples(
        total,
        limit=MAX_SWEEP_POINTS,
        bytes_each=BYTES_PER_SWEEP_POINT,
        what="the variant sweep grid (D* x A* x P* x f* x groups)",
        options="--dstar / --astar / --pstar / --freq / --axis",
        unit="points",
    )
    # The method resolved, so that the default and the same method named share a key.
    options = {**options, "method": options.get("method") or DEFAULT_VARIANT_METHOD}
    key = _settings_key(full, axes, held, options)
    out = None if out is None else writable_file(out, "--out")
    lock = contextlib.nullcontext() if out is None else OutputLock(out)
    # A library model goes to the workers by name (they resolve it once), another by value.
    target = name if name in names() and get(name) == full else full
    with lock:
        return _run(
            (target, axes, tuple(swept), held),
            options,
            key,
            out,
            int(workers),
            resume,
            chunk_size,
            progress,
        )


def _run(spec, options, key, out, workers, resume, chunk_size, progress) -> VariantSweep:
    from symhyd.experiment.executors import _run_pool
    from symhyd.experiment.store import _Checkpoint

    target, axes, swept, held = spec
    name = target if isinstance(target, str) else registry_name(target)
    shape = tuple(len(v) for v in axes.values())
    total = int(np.prod(shape))
    exists = np.zeros(shape, dtype=bool)
    te = np.full(shape, np.nan)
    reason = np.full(shape, None, dtype=object)
    fits = np.full((*shape, 4), np.nan)
    done = np.zeros(total, dtype=bool)
    ckpt = None
    if out is not None:
        ckpt = _Checkpoint(
            out,
            key,
            {"model": name, "axes": axes, "held": held, "options": options},
            decode=VariantChunk.from_columns,
        )
        if not resume:
            ckpt.discard()
        else:
            if out.exists():
                prev = _previous(out, key, shape)
                sw = VariantSweep(name, axes, held, *prev, reused=total, settings_key=key)
                if progress is not None:
                    progress(total, total)
                return sw
            if ckpt.exists() and ckpt.stored_key() != key:
                raise ParameterError(
                    f"checkpoint {str(ckpt.dir)!r} was made with other settings; rerun with "
                    f"--no-resume to discard it, or choose another --out"
                )

    def put(chunk: VariantChunk) -> None:
        idx = np.unravel_index(chunk.flat, shape)
        exists[idx] = chunk.exists
        te[idx] = chunk.escape_time
        reason[idx] = np.where(chunk.escape_reason == "", None, chunk.escape_reason)
        fits[idx] = chunk.fit
        done[chunk.flat] = True

    if ckpt is not None and resume:
        for chunk in ckpt.load():
            put(chunk)
    reused = int(done.sum())
    freq_axis = np.asarray(axes["freq"])
    n_after_freq = int(np.prod(shape[4:]))  # the group axes follow f* in C order

    def freq_of(i: int) -> float:
        return float(freq_axis[(i // n_after_freq) % len(freq_axis)])

    pending = [int(i) for i in np.flatnonzero(~done)]
    chunks = _chunks(pending, freq_of, chunk_size, workers, options["method"])
    stats = {"computed": 0, "executor": "serial"}
    t0 = time.perf_counter()

    def finish(chunk: VariantChunk) -> None:
        put(chunk)
        if ckpt is not None:
            ckpt.save(chunk)
        stats["computed"] += len(chunk.flat)
        if progress is not None:
            progress(reused + stats["computed"], total)

    if chunks:
        if ckpt is not None:
            ckpt.create()
        if workers == 1 or len(chunks) == 1:
            for c in chunks:
                finish(_variant_chunk(spec, options, c))
        else:
            stats["executor"] = f"process pool ({workers} workers)"
            _run_pool(
                workers, spec, options, chunks, finish, runner=_variant_chunk, module=__name__
            )
    sw = VariantSweep(
        name,
        axes,
        held,
        exists,
        te,
        reason,
        fits,
        computed=stats["computed"],
        reused=reused,
        elapsed_s=time.perf_counter() - t0,
        executor=stats["executor"],
        settings_key=key,
    )
    if out is not None:
        sw.to_netcdf(out)
        ckpt.discard()
    return sw
