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
from symhyd.experiment.variants import (
    DEFAULT_VARIANT_METHOD,
    GROUP_FORMULAS,
    group_key,
    registry_name,
    resolve_groups,
    run_variant_point,
)

__all__ = ["AXES", "VariantChunk", "VariantSweep", "run_variant_sweep"]

AXES = ("Dstar", "Astar", "Pstar", "freq")

#: Most points in one default chunk: a variant point costs ~10-300 ms of Python and
#: CVODES, so small chunks balance the workers and an interrupt loses little.
MAX_VARIANT_CHUNK = 16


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
    reduced model, :func:`_compiled_points`); otherwise point by point through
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
        out = _compiled_points(model, points, options)
    else:
        out = _python_points(model, points, options)
    return VariantChunk(np.asarray(flats, dtype=np.int64), *out)


def _python_points(model, points, options):
    n = len(points)
    exists = np.zeros(n, dtype=bool)
    te = np.full(n, np.nan)
    reason = np.full(n, "", dtype=object)
    fit = np.full((n, 4), np.nan)
    for j, (D, A, P, f, g) in enumerate(points):
        r = run_variant_point(model, D, A, P, f, g, **options)
        exists[j] = r.exists
        te[j] = math.nan if r.escape_time is None else r.escape_time
        reason[j] = r.escape_reason or ""
        fit[j] = [r.fit[k] for k in ("p_plus", "p_minus", "force", "s")]
    return exists, te, reason, fit


#: θ entries that θ_special fixes at 1 (Proposition 1's unity parameters): the compiled
#: variant libraries are specialised to them, as the paper cylinder's is.
_UNITY_NAMES = ("M", "L", "A+", "b", "C")


def _reduced(model, groups):
    from symhyd.experiment.variants import reduced_model
    from symhyd.models import resolve

    full = resolve(model)
    return reduced_model(full, tuple(k for k, v in groups.items() if v == 0.0))


def _library(m):
    """The compiled Rosenbrock library of (reduced) model ``m``, specialised to θ_special."""
    from symhyd.numeric.problem import scaled_problem
    from symhyd.numeric.rosenbrock import load_library
    from symhyd.numeric.rosenbrock.source import model_key
    from symhyd.numeric.signals import Sine

    problem = scaled_problem(m, Sine)
    unity = tuple(i for i, n in enumerate(m.parameter_names) if n in _UNITY_NAMES)
    lib, _ = load_library(model_key(m), Sine, None, lambda: problem, unity)
    return problem, lib


