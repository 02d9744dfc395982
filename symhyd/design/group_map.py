"""A sweep file read as a continuous map of (D*, A*, P*): interpolation between grid nodes.

The sweep (:mod:`symhyd.experiment.sweep`) stores, at every node of a rectangular grid
and every test frequency f*, the numerical existence and the FIT of each output. The
design tools read that map between the nodes by trilinear interpolation:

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

__all__ = ["GroupMap", "QUANTITIES", "quantity_variable", "json_ready", "refine_command"]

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
    axes : tuple of 3 arrays
        The grid values of (D*, A*, P*), increasing.
    freqs : array
        The test frequencies f* of the file.
    data : dict
        Sweep variable -> array of shape (nD, nA, nP, nf) (existence as 0/1 floats).
    attrs : dict
        The dataset attributes (experiment settings, for direct simulation alike).
    source : str
        Where the map came from.
    """

    axes: tuple
    freqs: np.ndarray
    data: dict
    attrs: dict = field(default_factory=dict)
    source: str = ""
    _interp: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_dataset(cls, ds, source: str = "") -> GroupMap:
        axes = tuple(np.asarray(ds[a].values, dtype=float) for a in ("Dstar", "Astar", "Pstar"))
        data = {}
        for var in QUANTITIES.values():
            arr = ds[var].transpose("Dstar", "Astar", "Pstar", "freq").values
            data[var] = np.asarray(arr, dtype=float)
        return cls(axes, np.asarray(ds["freq"].values, dtype=float), data, dict(ds.attrs), source)

    @classmethod
    def open(cls, path) -> GroupMap:
        from symhyd.experiment.sweep import open_results

        return cls.from_dataset(open_results(path), str(path))

    def check_model(self, group_axes) -> None:
        """The map's axes must be the model's groups (a (D*, A*, P*) map for the cylinder)."""
        if len(group_axes) != len(self.axes):
            raise ParameterError(
                f"the map {self.source!r} has the axes D*, A*, P*; the model's groups are "
                f"{', '.join(group_axes)}: sweep that model's groups to read it from a map"
            )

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
        var = quantity_variable(quantity)
        v = self.value(var, freq, points)
        if var == "exists":
            return v - 0.5
        return v - float(threshold)

    def node_margin(self, quantity: str, freq: float, threshold: float | None = None):
        """The margin at the grid nodes, straight from the file (no interpolation)."""
        var = quantity_variable(quantity)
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
