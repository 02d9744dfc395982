"""Matplotlib helpers shared by every layer that draws (design's Figure 6, report's 3-5).

Headless by default (the Agg backend), and every figure saved as PNG and PDF.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["grid_in_inches", "pyplot", "save_figure", "tight_bbox"]

#: Margin around the drawn artists in a saved figure [inch].
PAD_INCHES = 0.15


def pyplot():
    """``matplotlib.pyplot`` on the headless Agg backend."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def save_figure(
    fig, out_dir: str | os.PathLike, stem: str, dpi: int = 110, formats=("png", "pdf")
) -> list[Path]:
    """Save ``fig`` as ``<stem>.png`` and ``<stem>.pdf`` (``formats``) in ``out_dir``; close it."""
    plt = pyplot()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    # Lay out and measure once, for every file: constrained layout runs again at every
    # savefig, and a tight bounding box costs one more layout pass per file.
    bbox = tight_bbox(fig)
    paths = []
    for ext in formats:
        path = out_dir / f"{stem}.{ext}"
        fig.savefig(path, dpi=dpi, bbox_inches=bbox)
        paths.append(path)
    plt.close(fig)
    return paths


def tight_bbox(fig, pad: float = PAD_INCHES):
    """Lay ``fig`` out once (then freeze its layout) and return its tight box [inch].

    The box holds every drawn artist plus ``pad``, as ``bbox_inches="tight"`` would
    (no label, colour bar or legend below the panels is cut at the edge), but is
    measured once instead of at every ``savefig``.
    """
    # As savefig's "tight": a draw without rendering (it runs the layout engine and places
    # the 3-D axes' labels), then the box of what was placed.
    fig.draw_without_rendering()
    if fig.get_layout_engine() is not None:
        fig.set_layout_engine("none")
    return fig.get_tightbbox(fig.canvas.get_renderer()).padded(pad)


def grid_in_inches(
    size, shape, *, left: float, right: float, top: float, bottom: float, wgap: float, hgap: float
) -> dict:
    """``gridspec_kw`` of a fixed layout given in inches (margins and gaps between panels).

    A fixed layout instead of constrained layout where the figure's texts are known in
    advance: constrained layout measures every text of every panel at each draw (about
    2 s for a figure of 32-44 panels).

    Parameters
    ----------
    size : (float, float)
        Figure width and height [inch].
    shape : (int, int)
        Rows and columns of panels.
    left, right, top, bottom : float
        Margins [inch].
    wgap, hgap : float
        Space between neighbouring panels [inch].
    """
    (width, height), (nr, nc) = size, shape
    panel_w = (width - left - right - (nc - 1) * wgap) / nc
    panel_h = (height - top - bottom - (nr - 1) * hgap) / nr
    return dict(
        left=left / width,
        right=1 - right / width,
        top=1 - top / height,
        bottom=bottom / height,
        wspace=wgap / panel_w,
        hspace=hgap / panel_h,
    )
