"""The explorer's plotly figures: the map as P* planes and in 3-D, and the time responses."""

from __future__ import annotations

import math

import numpy as np

from symhyd.explore.generic_figures import face_line

__all__ = ["map_planes", "map_3d", "responses_figure", "NO_EXISTENCE_COLOUR", "plane_grid"]

#: Colour of the cells without numerical existence (its own colour, outside the FIT scale).
NO_EXISTENCE_COLOUR = "#7f1d1d"
_NOT_YET = "#d4d4d4"
_EXISTS = "#2e7d32"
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


def _axis_names(n: int) -> tuple[str, str]:
    """Trace axis ids of subplot n (1-based): ("x", "y"), ("x2", "y2"), ..."""
    return ("x", "y") if n == 1 else (f"x{n}", f"y{n}")


def _planes_layout(Ps, rows: int, cols: int) -> dict:
    """Axes of the small multiples (shared D* and A* ranges) and their titles."""
    hgap, vgap = 0.04, (0.12 if rows > 1 else 0.08)
    w, h = (1 - hgap * (cols - 1)) / cols, (1 - vgap * (rows - 1)) / rows
    layout, notes = {}, []
    for k, P in enumerate(Ps):
        r, c = divmod(k, cols)
        n = k + 1
        x0, y1 = c * (w + hgap), 1 - r * (h + vgap)
        sx = "" if n == 1 else str(n)
        layout[f"xaxis{sx}"] = {
            "domain": [x0, x0 + w],
            "anchor": f"y{sx}",
            **({} if n == 1 else {"matches": "x"}),
            "showticklabels": r == rows - 1 or k + cols >= len(Ps),
            **({"title": {"text": "D*"}} if r == rows - 1 or k + cols >= len(Ps) else {}),
        }
        layout[f"yaxis{sx}"] = {
            "domain": [y1 - h, y1],
            "anchor": f"x{sx}",
            **({} if n == 1 else {"matches": "y"}),
            "showticklabels": c == 0,
            **({"title": {"text": "A*"}} if c == 0 else {}),
        }
        notes.append(
            {
                "text": f"P* = {P:.4g}",
                "xref": "paper",
                "yref": "paper",
                "x": x0 + w / 2,
                "y": y1,
                "xanchor": "center",
                "yanchor": "bottom",
                "showarrow": False,
                "font": {"size": 12},
            }
        )
    return layout, notes


