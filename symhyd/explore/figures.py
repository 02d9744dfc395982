"""The explorer's plotly figures: the map as P* planes and in 3-D, and the time responses."""

from __future__ import annotations

import math

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

__all__ = ["map_planes", "map_3d", "responses_figure", "NO_EXISTENCE_COLOUR", "plane_grid"]

#: Colour of the cells without numerical existence (its own colour, outside the FIT scale).
NO_EXISTENCE_COLOUR = "#7f1d1d"
_NOT_YET = "#d4d4d4"
_REGION = "#00bcd4"
_AXIS_TITLES = ("D*", "A*", "P*")


def plane_grid(n: int) -> tuple[int, int]:
    """(rows, cols) of the small multiples for n P* planes."""
    cols = min(n, 4)
    return math.ceil(n / cols), cols


def _label(quantity: str) -> str:
    return "existence" if quantity == "exists" else f"FIT {quantity} [%]"


def _hover(md, q, quantity, values, esc, i, j, k) -> str:
    D, A, P = (md.axes[a][x] for a, x in zip(range(3), (i, j, k), strict=True))
    ex, te, why = esc
    head = f"D* = {D:.4g}, A* = {A:.4g}, P* = {P:.4g}<br>f* = {md.freqs[q]:g}<br>"
    e = ex[i, j, k]
    if math.isnan(e):
        return head + "not computed yet"
    if e < 0.5:
        return head + f"no existence: escapes through {why[i, j, k]} at t*_e = {te[i, j, k]:.4g}"
    v = values[i, j, k]
    if quantity == "exists":
        return head + "exists"
    return head + f"exists; {_label(quantity)} = " + ("undefined" if math.isnan(v) else f"{v:.2f}")


def map_planes(md, quantity: str, q: int, *, selected=None, user=None, region=None):
    """The map at f* index ``q`` as one heat map per P* plane (x = D*, y = A*).

    Parameters
    ----------
    md : MapData
    quantity : str
        ``"exists"`` or an output name (its FIT).
    q : int
        Frequency index.
    selected : (D*, A*, P*), optional
        Marked with a cross on the nearest P* plane.
    user : dict, optional
        ``{"groups": {...}, "arrows": [...]}`` of "my cylinder": a star and Remark 2's arrows.
    region : bool array (nD, nA, nP), optional
        Nodes that meet the target, outlined.

    Returns
    -------
    plotly Figure (each heat map's ``customdata`` is its P*).
    """
    vals = md.values(quantity, q)
    esc = md.escapes(q)
    ex = esc[0]
    Ds, As, Ps = md.axes
    nP = len(Ps)
    rows, cols = plane_grid(nP)
    fig = make_subplots(
        rows=rows,
        cols=cols,
        subplot_titles=[f"P* = {p:.4g}" for p in Ps],
        horizontal_spacing=0.04,
        vertical_spacing=0.12 if rows > 1 else 0.08,
        shared_xaxes=True,
        shared_yaxes=True,
    )
    zmin, zmax = (0.0, 1.0) if quantity == "exists" else (0.0, 100.0)
    for k in range(nP):
        r, c = divmod(k, cols)
        z = vals[:, :, k].T if quantity != "exists" else np.ones_like(vals[:, :, k].T)
        e = ex[:, :, k].T
        good = np.where(e >= 0.5, np.clip(z, zmin, zmax), np.nan)
        bad = np.where(e < 0.5, 1.0, np.nan)
        pending = np.where(np.isnan(e), 1.0, np.nan)
        text = [
            [_hover(md, q, quantity, vals, esc, i, j, k) for i in range(len(Ds))]
            for j in range(len(As))
        ]
        cd = np.full(good.shape, Ps[k])
        common = dict(x=Ds, y=As, text=text, hoverinfo="text", customdata=cd, xgap=1, ygap=1)
        fig.add_trace(
            go.Heatmap(
                z=good,
                zmin=zmin,
                zmax=zmax,
                colorscale="Viridis" if quantity != "exists" else [[0, "#2e7d32"], [1, "#2e7d32"]],
                showscale=(k == 0 and quantity != "exists"),
                colorbar=dict(title=_label(quantity), len=0.8),
                name="exists",
                **common,
            ),
            row=r + 1,
            col=c + 1,
        )
        fig.add_trace(
            go.Heatmap(
                z=bad,
                colorscale=[[0, NO_EXISTENCE_COLOUR], [1, NO_EXISTENCE_COLOUR]],
                showscale=False,
                name="no existence",
                **common,
            ),
            row=r + 1,
            col=c + 1,
        )
        if np.isfinite(pending).any():
            fig.add_trace(
                go.Heatmap(
                    z=pending,
                    colorscale=[[0, _NOT_YET], [1, _NOT_YET]],
                    showscale=False,
                    name="not computed yet",
                    **common,
                ),
                row=r + 1,
                col=c + 1,
            )
        if region is not None and region[:, :, k].any():
            ii, jj = np.nonzero(region[:, :, k])
            fig.add_trace(
                go.Scatter(
                    x=Ds[ii],
                    y=As[jj],
                    mode="markers",
                    marker=dict(symbol="square-open", size=14, color=_REGION, line=dict(width=3)),
                    name="meets the target",
                    showlegend=(k == int(np.nonzero(region.any(axis=(0, 1)))[0][0])),
                    hoverinfo="skip",
                ),
                row=r + 1,
                col=c + 1,
            )
    if selected is not None:
        k = int(np.argmin(np.abs(Ps - selected[2])))
        r, c = divmod(k, cols)
        fig.add_trace(
            go.Scatter(
                x=[selected[0]],
                y=[selected[1]],
                mode="markers",
                marker=dict(symbol="x", size=14, color="white", line=dict(width=2, color="black")),
                name="selected point",
                hoverinfo="skip",
            ),
            row=r + 1,
            col=c + 1,
        )
    if user is not None:
        _user_marks(fig, user, Ps, cols)
    fig.update_xaxes(title_text="D*", row=rows)
    fig.update_yaxes(title_text="A*", col=1)
    fig.update_layout(
        height=260 * rows + 80,
        margin=dict(l=50, r=20, t=60, b=40),
        title=f"{_label(quantity)} at f* = {md.freqs[q]:g}  (dark red: no numerical existence)",
        legend=dict(orientation="h", y=-0.12),
        clickmode="event",
        dragmode=False,
    )
    return fig


