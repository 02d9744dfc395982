"""The explorer's Dash app over any model's sweep file (:class:`GenericView`).

The page: the map of one quantity (existence or a FIT output of the file) over one or two
of the file's swept groups at one f*, the other groups sliced at a chosen node; a click on
the map runs the experiment there (the sweep's options) and shows the time responses of the
card's outputs, the escape time and face and the FITs. The same data is served as JSON:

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


def _map_figure(d: dict):
    import plotly.graph_objects as go

    title = (
        f"{d['model']}: {'existence' if d['quantity'] == 'exists' else 'FIT ' + d['quantity']}"
        f" at f* = {d['freq']:g}" + "".join(f", {k} = {v:g}" for k, v in d["slice"].items())
    )
    if d["y"] is None:
        tr = go.Scatter(x=d["x_values"], y=d["z"], mode="lines+markers", name=d["quantity"])
        fig = go.Figure(tr)
        fig.update_yaxes(title=d["quantity"])
    else:
        fig = go.Figure(go.Heatmap(x=d["x_values"], y=d["y_values"], z=d["z"]))
        fig.update_yaxes(title=d["y"])
    fig.update_xaxes(title=d["x"])
    fig.update_layout(title=title, height=420, margin={"t": 50})
    return fig


def _responses_figure(p: dict):
    import plotly.graph_objects as go

    r, resp = p["result"], p["responses"]
    fig = go.Figure()
    for name, o in resp["outputs"].items():
        fig.add_scatter(
            x=resp["t"], y=o["values"], mode="lines", name=f"{name} [scaled; {o['unit']}]"
        )
    if r["escape_time"] is not None:
        fig.add_vline(x=r["escape_time"], line_dash="dash", annotation_text=r["escape_reason"])
    groups = ", ".join(f"{k} = {v:g}" for k, v in r["groups"].items())
    fig.update_layout(title=f"{groups}, f* = {r['freq']:g}", height=420, margin={"t": 50})
    fig.update_xaxes(title=resp["time_unit"] if "time_unit" in resp else "t*")
    return fig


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


def build_generic_app(view: GenericView):
    """The Dash app of a :class:`GenericView` (JSON routes ``/api/map``, ``/api/point``)."""
    from dash import Input, Output, State, dcc, html, no_update
    from flask import jsonify, request

    app = dash_app()
    g = view.gmap
    labels = view.labels()
    swept = [g.label(n) for n in view.swept()] or labels[:1]
    quantities = [{"label": "existence", "value": "exists"}] + [
        {"label": f"FIT {k}", "value": k} for k in g.fit_outputs()
    ]
    freqs = [{"label": f"f* = {f:g}", "value": float(f)} for f in g.freqs]
    d0 = view.map_data()
    groups_text = "; ".join(f"{x['label']} = {x['formula']}" for x in d0["groups"])
    app.layout = html.Div(
        [
            html.H3(f"symhyd explore: the map of {view.card.name} over {', '.join(labels)}"),
            html.Div(f"groups: {groups_text}", id="groups"),
            html.Div(
                [
                    dcc.Dropdown(
                        id="quantity", options=quantities, value="exists", clearable=False
                    ),
                    dcc.Dropdown(
                        id="freq", options=freqs, value=freqs[0]["value"], clearable=False
                    ),
                    dcc.Dropdown(id="x-axis", options=swept, value=d0["x"], clearable=False),
                    dcc.Dropdown(id="y-axis", options=swept, value=d0["y"]),
                    dcc.Input(id="at", type="text", placeholder="sliced: G=VALUE,...", value=""),
                ],
                style={"display": "grid", "gridTemplateColumns": "repeat(5, 180px)", "gap": "6px"},
            ),
            html.Div(id="map-error", style={"color": "#b00"}),
            dcc.Graph(id="map", figure=_map_figure(d0)),
            html.Div(id="point-summary"),
            dcc.Graph(id="responses"),
            html.Pre(id="point-json", style={"fontSize": "11px"}),
        ],
        style={"fontFamily": "sans-serif", "margin": "10px"},
    )

    @app.callback(
        Output("map", "figure"),
        Output("map-error", "children"),
        Input("quantity", "value"),
        Input("freq", "value"),
        Input("x-axis", "value"),
        Input("y-axis", "value"),
        Input("at", "value"),
    )
    def _update_map(q, f, x, y, at):
        try:
            d = view.map_data(q, f, x, y or "none", _parse_at(at if isinstance(at, str) else ""))
        except (ParameterError, ValueError, TypeError) as exc:
            return no_update, _one_line(exc)
        return _map_figure(d), ""

    @app.callback(
        Output("responses", "figure"),
        Output("point-summary", "children"),
        Output("point-json", "children"),
        Input("map", "clickData"),
        State("freq", "value"),
        State("x-axis", "value"),
        State("y-axis", "value"),
        State("at", "value"),
        prevent_initial_call=True,
    )
    def _click(click, f, x, y, at):
        import json

        try:
            pt = (click or {}).get("points", [{}])[0]
            values = {k: v for k, v in _parse_at(at if isinstance(at, str) else "").items()}
            values[x] = pt["x"]
            if y:
                values[y] = pt["y"]
            with EXPERIMENT_LOCK:
                p = view.point(values, f)
        except (ParameterError, KeyError, IndexError, ValueError, TypeError) as exc:
            return no_update, _one_line(exc), ""
        return _responses_figure(p), _summary(p), json.dumps(p["result"], indent=1)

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
    """:func:`symhyd.explore.app.serve` for a generic sweep file (any model's map).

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
