"""The explorer's Dash app over any model's sweep file (:class:`GenericView`).

The page: the map of one quantity (existence or a FIT output of the file) over one or two
of the file's swept groups at one of its f* (a slider over the file's f*), every other
group sliced at the node its slider names (a group of one value is held); a click on the
map runs the experiment there (the sweep's options) and shows, per state and per output,
the nominal response and its linearization's (the pair the FIT compares), the faces of Ω
that bound each state, the escape time and face and the FITs. The same data is served as
JSON:

* ``GET /api/map?quantity=exists&freq=0.05&x=c*&y=&at=K*=0.5`` -> :meth:`GenericView.map_data`
* ``POST /api/point`` ``{"values": {"c*": 0.2}, "freq": 0.05}`` -> :meth:`GenericView.point`

Every error is a one-line message (HTTP 400 with ``{"error": ...}``, or on the page).
"""

from __future__ import annotations

import os
import time

from symhyd.errors import ParameterError
from symhyd.explore.generic_view import GenericView
from symhyd.explore.lock import EXPERIMENT_LOCK

__all__ = ["build_generic_app", "serve_generic"]


def _one_line(exc: BaseException) -> str:
    from symhyd.cli import one_line

    return one_line(exc)


def _summary(p: dict) -> str:
    r = p["result"]
    fits = ", ".join(
        f"FIT {k} = {'undefined' if v is None else f'{v:.2f} %'}" for k, v in r["fit"].items()
    )
    escape = "none" if r["escape_time"] is None else f"{r['escape_time']:g} ({r['escape_reason']})"
    return f"exists: {'yes' if r['exists'] else 'no'}; escape: {escape}; {fits}"


def _parse_at(text: str | None) -> dict:
    out = {}
    for part in (text or "").split(","):
        if not part.strip():
            continue
        if "=" not in part:
            raise ParameterError(f"at: {part!r} must be GROUP=VALUE")
        k, v = part.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def dash_app():
    """The explorer's Dash app, empty: no assets folder (it reads nothing from disk but
    what it was started with), scripts served locally, no title updates."""
    from dash import Dash

    here = os.path.dirname(os.path.abspath(__file__))
    return Dash(
        "symhyd-explore",
        title="symhyd explore",
        assets_folder=os.path.join(here, "no-assets"),  # none: serve nothing from disk
        assets_ignore=".*",
        serve_locally=True,
        update_title=None,
    )


def _index_slider(sid: str, values, value: int = 0, disabled: bool = False):
    """A slider over the nodes of one axis of the file: its value is the node's index."""
    from dash import dcc

    values = list(values)
    return dcc.Slider(
        id=sid,
        min=0,
        max=max(0, len(values) - 1),
        step=1,
        value=value,
        marks={i: f"{v:.4g}" for i, v in enumerate(values)},
        disabled=disabled or len(values) < 2,
        allow_direct_input=False,
        updatemode="mouseup",
    )


