"""The D*A*P* sweep of Section IV: the experiment at every grid point and frequency.

:func:`run_sweep` runs the one-point experiment (:func:`symhyd.experiment.point.run_point`:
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
import inspect
import json
import math
import os
import shutil
import signal
import threading
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from symhyd.experiment.grid import AXES, SweepGrid
from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA, ParameterError

__all__ = [
    "DATA_VARS",
    "FIT_OUTPUTS",
    "PAPER_TABLE_I",
    "REPRESENTATIONS",
    "SweepSettings",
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

#: Representations the sweep can run in.
REPRESENTATIONS = ("nondimensional", "original")

#: FIT outputs y0 = (p+, p-, f, s) and their data-variable names.
FIT_OUTPUTS: dict[str, str] = {
    "p_plus": "fit_p_plus",
    "p_minus": "fit_p_minus",
    "force": "fit_force",
    "s": "fit_s",
}

#: Data variables of a sweep dataset, with (dtype kind, fill value, units, description).
DATA_VARS: dict[str, tuple[str, object, str, str]] = {
    "exists": ("bool", False, "1", "numerical existence: the state stays in Omega on [0, 5/f*]"),
    "escape_time": (
        "float",
        math.nan,
        "1 (t*)",
        "first time t*_e the state leaves Omega; NaN if none",
    ),
    "escape_reason": (
        "str",
        "",
        "",
        "face of Omega crossed at t*_e (s_upper, ..., p_minus_high); '' if none",
    ),
    "fit_p_plus": (
        "float",
        math.nan,
        "%",
        "FIT of the linearized p+* against the nominal p+* on [0, T_e]",
    ),
    "fit_p_minus": (
        "float",
        math.nan,
        "%",
        "FIT of the linearized p-* against the nominal p-* on [0, T_e]",
    ),
    "fit_force": (
        "float",
        math.nan,
        "%",
        "FIT of the linearized f* against the nominal f* on [0, T_e]",
    ),
    "fit_s": (
        "float",
        math.nan,
        "%",
        "FIT of the linearized s* against the nominal s* on [0, T_e]",
    ),
    "steps": ("int", -1, "1", "integrator steps"),
    "rhs_evals": ("int", -1, "1", "right-hand-side evaluations of the nominal model"),
    "wall_time": ("float", math.nan, "s", "wall-clock time of the experiment at this point"),
    "cpu_time": (
        "float",
        math.nan,
        "s",
        "CPU time of the experiment at this point (process time: robust to other load)",
    ),
}

#: Table I of the paper (20-sim): f* -> (seconds in original, seconds in proposed).
PAPER_TABLE_I: dict[float, tuple[float, float]] = {
    0.001: (6942.0, 3131.0),
    0.002: (9028.0, 4777.0),
    0.003: (8242.0, 3909.0),
    0.02: (3295.0, 1722.0),
    0.1: (1675.0, 841.0),
    0.3: (1205.0, 572.0),
    0.5: (695.0, 486.0),
    10.0: (374.0, 272.0),
}

#: Initial-state convention, recorded in every dataset (READING-NOTES §1).
INITIAL_STATE_CONVENTION = (
    "x*(0) = X_s^-1 x(0) with x(0) = (0, 0, P/2, (A+/A-) P/2), i.e. (0, 0, P*/2, P*/(2 A*)) "
    "(Theorem 1; not the printed (0, 0, P*/2, A* P*/2))"
)

_RECORD_FIELDS = tuple(DATA_VARS)


@dataclass(frozen=True)
class SweepSettings:
    """Settings of the experiment that every point of a sweep shares.

    ``None`` means "the default of the point function" (:func:`symhyd.experiment.point.run_point`);
    the resolved values are recorded in the dataset attributes.

    Attributes
    ----------
    representation : {"nondimensional", "original"}
        Simulate (3)(4) at θ_special(θ*), or (1)(2) at the physical θ that maps to θ*
        with ``base_theta``'s (M, A+, L, b, C).
    amplitude : float
        Input amplitude A_u* [-] (paper: 0.01).
    periods : float
        Test period in input periods: T_u* = periods / f* (paper: 5).
    rtol, atol : float, optional
        Integrator tolerances.
    boundary : str
        Boundary convention of Ω (READING-NOTES §3): ``"closed"`` (default; pressures in
        [0, P*] are inside, a start on the boundary that moves inward stays inside) or
        ``"open"``/``"paper"`` (the boundary itself counts as outside).
    base_theta : tuple of 8 float
        θ whose (M, A+, L, b, C) the original representation uses (default: Figure 2).
    backend : str, optional
        Right-hand-side / integrator backend of the point function (e.g. ``"casadi"``,
        ``"generated"``; default: the point function's).
    method : str, optional
        Integration method of the point function (``"rosenbrock"``, the compiled default of
        :func:`symhyd.experiment.point.run_point`, or ``"cvodes"``).
    """

    representation: str = "nondimensional"
    amplitude: float = 0.01
    periods: float = 5.0
    rtol: float | None = None
    atol: float | None = None
    boundary: str | None = "closed"
    base_theta: tuple[float, ...] = FIGURE2_THETA
    backend: str | None = None
    method: str | None = None

    def __post_init__(self) -> None:
        if self.representation not in REPRESENTATIONS:
            raise ParameterError(
                f"representation {self.representation!r} is unknown: allowed "
                + " or ".join(repr(r) for r in REPRESENTATIONS)
            )
        for name in ("amplitude", "periods", "rtol", "atol"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(float(v)) and float(v) > 0):
                raise ParameterError(f"{name} = {v!r} is out of range: allowed {name} > 0")
        object.__setattr__(self, "base_theta", tuple(float(v) for v in self.base_theta))

    def point_kwargs(self) -> dict:
        """Keyword arguments for the point function (``None`` values left out)."""
        kw = {
            "amplitude": self.amplitude,
            "periods": self.periods,
            "representation": self.representation,
            "base_theta": self.base_theta,
            "rtol": self.rtol,
            "atol": self.atol,
            "boundary": self.boundary,
            "backend": self.backend,
            "method": self.method,
        }
        return {k: v for k, v in kw.items() if v is not None}

    def resolved(self, point_function: Callable) -> dict:
        """All settings with ``None`` replaced by the point function's defaults."""
        out = asdict(self)
        try:
            params = inspect.signature(point_function).parameters
        except (TypeError, ValueError):
            params = {}
        module = inspect.getmodule(point_function)
        for name, value in out.items():
            if value is None and name in params:
                default = params[name].default
                out[name] = None if default is inspect.Parameter.empty else default
            if out[name] is None:  # e.g. rtol=None meaning "the simulator's DEFAULT_RTOL"
                out[name] = getattr(module, f"DEFAULT_{name.upper()}", None)
        out["base_theta"] = list(self.base_theta)
        return out


@dataclass
class _SweepStats:
    # What one call of run_sweep did; copied into ds.attrs.

    total: int = 0
    reused: int = 0
    computed: int = 0
    chunks: int = 0
    elapsed: float = 0.0
    workers: int = 1
    executor: str = "serial"


# --------------------------------------------------------------------------------------
# Worker side
# --------------------------------------------------------------------------------------


def _get(result, name, default=None):
    if isinstance(result, Mapping):
        return result.get(name, default)
    return getattr(result, name, default)


def _num(v, default=math.nan) -> float:
    if v is None:
        return default
    try:
        f = float(v)
    except (TypeError, ValueError):
        return default
    return f


def _record(result, wall_time: float) -> dict:
    """Flatten a PointResult (or its ``as_dict()``) into one record of DATA_VARS."""
    fit = _get(result, "fit", None) or {}
    exists = bool(_get(result, "exists", False))
    reason = _get(result, "escape_reason", None)
    rec = {
        "exists": exists,
        "escape_time": _num(_get(result, "escape_time", None)),
        "escape_reason": "" if reason is None else str(reason),
        "steps": int(_num(_get(result, "steps", None), -1)),
        "rhs_evals": int(_num(_get(result, "rhs_evals", None), -1)),
        "wall_time": _num(_get(result, "wall_time", None), wall_time),
    }
    for key, var in FIT_OUTPUTS.items():
        rec[var] = _num(fit.get(key) if isinstance(fit, Mapping) else getattr(fit, key, None))
    return rec


#: A cheap point (f* = 10: t* in [0, 0.5]) run once per process and settings before any
#: timed point, so that one-time set-up (building casadi functions, about 1 s) does not
#: land in the first points' wall_time and skew Table I.
WARMUP_POINT = (1.0, 0.9, 0.035, 10.0)
_WARMED: set = set()


def _warm_up(point_function: Callable, kwargs: dict) -> None:
    key = (_function_name(point_function), json.dumps(_jsonable(kwargs), sort_keys=True))
    if key in _WARMED:
        return
    _WARMED.add(key)
    with contextlib.suppress(Exception):  # a failing warm-up shows again on a real point
        point_function(*WARMUP_POINT, **kwargs)


# The numerics are not thread-safe (cached casadi integrators hold work memory), and a
# Dask worker may run several tasks in threads: one chunk at a time per process. For
# parallelism on a cluster, start workers with one thread each (dask worker --nthreads 1).
_CHUNK_LOCK = threading.Lock()


def _run_chunk(point_function: Callable, kwargs: dict, tasks: Sequence[tuple]) -> list[dict]:
    """Run one chunk of (flat, D*, A*, P*, f*) tasks; return one record per task."""
    with _CHUNK_LOCK:
        return _run_chunk_unlocked(point_function, kwargs, tasks)


def _run_chunk_unlocked(point_function, kwargs, tasks) -> list[dict]:
    _warm_up(point_function, kwargs)
    out = []
    for flat, D, A, P, f in tasks:
        t0, c0 = time.perf_counter(), time.process_time()
        result = point_function(D, A, P, f, **kwargs)
        c1 = time.process_time()
        rec = _record(result, time.perf_counter() - t0)
        rec["cpu_time"] = c1 - c0
        rec.update(flat=int(flat), Dstar=D, Astar=A, Pstar=P, freq=f)
        out.append(rec)
    return out


def _ignore_sigint() -> None:
    # Ctrl-C is handled once, by the parent, which checkpoints and stops the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


# --------------------------------------------------------------------------------------
# Checkpoints
# --------------------------------------------------------------------------------------


def checkpoint_dir(out: str | os.PathLike) -> Path:
    """The sidecar directory ``<out>.partial/`` that holds the finished chunks of ``out``."""
    out = Path(out)
    return out.with_name(out.name + ".partial")


def _value_key(D, A, P, f) -> tuple:
    # Points are matched by value (12 significant digits), so a rerun with a changed grid
    # still reuses every point it shares with earlier work.
    return tuple(float(f"{float(v):.12g}") for v in (D, A, P, f))


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


class _Checkpoint:
    """Finished chunks of one sweep, one JSON file each, in ``<out>.partial/``."""

    def __init__(self, out: Path, key: str, meta: dict):
        self.dir = checkpoint_dir(out)
        self.key = key
        self.meta = meta

    def manifest_path(self) -> Path:
        return self.dir / "manifest.json"

    def exists(self) -> bool:
        return self.manifest_path().exists()

    def stored_key(self) -> str | None:
        try:
            return json.loads(self.manifest_path().read_text())["settings_key"]
        except (OSError, ValueError, KeyError):
            return None

    def discard(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)

    def create(self) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        if not self.exists():
            _atomic_write_text(
                self.manifest_path(), json.dumps({"settings_key": self.key, **self.meta}, indent=1)
            )

    def load(self) -> list[dict]:
        records = []
        for path in sorted(self.dir.glob("chunk-*.json")):
            try:
                data = json.loads(path.read_text())
            except (OSError, ValueError):
                continue  # a torn file cannot exist (os.replace), but be lenient
            if data.get("settings_key") == self.key:
                records.extend(data["records"])
        return records

    def save(self, records: list[dict]) -> None:
        name = f"chunk-{records[0]['flat']:08d}-{uuid.uuid4().hex[:8]}.json"
        payload = {"settings_key": self.key, "records": records}
        _atomic_write_text(self.dir / name, json.dumps(payload))


# --------------------------------------------------------------------------------------
# Dataset
# --------------------------------------------------------------------------------------


def _empty_arrays(shape) -> dict[str, np.ndarray]:
    arrays = {}
    for name, (kind, fill, _, _) in DATA_VARS.items():
        dtype = {"bool": bool, "float": float, "int": np.int64, "str": object}[kind]
        arrays[name] = np.full(shape, fill, dtype=dtype)
    return arrays


def _to_dataset(grid: SweepGrid, records: Mapping[int, dict], attrs: dict):
    import xarray as xr

    arrays = _empty_arrays(grid.shape)
    for flat, rec in records.items():
        idx = grid.index(flat)
        for name, (_, fill, _, _) in DATA_VARS.items():
            arrays[name][idx] = rec.get(name, fill)
    data_vars = {}
    for name, (_, _, units, desc) in DATA_VARS.items():
        data_vars[name] = (AXES, arrays[name], {"units": units, "long_name": desc})
    coords = grid.coords()
    coord_attrs = {
        "Dstar": "D* = D sqrt(L/(M b A+)), nondimensional damping",
        "Astar": "A* = A-/A+, area ratio",
        "Pstar": "P* = P/b, nondimensional source pressure",
        "freq": "f* = T_s f_u, nondimensional test frequency",
    }
    ds = xr.Dataset(
        data_vars,
        coords={a: (a, coords[a], {"long_name": coord_attrs[a], "units": "1"}) for a in AXES},
        attrs=attrs,
    )
    return ds


def _jsonable(v):
    if isinstance(v, str | int | float | bool) or v is None:
        return v
    if isinstance(v, Mapping):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, Iterable):
        return [_jsonable(x) for x in v]
    return repr(v)


