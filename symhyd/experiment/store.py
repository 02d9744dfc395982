"""Sweep storage: the data variables, NetCDF files and checkpoints.

A sweep's finished chunks are checkpointed one JSON file each in ``<out>.partial/``
(temp file + ``os.replace``: a file is complete or absent); the final dataset is written
to NetCDF atomically (:func:`grid_dataset`, :func:`write_results`: every sweep's file).
:class:`~symhyd.experiment.output_lock.OutputLock` keeps two sweeps from writing one output.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import uuid
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.grid import AXES
from symhyd.paths import atomic_write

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
    "wall_time": (
        "float",
        math.nan,
        "s",
        "wall-clock time of the experiment at this point (compiled path: its share of the "
        "chunk's time, two points integrating at a time)",
    ),
    "cpu_time": (
        "float",
        math.nan,
        "s",
        "CPU time of the experiment at this point (process time: robust to other load; "
        "compiled path: the chunk's, split as wall_time)",
    ),
}

#: Table I of the paper (20-sim): f* -> (seconds in original, seconds in proposed).

#: Initial-state convention, recorded in every dataset (READING-NOTES §1).
INITIAL_STATE_CONVENTION = (
    "x*(0) = X_s^-1 x(0) with x(0) = (0, 0, P/2, (A+/A-) P/2), i.e. (0, 0, P*/2, P*/(2 A*)) "
    "(Theorem 1; not the printed (0, 0, P*/2, A* P*/2))"
)

_RECORD_FIELDS = tuple(DATA_VARS)
_DTYPES = {"bool": bool, "float": float, "int": np.int64, "str": object}

# --------------------------------------------------------------------------------------
# Results of a chunk, and of the grid
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RecordLayout:
    """The columns of a sweep's records: its axes and its data variables.

    Attributes
    ----------
    axes : tuple of str
        Axis names, in array order (the paper: ``Dstar, Astar, Pstar, freq``).
    data_vars : tuple of (str, str, object)
        ``(name, kind, fill)`` of each data variable; kind one of ``bool, float, int, str``.

    Examples
    --------
    >>> PAPER_LAYOUT.fields[:5]
    ('Dstar', 'Astar', 'Pstar', 'freq', 'exists')
    """

    axes: tuple[str, ...]
    data_vars: tuple[tuple[str, str, object], ...]

    @property
    def names(self) -> tuple[str, ...]:
        """The data variables' names."""
        return tuple(v[0] for v in self.data_vars)

    @property
    def fields(self) -> tuple[str, ...]:
        """Every column but ``flat``: the axes, then the data variables."""
        return (*self.axes, *self.names)


#: The paper sweep's layout: (D*, A*, P*, f*) and :data:`DATA_VARS`.
PAPER_LAYOUT = RecordLayout(AXES, tuple((n, k, f) for n, (k, f, _, _) in DATA_VARS.items()))


