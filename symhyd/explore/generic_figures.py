"""The figures of the explorer over any model's sweep file, as plain plotly dicts.

* :func:`map_figure`: one panel of :meth:`GenericView.map_data` (a heat map over two
  groups, or a curve over one), the sliced groups and f* in the title;
* :func:`state_figure` and :func:`output_figure`: the responses at a clicked point
  (:meth:`GenericView.point`), the nominal model solid, its linearization dashed, one
  panel per state (with the faces of Ω that bound it as dotted horizontal lines) or per
  output (the same lines on an output that is one state times a constant), the escape
  time as a vertical line.

Plain dicts (no plotly object validation): this is the click path. Every axis names its
unit; the run is nondimensional, so the groups, t* and the scaled states and outputs are
[1], and the physical quantity each one scales is named beside it.
"""

from __future__ import annotations

__all__ = ["face_line", "map_figure", "output_figure", "state_figure"]

#: Colours of the nominal and the linearized responses.
NOMINAL, LINEAR = "#1f77b4", "#d62728"
TIME_LABEL = "t* [1] (time over the scaling's T_s)"


def _quantity_label(d: dict) -> str:
    return "numerical existence [1]" if d["quantity"] == "exists" else f"FIT of {d['quantity']} [%]"


def map_figure(d: dict) -> dict:
    """The map panel of ``d`` (:meth:`GenericView.map_data`).

    Parameters
    ----------
    d : dict
        The panel: ``x``, ``y`` (None: a curve), ``x_values``, ``y_values``, ``z``,
        ``quantity``, ``freq``, ``slice``, ``model``.

    Returns
    -------
    dict
        ``{"data": [...], "layout": {...}}``; existence in two colours (escapes, exists),
        FIT on the -100..100 % scale.

    Examples
    --------
    >>> d = {"model": "m", "quantity": "q", "freq": 0.1, "slice": {"k2*": 0.3}, "x": "c*",
    ...      "y": None, "x_values": [0.1, 0.2], "z": [99.0, 98.0]}
    >>> fig = map_figure(d)
    >>> fig["layout"]["xaxis"]["title"]["text"], fig["layout"]["yaxis"]["title"]["text"]
    ('c* [1]', 'FIT of q [%]')
    >>> fig["layout"]["title"]["text"]
    'm: FIT of q [%] at f* = 0.1, k2* = 0.3'
    """
    where = "".join(f", {k} = {v:.4g}" for k, v in d["slice"].items())
    title = f"{d['model']}: {_quantity_label(d)} at f* = {d['freq']:g}{where}"
    exists = d["quantity"] == "exists"
    layout = {
        "title": {"text": title},
        "height": 420,
        "margin": {"t": 50},
        "xaxis": {"title": {"text": f"{d['x']} [1]"}},
    }
    if d["y"] is None:
        data = [{"type": "scatter", "mode": "lines+markers", "x": d["x_values"], "y": d["z"]}]
        data[0]["name"] = d["quantity"]
        layout["yaxis"] = {"title": {"text": _quantity_label(d)}}
        if exists:  # a step between nodes: existence is not interpolated
            layout["yaxis"].update(tickvals=[0, 1], ticktext=["escapes", "exists"])
            data[0]["line"] = {"shape": "hvh"}
    else:
        trace = {"type": "heatmap", "x": d["x_values"], "y": d["y_values"], "z": d["z"]}
        if exists:
            trace.update(
                zmin=0,
                zmax=1,
                colorscale=[[0, "#d62728"], [0.5, "#d62728"], [0.5, "#9ecae1"], [1, "#9ecae1"]],
                colorbar={"tickvals": [0.25, 0.75], "ticktext": ["escapes", "exists"]},
            )
        else:
            trace.update(
                zmin=-100, zmax=100, colorscale="Viridis", colorbar={"title": {"text": "FIT [%]"}}
            )
        data = [trace]
        layout["yaxis"] = {"title": {"text": f"{d['y']} [1]"}}
    return {"data": data, "layout": layout}


def face_line(yaxis: str, value: float, face: str) -> tuple[dict, dict]:
    """A face of Ω on a plotly panel: a dotted horizontal line at ``value`` on ``yaxis``
    (``"y2"``) and its label ``Ω: face`` at the left edge, as (shape, annotation).

    Examples
    --------
    >>> shape, note = face_line("y", 1.0, "stroke")
    >>> shape["y0"], note["text"]
    (1.0, 'Ω: stroke')
    """
    shape = {
        "type": "line",
        "xref": "paper",
        "x0": 0,
        "x1": 1,
        "yref": yaxis,
        "y0": value,
        "y1": value,
        "line": {"color": "grey", "dash": "dot", "width": 1},
        "name": f"Ω: {face}",
    }
    note = {
        "xref": "paper",
        "x": 0,
        "xanchor": "left",
        "yref": yaxis,
        "y": value,
        "yanchor": "bottom",
        "text": f"Ω: {face}",
        "showarrow": False,
        "font": {"size": 9, "color": "grey"},
    }
    return shape, note