def _netcdf_attrs(attrs: dict) -> dict:
    # NetCDF attributes are numbers or strings; None and nested values go in as JSON text.
    out = {}
    for k, v in attrs.items():
        if isinstance(v, bool):
            out[k] = int(v)
        elif isinstance(v, str | int | float):
            out[k] = v
        else:
            out[k] = json.dumps(_jsonable(v))
    return out


def write_results(ds, out: str | os.PathLike) -> Path:
    """Write a sweep dataset to NetCDF (netCDF4 engine) atomically: temp file, then rename.

    Parameters
    ----------
    ds : xarray.Dataset
        A dataset from :func:`run_sweep`.
    out : path
        Destination ``.nc`` file; its directory is created if needed.

    Returns
    -------
    Path
        ``out``.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{uuid.uuid4().hex}.tmp")
    ds = ds.copy()
    ds.attrs = _netcdf_attrs(ds.attrs)
    encoding = {
        name: {"zlib": True, "complevel": 4} for name in DATA_VARS if name != "escape_reason"
    }
    try:
        ds.to_netcdf(tmp, engine="netcdf4", encoding=encoding)
        os.replace(tmp, out)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    return out


def open_results(path: str | os.PathLike):
    """Load a sweep NetCDF file fully into memory (the file is closed on return).

    Returns
    -------
    xarray.Dataset
        With ``exists`` as bool and ``escape_reason`` as str.
    """
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise ParameterError(f"results file {str(path)!r} does not exist")
    with xr.open_dataset(path, engine="netcdf4") as ds:
        ds = ds.load()
    missing = [v for v in DATA_VARS if v not in ds.data_vars and v not in ("steps", "cpu_time")]
    if missing or any(a not in ds.coords for a in AXES):
        raise ParameterError(f"{str(path)!r} is not a symhyd sweep file (missing {missing})")
    ds["exists"] = ds["exists"].astype(bool)
    ds["escape_reason"] = ds["escape_reason"].astype(str)
    return ds


def _records_from_dataset(ds) -> list[dict]:
    recs = []
    stacked = {name: ds[name].values for name in DATA_VARS if name in ds}
    grid_vals = [ds[a].values for a in AXES]
    for idx in np.ndindex(*stacked["exists"].shape):
        rec = {name: arr[idx] for name, arr in stacked.items()}
        rec = {k: (v.item() if hasattr(v, "item") else v) for k, v in rec.items()}
        rec.setdefault("steps", -1)
        rec["escape_reason"] = str(rec["escape_reason"])
        rec.update({a: float(g[i]) for a, g, i in zip(AXES, grid_vals, idx, strict=True)})
        recs.append(rec)
    return recs


# --------------------------------------------------------------------------------------
# The sweep
# --------------------------------------------------------------------------------------


def _default_point_function() -> Callable:
    from symhyd.experiment.point import run_point

    return run_point


def _integration_method(settings: SweepSettings, fn: Callable) -> str:
    """The method the points were integrated with, for the dataset attributes."""
    if settings.method is not None:
        return settings.method
    from symhyd.experiment import point as experiment

    if fn is experiment.run_point:
        return experiment.default_point_method()
    return "default of " + _function_name(fn)


def _function_name(fn: Callable) -> str:
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', repr(fn))}"


def _settings_key(resolved: dict, fn: Callable) -> str:
    from symhyd._version import __version__

    blob = json.dumps(
        {
            "settings": _jsonable(resolved),
            "point_function": _function_name(fn),
            "version": __version__,
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _expected_cost(task) -> float:
    # Cost grows with the simulated span 5/f* (lightly damped ringing at low f*).
    return 1.0 / task[4]


def _chunks(tasks: list[tuple], size: int) -> list[list[tuple]]:
    # Most expensive first, so that the pool ends on short chunks and idles little.
    tasks = sorted(tasks, key=_expected_cost, reverse=True)
    return [tasks[i : i + size] for i in range(0, len(tasks), size)]


def _default_chunk_size(n_tasks: int, workers: int) -> int:
    # Enough chunks per worker to balance load (~16), few enough that the per-chunk
    # overhead (pickling, a checkpoint file) stays negligible against ms simulations.
    return max(1, min(32, math.ceil(n_tasks / (16 * max(1, workers)))))


def _progress(total: int, initial: int, enabled: bool, desc: str):
    from tqdm.auto import tqdm

    return tqdm(
        total=total,
        initial=initial,
        unit="sim",
        desc=desc,
        disable=not enabled,
        dynamic_ncols=True,
        smoothing=0.05,
        mininterval=0.5,
    )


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
        Simulations per task (default: about 16 chunks per worker, at most 32 each).
    progress : bool
        Show a tqdm progress bar (points done, rate, ETA) on stderr.
    point_function : callable, optional
        ``f(Dstar, Astar, Pstar, freq, **settings.point_kwargs())`` returning a
        PointResult; default :func:`symhyd.experiment.point.run_point`. Must be picklable
        (a module-level function) for the process pool and Dask.
    on_chunk : callable, optional
        Called as ``on_chunk(done, total)`` after each finished chunk is checkpointed.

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
        If ``out`` holds results or a checkpoint made with different settings and
        ``resume`` is true (rerun with ``resume=False`` or another ``out``).
    KeyboardInterrupt
        On Ctrl-C; the finished chunks stay checkpointed, so a rerun resumes.
    """
    from symhyd._version import __version__

    settings = settings or SweepSettings()
    fn = point_function or _default_point_function()
    resolved = settings.resolved(fn)
    key = _settings_key(resolved, fn)
    kwargs = settings.point_kwargs()
    if workers is not None and int(workers) < 1:
        raise ParameterError(f"workers = {workers!r} is out of range: allowed workers >= 1")
    if chunk_size is not None and int(chunk_size) < 1:
        raise ParameterError(f"chunk_size = {chunk_size!r} is out of range: allowed >= 1")
    n_workers = int(workers or os.cpu_count() or 1)

    # ---- what is already done ---------------------------------------------------------
    done_by_value: dict[tuple, dict] = {}
    ckpt = None
    previous = None
    if out is not None:
        out = Path(out)
        ckpt = _Checkpoint(out, key, {"grid": grid.as_dict(), "settings": _jsonable(resolved)})
        if not resume:
            ckpt.discard()
        else:
            if out.exists():
                previous = open_results(out)
                if previous.attrs.get("settings_key") != key:
                    raise ParameterError(
                        f"{str(out)!r} holds results made with other settings "
                        f"(representation, tolerances, amplitude, ...); rerun with --no-resume "
                        f"to overwrite it, or choose another --out"
                    )
                for rec in _records_from_dataset(previous):
                    done_by_value[_value_key(*(rec[a] for a in AXES))] = rec
            if ckpt.exists() and ckpt.stored_key() != key:
                raise ParameterError(
                    f"checkpoint {str(ckpt.dir)!r} was made with other settings; rerun with "
                    f"--no-resume to discard it, or choose another --out"
                )
            for rec in ckpt.load():
                done_by_value[_value_key(*(rec[a] for a in AXES))] = rec

    records: dict[int, dict] = {}
    pending: list[tuple] = []
    for task in grid.tasks():
        flat = task[0]
        rec = done_by_value.get(_value_key(*task[1:]))
        if rec is not None:
            records[flat] = rec
        else:
            pending.append(task)

    stats = _SweepStats(total=grid.size, reused=len(records), workers=n_workers)
    size = int(chunk_size or _default_chunk_size(len(pending), 1 if scheduler else n_workers))
    chunks = _chunks(pending, size)
    stats.chunks = len(chunks)
    t0 = time.perf_counter()

    if chunks:
        if ckpt is not None:
            ckpt.create()
        desc = f"sweep {grid.name} ({settings.representation})"
        bar = _progress(grid.size, len(records), progress, desc)

        def finish(chunk_records: list[dict]) -> None:
            for rec in chunk_records:
                records[rec["flat"]] = rec
            if ckpt is not None:
                ckpt.save(chunk_records)
            stats.computed += len(chunk_records)
            bar.update(len(chunk_records))
            if on_chunk is not None:
                on_chunk(len(records), grid.size)

        try:
            if scheduler:
                stats.executor = f"dask {scheduler}"
                _run_dask(scheduler, fn, kwargs, chunks, finish)
            elif n_workers == 1 or len(chunks) == 1:
                stats.executor, stats.workers = "serial", 1
                for chunk in chunks:
                    finish(_run_chunk(fn, kwargs, chunk))
            else:
                stats.executor = f"process pool ({n_workers} workers)"
                _run_pool(n_workers, fn, kwargs, chunks, finish)
        finally:
            bar.close()
    stats.elapsed = time.perf_counter() - t0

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
    ds = _to_dataset(grid, records, attrs)
    if out is not None:
        # Nothing new on the same grid: leave the file (and its timestamps) as it is.
        unchanged = stats.computed == 0 and previous is not None and _same_grid(previous, grid)
        if not unchanged:
            write_results(ds, out)
        if ckpt is not None:
            ckpt.discard()
    return ds