class ChunkRecords:
    """Results of one chunk of simulations, one array per column (one entry a task).

    Columnar, so that a worker sends a few arrays instead of a dict per point, and the
    sweep stores a chunk with one indexed assignment per variable. Every axis and data
    variable of ``layout`` is an attribute (``chunk.Dstar``, ``chunk.exists``).

    Parameters
    ----------
    flat : array of int
        Flat task numbers in the sweep's grid (C order); -1 when not yet matched.
    layout : RecordLayout, optional
        Axes and data variables (default :data:`PAPER_LAYOUT`).
    **columns : ndarray
        One array per axis (the points) and per data variable (units in the sweep's file).

    Examples
    --------
    >>> layout = RecordLayout(("c", "freq"), (("exists", "bool", False),))
    >>> chunk = ChunkRecords.from_columns({"c": [0.1], "freq": [0.3]}, layout)
    >>> chunk.c.tolist(), chunk.exists.tolist(), chunk.flat.tolist()
    ([0.1], [False], [-1])
    """

    def __init__(self, flat, *, layout: RecordLayout | None = None, **columns):
        self.layout = layout or PAPER_LAYOUT
        self.flat = np.asarray(flat, dtype=np.int64)
        want = self.layout.fields
        if set(columns) != set(want):
            raise TypeError(
                f"ChunkRecords: columns {sorted(columns)} do not match the layout {list(want)}"
            )
        self.values = {name: columns[name] for name in want}

    def __getattr__(self, name: str):
        values = self.__dict__.get("values")  # absent while unpickling
        if values is not None and name in values:
            return values[name]
        raise AttributeError(name)

    def __len__(self) -> int:
        return len(self.flat)

    @classmethod
    def from_columns(
        cls, columns: Mapping[str, Sequence], layout: RecordLayout | None = None
    ) -> ChunkRecords:
        """From one sequence per field; a missing data variable takes its fill value."""
        layout = layout or PAPER_LAYOUT
        n = len(columns[layout.axes[0]])
        flat = columns.get("flat")
        flat = np.full(n, -1, dtype=np.int64) if flat is None else np.asarray(flat, np.int64)
        kw = {a: np.asarray(columns[a], dtype=float) for a in layout.axes}
        for name, kind, fill in layout.data_vars:
            col = columns.get(name)
            dtype = _DTYPES[kind]
            if col is None:
                kw[name] = np.full(n, fill, dtype=dtype)
            elif kind == "str":
                kw[name] = np.array([str(v) for v in col], dtype=object)
            else:
                kw[name] = np.asarray(col, dtype=dtype)
        return cls(flat, layout=layout, **kw)

    @classmethod
    def from_rows(cls, rows: Sequence[Mapping], layout: RecordLayout | None = None) -> ChunkRecords:
        """From one dict per point (the keys of :func:`from_columns`)."""
        layout = layout or PAPER_LAYOUT
        fills = {n: f for n, _, f in layout.data_vars}
        return cls.from_columns(
            {k: [r.get(k, fills.get(k, -1)) for r in rows] for k in ("flat", *layout.fields)},
            layout,
        )

    def columns(self) -> dict[str, list]:
        """Plain lists by field name (JSON)."""
        return {"flat": self.flat.tolist(), **{k: v.tolist() for k, v in self.values.items()}}

    def take(self, rows, flat) -> ChunkRecords:
        """The entries ``rows``, renumbered with the flat task numbers ``flat``."""
        kw = {k: v[rows] for k, v in self.values.items()}
        return ChunkRecords(flat, layout=self.layout, **kw)


class GridResults:
    """The data variables on the sweep's whole grid, filled chunk by chunk.

    ``grid``: anything with ``shape`` and ``size`` (a :class:`SweepGrid`, an
    :class:`AxesGrid`); ``layout``: its records' columns (default :data:`PAPER_LAYOUT`).
    """

    def __init__(self, grid, layout: RecordLayout | None = None):
        self.grid = grid
        self.layout = layout or PAPER_LAYOUT
        self.arrays = _empty_arrays(grid.shape, self.layout)
        self.done = np.zeros(grid.size, dtype=bool)

    @property
    def count(self) -> int:
        """Simulations with a result."""
        return int(self.done.sum())

    def put(self, chunk: ChunkRecords) -> None:
        """Store a chunk at its flat task numbers (later results replace earlier ones)."""
        for name in self.layout.names:
            self.arrays[name].reshape(-1)[chunk.flat] = getattr(chunk, name)
        self.done[chunk.flat] = True

    def match(self, chunk: ChunkRecords, wanted: Mapping[tuple, int]) -> ChunkRecords:
        """The entries of ``chunk`` at points of this grid (``wanted``: value key -> flat)."""
        rows, flat = [], []
        for i, key in enumerate(_value_keys(chunk)):
            k = wanted.get(key)
            if k is not None:
                rows.append(i)
                flat.append(k)
        return chunk.take(np.asarray(rows, dtype=np.int64), flat)


# --------------------------------------------------------------------------------------
# Checkpoints
# --------------------------------------------------------------------------------------


def checkpoint_dir(out: str | os.PathLike) -> Path:
    """The sidecar directory ``<out>.partial/`` that holds the finished chunks of ``out``."""
    out = Path(out)
    return out.with_name(out.name + ".partial")


def _value_key(*values) -> tuple:
    # Points are matched by value (12 significant digits), so a rerun with a changed grid
    # still reuses every point it shares with earlier work.
    return tuple(float(f"{float(v):.12g}") for v in values)


def _value_keys(chunk) -> list[tuple]:
    cols = [getattr(chunk, a).tolist() for a in chunk.layout.axes]
    return [_value_key(*p) for p in zip(*cols, strict=True)]


