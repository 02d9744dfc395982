"""The map the explorer shows: a sweep file read once, or the small grid computed on demand.

:class:`MapData` holds, for every node of a (D*, A*, P*) grid and every test frequency f*,
the numerical existence, the escape time and face, and the FIT of each output, as numpy
arrays of shape (nD, nA, nP, nf). A file is read fully at start-up and closed
(:func:`symhyd.experiment.store.open_results`); the explorer reads no other file. Without a
file, :meth:`MapData.on_demand` starts the small 3 x 3 x 3 grid at the paper's
frequencies and a background thread fills it, one frequency at a time, with the same
compiled experiment the sweep runs (:func:`symhyd.paper.experiment.point.run_points_compiled`);
:attr:`MapData.progress` reports how far it is.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np

from symhyd.errors import ParameterError
from symhyd.explore.lock import EXPERIMENT_LOCK  # the one lock both explorers share

__all__ = ["MapData", "FIT_VARIABLES", "AXES", "EXPERIMENT_LOCK"]

#: Sweep coordinates of the group axes, in order.
AXES = ("Dstar", "Astar", "Pstar")

#: Output name -> sweep variable of its FIT.
FIT_VARIABLES = {
    "p_plus": "fit_p_plus",
    "p_minus": "fit_p_minus",
    "force": "fit_force",
    "s": "fit_s",
}


@dataclass
class MapData:
    """The existence/FIT map (see the module docstring).

    Attributes
    ----------
    axes : tuple of 3 arrays
        D*, A*, P* grid values, increasing.
    freqs : array
        Test frequencies f*.
    exists : array of float (nD, nA, nP, nf)
        1 exists, 0 does not, NaN not computed yet.
    escape_time : array (nD, nA, nP, nf)
        t*_e, NaN where none.
    escape_reason : array of str (nD, nA, nP, nf)
        Face crossed ("" where none).
    fit : dict
        Output name -> FIT [%] array (nD, nA, nP, nf).
    source : str
        The file, or ``"small grid (computed on demand)"``.
    amplitude : float
        The map's input amplitude A_u*.
    """

    axes: tuple
    freqs: np.ndarray
    exists: np.ndarray
    escape_time: np.ndarray
    escape_reason: np.ndarray
    fit: dict
    source: str
    amplitude: float
    attrs: dict = field(default_factory=dict)
    _done: int = 0
    _total: int = 0
    _error: str = ""
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    # ---- construction --------------------------------------------------------------
    @classmethod
    def from_file(cls, path) -> MapData:
        """Read a sweep file (``symhyd sweep --out``) fully into memory.

        Raises
        ------
        ParameterError
            No such file, not a sweep file, or a sweep with axes other than D*, A*, P*.
        """
        from symhyd.experiment.store import UnreadableResults, open_results

        try:
            ds = open_results(path, "RESULTS.nc")
        except UnreadableResults as exc:
            raise ParameterError(f"RESULTS.nc: {exc}") from None
        extra = [d for d in ds.dims if d not in (*AXES, "freq")]
        if extra:
            raise ParameterError(
                f"RESULTS.nc {str(path)!r} has the extra axes {extra}: the explorer reads maps "
                "of (D*, A*, P*) and f* only"
            )
        order = (*AXES, "freq")

        def arr(name, dtype=float):
            return np.asarray(ds[name].transpose(*order).values, dtype=dtype)

        amp = float(ds.attrs.get("amplitude_Au_star", 0.01))
        return cls(
            axes=tuple(np.asarray(ds[a].values, dtype=float) for a in AXES),
            freqs=np.asarray(ds["freq"].values, dtype=float),
            exists=arr("exists"),
            escape_time=arr("escape_time"),
            escape_reason=np.asarray(ds["escape_reason"].transpose(*order).values, dtype=str),
            fit={k: arr(v) for k, v in FIT_VARIABLES.items()},
            source=str(path),
            amplitude=amp,
            attrs=dict(ds.attrs),
        )

    @classmethod
    def on_demand(cls, start: bool = True) -> MapData:
        """The small grid at the paper's frequencies, filled by a background thread."""
        from symhyd.experiment.grid import small_grid
        from symhyd.paper.experiment.point import DEFAULT_AMPLITUDE

        g = small_grid()
        axes = tuple(np.asarray(getattr(g, a), dtype=float) for a in AXES)
        freqs = np.asarray(g.freq, dtype=float)
        shape = (*(len(a) for a in axes), len(freqs))
        m = cls(
            axes=axes,
            freqs=freqs,
            exists=np.full(shape, np.nan),
            escape_time=np.full(shape, np.nan),
            escape_reason=np.full(shape, "", dtype="<U16"),
            fit={k: np.full(shape, np.nan) for k in FIT_VARIABLES},
            source="small grid (computed on demand)",
            amplitude=DEFAULT_AMPLITUDE,
        )
        m._total = int(np.prod(shape))
        if start:
            threading.Thread(target=m._fill, name="symhyd-explore-grid", daemon=True).start()
        return m

    def _fill(self) -> None:
        from symhyd.paper.experiment.point import run_points_compiled

        nD, nA, nP, _ = self.exists.shape
        idx = [(i, j, k) for i in range(nD) for j in range(nA) for k in range(nP)]
        try:
            for q, f in enumerate(self.freqs):
                pts = [(self.axes[0][i], self.axes[1][j], self.axes[2][k], f) for i, j, k in idx]
                with EXPERIMENT_LOCK:
                    res = run_points_compiled(pts, amplitude=self.amplitude)
                with self._lock:
                    for (i, j, k), r in zip(idx, res, strict=True):
                        self.exists[i, j, k, q] = float(r.exists)
                        self.escape_time[i, j, k, q] = (
                            np.nan if r.escape_time is None else r.escape_time
                        )
                        self.escape_reason[i, j, k, q] = r.escape_reason or ""
                        for name, v in r.fit.items():
                            if name in self.fit:
                                self.fit[name][i, j, k, q] = np.nan if v is None else v
                    self._done += len(idx)
        except Exception as exc:  # the page shows it; the server keeps running
            self._error = f"computing the grid failed: {' '.join(str(exc).split())}"

    # ---- reading -------------------------------------------------------------------
    @property
    def progress(self) -> tuple[int, int, str]:
        """(points done, points in all, error message or "") of an on-demand grid; (n, n, "")
        for a file."""
        if not self._total:
            n = int(self.exists.size)
            return n, n, ""
        return self._done, self._total, self._error

    def freq_index(self, f: float) -> int:
        """Index of the map's f* nearest to ``f`` (in log f*)."""
        return int(np.argmin(np.abs(np.log(self.freqs) - np.log(float(f)))))

    def values(self, quantity: str, q: int) -> np.ndarray:
        """(nD, nA, nP) of ``quantity`` ("exists" or an output's FIT) at frequency index q."""
        with self._lock:
            if quantity == "exists":
                return self.exists[..., q].copy()
            if quantity not in self.fit:
                raise ParameterError(
                    f"quantity {quantity!r} is unknown: allowed exists, {', '.join(self.fit)}"
                )
            return self.fit[quantity][..., q].copy()

    def escapes(self, q: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(exists, escape_time, escape_reason) at frequency index q, copies."""
        with self._lock:
            return (
                self.exists[..., q].copy(),
                self.escape_time[..., q].copy(),
                self.escape_reason[..., q].copy(),
            )

    def group_map(self):
        """The map as a :class:`symhyd.design.group_map.GroupMap` (for the target region);
        None while an on-demand grid is still being computed."""
        from symhyd.design.group_map import QUANTITIES, GroupMap

        done, total, _ = self.progress
        if done < total:
            return None
        with self._lock:
            data = {QUANTITIES["exists"]: self.exists.copy()}
            for k, v in self.fit.items():
                data[QUANTITIES[k]] = v.copy()
        return GroupMap(self.axes, self.freqs, data, dict(self.attrs), self.source)