def _panels(t, t_lin, rows, title, escape, ylabel):
    """Stacked panels sharing t*: rows = [(name, curves, faces)], faces [(value, face)]."""
    n = max(1, len(rows))
    gap = 0.04
    h = (1.0 - gap * (n - 1)) / n
    data, shapes, notes = [], [], []
    layout = {
        "height": 160 * n + 90,
        "margin": {"l": 90, "r": 20, "t": 60, "b": 45},
        "title": {"text": title},
        "legend": {"orientation": "h", "y": 1.0, "yanchor": "bottom"},
        "xaxis": {"title": {"text": TIME_LABEL}, "anchor": f"y{n}" if n > 1 else "y"},
    }
    for i, (name, curve, faces) in enumerate(rows):
        ya = "y" if i == 0 else f"y{i + 1}"
        top = 1.0 - i * (h + gap)
        layout["yaxis" if i == 0 else f"yaxis{i + 1}"] = {
            "domain": [top - h, top],
            "title": {"text": ylabel(name, curve["unit"]), "font": {"size": 11}},
            "anchor": "x",
        }
        for label, x, y, color, dash in (
            ("nominal", t, curve["values"], NOMINAL, "solid"),
            ("linearized", t_lin, curve["linear"], LINEAR, "dash"),
        ):
            data.append(
                {
                    "type": "scatter",
                    "mode": "lines",
                    "x": x,
                    "y": y,
                    "xaxis": "x",
                    "yaxis": ya,
                    "name": label,
                    "legendgroup": label,
                    "showlegend": i == 0,
                    "line": {"color": color, "dash": dash},
                }
            )
        for v, face in faces:
            shape, note = face_line(ya, v, face)
            shapes.append(shape)
            notes.append(note)
    if escape[0] is not None:
        shapes.append(
            {
                "type": "line",
                "xref": "x",
                "x0": escape[0],
                "x1": escape[0],
                "yref": "paper",
                "y0": 0,
                "y1": 1,
                "line": {"color": "black", "width": 1},
                "name": "escape",
            }
        )
        notes.append(
            {
                "xref": "x",
                "x": escape[0],
                "yref": "paper",
                "y": 1,
                "yanchor": "bottom",
                "text": f"escape ({escape[1]})",
                "showarrow": False,
                "font": {"size": 10},
            }
        )
    layout["shapes"] = shapes
    layout["annotations"] = notes
    return {"data": data, "layout": layout}


def _title(p: dict, what: str) -> str:
    r = p["result"]
    groups = ", ".join(f"{k} = {v:.4g}" for k, v in r["groups"].items())
    return f"{what} at {groups}, f* = {r['freq']:g}"


def state_figure(p: dict) -> dict:
    """The states at a point (:meth:`GenericView.point`), nominal and linearized, with the
    faces of Ω that bound each state as dotted lines.

    Returns
    -------
    dict
        A plotly figure dict: one panel per state; y axis ``q* [1] (q [m], scaled)``.

    Examples
    --------
    >>> q = {"values": [0.0, 0.5], "linear": [0.0, 0.5, 0.9], "unit": "m",
    ...      "faces": [{"value": 1.0, "face": "q_upper"}]}
    >>> p = {"result": {"groups": {"c*": 0.1}, "freq": 0.1, "escape_time": None,
    ...                 "escape_reason": None},
    ...      "responses": {"t": [0, 1], "t_lin": [0, 1, 2], "states": {"q": q}}}
    >>> fig = state_figure(p)
    >>> [d["name"] for d in fig["data"]], [s["y0"] for s in fig["layout"]["shapes"]]
    (['nominal', 'linearized'], [1.0])
    """
    r, resp = p["result"], p["responses"]
    rows = [
        (name, s, [(f["value"], f["face"]) for f in s["faces"]])
        for name, s in resp["states"].items()
    ]
    return _panels(
        resp["t"],
        resp["t_lin"],
        rows,
        _title(p, "states"),
        (r["escape_time"], r["escape_reason"]),
        lambda name, unit: f"{name}* [1]<br>({name} [{unit}], scaled)",
    )


def output_figure(p: dict) -> dict:
    """The card's outputs at a point, nominal and linearized (the two curves the FIT
    compares), one panel per output; y axis ``q* [1] (q [m], scaled)``; the faces of Ω on
    an output that is one state times a constant as dotted lines."""
    r, resp = p["result"], p["responses"]
    rows = [
        (name, o, [(f["value"], f["face"]) for f in o.get("faces", [])])
        for name, o in resp["outputs"].items()
    ]
    return _panels(
        resp["t"],
        resp["t_lin"],
        rows,
        _title(p, "outputs"),
        (r["escape_time"], r["escape_reason"]),
        lambda name, unit: f"{name}* [1]<br>({name} [{unit}], scaled)",
    )
