"""The interactive Figure 3: a rotatable 3-D view in one self-contained HTML file."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from symhyd.experiment.store import FIT_OUTPUTS
from symhyd.report.fit_cells import _PLAIN, FIT_LOWER_BOUND, FIT_UPPER_BOUND, fit_cells

__all__ = ["PlotlyMissing", "interactive_figure3", "plotly_available"]


class PlotlyMissing(ImportError):
    """plotly is missing (a dependency of symhyd since issue 13; a broken install)."""


def plotly_available() -> bool:
    """True if plotly imports (the HTML view is written only then; a broken install: False)."""
    try:
        import plotly.graph_objects  # noqa: F401
    except ImportError:
        return False
    return True


def interactive_figure3(ds, path: str | os.PathLike) -> Path:
    """Write Figure 3 as a self-contained, rotatable HTML file (plotly inlined).

    One 3-D scatter of the grid per (f*, output); a drop-down menu picks it. Points with
    numerical existence are colored by FIT on the same clipped scale as :func:`figure3`;
    the others are drawn as small hollow grey markers.

    Raises
    ------
    PlotlyMissing
        If plotly is not installed (a dependency of symhyd: a broken install).
    """
    try:
        import plotly.graph_objects as go
    except ImportError:
        raise PlotlyMissing(
            "the interactive 3-D view needs plotly (a dependency of symhyd): pip install plotly"
        ) from None
    D, A, P = np.meshgrid(ds["Dstar"].values, ds["Astar"].values, ds["Pstar"].values, indexing="ij")
    traces, labels = [], []
    for f in ds["freq"].values:
        for out in FIT_OUTPUTS:
            fit = fit_cells(ds, out, f)
            ok = np.isfinite(fit)
            raw = ds[FIT_OUTPUTS[out]].sel(freq=f).transpose("Dstar", "Astar", "Pstar").values
            text = [
                f"D*={d:g}<br>A*={a:g}<br>P*={p:g}<br>FIT={v:.1f} %"
                for d, a, p, v in zip(D[ok], A[ok], P[ok], raw[ok], strict=True)
            ]
            traces.append(
                go.Scatter3d(
                    x=D[ok],
                    y=A[ok],
                    z=P[ok],
                    mode="markers",
                    marker=dict(
                        size=5,
                        symbol="square",
                        color=fit[ok],
                        colorscale="Viridis",
                        cmin=FIT_LOWER_BOUND,
                        cmax=FIT_UPPER_BOUND,
                        colorbar=dict(
                            title=dict(text=f"FIT [%]<br>(clipped at {FIT_LOWER_BOUND:g})"),
                            len=0.85,
                            x=0.9,
                        ),
                    ),
                    text=text,
                    hoverinfo="text",
                    name="existence",
                    visible=False,
                )
            )
            traces.append(
                go.Scatter3d(
                    x=D[~ok],
                    y=A[~ok],
                    z=P[~ok],
                    mode="markers",
                    marker=dict(size=2, color="rgba(150,150,150,0.35)", symbol="circle-open"),
                    hoverinfo="skip",
                    name="no existence",
                    visible=False,
                )
            )
            labels.append(f"f* = {f:g}, FIT({_PLAIN[out]})")
    n = len(labels)
    buttons = []
    for i, label in enumerate(labels):
        vis = [False] * (2 * n)
        vis[2 * i] = vis[2 * i + 1] = True
        # The title goes as a full dict: plotly.js drops a plain-string "title" in
        # relayout/update (its layout.title is an object since v2), which deleted it.
        buttons.append(
            dict(label=label, method="update", args=[{"visible": vis}, {"title": _title(label)}])
        )
    traces[0].visible = traces[1].visible = True
    fig = go.Figure(traces)
    fig.update_layout(
        title=_title(labels[0]),
        # The menu sits in the top margin, left, below the centred title: it covers nothing.
        updatemenus=[
            dict(
                buttons=buttons,
                direction="down",
                x=0.0,
                xanchor="left",
                y=1.0,
                yanchor="bottom",
                pad=dict(b=6),
                showactive=True,
            )
        ],
        annotations=[
            dict(
                text="f* and output:",
                x=0.0,
                xanchor="left",
                y=1.0,
                yanchor="bottom",
                yshift=40,
                xref="paper",
                yref="paper",
                showarrow=False,
                font=dict(size=12),
            )
        ],
        scene=dict(
            xaxis_title="D*",
            yaxis_title="A*",
            zaxis_title="P*",
            aspectmode="cube",
            # Far enough out that the whole cube fits a 1400 x 1000 window.
            camera=dict(eye=dict(x=1.7, y=1.7, z=1.1)),
            domain=dict(x=[0.0, 0.88], y=[0.0, 1.0]),
        ),
        legend=dict(orientation="h", x=1.0, xanchor="right", y=1.0, yanchor="bottom"),
        margin=dict(l=10, r=10, t=120, b=10),
    )
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # The plot fills the window without scrolling: the default 100 % height plus the
    # page's margin made the window scroll and clipped the scene at 1400 x 1000.
    html = fig.to_html(
        include_plotlyjs=True, full_html=True, default_height="96vh", default_width="100%"
    )
    html = html.replace("<body>", '<body style="margin:0">', 1)
    path.write_text(html, encoding="utf-8")
    return path


def _html_title(label: str) -> str:
    return (
        f"Numerical existence and {label.split(', ')[1]} in D*A*P* space at {label.split(', ')[0]}"
    )


def _title(label: str) -> dict:
    """The layout title as plotly.js wants it in update(): an object, centred at the top."""
    return dict(
        text=_html_title(label), x=0.5, xanchor="center", y=0.985, yanchor="top", yref="container"
    )
