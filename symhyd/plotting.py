"""Matplotlib helpers shared by every layer that draws (design's Figure 6, report's 3-5).

Headless by default (the Agg backend), and every figure saved as PNG and PDF.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = [
    "grid_in_inches",
    "pyplot",
    "save_figure",
    "save_formats",
    "save_png",
    "tight_bbox",
    "freeze_ticks",
]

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
    paths, _ = save_formats(fig, out_dir, stem, dpi, formats)
    pyplot().close(fig)
    return paths


def save_formats(fig, out_dir, stem: str, dpi: int, formats, *, pad: float = PAD_INCHES):
    """Write ``fig`` as ``<stem>.<ext>`` for each of ``formats``, all cut to one box.

    With a PNG the box is found in the PNG's own draw (:func:`save_png`), so the figure
    is drawn once per file and never just to be measured; without, it is the tight box
    (:func:`tight_bbox`). Returns (paths, box [inch]).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{stem}.{ext}" for ext in formats]
    if "png" in formats:
        box = save_png(fig, out_dir / f"{stem}.png", dpi, pad=pad)
    else:
        box = tight_bbox(fig, pad)
    for path in paths:
        if path.suffix != ".png":
            fig.savefig(path, dpi=dpi, bbox_inches=box)
    return paths, box


def save_png(fig, path, dpi: int, *, pad: float = PAD_INCHES):
    """Draw ``fig`` once at ``dpi`` and write ``path`` (PNG): what it drew, plus ``pad``.

    As ``savefig(path, bbox_inches="tight")`` in one draw instead of two (a layout pass
    to measure, then the render): the figure is drawn on a canvas :data:`_MARGIN` larger
    than itself on every side (labels may stick out of the figure), and the PNG is the
    box of the drawn pixels (those not of the background's colour) plus ``pad``, cut
    from it. Artists' boxes are not measured: that cost about a tenth of a draw, and a
    figure refilled per frequency gets the same box as one drawn afresh from the same
    pixels. A drawing that reaches the canvas' edge is measured as savefig does.

    Returns
    -------
    matplotlib.transforms.Bbox
        The box of the PNG [inch, figure coordinates], for the figure's other formats.
    """
    import io
    import math

    import numpy as np
    from matplotlib.image import imsave
    from matplotlib.transforms import Bbox

    if fig.get_layout_engine() is None:
        m = math.ceil(_MARGIN * dpi)  # the margin in whole pixels
        w, h = fig.get_size_inches() * dpi
        canvas = Bbox(
            np.array([[-m, -m], [math.ceil(w - _EPS) + m, math.ceil(h - _EPS) + m]]) / dpi
        )
        seen = {}

        def grab(event):  # the pixels, at the end of savefig's draw
            r = event.renderer
            seen.update(rgba=np.asarray(r.buffer_rgba()).copy(), top=r.height)

        cid = fig.canvas.mpl_connect("draw_event", grab)
        try:
            fig.savefig(io.BytesIO(), format="rgba", dpi=dpi, bbox_inches=canvas)
        finally:
            fig.canvas.mpl_disconnect(cid)
        rgba, p = seen["rgba"], round(pad * dpi)
        px = rgba.view(np.uint32)[..., 0]  # one RGBA pixel = one uint32: 4x fewer compares
        ink = px != px[0, 0]
        rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
        if rows.size and min(rows[0], cols[0]) > p:
            r0, r1, c0, c1 = rows[0] - p, rows[-1] + 1 + p, cols[0] - p, cols[-1] + 1 + p
            if r1 < ink.shape[0] and c1 < ink.shape[1]:
                imsave(path, rgba[r0:r1, c0:c1], format="png", origin="upper", dpi=dpi)
                # Rows count down from the canvas' top; the canvas starts m pixels out.
                top = seen["top"] - m
                return Bbox(np.array([[c0 - m, top - r1], [c1 - m, top - r0]]) / dpi)
    # A layout engine (it moves the axes at each draw), or a drawing past the margin.
    box = tight_bbox(fig, pad)
    fig.savefig(path, dpi=dpi, bbox_inches=box)
    return box


#: Room drawn around a figure by :func:`save_png` [inch]: a tight box reaches past the
#: figure's edge where labels stick out (Figure 4's by ~0.2 in).
_MARGIN = 0.5
#: Tolerance of a pixel count that should be whole (boxes go through inch <-> pixel).
_EPS = 1e-6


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


def freeze_ticks(axes) -> None:
    """Fix the ticks and tick labels of ``axes`` where they are now (after a draw).

    For a figure refilled and drawn again (one per frequency) whose limits stay: the
    locator and formatter ran at every draw, several times per axis (the label placement
    asks for the ticks again). The same ticks and texts, so the same pixels; an axis
    whose formatter shows an offset (``1e-5``, ...) keeps its own.
    """
    from matplotlib.ticker import FixedFormatter, FixedLocator

    for ax in axes:
        for axis in (ax.xaxis, ax.yaxis, getattr(ax, "zaxis", None)):
            if axis is None:
                continue
            fmt = axis.get_major_formatter()
            locs = axis.get_majorticklocs()
            labels = fmt.format_ticks(locs)
            if getattr(fmt, "get_offset", lambda: "")():
                continue
            axis.set_major_locator(FixedLocator(locs))
            axis.set_major_formatter(FixedFormatter(labels))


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
