"""The explorer's Dash app: layout, callbacks and :func:`serve`.

Dash (on Flask) because plotly, which draws every figure here, is already a dependency:
the figures are plotly figures and Dash ships them to the browser as they are.

Safety: the app serves only its own layout and callbacks (no assets folder, no file
upload, nothing evaluated); it reads only the sweep file it was started with, once, at
start-up; every callback validates its input (:mod:`symhyd.paper.explore.forms`) and turns any
error into a message on the page (:func:`_guard`), so a bad request never kills it.
"""

from __future__ import annotations

import math
import time

import numpy as np

from symhyd.errors import ParameterError
from symhyd.paper.explore import forms
from symhyd.paper.explore.mapdata import EXPERIMENT_LOCK, FIT_VARIABLES, MapData

__all__ = ["Explorer", "build_app", "serve"]

_FIELD = {"width": "120px", "display": "inline-block"}
_CELL = {"display": "inline-block", "marginRight": "10px"}
_FIT_NAMES = {"p_plus": "p+", "p_minus": "p-", "force": "f", "s": "s"}


def _one_line(exc: BaseException) -> str:
    from symhyd.cli import one_line

    return one_line(exc)


class Explorer:
    """The explorer's state and callback bodies (no Dash here: the tests call them directly).

    Parameters
    ----------
    md : MapData
        The map (a file, or the on-demand small grid).
    """

    def __init__(self, md: MapData):
        self.md = md
        self._region_cache: dict = {}

    # ---- defaults --------------------------------------------------------------------
    def default_freq_index(self) -> int:
        return self.md.freq_index(0.02)

    def default_point(self) -> tuple[float, float, float]:
        """The grid node nearest the middle of the map."""
        return tuple(float(a[len(a) // 2]) for a in self.md.axes)

    def snap_freq(self, f: float) -> float:
        """A map f* if ``f`` is one to 1e-9 (the slider's log10 round trip), else ``f``."""
        q = self.md.freq_index(f)
        g = float(self.md.freqs[q])
        return g if abs(f - g) <= 1e-9 * g else f

    def snap_amplitude(self, a: float) -> float:
        m = self.md.amplitude
        return m if abs(a - m) <= 1e-9 * m else a

    # ---- callbacks ---------------------------------------------------------------------
    def run_point(self, dstar, astar, pstar, freq_log, amp_log) -> dict:
        """The experiment at the form's point: a dict of what the page shows.

        Raises
        ------
        ParameterError
            Bad input (the page shows the line).
        """
        from symhyd.paper.explore.compute import point_view
        from symhyd.paper.explore.figures import responses_figure

        D, A, P, f, amp = forms.point_inputs(dstar, astar, pstar, freq_log, amp_log)
        f, amp = self.snap_freq(f), self.snap_amplitude(amp)
        with EXPERIMENT_LOCK:
            v = point_view(D, A, P, f, amp)
        r = v.result
        fig = responses_figure(
            v.t,
            v.y,
            v.t_lin,
            v.y_lin,
            v.outputs,
            v.faces,
            escape_time=r.escape_time,
            title=f"(D*, A*, P*) = ({D:g}, {A:g}, {P:g}), f* = {f:g}, A_u* = {amp:g}",
        )
        return {
            "point": (D, A, P),
            "freq": f,
            "amplitude": amp,
            "exists": "yes" if r.exists else "no",
            "escape_face": r.escape_reason or "none",
            "escape_time": "none" if r.escape_time is None else repr(float(r.escape_time)),
            "fit": {k: (None if v is None else float(v)) for k, v in r.as_dict()["fit"].items()},
            "figure": fig,
            "server_ms": v.server_ms,
            "experiment_ms": 1e3 * r.wall_time,
        }

    def run_cylinder(self, texts: dict, freq_log, amp_log) -> dict:
        """ "My cylinder": its place on the map, its responses in SI, Remark 2's arrows."""
        from symhyd.paper.explore.compute import cylinder_view
        from symhyd.paper.explore.figures import responses_figure

        if not isinstance(texts, dict):
            raise ParameterError("my cylinder: the parameters must be a form")
        for k, v in texts.items():
            if v is not None and (not isinstance(v, str | int | float) or len(str(v)) > 64):
                raise ParameterError(f"my cylinder: {k} must be short text (a value and a unit)")
        f = self.snap_freq(forms.log_slider("f*", freq_log, forms.FREQ_RANGE))
        amp = self.snap_amplitude(forms.log_slider("A_u*", amp_log, forms.AMPLITUDE_RANGE))
        with EXPERIMENT_LOCK:
            c = cylinder_view({k: "" if v is None else str(v) for k, v in texts.items()}, f, amp)
        te = c.point.result.escape_time
        fig = responses_figure(
            c.t_s,
            c.y_phys,
            c.t_lin_s,
            c.y_lin_phys,
            c.point.outputs,
            c.faces_phys,
            escape_time=None if te is None else te * c.scales["T_s"],
            star=False,
            title=f"my cylinder at f = {f / c.scales['T_s']:.4g} Hz (f* = {f:g})",
        )
        return {
            "groups": c.groups,
            "groups_line": c.groups_line,
            "verdict": c.verdict,
            "figure": fig,
            "arrows": c.arrows,
            "escape": "stays in Ω"
            if te is None
            else f"leaves Ω through {c.point.result.escape_reason} at t = {te * c.scales['T_s']:.4g} s",
        }

    def region(self, target: str | None):
        """(node mask or None, message) of a target typed on the page."""
        from symhyd.paper.explore.compute import target_region

        if target is None or not str(target).strip():
            return None, ""
        text = str(target)
        if len(text) > 200:
            raise ParameterError("target: at most 200 characters")
        gmap = self.md.group_map()
        if gmap is None:
            return None, "target: waiting for the grid to finish"
        if text not in self._region_cache:
            if len(self._region_cache) > 64:
                self._region_cache.clear()
            self._region_cache[text] = target_region(gmap, text)
        mask, labels = self._region_cache[text]
        return mask, f"{int(mask.sum())} of {mask.size} nodes meet: " + "; ".join(labels)

    def map_figures(self, freq_index, quantity, target, point, user):
        """(planes figure, 3-D figure, target message) for the map controls."""
        from symhyd.paper.explore.figures import map_3d, map_planes

        q = int(forms.number("map f*", freq_index, 0, len(self.md.freqs) - 1))
        if quantity not in ("exists", *FIT_VARIABLES):
            raise ParameterError(
                f"quantity {quantity!r}: allowed exists, {', '.join(FIT_VARIABLES)}"
            )
        mask, msg = self.region(target)
        sel = None
        if isinstance(point, list | tuple) and len(point) == 3:
            sel = tuple(forms.number("point", p) for p in point)
        usr = user if isinstance(user, dict) and isinstance(user.get("groups"), dict) else None
        kw = dict(selected=sel, user=usr, region=mask)
        return map_planes(self.md, quantity, q, **kw), map_3d(self.md, quantity, q, **kw), msg

    def progress_text(self) -> tuple[str, bool]:
        """(progress line, finished) of the map."""
        done, total, err = self.md.progress
        if err:
            return err, True
        if done >= total:
            return f"map: {self.md.source} ({total} cells)", True
        return f"computing the small grid on demand: {done} of {total} cells", False


def _guard(fn, n_out: int, msg_index: int | None):
    """Run a callback body; on any error put one line at ``msg_index`` and leave the rest
    (``msg_index`` None: a single output, left as it is)."""
    from dash import no_update

    def wrapped(*args):
        try:
            return fn(*args)
        except ParameterError as exc:
            text = f"error: {_one_line(exc)}"
        except Exception as exc:  # never a traceback on the page, never a dead server
            text = f"error: could not compute this ({type(exc).__name__}: {_one_line(exc)[:200]})"
        if msg_index is None:
            return no_update if n_out == 1 else (no_update,) * n_out
        out = [no_update] * n_out
        out[msg_index] = text
        return tuple(out)

    return wrapped


def _slider_marks(values) -> dict:
    return {float(math.log10(v)): f"{v:g}" for v in values}


def build_app(ex: Explorer):
    """The Dash app of an :class:`Explorer`."""
    from dash import Input, Output, State, ctx, dash_table, dcc, html, no_update

    from symhyd.explore.generic_app import dash_app

    md = ex.md
    app = dash_app()
    q0 = ex.default_freq_index()
    D0, A0, P0 = ex.default_point()
    from symhyd.numeric.model_access import model_access

    ad = model_access(None)
    texts0 = forms.figure2_text()
    box = {"border": "1px solid #ddd", "padding": "8px", "margin": "6px", "borderRadius": "4px"}
    quantities = [{"label": "existence", "value": "exists"}] + [
        {"label": f"FIT {_FIT_NAMES.get(k, k)}", "value": k} for k in FIT_VARIABLES
    ]
    app.layout = html.Div(
        [
            html.H3("symhyd explore: the (D*, A*, P*) map, the experiment run at each click"),
            html.Div(id="map-progress", children=ex.progress_text()[0]),
            dcc.Store(id="map-last-trace"),
            dcc.Interval(id="map-interval", interval=700, disabled=ex.progress_text()[1]),
            html.Div(
                [
                    html.Label("map f* "),
                    dcc.Dropdown(
                        id="map-freq",
                        options=[{"label": f"{f:g}", "value": i} for i, f in enumerate(md.freqs)],
                        value=q0,
                        clearable=False,
                        style={"width": "120px", "display": "inline-block"},
                    ),
                    html.Label(" shown "),
                    dcc.Dropdown(
                        id="map-quantity",
                        options=quantities,
                        value="force",
                        clearable=False,
                        style={"width": "160px", "display": "inline-block"},
                    ),
                    html.Label(" target "),
                    dcc.Input(
                        id="map-target",
                        type="text",
                        debounce=True,
                        placeholder="force=80@0.02; exists@0:0.02",
                        style={"width": "260px"},
                    ),
                    html.Span(id="map-target-msg", style={"marginLeft": "8px"}),
                ],
                style=box,
            ),
            dcc.Tabs(
                [
                    dcc.Tab(label="P* planes", children=[dcc.Graph(id="map-planes")]),
                    dcc.Tab(label="3-D", children=[dcc.Graph(id="map-3d")]),
                ]
            ),
            html.Div(
                [
                    html.H4("The point (click the map, or type it)"),
                    *[
                        html.Span(
                            style=_CELL,
                            children=[
                                html.Label(f" {lab} "),
                                dcc.Input(id=i, type="text", value=f"{v:.12g}", style=_FIELD),
                            ],
                        )
                        for i, lab, v in (
                            ("point-dstar", "D*", D0),
                            ("point-astar", "A*", A0),
                            ("point-pstar", "P*", P0),
                        )
                    ],
                    html.Button("run", id="point-run", style={"marginLeft": "8px"}),
                    html.Div(
                        [
                            html.Label("f* (log scale)"),
                            dcc.Slider(
                                id="point-freq",
                                min=math.log10(forms.FREQ_RANGE[0]),
                                max=math.log10(forms.FREQ_RANGE[1]),
                                step=0.01,
                                value=math.log10(md.freqs[q0]),
                                marks=_slider_marks(md.freqs),
                            ),
                            html.Label("input amplitude A_u* (log scale)"),
                            dcc.Slider(
                                id="point-amp",
                                min=math.log10(forms.AMPLITUDE_RANGE[0]),
                                max=math.log10(forms.AMPLITUDE_RANGE[1]),
                                step=0.01,
                                value=math.log10(md.amplitude),
                                marks=_slider_marks([1e-4, 1e-3, 1e-2, 0.1, 0.5]),
                            ),
                        ]
                    ),
                    html.Div(id="point-msg", style={"color": "#b00020"}),
                    html.Div(
                        [
                            html.Span("numerical existence: "),
                            html.B(id="point-exists"),
                            html.Span("; escape face: "),
                            html.B(id="point-escape-face"),
                            html.Span("; escape time t*_e = "),
                            html.B(id="point-escape-time"),
                        ]
                    ),
                    html.Div(id="point-timing", style={"fontSize": "small", "color": "#666"}),
                    dash_table.DataTable(
                        id="point-fit",
                        columns=[{"name": n, "id": n} for n in ("output", "FIT [%]")],
                        style_table={"width": "300px"},
                    ),
                    dcc.Graph(id="point-figure"),
                    dcc.Store(id="point-store"),
                ],
                style=box,
            ),
            html.Div(
                [
                    html.H4("My cylinder (values with units, e.g. L = 75 mm, b = 5300 bar)"),
                    *[
                        html.Span(
                            style=_CELL,
                            children=[
                                html.Label(f" {n} [{ad.parameter_units[n]}] "),
                                dcc.Input(
                                    id=f"cyl-{k}", type="text", value=texts0[n], style=_FIELD
                                ),
                            ],
                        )
                        for k, n in enumerate(ad.parameter_names)
                    ],
                    html.Button("locate", id="cyl-locate", style={"marginLeft": "8px"}),
                    html.Div(id="cyl-msg", style={"color": "#b00020"}),
                    html.Div(html.B(id="cyl-groups")),
                    html.Div(id="cyl-escape"),
                    html.Div(id="cyl-verdict", style={"fontSize": "small"}),
                    html.H5(
                        "Remark 2: a +20 % change of one parameter moves the groups by (1.2)^e "
                        "(arrows on the map)"
                    ),
                    dash_table.DataTable(id="cyl-arrows", style_table={"width": "560px"}),
                    dcc.Graph(id="cyl-figure"),
                    dcc.Store(id="cyl-store"),
                ],
                style=box,
            ),
            html.Div(
                f"map: {md.source}; settings {md.attrs.get('settings_key', '')}",
                style={"fontSize": "small", "color": "#666"},
            ),
        ],
        style={"fontFamily": "sans-serif", "maxWidth": "1300px", "margin": "auto"},
    )

    # ---- map ------------------------------------------------------------------------
    def on_map(q, quantity, target, user, _n, point):
        progress, finished = ex.progress_text()
        planes, cube, msg = ex.map_figures(q, quantity, target, point, user)
        last = {"planes": len(planes["data"]) - 1, "cube": len(cube["data"]) - 1}
        return planes, cube, msg, progress, finished, last

    app.callback(
        Output("map-planes", "figure"),
        Output("map-3d", "figure"),
        Output("map-target-msg", "children"),
        Output("map-progress", "children"),
        Output("map-interval", "disabled"),
        Output("map-last-trace", "data"),
        Input("map-freq", "value"),
        Input("map-quantity", "value"),
        Input("map-target", "value"),
        Input("cyl-store", "data"),
        Input("map-interval", "n_intervals"),
        State("point-store", "data"),
    )(_guard(on_map, 6, 2))

    # A click moves the selected-point marker only (a patch of the last trace of each
    # figure), not the whole map: the map is the heavy part of the page.
    def on_selected(point, last):
        from dash import Patch

        from symhyd.paper.explore.figures import selected_3d, selected_planes

        if not (isinstance(point, list) and len(point) == 3 and isinstance(last, dict)):
            return no_update, no_update
        sel = tuple(forms.number("point", v) for v in point)
        i = int(forms.number("trace", last.get("planes"), 0, 10_000))
        j = int(forms.number("trace", last.get("cube"), 0, 10_000))
        planes, cube = Patch(), Patch()
        for key, v in selected_planes(sel, md.axes[2]).items():
            planes["data"][i][key] = v
        for key, v in selected_3d(sel).items():
            cube["data"][j][key] = v
        return planes, cube

    app.callback(
        Output("map-planes", "figure", allow_duplicate=True),
        Output("map-3d", "figure", allow_duplicate=True),
        Input("point-store", "data"),
        State("map-last-trace", "data"),
        prevent_initial_call=True,
    )(_guard(on_selected, 2, None))

    def on_map_freq(q):
        return math.log10(md.freqs[int(forms.number("map f*", q, 0, len(md.freqs) - 1))])

    app.callback(Output("point-freq", "value"), Input("map-freq", "value"))(
        _guard(on_map_freq, 1, None)
    )

    # ---- point ----------------------------------------------------------------------
    def on_point(click_planes, click_3d, _run, freq_log, amp_log, d, a, p):
        from dash import no_update

        trig = ctx.triggered_id
        dd = [no_update] * 3
        if trig in ("map-planes", "map-3d"):
            pt = _clicked(click_planes if trig == "map-planes" else click_3d, trig)
            if pt is not None:
                d, a, p = (f"{v:.12g}" for v in pt)
                dd = [d, a, p]
        r = ex.run_point(d, a, p, freq_log, amp_log)
        rows = [
            {"output": k, "FIT [%]": "undefined" if v is None else f"{v:.3f}"}
            for k, v in r["fit"].items()
        ]
        return (
            *dd,
            "",
            r["exists"],
            r["escape_face"],
            r["escape_time"],
            rows,
            r["figure"],
            list(r["point"]),
            f"server {r['server_ms']:.1f} ms, of which the C experiment {r['experiment_ms']:.2f} ms",
        )

    app.callback(
        Output("point-dstar", "value"),
        Output("point-astar", "value"),
        Output("point-pstar", "value"),
        Output("point-msg", "children"),
        Output("point-exists", "children"),
        Output("point-escape-face", "children"),
        Output("point-escape-time", "children"),
        Output("point-fit", "data"),
        Output("point-figure", "figure"),
        Output("point-store", "data"),
        Output("point-timing", "children"),
        Input("map-planes", "clickData"),
        Input("map-3d", "clickData"),
        Input("point-run", "n_clicks"),
        Input("point-freq", "value"),
        Input("point-amp", "value"),
        State("point-dstar", "value"),
        State("point-astar", "value"),
        State("point-pstar", "value"),
    )(_guard(on_point, 11, 3))

    # ---- my cylinder ------------------------------------------------------------------
    names = ad.parameter_names

    def on_cylinder(_n, freq_log, amp_log, *values):
        r = ex.run_cylinder(dict(zip(names, values, strict=True)), freq_log, amp_log)
        rows = [
            {
                "parameter +20 %": x["parameter"],
                **{f"{g} -> ": f"{v:.4g}" for g, v in x["to"].items()},
                "exponents e": ", ".join(f"{g}: {e:g}" for g, e in x["exponents"].items() if e),
            }
            for x in r["arrows"]
        ]
        return (
            "",
            r["groups_line"],
            r["escape"],
            r["verdict"],
            rows,
            r["figure"],
            {"groups": r["groups"], "arrows": r["arrows"]},
        )

    app.callback(
        Output("cyl-msg", "children"),
        Output("cyl-groups", "children"),
        Output("cyl-escape", "children"),
        Output("cyl-verdict", "children"),
        Output("cyl-arrows", "data"),
        Output("cyl-figure", "figure"),
        Output("cyl-store", "data"),
        Input("cyl-locate", "n_clicks"),
        Input("point-freq", "value"),
        Input("point-amp", "value"),
        *[State(f"cyl-{k}", "value") for k in range(len(names))],
    )(_guard(on_cylinder, 7, 0))
    app._symhyd_explorer = ex
    return app


def _clicked(data, source):
    """(D*, A*, P*) of a click on the planes (P* from customdata) or the 3-D view."""
    if not isinstance(data, dict):
        return None
    pts = data.get("points")
    if not isinstance(pts, list) or not pts or not isinstance(pts[0], dict):
        return None
    p = pts[0]
    try:
        if source == "map-3d":
            return tuple(float(p[k]) for k in ("x", "y", "z"))
        cd = p.get("customdata")
        if cd is None:
            return None
        return float(p["x"]), float(p["y"]), float(cd)
    except (KeyError, TypeError, ValueError):
        return None


def serve(results=None, *, model=None, host: str = "127.0.0.1", port: int = 8050, ready=None):
    """Open the explorer on ``results`` (a sweep file; None: the small grid on demand).

    Parameters
    ----------
    results : path, optional
    model : str, optional
        For the paper's D*A*P* file only the paper's cylinder (``None`` or ``"cylinder"``);
        for a generic sweep file (``symhyd sweep --model M --axis ...``) optional, and it
        must be the file's model (:mod:`symhyd.explore.generic_app`).
    host, port : str, int
        Where to listen (default 127.0.0.1:8050: this machine only).
    ready : callable, optional
        Called with the URL once the app is built, before serving.

    Raises
    ------
    ParameterError
        A missing or unreadable file, an unknown model, a bad port.
    """
    from symhyd.explore.generic_view import is_generic_file

    if results is not None and is_generic_file(results):
        from symhyd.explore.generic_app import serve_generic

        return serve_generic(results, model=model, host=host, port=port, ready=ready)
    if model not in (None, "cylinder"):
        from symhyd.models import names

        known = names() if callable(names) else names
        raise ParameterError(
            f"--model {model!r}: the explorer maps the paper's cylinder for now (allowed: "
            f"cylinder; library models {', '.join(known)} are swept by symhyd sweep --model)"
        )
    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise ParameterError(f"--port = {port!r} is out of range: allowed 1..65535")
    if not isinstance(host, str) or not host.strip():
        raise ParameterError("--host: give an address, e.g. 127.0.0.1")
    t0 = time.perf_counter()
    md = MapData.on_demand() if results is None else MapData.from_file(results)
    ex = Explorer(md)
    app = build_app(ex)
    # Warm the experiment (compiled library, sympy caches) so the first click is fast.
    try:
        D, A, P = ex.default_point()
        ex.run_point(D, A, P, math.log10(md.freqs[ex.default_freq_index()]), np.log10(md.amplitude))
    except ParameterError:
        pass
    url = f"http://{host}:{port}/"
    if ready is not None:
        ready(url, time.perf_counter() - t0)
    app.run(host=host, port=port, debug=False, dev_tools_ui=False, dev_tools_props_check=False)