def _compiled_points(model, points, options):
    """The experiment of variant points in C (:func:`~symhyd.experiment.compiled_experiment.run_prepared`).

    The same experiment as :func:`~symhyd.experiment.variants.run_variant_point` with
    ``method="rosenbrock"``: θ_special with the groups, the test state, the FIT grid of
    step ~ fit_step(f*) on [0, periods/f*], the linearization at the paper's reference
    point (AD at the one-sided opening), outputs (p+, p−, f, s) linear in x.
    """
    from symhyd.experiment.chunk import LANES
    from symhyd.experiment.compiled_experiment import run_prepared
    from symhyd.experiment.point import DEFAULT_AMPLITUDE, DEFAULT_PERIODS
    from symhyd.experiment.variants import _theta, linearization, test_state
    from symhyd.numeric import defaults
    from symhyd.numeric.domain import scale_fallback
    from symhyd.numeric.fit import fit_step
    from symhyd.numeric.functions import output_matrix
    from symhyd.numeric.signals import sine

    amp = options.get("amplitude")
    periods = options.get("periods")
    amp = DEFAULT_AMPLITUDE if amp is None else float(amp)
    periods = DEFAULT_PERIODS if periods is None else float(periods)
    rtol = options.get("rtol")
    atol = options.get("atol")
    eps = defaults.boundary_eps(options.get("boundary", "closed"), defaults.DEFAULT_BOUNDARY_TOL)
    n = len(points)
    exists = np.zeros(n, dtype=bool)
    te = np.full(n, np.nan)
    reason = np.full(n, "", dtype=object)
    fit = np.full((n, 4), np.nan)
    by_model: dict = {}
    for j, pt in enumerate(points):
        m = _reduced(model, pt[4])
        by_model.setdefault(id(m), (m, []))[1].append(j)
    for m, js in by_model.values():
        problem, lib = _library(m)
        ths = [_theta(m, *points[j][:3], points[j][4]) for j in js]
        theta = np.array([m.theta_values(t) for t in ths], dtype=float)
        x0 = np.array([test_state(m, t) for t in ths], dtype=float)
        # The error weights as simulate() takes them (a scale the rules leave 0: |x0|, else 1).
        xs = np.array(
            [
                scale_fallback(problem.natural_state_scale(t), x)
                for t, x in zip(theta, x0, strict=True)
            ]
        )
        m0 = np.array(
            [problem.margins_numpy(x0[i][None], theta[i], xs[i], eps)[0] for i in range(len(js))]
        )
        run = problem.inside_numpy(m0)
        freq = np.array([points[j][3] for j in js], dtype=float)
        T = periods / freq
        n_steps = np.array([max(1, round(T[i] / fit_step(freq[i]))) for i in range(len(js))])
        sig_of: dict = {}  # one signal per f*: the C call sets up its input once
        signals = [sig_of.setdefault(f, sine(amp, f)) for f in freq.tolist()]

        # The linearized model at every point. The C observer has no affine term: c is
        # rounding (~1e-16 at the one-sided opening) for the library models; a model with
        # a real one runs point by point.
        lin = [linearization(m, t) for t in ths]
        if any(np.abs(c).max() > 1e-9 * amp * np.abs(b).max() for _, b, c in lin):
            sub = _python_points(model, [points[j] for j in js], options)
            for dst, src in zip((exists, te, reason, fit), sub, strict=True):
                dst[np.asarray(js)] = src
            continue
        Cy = np.array([output_matrix(m, t) for t in ths])
        A_all = np.array([a for a, _, _ in lin])
        B_all = np.array([b for _, b, _ in lin])

        def linear(idx, A_all=A_all, B_all=B_all, Cy=Cy):
            return A_all[idx], B_all[idx], Cy[idx]

        r = run_prepared(
            lib,
            theta=theta,
            x0=x0,
            x_scale=xs,
            T=T,
            n_steps=n_steps,
            signals=signals,
            run=run,
            linear=linear,
            ny=4,
            boundary_eps=eps,
            rtol=defaults.DEFAULT_RTOL if rtol is None else float(rtol),
            atol=defaults.DEFAULT_ATOL if atol is None else float(atol),
            escape_rtol=defaults.DEFAULT_ESCAPE_RTOL,
            max_steps=defaults.DEFAULT_MAX_STEPS,
            keep_states=False,
            lanes=LANES,
        )
        face = r.face.copy()
        face[~run] = np.argmin(m0[~run], axis=1) if (~run).any() else face[~run]
        escaped = (r.status == 1) | ~run
        js = np.asarray(js)
        exists[js] = r.status == 0
        te[js] = np.where(~run, 0.0, np.where(escaped, r.res[:, 1] * T, np.nan))
        reason[js] = [
            problem.face_names[f] if e else "" for f, e in zip(face, escaped, strict=True)
        ]
        fit[js] = r.fit
    return exists, te, reason, fit


def _chunks(pending: list[int], freq_of, size: int | None, workers: int) -> list[list[int]]:
    # The most expensive points first (the pool then ends on short chunks), by the paper
    # sweep's cost model in f*.
    from symhyd.experiment.sweep import _expected_cost

    pending = sorted(pending, key=lambda i: _expected_cost((i, 0, 0, 0, freq_of(i))), reverse=True)
    if size is None:
        size = max(1, min(MAX_VARIANT_CHUNK, math.ceil(len(pending) / (8 * max(1, workers)))))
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
        Points per task (default: ~8 tasks a worker, at most :data:`MAX_VARIANT_CHUNK`).
    progress : callable(done, total), optional
        Called after each finished chunk (``done`` counts reused points too).
    **options
        Passed to :func:`~symhyd.experiment.variants.run_variant_point` (amplitude,
        periods, rtol, atol, boundary, method). With ``method="rosenbrock"`` (the default)
        a chunk's experiment runs in one C call per reduced model (:func:`_compiled_points`),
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
    chunks = _chunks(pending, freq_of, chunk_size, workers)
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