def _user_marks(fig, user, Ps, cols) -> None:
    g = user["groups"]
    k = int(np.argmin(np.abs(np.log(Ps) - math.log(g["P*"]))))
    r, c = divmod(k, cols)
    fig.add_trace(
        go.Scatter(
            x=[g["D*"]],
            y=[g["A*"]],
            mode="markers+text",
            text=["my cylinder"],
            textposition="top center",
            marker=dict(symbol="star", size=16, color="gold", line=dict(width=1, color="black")),
            name=f"my cylinder (P* = {g['P*']:.4g}, drawn on the nearest plane)",
            hoverinfo="skip",
        ),
        row=r + 1,
        col=c + 1,
    )
    n = k + 1
    xref, yref = ("x" if n == 1 else f"x{n}"), ("y" if n == 1 else f"y{n}")
    for a in user.get("arrows", []):
        to = a["to"]
        if abs(to["D*"] - g["D*"]) + abs(to["A*"] - g["A*"]) < 1e-12:
            continue  # moves P* only: listed in the table
        fig.add_annotation(
            x=to["D*"],
            y=to["A*"],
            ax=g["D*"],
            ay=g["A*"],
            xref=xref,
            yref=yref,
            axref=xref,
            ayref=yref,
            text=a["parameter"],
            showarrow=True,
            arrowhead=2,
            arrowcolor="gold",
            font=dict(color="black", size=11),
            bgcolor="rgba(255,255,255,0.7)",
        )


def map_3d(md, quantity: str, q: int, *, selected=None, user=None, region=None):
    """The map at f* index ``q`` as points in (D*, A*, P*); non-existence in its own colour."""
    vals = md.values(quantity, q)
    ex, te, why = md.escapes(q)
    D, A, P = np.meshgrid(*md.axes, indexing="ij")
    fig = go.Figure()
    ok = ex >= 0.5
    fig.add_trace(
        go.Scatter3d(
            x=D[ok],
            y=A[ok],
            z=P[ok],
            mode="markers",
            marker=dict(
                size=5,
                color=np.ones(ok.sum()) if quantity == "exists" else np.clip(vals[ok], 0, 100),
                colorscale="Viridis",
                cmin=0,
                cmax=100 if quantity != "exists" else 1,
                colorbar=dict(title=_label(quantity)) if quantity != "exists" else None,
            ),
            text=[
                f"D* = {a:.4g}, A* = {b:.4g}, P* = {c:.4g}: {_label(quantity)} = {v:.2f}"
                for a, b, c, v in zip(D[ok], A[ok], P[ok], vals[ok], strict=True)
            ],
            hoverinfo="text",
            name="exists",
        )
    )
    bad = ex < 0.5
    fig.add_trace(
        go.Scatter3d(
            x=D[bad],
            y=A[bad],
            z=P[bad],
            mode="markers",
            marker=dict(size=4, color=NO_EXISTENCE_COLOUR, symbol="x"),
            text=[
                f"D* = {a:.4g}, A* = {b:.4g}, P* = {c:.4g}: no existence, {w} at t*_e = {t:.4g}"
                for a, b, c, w, t in zip(D[bad], A[bad], P[bad], why[bad], te[bad], strict=True)
            ],
            hoverinfo="text",
            name="no existence (escape face on hover)",
        )
    )
    if region is not None and region.any():
        fig.add_trace(
            go.Scatter3d(
                x=D[region],
                y=A[region],
                z=P[region],
                mode="markers",
                marker=dict(size=9, color=_REGION, opacity=0.35),
                name="meets the target",
                hoverinfo="skip",
            )
        )
    for pt, name, colour in (
        (selected, "selected point", "black"),
        (
            None if user is None else tuple(user["groups"][g] for g in _AXIS_TITLES),
            "my cylinder",
            "gold",
        ),
    ):
        if pt is not None:
            fig.add_trace(
                go.Scatter3d(
                    x=[pt[0]],
                    y=[pt[1]],
                    z=[pt[2]],
                    mode="markers",
                    marker=dict(size=8, color=colour, symbol="diamond"),
                    name=name,
                )
            )
    fig.update_layout(
        scene=dict(xaxis_title="D*", yaxis_title="A*", zaxis_title="P*"),
        height=520,
        margin=dict(l=0, r=0, t=40, b=0),
        title=f"{_label(quantity)} at f* = {md.freqs[q]:g}",
        legend=dict(orientation="h"),
    )
    return fig


