"""Figure 3 as small multiples: one flat D*-A* map per P* plane, per output.

The 3-D overview stacks the P* = const planes, so an upper plane hides the FIT of the
planes below it. This companion figure draws every plane side by side as a 2-D map
(rows: P*, highest first; columns: the outputs), on Figure 3's shared colour scale;
white cells have no numerical existence.
"""

from __future__ import annotations

import numpy as np

from symhyd.report.fit_cells import (
    FIT_CMAP,
    FIT_LOWER_BOUND,
    FIT_UPPER_BOUND,
    _check_output,
    _edges,
    fit_cells,
)
from symhyd.report.time_responses import OUTPUT_LABELS

__all__ = ["figure3_planes", "save_planes"]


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
    fig, meshes = _planes_figure(ds, outputs)
    _show_frequency(fig, meshes, ds, freq)
    return fig


def save_planes(ds, out_dir, freqs, *, dpi: int = 110, outputs=("p_plus", "p_minus", "force", "s")):
    """Write ``figure3_planes_f<f*>.png`` for every f* in ``freqs``; returns {f*: [path]}.

    One figure is built and laid out once; each frequency only refills its cells and
    title (the axes, ticks and colour bar do not depend on f*). PNG only: 44 panels
    make a slow PDF, and Figure 3 itself has both.
    """
    from symhyd.plotting import freeze_ticks, pyplot, save_formats

    fig, meshes = _planes_figure(ds, outputs)
    written = {}
    for k, f in enumerate(freqs):
        _show_frequency(fig, meshes, ds, f)
        (path,), _ = save_formats(fig, out_dir, f"figure3_planes_f{float(f):g}", dpi, ("png",))
        written[float(f)] = [path]
        if not k:
            freeze_ticks(mesh.axes for mesh in meshes.values())
    pyplot().close(fig)
    return written


def _planes_figure(ds, outputs):
    """The empty small multiples: {(output, P* index): mesh}, cells filled per f* later."""
    from matplotlib.colors import Normalize

    from symhyd.plotting import grid_in_inches, pyplot

    plt = pyplot()
    outputs = [_check_output(o) for o in outputs]
    D, A, P = (ds[a].values for a in ("Dstar", "Astar", "Pstar"))
    eD, eA = _edges(D), _edges(A)
    norm = Normalize(FIT_LOWER_BOUND, FIT_UPPER_BOUND)
    cmap = plt.get_cmap(FIT_CMAP).with_extremes(bad="white")
    nr, nc = len(P), len(outputs)
    # A fixed layout in inches (constrained layout cost ~2 s per figure with 44 maps):
    # left for the two-line P*/A* labels, right for the colour bar, top for the title.
    left, right, top, bottom, cbar = 1.0, 0.35, 0.75, 0.55, 1.0
    width, height = 2.3 * nc + left + right + cbar, 1.35 * nr + top + bottom
    # Axes not shared: the same limits are set on each (sharing 44 axes makes every
    # draw walk all siblings per axis); inner tick labels are hidden as shared ones would be.
    layout = grid_in_inches(
        (width, height),
        (nr, nc),
        left=left,
        right=right + cbar,
        top=top,
        bottom=bottom,
        wgap=0.18,
        hgap=0.16,
    )
    fig, axes = plt.subplots(nr, nc, figsize=(width, height), squeeze=False, gridspec_kw=layout)
    blank = np.ma.masked_all((len(A), len(D)))
    meshes = {}
    for r, k in enumerate(range(nr - 1, -1, -1)):  # highest P* on top, as in the 3-D view
        for c, out in enumerate(outputs):
            ax = axes[r, c]
            # Rows A*, columns D*; filled by _show_frequency.
            mesh = ax.pcolormesh(eD, eA, blank, cmap=cmap, norm=norm, edgecolors="0.85", lw=0.3)
            meshes[(out, k)] = mesh
            ax.set_xlim(eD[0], eD[-1])
            ax.set_ylim(eA[0], eA[-1])
            ax.tick_params(labelsize=7)
            if r == 0:
                ax.set_title(f"FIT({OUTPUT_LABELS[out]})", fontsize=10)
            if c == 0:
                ax.set_ylabel(f"$P^*$ = {P[k]:.4g}\n$A^*$ [1]", fontsize=8)
            if r == nr - 1:
                ax.set_xlabel("$D^*$ [1]", fontsize=8)
            ax.tick_params(labelbottom=r == nr - 1, labelleft=c == 0)
    cb_height = min(1.0, 6.0 / nr) * (1 - (top + bottom) / height)
    cax = fig.add_axes(
        (
            1 - (right + 0.75) / width,
            0.5 - cb_height / 2 + 0.5 * (bottom - top) / height,
            0.15 / width,
            cb_height,
        )
    )
    cb = fig.colorbar(mesh, cax=cax, extend="min")
    cb.set_label(f"FIT [%] (clipped at {FIT_LOWER_BOUND:g}; white: no existence)")
    fig.suptitle(" ", fontsize=11, y=1 - 0.2 / height, va="top")
    return fig, meshes


def _show_frequency(fig, meshes, ds, freq) -> None:
    """Fill every map with the FIT at ``freq`` and name f* in the title."""
    fits = {}
    for (out, k), mesh in meshes.items():
        if out not in fits:
            fits[out] = fit_cells(ds, out, freq)
        mesh.set_array(np.ma.masked_invalid(fits[out][:, :, k].T))
    f = float(ds["freq"].sel(freq=freq, method="nearest"))
    fig._suptitle.set_text(
        f"Fig. 3, every $P^*$ plane at $f^*$ = {f:g} "
        f"({ds.attrs.get('representation', 'nondimensional')} representation, "
        f"boundary convention: {ds.attrs.get('boundary_convention', '?')})"
    )
