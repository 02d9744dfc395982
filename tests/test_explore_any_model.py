"""``symhyd explore FILE.nc`` on a generic sweep file of a model the user declares.

A user file declares a Duffing oscillator with two dampers (groups c* and d*: the scaling
of the derived unity set leaves c/sqrt(k m) and d/sqrt(k m)); a tiny sweep of both groups
at resonance with a large amplitude has an escaping node. The explorer, started through
the CLI on a free loopback port, must serve that file's map (its groups, its FIT outputs,
its values as the file holds them) and run the experiment of the sweep at a click: the
same existence, escape face and time as a direct ``run_generic_point`` with the file's
options, and as the sweep's own node; responses that start at x(0) = 0 and stop at the
escape.

A second user file declares a linear oscillator with three groups (c*, d*, k2*: two dampers
and a second spring, the stroke |q| < L a pair of affine faces), whose response has a
closed form worked out here: the page's sliders for f* and for the group off the map's
axes must slice the file's grid (the map shows the file's values there), and a click must
show, per state and output, the nominal and linearized curves (equal here: the model is
linear, and both equal the closed form) with Ω's faces q* = +-1 on the state q.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from explore_server import env, explore_server

MODEL = """
import sympy as sp
import symhyd as sh

m, c, d, k, k3 = sp.symbols("m c d k k3", positive=True)
q, p, F = sp.symbols("q p F", real=True)
two_dampers = sh.PortHamiltonianModel(
    name="two_dampers", states={q: "m", p: "kg*m/s"}, inputs={F: "N"},
    parameters={m: "kg", c: "N*s/m", d: "N*s/m", k: "N/m", k3: "N/m**3"},
    H=p**2 / (2 * m) + k * q**2 / 2 + k3 * q**4 / 4,
    J=sp.Matrix([[0, 1], [-1, 0]]), R=sp.diag(0, c + d), g=sp.Matrix([0, 1]),
    domain={"stroke": 1 - q**2 * k3 / k},
    outputs={"q": (q, "m"), "p": (p, "kg*m/s")},
)
"""
FREQ = 0.16  # near the linear resonance 1/(2 pi) of the scaled model
AMPLITUDE = 0.3


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("explore_any")
    (d / "my_model.py").write_text(MODEL)
    out = d / "two.nc"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "symhyd",
            "sweep",
            "--model",
            f"{d / 'my_model.py'}:two_dampers",
            "--axis",
            "c=0.01:0.5:3:log",
            "--axis",
            "d=0.01:0.1:2",
            "--amplitude",
            str(AMPLITUDE),
            "--freq",
            str(FREQ),
            "--workers",
            "1",
            "--no-progress",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        env=env(),
        check=True,
        timeout=180,
    )
    return out


@pytest.fixture(scope="module")
def server(sweep_file):
    """``symhyd explore FILE.nc`` in a subprocess; yields its URL."""
    with explore_server(sweep_file) as url:
        yield url


def _get(url):
    with urllib.request.urlopen(url, timeout=30) as r:
        return json.loads(r.read())


def _post(url, body):
    req = urllib.request.Request(
        url, json.dumps(body).encode(), {"Content-Type": "application/json"}
    )
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def _file(sweep_file):
    import xarray as xr

    with xr.open_dataset(sweep_file, engine="netcdf4") as ds:
        return ds.load()


def test_map_json_has_the_models_groups_and_the_files_values(server, sweep_file):
    d = _get(server + "api/map?quantity=exists&freq=0.16")
    assert d["model"] == "two_dampers"
    assert [g["label"] for g in d["groups"]] == ["c*", "d*"]
    assert [g["formula"] for g in d["groups"]] == ["c/(sqrt(k)*sqrt(m))", "d/(sqrt(k)*sqrt(m))"]
    assert d["quantities"] == ["exists", "q", "p"]
    assert (d["x"], d["y"]) == ("c*", "d*")
    ds = _file(sweep_file)
    # rows over d*, columns over c*, as the file holds them (read here with xarray)
    want = ds["exists"].sel(freq=FREQ).transpose("dstar", "cstar").values.astype(float)
    np.testing.assert_array_equal(np.array(d["z"], dtype=float), want)
    assert d["x_values"] == pytest.approx(ds["cstar"].values.tolist())
    assert want.min() == 0  # the tiny sweep has an escaping node to click on
    # One swept group on the panel, the other sliced at a node: the file's column.
    d1 = _get(server + "api/map?quantity=q&freq=0.16&x=d*&y=&at=c*=0.5")
    assert d1["y"] is None and d1["slice"] == {"c*": pytest.approx(0.5)}
    col = ds["fit_q"].sel(freq=FREQ, cstar=0.5, method="nearest").values
    np.testing.assert_allclose(np.array(d1["z"], dtype=float), col, rtol=1e-12)


def test_point_request_matches_run_generic_point_and_the_sweep(server, sweep_file):
    from symhyd.experiment.card_point import run_generic_point
    from symhyd.models import get_card

    ds = _file(sweep_file)
    card = get_card(ds.attrs["model_spec"])
    node = ds.sel(cstar=0.01, dstar=0.01, freq=FREQ)
    for values in ({"c*": 0.01, "d*": 0.01}, {"c*": 0.5, "d*": 0.1}):
        status, p = _post(server + "api/point", {"values": values, "freq": FREQ})
        assert status == 200, p
        r = p["result"]
        direct = run_generic_point(card, values, FREQ, amplitude=AMPLITUDE, periods=5.0)
        assert r["exists"] == direct.exists
        assert r["escape_reason"] == direct.escape_reason
        if direct.escape_time is None:
            assert r["escape_time"] is None
        else:
            assert r["escape_time"] == pytest.approx(direct.escape_time, rel=1e-9)
        for k, v in direct.fit.items():
            assert (r["fit"][k] is None) if math.isnan(v) else r["fit"][k] == pytest.approx(v)
        resp = p["responses"]
        assert resp["outputs"]["q"]["unit"] == "m" and resp["outputs"]["p"]["unit"] == "kg*m/s"
        assert resp["outputs"]["q"]["values"][0] == 0.0  # x(0) = 0: the card's default
        if direct.escape_time is not None:
            # the grid stops at its last node before the escape
            assert 0 <= direct.escape_time - resp["t"][-1] < direct.fit_step
        else:
            assert resp["t"][-1] == pytest.approx(5.0 / FREQ)
    # The escaping node is the sweep's own: not existing, through the stroke face.
    status, p = _post(server + "api/point", {"values": {"c*": 0.01, "d*": 0.01}, "freq": FREQ})
    assert bool(node["exists"]) is p["result"]["exists"] is False
    assert str(node["escape_reason"].values) == p["result"]["escape_reason"] == "stroke"
    assert float(node["escape_time"]) == pytest.approx(p["result"]["escape_time"], rel=1e-6)


def test_bad_requests_get_one_line_naming_the_groups(server):
    status, p = _post(server + "api/point", {"values": {"K*": 1.0}, "freq": FREQ})
    assert status == 400 and "c*" in p["error"] and "d*" in p["error"]
    assert "\n" not in p["error"]
    status, p = _post(server + "api/point", {"values": {"c*": "nan"}, "freq": FREQ})
    assert status == 400 and "c*" in p["error"]
    try:
        _get(server + "api/map?quantity=force")
        raise AssertionError("force is not an output of this file")
    except urllib.error.HTTPError as e:
        assert e.code == 400 and "q, p" in json.loads(e.read())["error"]
    for bad in ("abc", "0.3"):  # not a number; not one of the file's f*
        try:
            _get(server + f"api/map?freq={bad}")
            raise AssertionError(f"freq={bad} is not a map frequency")
        except urllib.error.HTTPError as e:
            assert e.code == 400 and "f*" in json.loads(e.read())["error"]


def test_page_shows_the_groups_and_a_click_runs_the_point(server, sweep_file):
    from headless_browser import start_chromium

    drv = start_chromium()
    try:
        drv.get(server)
        deadline = time.monotonic() + 60
        while "c/(sqrt(k)*sqrt(m))" not in drv.find_element("tag name", "body").text:
            assert time.monotonic() < deadline, "the page did not show the groups"
            time.sleep(0.2)
        body = drv.find_element("tag name", "body").text
        assert "two_dampers" in body and "c*" in body and "d*" in body
        plot = (
            "var g = document.querySelector('#map .js-plotly-plot');"
            "return !!(g && g._fullData && g._fullData.length);"
        )
        deadline = time.monotonic() + 60
        while not drv.execute_script(plot):
            assert time.monotonic() < deadline, "the map did not draw"
            time.sleep(0.2)
        # A click on the map's cell (c*, d*) = (0.01, 0.01): plotly's own click event.
        drv.execute_script(
            "var g = document.querySelector('#map .js-plotly-plot');"
            "g.emit('plotly_click', {points: [{x: 0.01, y: 0.01, curveNumber: 0,"
            " pointNumber: [0, 0], data: g.data[0], fullData: g._fullData[0]}]});"
        )
        deadline = time.monotonic() + 60
        while "exists:" not in drv.find_element("id", "point-summary").text:
            assert time.monotonic() < deadline, "the click did not run the point"
            time.sleep(0.2)
        assert "exists: no" in drv.find_element("id", "point-summary").text
        assert "stroke" in drv.find_element("id", "point-summary").text
        traces = drv.execute_script(
            "var g = document.querySelector('#responses .js-plotly-plot');"
            "return g.data.map(function (d) { return [d.name, d.yaxis, d.y.length]; });"
        )
        # per output (q, p): the nominal run, stopped at the escape, and the linearized
        # one over the whole test (the linear model does not leave Ω)
        assert [(n, a) for n, a, _ in traces] == [
            ("nominal", "y"),
            ("linearized", "y"),
            ("nominal", "y2"),
            ("linearized", "y2"),
        ]
        assert traces[0][2] < traces[1][2]
    finally:
        drv.quit()


def test_generic_file_is_recognised_and_read_with_the_map_reader(sweep_file):
    from symhyd.explore.generic_view import GenericView, is_generic_file

    assert is_generic_file(sweep_file)
    assert not is_generic_file(sweep_file.with_suffix(".missing.nc"))
    v = GenericView.open(sweep_file)
    assert v.labels() == ["c*", "d*"] and v.swept() == ["cstar", "dstar"]


def test_another_model_on_a_generic_file_is_one_line_exit_2(sweep_file):
    out = subprocess.run(
        [sys.executable, "-m", "symhyd", "explore", str(sweep_file), "--model", "cylinder"],
        capture_output=True,
        text=True,
        env=env(),
        timeout=120,
    )
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "two_dampers" in out.stderr and "--model" in out.stderr


# ---- a linear model of three groups: closed form, sliders, faces ----------------------
MODEL3 = """
import sympy as sp
import symhyd as sh
from symhyd.models.card import ModelCard

