"""Matplotlib helpers shared by every layer that draws (design's Figure 6, report's 3-5).

Headless by default (the Agg backend), and every figure saved as PNG and PDF.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["pyplot", "save_figure"]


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
    if fig.get_layout_engine() is not None:
        # Lay out once and keep it for both files: constrained layout runs again at every
        # savefig (and twice with a tight bounding box), which dominated the figure step.
        fig.canvas.draw()
        fig.set_layout_engine("none")
    paths = []
    for ext in formats:
        path = out_dir / f"{stem}.{ext}"
        # Tight: no label (a colour bar's, a legend below the panels) is cut at the edge.
        fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.15)
        paths.append(path)
    plt.close(fig)
    return paths