def map_planes(md, quantity: str, q: int, *, selected=None, user=None, region=None) -> dict:
    """The map at f* index ``q`` as one heat map per P* plane (x = D*, y = A*).

    Built as a plain figure dict (plotly's object validation costs seconds on the paper's
    grid).

    Parameters
    ----------
    md : MapData
    quantity : str
        ``"exists"`` or an output name (its FIT).
    q : int
        Frequency index.
    selected : (D*, A*, P*), optional
        Marked with a cross on the nearest P* plane (the last trace).
    user : dict, optional
        ``{"groups": {...}, "arrows": [...]}`` of "my cylinder": a star and Remark 2's arrows.
    region : bool array (nD, nA, nP), optional
        Nodes that meet the target, outlined.

    Returns
    -------
    dict
        ``{"data", "layout"}``; each heat map's ``customdata`` is its P*.
    """
    vals = md.values(quantity, q)
    esc = md.escapes(q)
    ex = esc[0]
    Ds, As, Ps = md.axes
    nP = len(Ps)
    rows, cols = plane_grid(nP)
    layout, notes = _planes_layout(Ps, rows, cols)
    data = []
    zmin, zmax = (0.0, 1.0) if quantity == "exists" else (0.0, 100.0)
    first_region = None
    if region is not None and region.any():
        first_region = int(np.nonzero(region.any(axis=(0, 1)))[0][0])
    for k in range(nP):
        xa, ya = _axis_names(k + 1)
        z = vals[:, :, k].T if quantity != "exists" else np.ones_like(vals[:, :, k].T)
        e = ex[:, :, k].T
        text = [
            [_hover(md, q, quantity, vals, esc, i, j, k) for i in range(len(Ds))]
            for j in range(len(As))
        ]
        common = {
            "type": "heatmap",
            "x": Ds,
            "y": As,
            "text": text,
            "hoverinfo": "text",
            "customdata": np.full(e.shape, Ps[k]),
            "xgap": 1,
            "ygap": 1,
            "xaxis": xa,
            "yaxis": ya,
            "showscale": False,
        }
        good = np.where(e >= 0.5, np.clip(z, zmin, zmax), np.nan)
        data.append(
            {
                **common,
                "z": good,
                "zmin": zmin,
                "zmax": zmax,
                "colorscale": "Viridis" if quantity != "exists" else [[0, _EXISTS], [1, _EXISTS]],
                "showscale": k == 0 and quantity != "exists",
                "colorbar": {"title": {"text": _label(quantity)}, "len": 0.8},
                "name": "exists",
            }
        )
        data.append(
            {
                **common,
                "z": np.where(e < 0.5, 1.0, np.nan),
                "colorscale": [[0, NO_EXISTENCE_COLOUR], [1, NO_EXISTENCE_COLOUR]],
                "name": "no existence",
            }
        )
        pending = np.isnan(e)
        if pending.any():
            data.append(
                {
                    **common,
                    "z": np.where(pending, 1.0, np.nan),
                    "colorscale": [[0, _NOT_YET], [1, _NOT_YET]],
                    "name": "not computed yet",
                }
            )
        if region is not None and region[:, :, k].any():
            ii, jj = np.nonzero(region[:, :, k])
            data.append(
                {
                    "type": "scatter",
                    "x": Ds[ii],
                    "y": As[jj],
                    "xaxis": xa,
                    "yaxis": ya,
                    "mode": "markers",
                    "marker": {
                        "symbol": "square-open",
                        "size": 14,
                        "color": _REGION,
                        "line": {"width": 3},
                    },
                    "name": "meets the target",
                    "showlegend": k == first_region,
                    "hoverinfo": "skip",
                }
            )
    if user is not None:
        _user_marks(data, notes, user, Ps)
    # The selected point is the last trace, so that a click can move it alone (a patch).
    data.append(
        {
            "type": "scatter",
            "mode": "markers",
            "marker": {
                "symbol": "x",
                "size": 14,
                "color": "white",
                "line": {"width": 2, "color": "black"},
            },
            "name": "selected point",
            "hoverinfo": "skip",
            **selected_planes(selected, Ps),
        }
    )
    layout.update(
        {
            "height": 260 * rows + 80,
            "margin": {"l": 50, "r": 20, "t": 60, "b": 40},
            "title": {
                "text": f"{_label(quantity)} at f* = {md.freqs[q]:g}  (dark red: no numerical "
                "existence; hover for the escape face)"
            },
            "legend": {"orientation": "h", "y": -0.12},
            "clickmode": "event",
            "dragmode": False,
            "annotations": notes,
        }
    )
    return {"data": data, "layout": layout}


def selected_planes(selected, Ps) -> dict:
    """x, y and the axes of the selected-point marker on the P* planes (on the nearest)."""
    if selected is None:
        return {"x": [], "y": [], "xaxis": "x", "yaxis": "y"}
    n = int(np.argmin(np.abs(np.asarray(Ps) - selected[2]))) + 1
    xa, ya = _axis_names(n)
    return {"x": [float(selected[0])], "y": [float(selected[1])], "xaxis": xa, "yaxis": ya}


def selected_3d(selected) -> dict:
    """x, y, z of the selected-point marker of the 3-D view."""
    if selected is None:
        return {"x": [], "y": [], "z": []}
    return {"x": [float(selected[0])], "y": [float(selected[1])], "z": [float(selected[2])]}