def _atomic_write_text(path: Path, text: str) -> None:
    # A checkpoint is small: SIGTERM waits for it (deferred), so a stopped sweep leaves
    # the file complete or absent and no temporary beside it.
    with atomic_write(path, fsync=True, deferred=True) as tmp:
        tmp.write_text(text)


class _Checkpoint:
    """Finished chunks of one sweep, one JSON file each, in ``<out>.partial/``.

    A chunk is any object with ``flat`` (its task numbers) and ``columns()`` (JSON-able
    columns); ``decode`` rebuilds it from those columns (default :class:`ChunkRecords`).
    ``aliases``: earlier spellings of ``key`` (the same settings keyed by an older symhyd,
    e.g. before the paper's modules moved) whose chunks are reused too.
    """

    def __init__(self, out: Path, key: str, meta: dict, decode=None, aliases=()):
        self.dir = checkpoint_dir(out)
        self.key = key
        self.keys = frozenset((key, *aliases))
        self.meta = meta
        self.decode = decode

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

    def remove_stale_temporaries(self) -> list[Path]:
        """Remove the temporary files a killed sweep (SIGKILL, power cut) left in the
        folder; return them. Only the sweep holding the output's lock writes here."""
        stale = [p for p in self.dir.glob(".*.tmp*") if p.is_file()]
        for p in stale:
            with contextlib.suppress(OSError):
                p.unlink()
        return stale

    def create(self) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        self.remove_stale_temporaries()
        if not self.exists():
            _atomic_write_text(
                self.manifest_path(), json.dumps({"settings_key": self.key, **self.meta}, indent=1)
            )

    def load(self) -> list[ChunkRecords]:
        chunks = []
        for path in sorted(self.dir.glob("chunk-*.json")):
            try:
                data = json.loads(path.read_text())
            except (OSError, ValueError):
                continue  # a torn file cannot exist (os.replace), but be lenient
            if data.get("settings_key") not in self.keys:
                continue
            if "columns" in data:
                try:
                    chunks.append((self.decode or ChunkRecords.from_columns)(data["columns"]))
                except (KeyError, TypeError, ValueError):
                    # Columns of another layout (a generic chunk before the one driver had
                    # no axis columns): not reused, its points run again.
                    continue
            elif self.decode is None and data.get("records"):
                # one dict per point (symhyd before columnar chunks)
                chunks.append(ChunkRecords.from_rows(data["records"]))
        return chunks

    def save(self, chunk) -> None:
        name = f"chunk-{int(chunk.flat[0]):08d}-{uuid.uuid4().hex[:8]}.json"
        payload = {"settings_key": self.key, "columns": chunk.columns()}
        _atomic_write_text(self.dir / name, json.dumps(payload))


# --------------------------------------------------------------------------------------
# Dataset
# --------------------------------------------------------------------------------------


def _empty_arrays(shape, layout: RecordLayout | None = None) -> dict[str, np.ndarray]:
    return {
        name: np.full(shape, fill, dtype=_DTYPES[kind])
        for name, kind, fill in (layout or PAPER_LAYOUT).data_vars
    }


