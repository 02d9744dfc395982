"""Synthetic sweep datasets for the map tools (same schema as symhyd.experiment.sweep)."""

from __future__ import annotations

import numpy as np

from symhyd.experiment.grid import SweepGrid
from symhyd.experiment.sweep import DATA_VARS, _empty_arrays, _to_dataset


def synthetic_dataset(Dstar, Astar, Pstar, freqs, fields):
    """A sweep dataset whose variables are given functions of the node coordinates.

    ``fields(var, D, A, P, f)`` returns the value of a data variable at arrays of node
    coordinates (broadcast over the grid), or None to keep the schema's fill value.
    """
    grid = SweepGrid(tuple(Dstar), tuple(Astar), tuple(Pstar), tuple(freqs), "synthetic")
    ds = _to_dataset(grid, {}, {"title": "synthetic map"})
    D, A, P, F = np.meshgrid(grid.Dstar, grid.Astar, grid.Pstar, grid.freq, indexing="ij")
    base = _empty_arrays(grid.shape)
    for name in DATA_VARS:
        v = fields(name, D, A, P, F)
        arr = base[name] if v is None else np.broadcast_to(v, grid.shape).astype(base[name].dtype)
        ds[name].values = np.array(arr)
    return ds