def _user_marks(data, notes, user, Ps) -> None:
    """My cylinder's star on the nearest P* plane and Remark 2's arrows from it."""
    g = user["groups"]
    n = int(np.argmin(np.abs(np.log(Ps) - math.log(g["P*"])))) + 1
    xa, ya = _axis_names(n)
    data.append(
        {
            "type": "scatter",
            "x": [g["D*"]],
            "y": [g["A*"]],
            "xaxis": xa,
            "yaxis": ya,
            "mode": "markers+text",
            "text": ["my cylinder"],
            "textposition": "top center",
            "marker": {
                "symbol": "star",
                "size": 16,
                "color": "gold",
                "line": {"width": 1, "color": "black"},
            },
            "name": f"my cylinder (P* = {g['P*']:.4g}, drawn on the nearest plane)",
            "hoverinfo": "skip",
        }
    )
    for a in user.get("arrows", []):
        to = a["to"]
        if abs(to["D*"] - g["D*"]) + abs(to["A*"] - g["A*"]) < 1e-12:
            continue  # moves P* only: listed in the table
        notes.append(
            {
                "x": to["D*"],
                "y": to["A*"],
                "ax": g["D*"],
                "ay": g["A*"],
                "xref": xa,
                "yref": ya,
                "axref": xa,
                "ayref": ya,
                "text": a["parameter"],
                "showarrow": True,
                "arrowhead": 2,
                "arrowcolor": "gold",
                "font": {"color": "black", "size": 11},
                "bgcolor": "rgba(255,255,255,0.7)",
            }
        )


def map_3d(md, quantity: str, q: int, *, selected=None, user=None, region=None) -> dict:
    """The map at f* index ``q`` as points in (D*, A*, P*); non-existence in its own colour.

    Returns a plain figure dict; the selected point is the last trace.
    """
    vals = md.values(quantity, q)
    ex, te, why = md.escapes(q)
    D, A, P = np.meshgrid(*md.axes, indexing="ij")
    ok = ex >= 0.5
    marker = {"size": 5, "colorscale": "Viridis", "cmin": 0}
    if quantity == "exists":
        marker.update(color=_EXISTS)
    else:
        marker.update(
            color=np.clip(vals[ok], 0, 100),
            cmax=100,
            colorbar={"title": {"text": _label(quantity)}},
        )
    data = [
        {
            "type": "scatter3d",
            "x": D[ok],
            "y": A[ok],
            "z": P[ok],
            "mode": "markers",
            "marker": marker,
            "text": [
                f"D* = {a:.4g}, A* = {b:.4g}, P* = {c:.4g}: {_label(quantity)} = {v:.2f}"
                for a, b, c, v in zip(D[ok], A[ok], P[ok], vals[ok], strict=True)
            ],
            "hoverinfo": "text",
            "name": "exists",
        }
    ]
    bad = ex < 0.5
    data.append(
        {
            "type": "scatter3d",
            "x": D[bad],
            "y": A[bad],
            "z": P[bad],
            "mode": "markers",
            "marker": {"size": 4, "color": NO_EXISTENCE_COLOUR, "symbol": "x"},
            "text": [
                f"D* = {a:.4g}, A* = {b:.4g}, P* = {c:.4g}: no existence, {w} at t*_e = {t:.4g}"
                for a, b, c, w, t in zip(D[bad], A[bad], P[bad], why[bad], te[bad], strict=True)
            ],
            "hoverinfo": "text",
            "name": "no existence (escape face on hover)",
        }
    )
    if region is not None and region.any():
        data.append(
            {
                "type": "scatter3d",
                "x": D[region],
                "y": A[region],
                "z": P[region],
                "mode": "markers",
                "marker": {"size": 9, "color": _REGION, "opacity": 0.35},
                "name": "meets the target",
                "hoverinfo": "skip",
            }
        )
    if user is not None:
        g = user["groups"]
        data.append(
            {
                "type": "scatter3d",
                "x": [g["D*"]],
                "y": [g["A*"]],
                "z": [g["P*"]],
                "mode": "markers",
                "marker": {"size": 8, "color": "gold", "symbol": "diamond"},
                "name": "my cylinder",
            }
        )
    data.append(
        {
            "type": "scatter3d",
            "mode": "markers",
            "marker": {"size": 8, "color": "black", "symbol": "diamond"},
            "name": "selected point",
            **selected_3d(selected),
        }
    )
    layout = {
        "scene": {
            "xaxis": {"title": {"text": "D*"}},
            "yaxis": {"title": {"text": "A*"}},
            "zaxis": {"title": {"text": "P*"}},
        },
        "height": 520,
        "margin": {"l": 0, "r": 0, "t": 40, "b": 0},
        "title": {"text": f"{_label(quantity)} at f* = {md.freqs[q]:g}"},
        "legend": {"orientation": "h"},
    }
    return {"data": data, "layout": layout}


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
            shape, note = face_line(ya, v, face)
            shapes.append(shape)
            notes.append(note)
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