def grid_dataset(dims, coords, arrays, attrs: dict, long_names=None):
    """The dataset of a sweep's records on its grid: the one layout of every sweep file.

    Parameters
    ----------
    dims : tuple of str
        The dataset's dimension of each axis, in array order.
    coords : mapping
        Dimension -> (values, long_name); units "1" (the axes are nondimensional).
    arrays : mapping
        Data variable -> array on the grid, in file order.
    attrs : dict
        The file's attributes.
    long_names : mapping, optional
        Long names that replace :data:`DATA_VARS`'s (whose text is the paper's): a card's
        FIT variables (``fit_*``: units %), its faces of Ω.

    Returns
    -------
    xarray.Dataset

    Examples
    --------
    >>> import numpy as np
    >>> ds = grid_dataset(("c",), {"c": ([0.1, 0.2], "c* = c/sqrt(m k)")},
    ...     {"exists": np.array([True, False]), "fit_q": np.array([99.0, 98.0])}, {},
    ...     {"fit_q": "FIT of q"})
    >>> ds["exists"].attrs["units"], ds["fit_q"].attrs["units"], ds["c"].attrs["long_name"]
    ('1', '%', 'c* = c/sqrt(m k)')
    """
    import xarray as xr

    data_vars, named = {}, dict(long_names or {})
    for name, values in arrays.items():
        units, desc = DATA_VARS[name][2:] if name in DATA_VARS else ("%", name.replace("_", " "))
        if name in named:
            units, desc = ("%" if name.startswith("fit_") else units), named[name]
        data_vars[name] = (tuple(dims), values, {"units": units, "long_name": desc})
    return xr.Dataset(
        data_vars,
        coords={d: (d, coords[d][0], {"long_name": coords[d][1], "units": "1"}) for d in dims},
        attrs=attrs,
    )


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

    Every sweep file is written here (the paper's and any card's): the numeric data
    variables zlib-compressed, CF attributes.

    Parameters
    ----------
    ds : xarray.Dataset
        A dataset of :func:`grid_dataset` (the paper's :func:`run_sweep`, any card's
        :class:`~symhyd.experiment.generic_results.GenericSweep`).
    out : path
        Destination ``.nc`` file; its directory is created if needed.

    Returns
    -------
    Path
        ``out``.
    """
    numeric = [n for n in ds.data_vars if ds[n].dtype.kind not in "OSU"]
    return write_netcdf(ds, out, compressed=numeric)


def write_netcdf(ds, out: str | os.PathLike, compressed=()) -> Path:
    """Write ``ds`` to NetCDF (netCDF4 engine) atomically, with CF attributes.

    Parameters
    ----------
    ds : xarray.Dataset
    out : path
        Destination ``.nc`` file; its directory is created if needed. A temporary file
        is renamed onto it, so a reader (or an interrupted writer) never sees half a file.
    compressed : sequence of str
        Numeric data variables to store zlib-compressed.

    Returns
    -------
    Path
        ``out``.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    from symhyd.experiment.cf import with_cf_attributes

    ds = with_cf_attributes(ds)  # CF units and long_name on every variable and coordinate
    ds.attrs = _netcdf_attrs(ds.attrs)
    encoding = {name: {"zlib": True, "complevel": 4} for name in compressed}
    with atomic_write(out) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", encoding=encoding)
    return out


class UnreadableResults(ParameterError):
    """A results file exists but is not a readable symhyd sweep (truncated, corrupt, other)."""


def open_results(path: str | os.PathLike, option: str = "results file"):
    """Load a sweep NetCDF file fully into memory (the file is closed on return).

    Parameters
    ----------
    path : path
        The ``.nc`` file.
    option : str
        How the caller named it (e.g. ``"--results"``), for the messages.

    Returns
    -------
    xarray.Dataset
        With ``exists`` as bool and ``escape_reason`` as str.

    Raises
    ------
    ParameterError
        If ``path`` does not exist.
    UnreadableResults
        If it is a folder, not NetCDF, truncated, or not a sweep.
    """
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise ParameterError(f"{option} {str(path)!r} does not exist")
    if path.is_dir():
        raise UnreadableResults(f"{option} {str(path)!r} is a folder, not a NetCDF file")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            ds = ds.load()
    except Exception as exc:  # netCDF4/HDF5 raise OSError, ValueError, RuntimeError, ...
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UnreadableResults(
            f"{option} {str(path)!r} is not a readable NetCDF file (truncated or corrupt? {reason})"
        ) from None
    missing = [v for v in DATA_VARS if v not in ds.data_vars and v not in ("steps", "cpu_time")]
    if missing or any(a not in ds.coords for a in AXES):
        raise UnreadableResults(
            f"{option} {str(path)!r} is not a symhyd sweep file (missing {missing})"
        )
    ds["exists"] = ds["exists"].astype(bool)
    ds["escape_reason"] = ds["escape_reason"].astype(str)
    return ds


def _chunk_from_dataset(ds, layout: RecordLayout | None = None, dims=None) -> ChunkRecords:
    """Every point of a sweep dataset as one chunk (variables it lacks take their fill).

    ``dims``: the dataset's dimension of each of ``layout``'s axes (default: the same names).
    """
    layout = layout or PAPER_LAYOUT
    dims = tuple(dims or layout.axes)
    shape = ds["exists"].shape
    mesh = np.meshgrid(*(ds[d].values.astype(float) for d in dims), indexing="ij")
    columns = {a: m.reshape(-1) for a, m in zip(layout.axes, mesh, strict=True)}
    columns.update({n: ds[n].values.reshape(-1) for n in layout.names if n in ds})
    assert all(len(v) == int(np.prod(shape)) for v in columns.values())
    return ChunkRecords.from_columns(columns, layout)