m, c, d, k, L, k2 = sp.symbols("m c d k L k2", positive=True)
q, p, F = sp.symbols("q p F", real=True)

def three():
    model = sh.PortHamiltonianModel(
        name="three_groups", states={q: "m", p: "kg*m/s"}, inputs={F: "N"},
        parameters={m: "kg", c: "N*s/m", d: "N*s/m", k: "N/m", L: "m", k2: "N/m"},
        H=p**2 / (2 * m) + (k + k2) * q**2 / 2,
        J=sp.Matrix([[0, 1], [-1, 0]]), R=sp.diag(0, c + d), g=sp.Matrix([0, 1]),
        domain={"q_upper": L - q, "q_lower": L + q},
        outputs={"q": (q, "m"), "v": (p / m, "m/s")},
    )
    return ModelCard(model, unity=("m", "k", "L"), amplitude=AMPLITUDE3)
"""
AMPLITUDE3 = 0.2
FREQS3 = (0.1, 0.16)


def closed_form(cs, ds, k2s, f, t):
    """q*(t) of q'' + (c* + d*) q' + (1 + k2*) q = A sin(2 pi f* t) from rest (scaled by
    the unity set {m, k, L}: T = sqrt(m/k), X_q = L, U = k L), underdamped."""
    C, K, w = cs + ds, 1.0 + k2s, 2 * math.pi * f
    den = (K - w**2) ** 2 + (C * w) ** 2
    P, Q = AMPLITUDE3 * (K - w**2) / den, -AMPLITUDE3 * C * w / den
    sigma = C / 2
    wd = math.sqrt(K - sigma**2)
    c1 = -Q
    c2 = (sigma * c1 - P * w) / wd
    t = np.asarray(t)
    hom = np.exp(-sigma * t) * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))
    return P * np.sin(w * t) + Q * np.cos(w * t) + hom


@pytest.fixture(scope="module")
def three_file(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("explore_three")
    (d / "three.py").write_text(MODEL3.replace("AMPLITUDE3", repr(AMPLITUDE3)))
    out = d / "three.nc"
    subprocess.run(
        [
            sys.executable, "-m", "symhyd", "sweep", "--model", f"{d / 'three.py'}:three",
            "--axis", "c=0.02,0.16", "--axis", "d=0,0.2", "--axis", "k2=0,0.3",
            "--freq", *map(str, FREQS3), "--workers", "1", "--no-progress", "--out", str(out),
        ],
        capture_output=True, text=True, env=env(), check=True, timeout=300,
    )  # fmt: skip
    return out


def test_linear_model_linear_and_nominal_curves_coincide_with_the_closed_form(three_file):
    from symhyd.explore.generic_figures import output_figure, state_figure
    from symhyd.explore.generic_view import GenericView

    v = GenericView.open(three_file)
    values = {"c*": 0.16, "d*": 0.2, "k2*": 0.3}
    p = v.point(values, 0.1)
    assert p["result"]["exists"]
    resp = p["responses"]
    t = np.array(resp["t"])
    assert resp["t_lin"] == resp["t"]  # no escape: both over the whole test
    want = closed_form(0.16, 0.2, 0.3, 0.1, t)
    q = resp["states"]["q"]
    np.testing.assert_allclose(q["values"], want, atol=1e-6)
    np.testing.assert_allclose(q["linear"], want, atol=1e-9)
    # one value by hand: q*(t = 25) (2.5 periods of f* = 0.1)
    j = int(np.argmin(abs(t - 25.0)))
    assert t[j] == pytest.approx(25.0) and q["values"][j] == pytest.approx(want[j], abs=1e-6)
    # v = p/m = q' (m = 1 in the unity set): the outputs' curves coincide too
    out = resp["outputs"]["v"]
    np.testing.assert_allclose(out["values"], out["linear"], atol=1e-6)
    # Ω's faces: |q| < L, L = 1 scaled; none on p
    assert q["faces"] == [{"value": 1.0, "face": "q_upper"}, {"value": -1.0, "face": "q_lower"}]
    assert resp["states"]["p"]["faces"] == []
    fig = state_figure(p)
    assert [s["y0"] for s in fig["layout"]["shapes"]] == [1.0, -1.0]
    assert {s["yref"] for s in fig["layout"]["shapes"]} == {"y"}  # on q's panel
    assert fig["layout"]["yaxis"]["title"]["text"].startswith("q* [1]")
    assert "q [m]" in fig["layout"]["yaxis"]["title"]["text"]
    assert "p [kg*m/s]" in fig["layout"]["yaxis2"]["title"]["text"]
    assert "t* [1]" in fig["layout"]["xaxis"]["title"]["text"]
    assert [d["name"] for d in fig["data"]] == ["nominal", "linearized"] * 2
    ofig = output_figure(p)
    assert "v [m/s]" in ofig["layout"]["yaxis2"]["title"]["text"]
    # output q is the state q: the same faces; v = p/m bounds nothing
    assert resp["outputs"]["q"]["faces"] == q["faces"] and resp["outputs"]["v"]["faces"] == []
    assert [(s["yref"], s["y0"]) for s in ofig["layout"]["shapes"]] == [("y", 1.0), ("y", -1.0)]


def test_escaping_point_the_linear_curve_runs_on_past_the_face(three_file):
    from symhyd.explore.generic_view import GenericView

    v = GenericView.open(three_file)
    p = v.point({"c*": 0.02, "d*": 0.0, "k2*": 0.0}, 0.16)
    r, resp = p["result"], p["responses"]
    assert not r["exists"] and r["escape_reason"] in ("q_upper", "q_lower")
    q = resp["states"]["q"]
    n = len(resp["t"])
    assert n < len(resp["t_lin"]) and resp["t_lin"][-1] == pytest.approx(5 / 0.16)
    # the closed form crosses |q| = 1 between the last grid node and the escape time
    t_lin = np.array(resp["t_lin"])
    want = closed_form(0.02, 0.0, 0.0, 0.16, t_lin)
    np.testing.assert_allclose(q["linear"], want, atol=1e-9)
    assert np.all(np.abs(want[:n]) < 1) and abs(closed_form(0.02, 0, 0, 0.16, r["escape_time"])) > (
        1 - 1e-6
    )


def test_map_figure_names_units_and_the_slice(three_file):
    from symhyd.explore.generic_figures import map_figure
    from symhyd.explore.generic_view import GenericView

    v = GenericView.open(three_file)
    fig = map_figure(v.map_data("q", 0.16, "c*", "d*", {"k2*": 0.3}))
    assert fig["layout"]["xaxis"]["title"]["text"] == "c* [1]"
    assert fig["layout"]["yaxis"]["title"]["text"] == "d* [1]"
    assert (
        "k2* = 0.3" in fig["layout"]["title"]["text"]
        and "FIT of q [%]" in (fig["layout"]["title"]["text"])
    )
    one = map_figure(v.map_data("exists", 0.16, "c*", "none", {"k2*": 0, "d*": 0.2}))
    assert one["layout"]["yaxis"]["title"]["text"] == "numerical existence [1]"


@pytest.fixture(scope="module")
def three_server(three_file):
    with explore_server(three_file) as url:
        yield url


def _map_state(drv):
    return drv.execute_script(
        "var g = document.querySelector('#map .js-plotly-plot');"
        "return g && g.data && g.data.length ? [g.layout.title.text, g.data[0].z] : null;"
    )


def _wait(drv, what, ok, timeout=60):
    deadline = time.monotonic() + timeout
    while True:
        v = ok()
        if v:
            return v
        assert time.monotonic() < deadline, what
        time.sleep(0.2)


def test_sliders_slice_the_files_grid_and_a_click_shows_both_curves(three_server, three_file):
    from headless_browser import start_chromium
    from selenium.webdriver.common.keys import Keys

    ds = _file(three_file)

    def file_slice(k2, f):
        return ds["exists"].sel(k2star=k2, freq=f).transpose("dstar", "cstar").values

    drv = start_chromium()
    try:
        drv.get(three_server)
        title, z = _wait(drv, "the map did not draw", lambda: _map_state(drv))
        # the default: x = c*, y = d*, k2* sliced at its middle node (index 1 of 2: 0.3)
        assert "f* = 0.1," in title and "k2* = 0.3" in title
        np.testing.assert_array_equal(np.array(z, float), file_slice(0.3, 0.1))
        # the sliders of the groups on the map's axes are disabled; k2*'s is not
        assert "on the map" in drv.find_element("id", "slice-label-cstar").text
        assert "sliced" in drv.find_element("id", "slice-label-k2star").text

        # f* slider one node right: f* = 0.16
        drv.find_element("css selector", "#freq [role=slider]").send_keys(Keys.ARROW_RIGHT)
        title, z = _wait(
            drv, "the f* slider did not move the map",
            lambda: (s := _map_state(drv)) and "f* = 0.16" in s[0] and s,
        )  # fmt: skip
        np.testing.assert_array_equal(np.array(z, float), file_slice(0.3, 0.16))
        # k2* slider one node left: k2* = 0, where more nodes escape
        drv.find_element("css selector", "#slice-k2star [role=slider]").send_keys(Keys.ARROW_LEFT)
        title, z2 = _wait(
            drv, "the k2* slider did not move the map",
            # (the old title "k2* = 0.3" holds "k2* = 0" too: match the whole number)
            lambda: (s := _map_state(drv)) and re.search(r"k2\* = 0(?![\d.])", s[0]) and s,
        )  # fmt: skip
        np.testing.assert_array_equal(np.array(z2, float), file_slice(0.0, 0.16))
        assert not np.array_equal(np.array(z, float), np.array(z2, float))

        # a click at (c*, d*) = (0.16, 0.2): the point at f* = 0.16, k2* = 0 (the sliders)
        drv.execute_script(
            "var g = document.querySelector('#map .js-plotly-plot');"
            "g.emit('plotly_click', {points: [{x: 0.16, y: 0.2, curveNumber: 0,"
            " pointNumber: [1, 1], data: g.data[0], fullData: g._fullData[0]}]});"
        )
        _wait(drv, "the click did not run", lambda: "exists:" in drv.find_element(
            "id", "point-summary").text)  # fmt: skip
        fig = _wait(
            drv, "the states did not draw",
            lambda: drv.execute_script(
                "var g = document.querySelector('#states .js-plotly-plot');"
                "return g && g.data && g.data.length ? {title: g.layout.title.text,"
                " names: g.data.map(function (d) { return d.name; }),"
                " q: g.data[0].y, q_lin: g.data[1].y, t: g.data[0].x,"
                " faces: (g.layout.shapes || []).map(function (s) { return s.y0; }),"
                " ylabel: g.layout.yaxis.title.text} : null;"
            ),
        )  # fmt: skip
        assert "k2* = 0," in fig["title"] and "f* = 0.16" in fig["title"]
        assert fig["names"] == ["nominal", "linearized"] * 2
        assert fig["faces"] == [1, -1] and "q [m]" in fig["ylabel"]
        want = closed_form(0.16, 0.2, 0.0, 0.16, np.array(fig["t"]))
        np.testing.assert_allclose(fig["q"], want, atol=1e-6)
        np.testing.assert_allclose(fig["q_lin"], want, atol=1e-6)
    finally:
        drv.quit()