def responses_figure(t, y, t_lin, y_lin, outputs, faces, *, escape_time=None, star=True, title=""):
    """Nominal and linearized responses of every output, Ω's faces dotted, the escape marked.

    Built as a plain figure dict (no plotly object validation: this is on the click path).

    Parameters
    ----------
    t, y, t_lin, y_lin : arrays
        Times and (N, n_outputs) outputs.
    outputs : list of (name, unit)
    faces : list of list of (value, face name)
    escape_time : float, optional
        Drawn as a vertical line (same unit as t).
    star : bool
        Nondimensional labels (name*, t*) or SI units.

    Returns
    -------
    dict
        ``{"data": [...], "layout": {...}}``.
    """
    n = len(outputs)
    gap = 0.03
    h = (1.0 - gap * (n - 1)) / n
    data, shapes, notes = [], [], []
    layout = {
        "height": 170 * n + 60,
        "margin": {"l": 70, "r": 20, "t": 50, "b": 40},
        "title": {"text": title},
        "legend": {"orientation": "h", "y": 1.0, "yanchor": "bottom"},
        "xaxis": {"title": {"text": "t*" if star else "t [s]"}, "anchor": f"y{n}"},
    }
    for i, (name, unit) in enumerate(outputs):
        ya = "y" if i == 0 else f"y{i + 1}"
        top = 1.0 - i * (h + gap)
        layout["yaxis" if i == 0 else f"yaxis{i + 1}"] = {
            "domain": [top - h, top],
            "title": {"text": f"{name}*" if star else f"{name} [{unit}]"},
            "anchor": "x",
        }
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": t,
                "y": y[:, i],
                "xaxis": "x",
                "yaxis": ya,
                "name": "nominal",
                "legendgroup": "nom",
                "showlegend": i == 0,
                "line": {"color": "#1f77b4"},
            }
        )
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": t_lin,
                "y": y_lin[:, i],
                "xaxis": "x",
                "yaxis": ya,
                "name": "linearized (12)",
                "legendgroup": "lin",
                "showlegend": i == 0,
                "line": {"color": "#d62728", "dash": "dash"},
            }
        )
        for v, face in faces[i]:
            shapes.append(
                {
                    "type": "line",
                    "xref": "paper",
                    "x0": 0,
                    "x1": 1,
                    "yref": ya,
                    "y0": v,
                    "y1": v,
                    "line": {"color": "grey", "dash": "dot", "width": 1},
                }
            )
            notes.append(
                {
                    "xref": "paper",
                    "x": 0,
                    "xanchor": "left",
                    "yref": ya,
                    "y": v,
                    "yanchor": "bottom",
                    "text": f"Ω: {face}",
                    "showarrow": False,
                    "font": {"size": 9, "color": "grey"},
                }
            )
    if escape_time is not None:
        shapes.append(
            {
                "type": "line",
                "xref": "x",
                "x0": escape_time,
                "x1": escape_time,
                "yref": "paper",
                "y0": 0,
                "y1": 1,
                "line": {"color": "black", "width": 1},
            }
        )
        notes.append(
            {
                "xref": "x",
                "x": escape_time,
                "yref": "paper",
                "y": 1,
                "yanchor": "bottom",
                "text": "escape",
                "showarrow": False,
                "font": {"size": 10},
            }
        )
    layout["shapes"] = shapes
    layout["annotations"] = notes
    return {"data": data, "layout": layout}