def _same_grid(ds, grid: SweepGrid) -> bool:
    coords = grid.coords()
    return all(
        ds.sizes[a] == len(coords[a]) and np.allclose(ds[a].values, coords[a], rtol=1e-12)
        for a in AXES
    )


_POOLS: dict[int, ProcessPoolExecutor] = {}
_SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _pool(n_workers: int, module: str) -> ProcessPoolExecutor:
    # One pool per worker count, kept for the life of the process: the workers' caches
    # (compiled casadi functions) then serve every later sweep (e.g. both representations).
    pool = _POOLS.get(n_workers)
    if pool is not None:
        return pool
    import atexit
    import multiprocessing as mp

    # forkserver: workers fork from a clean server that already imported the numerics,
    # not from this process (which may hold threads: tqdm, dask, a GUI).
    # One BLAS/OpenMP thread per worker: the numerics multiply 4x4..6x6 matrices, where
    # threads only add overhead, and n workers x n threads oversubscribe the cores
    # (measured: a 3x3x3 sweep on 2 cores took 25 s with threaded BLAS, 6.5 s without).
    # The variables must be set when the forkserver imports numpy; user settings win.
    saved = {k: os.environ.get(k) for k in _SINGLE_THREAD_ENV}
    os.environ.update({k: v for k, v in _SINGLE_THREAD_ENV.items() if saved[k] is None})
    try:
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload([module, "symhyd.experiment.sweep"])
        from multiprocessing import forkserver

        forkserver.ensure_running()
    except ValueError:  # pragma: no cover - platforms without forkserver
        ctx = mp.get_context("spawn")
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
    pool = ProcessPoolExecutor(max_workers=n_workers, mp_context=ctx, initializer=_ignore_sigint)
    if not _POOLS:
        atexit.register(_close_pools)
    _POOLS[n_workers] = pool
    return pool