def build_generic_app(view: GenericView):
    """The Dash app of a :class:`GenericView` (JSON routes ``/api/map``, ``/api/point``).

    Parameters
    ----------
    view : GenericView

    Returns
    -------
    dash.Dash
        Its page: the map (``#map``), a slider over the file's f* (``#freq``, the node's
        index) and one per group (``#slice-<coord>``: the node its map is sliced at;
        disabled while the group is on the map's axes or has one value), the states
        (``#states``) and outputs (``#responses``) at a clicked point.
    """
    from dash import Input, Output, State, dcc, html, no_update
    from flask import jsonify, request

    from symhyd.explore.generic_figures import map_figure, output_figure, state_figure

    app = dash_app()
    g = view.gmap
    labels = view.labels()
    swept = [g.label(n) for n in view.swept()] or labels[:1]
    quantities = [{"label": "existence", "value": "exists"}] + [
        {"label": f"FIT {k}", "value": k} for k in g.fit_outputs()
    ]
    freqs = [float(f) for f in g.freqs]
    d0 = view.map_data()
    coords = list(g.names)
    axes = {n: [float(v) for v in a] for n, a in zip(g.names, g.axes, strict=True)}
    groups_text = "; ".join(f"{x['label']} = {x['formula']}" for x in d0["groups"])
    slice_rows = [
        html.Div(
            [
                html.Label(f"{g.label(n)} [1]", id=f"slice-label-{n}"),
                _index_slider(f"slice-{n}", axes[n], len(axes[n]) // 2),
            ],
            style={"width": "420px"},
        )
        for n in coords
    ]
    app.layout = html.Div(
        [
            html.H3(f"symhyd explore: the map of {view.card.name} over {', '.join(labels)}"),
            html.Div(f"groups: {groups_text}", id="groups"),
            html.Div(
                [
                    dcc.Dropdown(
                        id="quantity", options=quantities, value="exists", clearable=False
                    ),
                    dcc.Dropdown(id="x-axis", options=swept, value=d0["x"], clearable=False),
                    dcc.Dropdown(id="y-axis", options=swept, value=d0["y"]),
                ],
                style={"display": "grid", "gridTemplateColumns": "repeat(3, 200px)", "gap": "6px"},
            ),
            html.Div(
                [
                    html.Div(
                        [
                            html.Label("f* [1] (the file's test frequencies)"),
                            _index_slider("freq", freqs),
                        ],
                        style={"width": "420px"},
                    ),
                    *slice_rows,
                ],
                style={"display": "flex", "flexWrap": "wrap", "gap": "12px", "margin": "8px 0"},
            ),  # fmt: skip
            html.Div(id="map-error", style={"color": "#b00"}),
            dcc.Graph(id="map", figure=map_figure(d0)),
            html.Div(id="point-summary"),
            dcc.Graph(id="states"),
            dcc.Graph(id="responses"),
            html.Pre(id="point-json", style={"fontSize": "11px"}),
        ],
        style={"fontFamily": "sans-serif", "margin": "10px"},
    )

    def sliced(x, y, idx) -> dict:
        """Label -> node value of the groups off the map's axes, from their sliders."""
        out = {}
        for n, i in zip(coords, idx, strict=True):
            lab = g.label(n)
            if lab in (x, y):
                continue
            j = i if isinstance(i, int) and 0 <= i < len(axes[n]) else len(axes[n]) // 2
            out[lab] = axes[n][j]
        return out

    def freq_of(i) -> float:
        return freqs[i] if isinstance(i, int) and 0 <= i < len(freqs) else freqs[0]

    @app.callback(
        Output("map", "figure"),
        Output("map-error", "children"),
        *(Output(f"slice-{n}", "disabled") for n in coords),
        *(Output(f"slice-label-{n}", "children") for n in coords),
        Input("quantity", "value"),
        Input("freq", "value"),
        Input("x-axis", "value"),
        Input("y-axis", "value"),
        *(Input(f"slice-{n}", "value") for n in coords),
    )
    def _update_map(q, fi, x, y, *idx):
        on_axes = [g.label(n) in (x, y) or len(axes[n]) < 2 for n in coords]
        texts = [
            f"{g.label(n)} [1]: "
            + ("on the map" if g.label(n) in (x, y) else "held" if len(axes[n]) < 2 else "sliced")
            for n in coords
        ]
        try:
            d = view.map_data(q, freq_of(fi), x, y or "none", sliced(x, y, idx))
        except (ParameterError, ValueError, TypeError) as exc:
            return no_update, _one_line(exc), *on_axes, *texts
        return map_figure(d), "", *on_axes, *texts

    @app.callback(
        Output("states", "figure"),
        Output("responses", "figure"),
        Output("point-summary", "children"),
        Output("point-json", "children"),
        Input("map", "clickData"),
        State("freq", "value"),
        State("x-axis", "value"),
        State("y-axis", "value"),
        *(State(f"slice-{n}", "value") for n in coords),
        prevent_initial_call=True,
    )
    def _click(click, fi, x, y, *idx):
        import json

        try:
            pt = (click or {}).get("points", [{}])[0]
            values = sliced(x, y, idx)
            values[x] = pt["x"]
            if y:
                values[y] = pt["y"]
            with EXPERIMENT_LOCK:
                p = view.point(values, freq_of(fi))
        except (ParameterError, KeyError, IndexError, ValueError, TypeError) as exc:
            return no_update, no_update, _one_line(exc), ""
        summary = _summary(p)
        return state_figure(p), output_figure(p), summary, json.dumps(p["result"], indent=1)

    server = app.server

    @server.get("/api/map")
    def _api_map():
        a = request.args
        try:
            f = a.get("freq")
            d = view.map_data(
                a.get("quantity", "exists"),
                None if f in (None, "") else f,
                a.get("x") or None,
                a.get("y"),
                _parse_at(a.get("at")),
            )
        except (ParameterError, ValueError) as exc:
            return jsonify({"error": _one_line(exc)}), 400
        return jsonify(d)

    @server.post("/api/point")
    def _api_point():
        body = request.get_json(silent=True)
        if not isinstance(body, dict):
            return jsonify({"error": "point: send a JSON object {values, freq}"}), 400
        try:
            with EXPERIMENT_LOCK:
                p = view.point(body.get("values"), body.get("freq"), body.get("amplitude"))
        except ParameterError as exc:
            return jsonify({"error": _one_line(exc)}), 400
        return jsonify(p)

    return app


def serve_generic(results, *, model=None, host="127.0.0.1", port=8050, ready=None):
    """:func:`symhyd.paper.explore.app.serve` for a generic sweep file (any model's map).

    Raises
    ------
    ParameterError
        A bad port or host, a model that does not load or is not the file's.
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise ParameterError(f"--port = {port!r} is out of range: allowed 1..65535")
    if not isinstance(host, str) or not host.strip():
        raise ParameterError("--host: give an address, e.g. 127.0.0.1")
    t0 = time.perf_counter()
    view = GenericView.open(results, model)
    app = build_generic_app(view)
    try:  # warm the experiment (compiled library, sympy caches) so the first click is fast
        view.point()
    except ParameterError:
        pass
    url = f"http://{host}:{port}/"
    if ready is not None:
        ready(url, time.perf_counter() - t0)
    app.run(host=host, port=port, debug=False, dev_tools_ui=False, dev_tools_props_check=False)
