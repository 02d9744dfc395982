"""``symhyd explore FILE.nc`` on a generic sweep file of a model the user declares.

A user file declares a Duffing oscillator with two dampers (groups c* and d*: the scaling
of the derived unity set leaves c/sqrt(k m) and d/sqrt(k m)); a tiny sweep of both groups
at resonance with a large amplitude has an escaping node. The explorer, started through
the CLI on a free loopback port, must serve that file's map (its groups, its FIT outputs,
its values as the file holds them) and run the experiment of the sweep at a click: the
same existence, escape face and time as a direct ``run_generic_point`` with the file's
options, and as the sweep's own node; responses that start at x(0) = 0 and stop at the
escape.
"""

from __future__ import annotations

import json
import math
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