def _close_pools(wait_for_workers: bool = True) -> None:
    """Shut down the cached worker pools (also registered with atexit)."""
    while _POOLS:
        _, pool = _POOLS.popitem()
        pool.shutdown(wait=wait_for_workers, cancel_futures=True)


def _run_pool(n_workers, fn, kwargs, chunks, finish) -> None:
    pool = _pool(n_workers, fn.__module__)
    # Keep at most ~2 chunks queued per worker: an interrupt then loses little work in flight.
    todo = list(reversed(chunks))
    running = set()
    try:
        while todo or running:
            while todo and len(running) < 2 * n_workers:
                running.add(pool.submit(_run_chunk, fn, kwargs, todo.pop()))
            finished, running = wait(running, return_when=FIRST_COMPLETED)
            for fut in finished:
                finish(fut.result())
    except BaseException:
        # Interrupted or a worker died: drop this pool, the next sweep starts a fresh one.
        for fut in running:
            fut.cancel()
        _POOLS.pop(n_workers, None)
        pool.shutdown(wait=False, cancel_futures=True)
        raise


def _run_dask(address, fn, kwargs, chunks, finish) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - dask[distributed] is a dependency
        raise ParameterError(f"--scheduler needs dask.distributed: {exc}") from None
    try:
        client = Client(address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ParameterError(
            f"cannot connect to the Dask scheduler at {address!r}: {exc}"
        ) from None
    try:
        futures = [client.submit(_run_chunk, fn, kwargs, chunk, pure=False) for chunk in chunks]
        try:
            with client.as_current():  # as_completed looks up the current client
                for fut in as_completed(futures):
                    finish(fut.result())
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        client.close()


# --------------------------------------------------------------------------------------
# Original vs nondimensional: equality and Table I
# --------------------------------------------------------------------------------------


def fit_excess(fit_a, fit_b, fit_tol: float = 1e-3):
    """|FIT_a - FIT_b| in units of the allowed difference; <= 1 means "equal".

    The allowed difference is ``fit_tol`` [% points] for |FIT| <= 100 % and grows in
    proportion beyond, fit_tol * |FIT|/100: a FIT of -14000 % (the linearized model's
    error 140 times the output's spread) is then compared to 1e-5 relative, as the FITs
    in [-100, 100] % are. NaN where either FIT is undefined.
    """
    a, b = np.asarray(fit_a, dtype=float), np.asarray(fit_b, dtype=float)
    allowed = fit_tol * np.maximum(1.0, np.abs(a) / 100.0)
    return np.abs(a - b) / allowed


def compare_representations(ds_nondim, ds_original, fit_tol: float = 1e-3) -> dict:
    """Check that two sweeps of the same grid agree (Theorem 1 over a whole grid).

    Parameters
    ----------
    ds_nondim, ds_original : xarray.Dataset
        Sweeps in the nondimensional and the original representation.
    fit_tol : float
        Allowed FIT difference [% points] where both exist (scaled up for |FIT| > 100 %,
        see :func:`fit_excess`).

    Returns
    -------
    dict
        ``exists_mismatches`` (count), ``max_fit_diff`` per output [% points] and
        ``max_fit_excess`` per output (difference / allowed) over the points where both
        sweeps agree on existence, ``max_escape_time_rel_diff``, and ``ok`` (same
        existence everywhere and every FIT within its allowed difference).
    """
    for a in AXES:
        if not np.allclose(ds_nondim[a].values, ds_original[a].values):
            raise ParameterError(f"the two sweeps have different {a} coordinates")
    ex_a = ds_nondim["exists"].values.astype(bool)
    ex_b = ds_original["exists"].values.astype(bool)
    mism = int(np.sum(ex_a != ex_b))
    same = ex_a == ex_b
    diffs, excess = {}, {}
    for key, var in FIT_OUTPUTS.items():
        fa, fb = ds_nondim[var].values[same], ds_original[var].values[same]
        d, x = np.abs(fa - fb), fit_excess(fa, fb, fit_tol)
        ok = np.isfinite(d)
        diffs[key] = float(d[ok].max()) if ok.any() else 0.0
        excess[key] = float(x[ok].max()) if ok.any() else 0.0
    te_a, te_b = ds_nondim["escape_time"].values, ds_original["escape_time"].values
    both = np.isfinite(te_a) & np.isfinite(te_b)
    rel = np.abs(te_a - te_b)[both] / np.maximum(np.abs(te_a[both]), 1e-300)
    return {
        "points": int(ex_a.size),
        "exists_mismatches": mism,
        "max_fit_diff": diffs,
        "max_fit_excess": excess,
        "max_escape_time_rel_diff": float(rel.max()) if rel.size else 0.0,
        "fit_tol": fit_tol,
        "ok": mism == 0 and all(v <= 1.0 for v in excess.values()),
    }


def mismatched_points(ds_nondim, ds_original, fit_tol: float = 1e-3) -> list[tuple]:
    """(D*, A*, P*, f*) where the two representations differ, the worst first.

    A point differs if its existence differs or any FIT differs by more than allowed
    (:func:`fit_excess` > 1).
    """
    ex_a = ds_nondim["exists"].values.astype(bool)
    # Severity: existence mismatches first (inf), then the largest FIT excess.
    severity = np.where(ex_a != ds_original["exists"].values.astype(bool), np.inf, 0.0)
    for var in FIT_OUTPUTS.values():
        x = fit_excess(ds_nondim[var].values, ds_original[var].values, fit_tol)
        severity = np.fmax(severity, np.where(np.isfinite(x), x, 0.0))
    coords = [ds_nondim[a].values for a in AXES]
    idx = np.argwhere(severity > 1.0)
    idx = idx[np.argsort(-severity[tuple(idx.T)], kind="stable")]
    return [tuple(float(c[i]) for c, i in zip(coords, row, strict=True)) for row in idx]


def recheck_mismatches(
    ds_nondim,
    ds_original,
    settings: SweepSettings | None = None,
    *,
    fit_tol: float = 1e-3,
    tighten: float = 0.01,
    max_points: int = 200,
    point_function: Callable | None = None,
) -> dict:
    """Rerun the points where the representations differ, at tighter tolerances.

    If the difference is integration error (not a difference of the models), it shrinks
    with the tolerances; this measures that on the mismatching points only.

    Parameters
    ----------
    ds_nondim, ds_original : xarray.Dataset
        The two sweeps.
    settings : SweepSettings, optional
        The settings of the sweeps (representation is overridden).
    fit_tol : float
        FIT tolerance [% points].
    tighten : float
        Factor applied to rtol and atol for the rerun.
    max_points : int
        Rerun at most this many points, the worst first.
    point_function : callable, optional
        Default :func:`symhyd.experiment.point.run_point`.

    Returns
    -------
    dict
        ``points`` (rerun), ``total_mismatched``, ``rtol``, ``atol``, and after the rerun
        ``exists_mismatches``, ``max_fit_diff`` and ``max_fit_excess`` (per output) and
        ``ok``.
    """
    fn = point_function or _default_point_function()
    settings = settings or SweepSettings()
    resolved = settings.resolved(fn)
    rtol = (resolved.get("rtol") or 1e-8) * tighten
    atol = (resolved.get("atol") or 1e-10) * tighten
    pts = mismatched_points(ds_nondim, ds_original, fit_tol)
    todo = pts[:max_points]
    mism, diffs, excess = 0, dict.fromkeys(FIT_OUTPUTS, 0.0), dict.fromkeys(FIT_OUTPUTS, 0.0)
    for D, A, P, f in todo:
        res = []
        for rep in REPRESENTATIONS:
            kw = {**settings.point_kwargs(), "representation": rep, "rtol": rtol, "atol": atol}
            res.append(_record(fn(D, A, P, f, **kw), math.nan))
        mism += res[0]["exists"] != res[1]["exists"]
        for key, var in FIT_OUTPUTS.items():
            d = abs(res[0][var] - res[1][var])
            if math.isfinite(d):
                diffs[key] = max(diffs[key], d)
                excess[key] = max(excess[key], float(fit_excess(res[0][var], res[1][var], fit_tol)))
    return {
        "total_mismatched": len(pts),
        "points": len(todo),
        "rtol": rtol,
        "atol": atol,
        "exists_mismatches": int(mism),
        "max_fit_diff": diffs,
        "max_fit_excess": excess,
        "ok": mism == 0 and all(v <= 1.0 for v in excess.values()),
    }


def _time_var(ds, time: str | None) -> str:
    if time is not None:
        if time not in ("cpu_time", "wall_time"):
            raise ParameterError(f"time = {time!r} is unknown: allowed 'cpu_time' or 'wall_time'")
        return time
    ok = "cpu_time" in ds and bool(np.isfinite(ds["cpu_time"].values).all())
    return "cpu_time" if ok else "wall_time"


def table_one(ds_nondim, ds_original=None, time: str | None = None) -> list[dict]:
    """Table I: the computation time per frequency in each representation.

    The time of a frequency is the sum, over the grid, of the per-point time of the
    experiment (as the paper sums the computation times within D*A*P* space).

    Parameters
    ----------
    ds_nondim : xarray.Dataset
        Sweep in the proposed (nondimensional) representation.
    ds_original : xarray.Dataset, optional
        The same sweep in the original representation.
    time : {"cpu_time", "wall_time"}, optional
        Which per-point time to sum. Default: ``cpu_time`` when both sweeps have it (the
        process time of each point, which other programs on a shared machine disturb far
        less than the wall time), else ``wall_time``.

    Returns
    -------
    list of dict
        One row per frequency plus a ``"total"`` row, with ``freq``, ``original_s``,
        ``proposed_s``, ``ratio`` (original / proposed), ``time`` (which time), and the
        paper's ``paper_original_s``, ``paper_proposed_s``, ``paper_ratio`` where f* is in
        Table I.
    """
    var = _time_var(ds_nondim, time)
    if ds_original is not None and time is None and _time_var(ds_original, None) != var:
        var = "wall_time"
    rows = []
    t_nd = ds_nondim[var].sum(dim=("Dstar", "Astar", "Pstar")).values
    t_or = (
        ds_original[var].sum(dim=("Dstar", "Astar", "Pstar")).values
        if ds_original is not None
        else np.full_like(t_nd, np.nan)
    )
    for f, a, b in zip(ds_nondim["freq"].values, t_or, t_nd, strict=True):
        paper = PAPER_TABLE_I.get(float(f"{f:.12g}"))
        rows.append(_table_row(float(f), float(a), float(b), paper, var))
    paper_tot = None
    if all(float(f"{f:.12g}") in PAPER_TABLE_I for f in ds_nondim["freq"].values):
        paper_tot = tuple(
            sum(PAPER_TABLE_I[float(f"{f:.12g}")][i] for f in ds_nondim["freq"].values)
            for i in (0, 1)
        )
    rows.append(_table_row("total", float(np.sum(t_or)), float(np.sum(t_nd)), paper_tot, var))
    return rows


def _table_row(freq, t_orig, t_prop, paper, var) -> dict:
    ratio = t_orig / t_prop if t_prop > 0 and math.isfinite(t_orig) else math.nan
    row = {"freq": freq, "original_s": t_orig, "proposed_s": t_prop, "ratio": ratio, "time": var}
    if paper is not None:
        row.update(
            paper_original_s=paper[0], paper_proposed_s=paper[1], paper_ratio=paper[0] / paper[1]
        )
    return row


def format_table_one(rows: list[dict]) -> str:
    """Table I as a markdown table (measured beside the paper's 20-sim times)."""

    def fmt(v, spec=".3f"):
        return (
            "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)
        )

    lines = [
        "| f* | original [s] | proposed [s] | ratio orig/prop | paper original [s] | paper proposed [s] | paper ratio |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        f = r["freq"] if isinstance(r["freq"], str) else f"{r['freq']:g}"
        lines.append(
            f"| {f} | {fmt(r['original_s'])} | {fmt(r['proposed_s'])} | {fmt(r['ratio'], '.2f')} | "
            f"{fmt(r.get('paper_original_s'), '.0f')} | {fmt(r.get('paper_proposed_s'), '.0f')} | "
            f"{fmt(r.get('paper_ratio'), '.2f')} |"
        )
    return "\n".join(lines)


def write_table_one(
    rows: list[dict], stem: str | os.PathLike, extra: dict | None = None
) -> tuple[Path, Path]:
    """Save Table I as ``<stem>.json`` and ``<stem>.md``; return both paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    js, md = stem.with_suffix(".json"), stem.with_suffix(".md")
    what = rows[0].get("time", "wall_time") if rows else "wall_time"
    payload = {"rows": rows, "time": f"sum of per-point {what} [s]", **(extra or {})}
    _atomic_write_text(js, json.dumps(_jsonable(payload), indent=1))
    text = (
        f"# Table I: computation time per frequency (sum of per-point {what})\n\n"
        + format_table_one(rows)
        + "\n"
    )
    _atomic_write_text(md, text)
    return js, md
