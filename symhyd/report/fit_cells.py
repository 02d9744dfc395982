"""The FIT cells of a sweep and the shared FIT colour scale, read by every Figure 3 view.

Kept apart from :mod:`symhyd.report.figures` so that the flat planes
(:mod:`symhyd.report.planes`) and the interactive view (:mod:`symhyd.report.interactive`)
read the same cells without importing the module that draws them all.
"""

from __future__ import annotations

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.store import FIT_OUTPUTS

__all__ = ["FIT_CMAP", "FIT_LOWER_BOUND", "FIT_UPPER_BOUND", "fit_cells"]

#: Lower end of the shared FIT color scale [%]. FIT below it is clipped to it: at -100 %
#: the linearized model's error is already twice the output's own spread about its mean.
FIT_LOWER_BOUND = -100.0
#: Upper end of the FIT color scale [%] (a perfect fit).
FIT_UPPER_BOUND = 100.0
#: Colormap of FIT (perceptually uniform; low = dark).
FIT_CMAP = "viridis"

_PLAIN = {"p_plus": "p+*", "p_minus": "p-*", "force": "f*", "s": "s*"}


def _check_output(output: str) -> str:
    if output not in FIT_OUTPUTS:
        raise ParameterError(f"output {output!r} is unknown: allowed {list(FIT_OUTPUTS)}")
    return output


def fit_cells(ds, output: str, freq: float, lower: float = FIT_LOWER_BOUND) -> np.ndarray:
    """FIT values to color, on the (D*, A*, P*) grid at one frequency.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep dataset.
    output : {"p_plus", "p_minus", "force", "s"}
        Output y0 whose FIT is shown.
    freq : float
        Test frequency f* (nearest grid frequency is used).
    lower : float
        Clip FIT below this value [%] (default :data:`FIT_LOWER_BOUND`).

    Returns
    -------
    numpy.ndarray, shape (n_D*, n_A*, n_P*)
        FIT in [lower, 100] %, and NaN (colorless) wherever the numerical existence is not
        achieved or FIT is undefined.
    """
    var = FIT_OUTPUTS[_check_output(output)]
    sel = ds.sel(freq=freq, method="nearest")
    sel = sel.transpose("Dstar", "Astar", "Pstar")
    fit = np.asarray(sel[var].values, dtype=float)
    exists = np.asarray(sel["exists"].values, dtype=bool)
    out = np.where(exists & np.isfinite(fit), np.clip(fit, lower, FIT_UPPER_BOUND), np.nan)
    # -inf (a flat nominal output) is finite-clipped above; NaN stays colorless.
    return out


def _edges(v: np.ndarray) -> np.ndarray:
    # Cell edges half-way between grid values, so each grid point owns one cell.
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        half = 0.5 * (abs(v[0]) or 1.0) * 0.2
        return np.array([v[0] - half, v[0] + half])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
