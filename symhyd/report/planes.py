"""Figure 3 as small multiples: one flat D*-A* map per P* plane, per output.

The 3-D overview stacks the P* = const planes, so an upper plane hides the FIT of the
planes below it. This companion figure draws every plane side by side as a 2-D map
(rows: P*, highest first; columns: the outputs), on Figure 3's shared colour scale;
white cells have no numerical existence.
"""

from __future__ import annotations

import numpy as np

from symhyd.report.figures import (
    FIT_CMAP,
    FIT_LOWER_BOUND,
    FIT_UPPER_BOUND,
    _check_output,
    _edges,
    fit_cells,
)
from symhyd.report.time_responses import OUTPUT_LABELS

__all__ = ["figure3_planes"]


def figure3_planes(ds, freq: float, outputs=("p_plus", "p_minus", "force", "s")):
    """Every P* plane of Figure 3 at one f* as a 2-D map (D* across, A* up).

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep dataset.
    freq : float
        The test frequency f* (nearest grid frequency).
    outputs : sequence of str
        Columns, among ``"p_plus", "p_minus", "force", "s"``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import Normalize

    from symhyd.plotting import pyplot

    plt = pyplot()
    outputs = [_check_output(o) for o in outputs]
    D, A, P = (ds[a].values for a in ("Dstar", "Astar", "Pstar"))
    eD, eA = _edges(D), _edges(A)
    norm = Normalize(FIT_LOWER_BOUND, FIT_UPPER_BOUND)
    cmap = plt.get_cmap(FIT_CMAP).with_extremes(bad="white")
    nr, nc = len(P), len(outputs)
    fig, axes = plt.subplots(
        nr,
        nc,
        figsize=(2.6 * nc + 1.6, 1.55 * nr + 1.4),
        squeeze=False,
        sharex=True,
        sharey=True,
        layout="constrained",
    )
    fits = {o: fit_cells(ds, o, freq) for o in outputs}
    mesh = None
    for r, k in enumerate(range(nr - 1, -1, -1)):  # highest P* on top, as in the 3-D view
        for c, out in enumerate(outputs):
            ax = axes[r, c]
            vals = np.ma.masked_invalid(fits[out][:, :, k].T)  # rows A*, columns D*
            mesh = ax.pcolormesh(eD, eA, vals, cmap=cmap, norm=norm, edgecolors="0.85", lw=0.3)
            ax.tick_params(labelsize=7)
            if r == 0:
                ax.set_title(f"FIT({OUTPUT_LABELS[out]})", fontsize=10)
            if c == 0:
                ax.set_ylabel(f"$P^*$ = {P[k]:.4g}\n$A^*$ [1]", fontsize=8)
            if r == nr - 1:
                ax.set_xlabel("$D^*$ [1]", fontsize=8)
    cb = fig.colorbar(mesh, ax=axes, extend="min", shrink=min(1.0, 6.0 / nr), aspect=30)
    cb.set_label(f"FIT [%] (clipped at {FIT_LOWER_BOUND:g}; white: no existence)")
    f = float(ds["freq"].sel(freq=freq, method="nearest"))
    fig.suptitle(
        f"Fig. 3, every $P^*$ plane at $f^*$ = {f:g} "
        f"({ds.attrs.get('representation', 'nondimensional')} representation, "
        f"boundary convention: {ds.attrs.get('boundary_convention', '?')})",
        fontsize=11,
    )
    return fig
