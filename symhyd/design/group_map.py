"""A sweep file read as a continuous map of its groups: interpolation between grid nodes.

A sweep stores, at every node of a rectangular grid and every test frequency f*, the
numerical existence and the FIT of each output. Two kinds of file are read:

* the paper's (:mod:`symhyd.paper.experiment.sweep`): the axes D*, A*, P* and the FIT of
  p_plus, p_minus, force and s;
* the generic experiment's (:mod:`symhyd.experiment.generic_sweep`, any model): one axis
  per swept group, and the FIT of the card's outputs (the file's ``fit_outputs``). Every
  group of the card is an axis of the map, in the card's order: a group the sweep held
  is an axis with its one held value.

The design tools read that map between the nodes by multilinear interpolation:

* a FIT is interpolated as it is [%];
* existence is a 0/1 indicator; its interpolant is read as "exists" where it is >= 1/2.

The interpolant is multilinear in each grid cell, so over an axis-aligned box its extremes
lie at points whose coordinates are box ends or grid nodes inside the box
(:meth:`GroupMap.box_candidates`): the worst case over a box is exact for the interpolant,
with no sampling.

An axis with one value (a planar map) is a valid map only on that value.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from symhyd.errors import ParameterError

__all__ = [
    "GroupMap",
    "QUANTITIES",
    "PAPER_AXES",
    "is_generic",
    "quantity_variable",
    "json_ready",
    "refine_command",
]

#: The axes of the paper's sweep file.
PAPER_AXES = ("Dstar", "Astar", "Pstar")

#: Quantities the map can be asked for, and the sweep data variable of each.
QUANTITIES = {
    "exists": "exists",
    "p_plus": "fit_p_plus",
    "p_minus": "fit_p_minus",
    "force": "fit_force",
    "s": "fit_s",
}


def quantity_variable(name: str) -> str:
    """Sweep variable of a quantity name (``force`` or ``fit_force`` -> ``fit_force``)."""
    key = name[4:] if name.startswith("fit_") else name
    if key not in QUANTITIES:
        raise ParameterError(
            f"unknown quantity {name!r}; allowed: exists or the FIT of "
            + ", ".join(k for k in QUANTITIES if k != "exists")
        )
    return QUANTITIES[key]


@dataclass
class GroupMap:
    """The map of a sweep dataset (see the module docstring).

    Attributes
    ----------
    axes : tuple of arrays
        The grid values of each group, increasing (D*, A*, P* for the paper's file).
    freqs : array
        The test frequencies f* of the file.
    data : dict
        Sweep variable -> array of shape (n_1, ..., n_k, nf) (existence as 0/1 floats).
    attrs : dict
        The dataset attributes (experiment settings, for direct simulation alike).
    source : str
        Where the map came from.
    names : tuple of str
        The coordinate name of each axis (``"Dstar"``, ``"cstar"``).
    quantities : dict
        Quantity name (``"exists"`` and each FIT output) -> sweep variable.
    groups : dict
        A generic file's group table (coordinate -> parameter, label, formula); empty for
        the paper's file.
    """

    axes: tuple
    freqs: np.ndarray
    data: dict
    attrs: dict = field(default_factory=dict)
    source: str = ""
    names: tuple = PAPER_AXES
    quantities: dict = field(default_factory=lambda: dict(QUANTITIES))
    groups: dict = field(default_factory=dict)
    _interp: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_dataset(cls, ds, source: str = "") -> GroupMap:
        if is_generic(ds.attrs):
            return _generic_map(cls, ds, source)
        axes = tuple(np.asarray(ds[a].values, dtype=float) for a in PAPER_AXES)
        data = {}
        for var in QUANTITIES.values():
            arr = ds[var].transpose("Dstar", "Astar", "Pstar", "freq").values
            data[var] = np.asarray(arr, dtype=float)
        return cls(axes, np.asarray(ds["freq"].values, dtype=float), data, dict(ds.attrs), source)

    @classmethod
    def open(cls, path, option: str = "results file") -> GroupMap:
        """Read a sweep file of either kind (module docstring)."""
        from symhyd.report.group_figures import is_group_sweep

        if is_group_sweep(path):
            import xarray as xr

            with xr.open_dataset(path, engine="netcdf4") as ds:
                return cls.from_dataset(ds.load(), str(path))
        _no_group_formulas(path, option)
        from symhyd.experiment.store import open_results

        return cls.from_dataset(open_results(path, option), str(path))

    @property
    def is_generic(self) -> bool:
        """A file of the generic experiment (it names its model and groups)."""
        return bool(self.groups)

    def fit_outputs(self) -> tuple[str, ...]:
        """The outputs whose FIT the map holds."""
        return tuple(q for q in self.quantities if q != "exists")

    def default_output(self) -> str:
        """The output a tolerance reports by default (force for the paper's map)."""
        return "force" if not self.is_generic else self.fit_outputs()[0]

    def variable(self, name: str) -> str:
        """Sweep variable of a quantity of this map (``q`` or ``fit_q`` -> ``fit_q``)."""
        if not self.is_generic:
            return quantity_variable(name)
        if name in self.quantities.values():
            return name
        key = name[4:] if name.startswith("fit_") else name
        if key not in self.quantities:
            raise ParameterError(
                f"unknown quantity {name!r}; the map {self.source!r} has exists and the FIT of "
                + ", ".join(self.fit_outputs())
            )
        return self.quantities[key]

    def check_model(self, group_axes) -> None:
        """The map's axes must be the model's groups (a (D*, A*, P*) map for the cylinder)."""
        if tuple(group_axes) != tuple(self.names):
            raise ParameterError(
                f"the map {self.source!r} has the axes {', '.join(self._labels())}; the "
                f"model's groups are {', '.join(group_axes)}: sweep that model's groups to "
                "read it from a map"
            )

    def _labels(self) -> list[str]:
        if not self.is_generic:
            return ["D*", "A*", "P*"]
        return [self.groups[n]["label"] for n in self.names]

    def label(self, name: str) -> str:
        """The printed group of an axis (``"Dstar"`` -> ``"D*"``)."""
        return dict(zip(self.names, self._labels(), strict=True)).get(name, name)

    # ---- frequencies -------------------------------------------------------------
    def freq_index(self, f: float) -> int:
        hit = np.flatnonzero(np.isclose(self.freqs, f, rtol=1e-9, atol=0))
        if not hit.size:
            raise ParameterError(
                f"f* = {f:g} is not in the map {self.source!r}; it has f* in "
                f"{{{', '.join(f'{v:g}' for v in self.freqs)}}}"
            )
        return int(hit[0])

    def freqs_in(self, lo: float, hi: float) -> list[float]:
        """The map's f* in [lo, hi] (a relative tolerance of 1e-9 on the ends)."""
        tol = 1e-9
        return [float(f) for f in self.freqs if lo * (1 - tol) <= f <= hi * (1 + tol)]

    # ---- geometry ----------------------------------------------------------------
    def bounds(self) -> list[tuple[float, float]]:
        return [(float(a[0]), float(a[-1])) for a in self.axes]

    def inside(self, points, rtol: float = 1e-9) -> np.ndarray:
        """Mask of the points (N x 3) inside the grid's hull."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        ok = np.ones(len(p), dtype=bool)
        for j, a in enumerate(self.axes):
            tol = rtol * max(abs(a[-1]), 1e-300)
            ok &= (p[:, j] >= a[0] - tol) & (p[:, j] <= a[-1] + tol)
        return ok

    # ---- values ------------------------------------------------------------------
    def _interpolator(self, var: str, fi: int):
        key = (var, fi)
        if key not in self._interp:
            from scipy.interpolate import RegularGridInterpolator

            keep = [j for j, a in enumerate(self.axes) if len(a) > 1]
            vals = self.data[var][..., fi]
            vals = vals.reshape([len(self.axes[j]) for j in keep])
            if keep:
                f = RegularGridInterpolator(
                    [self.axes[j] for j in keep], vals, method="linear", bounds_error=False
                )
            else:
                f = None
            self._interp[key] = (keep, f, vals)
        return self._interp[key]

    def value(self, var: str, freq: float, points) -> np.ndarray:
        """The interpolated sweep variable at points (N x 3); NaN outside the map."""
        keep, f, vals = self._interpolator(var, self.freq_index(freq))
        p = np.atleast_2d(np.asarray(points, dtype=float))
        inside = self.inside(p)
        out = np.full(len(p), np.nan)
        if not inside.any():
            return out
        out[inside] = f(np.clip(p[inside][:, keep], *self._clip(keep))) if f else float(vals)
        return out

    def _clip(self, keep):
        lo = np.array([self.axes[j][0] for j in keep])
        hi = np.array([self.axes[j][-1] for j in keep])
        return lo, hi

    def exists(self, freq: float, points) -> np.ndarray:
        """Interpolated existence (indicator >= 1/2); False outside the map."""
        v = self.value("exists", freq, points)
        return np.nan_to_num(v, nan=0.0) >= 0.5

    def margin(self, quantity: str, freq: float, points, threshold: float | None = None):
        """A continuous margin >= 0 where the requirement holds.

        ``exists``: interpolated indicator - 1/2; a FIT: interpolated FIT - threshold.
        NaN outside the map (and where a FIT is undefined).
        """
        var = self.variable(quantity)
        v = self.value(var, freq, points)
        if var == "exists":
            return v - 0.5
        return v - float(threshold)

    def node_margin(self, quantity: str, freq: float, threshold: float | None = None):
        """The margin at the grid nodes, straight from the file (no interpolation)."""
        var = self.variable(quantity)
        v = self.data[var][..., self.freq_index(freq)]
        return v - 0.5 if var == "exists" else v - float(threshold)

    def box_candidates(self, lo, hi) -> np.ndarray:
        """Points where the interpolant's extremes over the box [lo, hi] can lie.

        Per axis: the box ends and every grid value strictly between them; the tensor
        product of these (the vertices of the box cut by the grid cells).
        """
        per_axis = []
        for a, l, h in zip(self.axes, lo, hi, strict=True):
            inner = [float(v) for v in a if l < v < h]
            per_axis.append(sorted({float(l), float(h), *inner}))
        return np.array(list(itertools.product(*per_axis)), dtype=float)

    def cell_size(self) -> tuple[float, ...]:
        """The largest grid step of each axis (0 for a single-valued axis)."""
        return tuple(float(np.max(np.diff(a))) if len(a) > 1 else 0.0 for a in self.axes)

    def settings(self) -> dict:
        """run_point options that reproduce the sweep's experiment (from the attributes)."""
        a = self.attrs
        if self.is_generic:
            return _generic_settings(a)
        out = {}
        for key, attr in (("amplitude", "amplitude_Au_star"), ("periods", "test_periods")):
            if attr in a and _finite(a[attr]):
                out[key] = float(a[attr])
        for key in ("rtol", "atol"):
            if key in a and _finite(a[key]):
                out[key] = float(a[key])
        if a.get("boundary_convention") in ("closed", "open", "paper"):
            out["boundary"] = str(a["boundary_convention"])
        if a.get("integration_method") in ("rosenbrock", "cvodes"):
            out["method"] = str(a["integration_method"])
        return out

    def refine(self, lo, hi, freqs, points: int = 9) -> str:
        """A ``symhyd sweep`` command for a denser local map over the group box [lo, hi]."""
        if not self.is_generic:
            return refine_command(lo, hi, freqs, points)
        spec = self.attrs.get("model_spec") or "FILE.py:NAME"
        axes, held = [], []
        for n, a, b in zip(self.names, lo, hi, strict=True):
            par = self.groups[n]["parameter"]
            if b - a <= 1e-12 * abs(b):
                held.append(f"{par}={a:.12g}")
                continue
            a, b = _round_out(a, -1) if a > 0 else 0.0, _round_out(b, +1)
            axes.append(f"--axis {par}={a:.6g}:{b:.6g}:{points}")
        fl = " ".join(f"{f:g}" for f in freqs)
        group = f" --group {','.join(held)}" if held else ""
        return f"symhyd sweep --model {spec} {' '.join(axes)}{group} --freq {fl} --out local.nc"


def _no_group_formulas(path, option: str) -> None:
    """Refuse (one line) a generic sweep's file that lost its group formulas."""
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            generic = "fit_outputs" in ds.attrs or "model_spec" in ds.attrs
            paper = all(a in ds.coords for a in PAPER_AXES)
    except Exception:  # noqa: BLE001 - unreadable: open_results says why
        return
    if generic and not paper:
        raise ParameterError(
            f"{option} {str(path)!r} records no group formulas (attributes 'groups' and "
            "'fit_outputs'): write it again with symhyd sweep --model M --axis G=LO:HI:N"
        )


def is_generic(attrs) -> bool:
    """Whether dataset attributes are a generic sweep's (group formulas and FIT outputs)."""
    return "groups" in attrs and "fit_outputs" in attrs


def _generic_map(cls, ds, source: str) -> GroupMap:
    import json

    groups = json.loads(ds.attrs["groups"])
    outputs = tuple(json.loads(ds.attrs["fit_outputs"]))
    swept = [n for n in groups if n in ds["exists"].dims]
    axes = []
    for n in groups:
        if n in ds["exists"].dims:
            axes.append(np.asarray(ds[n].values, dtype=float))
        elif f"held_{n}" in ds.attrs:
            axes.append(np.array([float(ds.attrs[f"held_{n}"])]))
        else:
            raise ParameterError(
                f"the map {source!r} neither sweeps nor holds the group {groups[n]['label']}"
            )
    for j, a in enumerate(axes):
        if len(a) > 1 and np.any(np.diff(a) <= 0):
            # The interpolation needs increasing axes: sort the file's values.
            idx = np.argsort(a)
            axes[j] = a[idx]
            ds = ds.isel({list(groups)[j]: idx})
    # The file names each FIT's variable (the card's: fit_force for the output f); older
    # files: fit_<output>.
    names = json.loads(ds.attrs.get("fit_variables", "[]")) or [f"fit_{k}" for k in outputs]
    quantities = {"exists": "exists", **dict(zip(outputs, names, strict=True))}
    held_pos = [j for j, n in enumerate(groups) if n not in swept]
    data = {}
    for var in quantities.values():
        arr = np.asarray(ds[var].transpose(*swept, "freq").values, dtype=float)
        for j in held_pos:  # ascending: each insert keeps the later positions right
            arr = np.expand_dims(arr, j)
        data[var] = arr
    return cls(
        tuple(axes),
        np.asarray(ds["freq"].values, dtype=float),
        data,
        dict(ds.attrs),
        source,
        names=tuple(groups),
        quantities=quantities,
        groups=groups,
    )


def _generic_settings(attrs) -> dict:
    import json

    opts = json.loads(attrs.get("experiment_options", "{}"))
    keep = ("amplitude", "periods", "rtol", "atol", "boundary", "method")
    return {k: opts[k] for k in keep if opts.get(k) is not None}


def refine_command(lo, hi, freqs, points: int = 9) -> str:
    """A ``symhyd sweep`` command for a local map spanning the group box [lo, hi]."""
    axes = []
    for flag, a, b in zip(("--dstar", "--astar", "--pstar"), lo, hi, strict=True):
        if b - a <= 1e-12 * abs(b):
            axes.append(f"{flag} {a:.12g}")  # a fixed group: one value, as precise as the grid
            continue
        a, b = _round_out(a, -1), _round_out(b, +1)
        if flag == "--astar":
            b = min(b, 1.0)
        axes.append(f"{flag} {a:.6g}:{b:.6g}:{points}" if b > a else f"{flag} {a:.6g}")
    fl = " ".join(f"{f:g}" for f in freqs)
    return f"symhyd sweep {' '.join(axes)} --freq {fl} --out local.nc"


def _round_out(v: float, direction: int) -> float:
    # 6 significant digits, rounded away from the box so the local map covers it.
    r = float(f"{v:.6g}")
    step = 10 ** (math.floor(math.log10(abs(v))) - 5)
    if direction < 0 and r > v:
        r -= step
    elif direction > 0 and r < v:
        r += step
    return float(f"{r:.6g}")


def json_ready(v):
    """Plain JSON data: numpy scalars to Python, non-finite floats to None (nested)."""
    if isinstance(v, dict):
        return {str(k): json_ready(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [json_ready(x) for x in v]
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, float | np.floating):
        return float(v) if math.isfinite(float(v)) else None
    if isinstance(v, np.integer):
        return int(v)
    return v


def _finite(v) -> bool:
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False
