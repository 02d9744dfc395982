"""``symhyd explore``: the live explorer, driven in real headless Chromium.

The page's numbers are checked against the commands users already trust: a clicked
grid point's escape face and time against ``symhyd point --json`` at that point, a typed
cylinder's (D*, A*, P*) against ``symhyd locate``'s line. The physical conversions are
checked against closed forms (the test initial state x(0) = (0, 0, P/2, (A+/A-) P/2) of
the paper's Section IV-A; Remark 2's exponents of D* = D sqrt(L/(M b A+))). A fuzz test
sends a thousand random form submissions to the running server's callback endpoint and
checks that it still answers.
"""

from __future__ import annotations

import json
import math
import random
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from explore_server import env, explore_server
from headless_browser import start_chromium

from symhyd.errors import ParameterError

#: Figure 2's cylinder as a user types it, with units (the paper's Figure 2 values).
FIGURE2_WITH_UNITS = {
    "M": "14 kg",
    "D": "3200 N*s/m",
    "L": "75 mm",
    "A+": "7 cm^2",
    "A-": "5.4 cm^2",
    "b": "5300 bar",
    "C": "1.6e-4",
    "P": "70 bar",
}
FIGURE2_SI = "M=14,D=3200,L=0.075,A+=7e-4,A-=5.4e-4,b=5.3e8,C=1.6e-4,P=7e6"


def _cli(*args, timeout=120) -> str:
    out = subprocess.run(
        [sys.executable, "-m", "symhyd", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env(),
        check=True,
    )
    return out.stdout


# ---- fixtures ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    """A tiny sweep: the small 3x3x3 grid at f* = 0.001 and 0.02."""
    out = tmp_path_factory.mktemp("explore") / "small.nc"
    _cli(
        "sweep",
        "--grid",
        "small",
        "--freq",
        "0.001",
        "0.02",
        "--out",
        str(out),
        "--workers",
        "1",
        "--no-progress",
    )
    return out


@pytest.fixture(scope="module")
def server(sweep_file):
    """``symhyd explore FILE.nc`` in a subprocess; yields its URL."""
    with explore_server(sweep_file) as url:
        yield url


@pytest.fixture(scope="module")
def browser():
    drv = start_chromium()
    yield drv
    drv.quit()


def _wait(pred, timeout=30.0, what="the page"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            v = pred()
        except Exception:  # element not there yet, stale, ...
            v = None
        if v:
            return v
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def _text(drv, id_):
    return drv.find_element("id", id_).text


def _value(drv, id_):
    return drv.find_element("id", id_).get_attribute("value")


def _open(drv, url):
    drv.get(url)
    # The map has drawn (heat maps present) and the first point has run.
    _wait(
        lambda: drv.execute_script(
            "var g = document.querySelector('#map-planes .js-plotly-plot');"
            "return g && g._fullData && g._fullData.some(t => t.type === 'heatmap');"
        ),
        60,
        "the map",
    )
    _wait(lambda: _text(drv, "point-exists") in ("yes", "no"), 60, "the first point")


def click_cell(drv, D, A, P, axes_P):
    """A real mouse click on the heat-map cell (D*, A*) of the plane P*."""
    from selenium.webdriver.common.action_chains import ActionChains

    k = int(np.argmin(np.abs(np.asarray(axes_P) - P))) + 1
    gd = drv.find_element("css selector", "#map-planes .js-plotly-plot")
    drv.execute_script("arguments[0].scrollIntoView({block: 'center'});", gd)
    x, y, w, h = drv.execute_script(
        """
        var gd = arguments[0], k = arguments[1];
        var xa = gd._fullLayout[k === 1 ? 'xaxis' : 'xaxis' + k];
        var ya = gd._fullLayout[k === 1 ? 'yaxis' : 'yaxis' + k];
        var r = gd.getBoundingClientRect();
        return [xa._offset + xa.l2p(arguments[2]), ya._offset + ya.l2p(arguments[3]),
                r.width, r.height];
        """,
        gd,
        k,
        float(D),
        float(A),
    )
    ActionChains(drv).move_to_element_with_offset(gd, x - w / 2, y - h / 2).click().perform()


# ---- the browser tests -----------------------------------------------------------------
def test_click_escaping_grid_point_shows_point_json(server, browser, sweep_file, tmp_path):
    import xarray as xr

    drv = browser
    _open(drv, server)
    ds = xr.open_dataset(sweep_file)
    f = 0.02  # the map's default f*
    ex = ds["exists"].sel(freq=f).transpose("Dstar", "Astar", "Pstar").values
    i, j, k = (int(v) for v in np.argwhere(~ex)[0])
    D, A, P = (
        float(ds[a].values[n]) for a, n in zip(("Dstar", "Astar", "Pstar"), (i, j, k), strict=True)
    )
    click_cell(drv, D, A, P, ds["Pstar"].values)
    _wait(
        lambda: (
            float(_value(drv, "point-dstar")) == D
            and float(_value(drv, "point-astar")) == A
            and float(_value(drv, "point-pstar")) == P
            and _text(drv, "point-exists") == "no"
        ),
        30,
        "the clicked point",
    )
    ref = json.loads(
        _cli(
            "point",
            "--dstar",
            repr(D),
            "--astar",
            repr(A),
            "--pstar",
            repr(P),
            "--freq",
            "0.02",
            "--json",
        )
    )
    assert ref["exists"] is False
    _wait(lambda: _text(drv, "point-escape-face") == ref["escape_reason"], 10, "the face")
    assert float(_text(drv, "point-escape-time")) == ref["escape_time"]
    # The responses are drawn: nominal and linearized of every output.
    n = drv.execute_script(
        "return document.querySelector('#point-figure .js-plotly-plot').data.length"
    )
    assert n == 2 * 4
    shot = tmp_path / "explore.png"
    drv.save_screenshot(str(shot))
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 10_000


def _type(drv, id_, text):
    from selenium.webdriver.common.keys import Keys

    el = drv.find_element("id", id_)
    el.send_keys(Keys.CONTROL, "a")
    el.send_keys(Keys.DELETE)
    el.send_keys(text)
    assert el.get_attribute("value") == text


def test_my_cylinder_with_units_shows_locate_groups(server, browser):
    from symhyd.numeric.model_access import model_access

    drv = browser
    _open(drv, server)
    names = model_access(None).parameter_names
    # A unit of the wrong dimension first: a one-line message on the page.
    _type(drv, f"cyl-{names.index('L')}", "75 kg")
    drv.execute_script("document.getElementById('cyl-locate').scrollIntoView()")
    drv.find_element("id", "cyl-locate").click()
    msg = _wait(lambda: _text(drv, "cyl-msg"), 30, "the error message")
    assert "parameter L" in msg and "dimension" in msg and "Traceback" not in msg
    # Figure 2's cylinder typed with units: the groups symbol locate prints.
    for k, n in enumerate(names):
        _type(drv, f"cyl-{k}", FIGURE2_WITH_UNITS[n])
    drv.find_element("id", "cyl-locate").click()
    line = _cli("locate", "--theta", FIGURE2_SI, "--quiet").splitlines()[0]
    assert line.startswith("D* = ")
    _wait(lambda: _text(drv, "cyl-msg") == "", 30, "the message to clear")
    assert _text(drv, "cyl-groups") == line
    with urllib.request.urlopen(server, timeout=5) as r:
        assert r.status == 200


# ---- fuzz: a thousand random submissions to the callback endpoint ----------------------
_ODD = [
    None,
    "",
    " ",
    "nan",
    "inf",
    "-inf",
    "1e400",
    "-1",
    "0",
    "1e-300",
    "abc",
    "__import__('os')",
    "75 mm",
    "5300 bar",
    "7 cm^2",
    "1,2",
    "x" * 5000,
    "é∂ƒ",
    True,
    False,
    0,
    -3,
    1e308,
    float("1e-12"),
    [],
    [1, 2, 3],
    {"a": 1},
    {"points": [{"x": 1, "y": 0.7, "customdata": 0.03}]},
    {"points": [{"x": "a"}]},
]


def _random_value(rng: random.Random):
    r = rng.random()
    if r < 0.35:
        return rng.choice(_ODD)
    if r < 0.55:
        return rng.uniform(-4, 2)  # a slider's log10 or a number in range
    if r < 0.75:
        return f"{rng.uniform(-0.2, 1.3) * 10 ** rng.uniform(-3, 1):.6g}"
    if r < 0.85:
        return rng.randint(-5, 12)
    return rng.choice(list(FIGURE2_WITH_UNITS.values()))


def _post(url, body, timeout=30):
    req = urllib.request.Request(
        url + "_dash-update-component",
        data=json.dumps(body).encode(),
        headers={"Content-Type": "application/json"},
    )
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read()


@pytest.mark.parametrize(
    "count", [pytest.param(150, id="150"), pytest.param(1000, id="1000", marks=pytest.mark.slow)]
)
def test_server_survives_a_thousand_random_submissions(server, count):
    with urllib.request.urlopen(server + "_dash-dependencies", timeout=10) as r:
        deps = json.loads(r.read())
    rng = random.Random(24)
    statuses = {}
    t0 = time.monotonic()
    for _ in range(count):
        dep = rng.choice(deps)
        outputs = dep["output"].strip(".").split("...")
        body = {
            "output": dep["output"],
            "outputs": [
                {"id": o.rsplit(".", 1)[0], "property": o.rsplit(".", 1)[1]} for o in outputs
            ]
            if dep["output"].startswith("..")
            else {"id": dep["output"].split(".")[0], "property": dep["output"].split(".")[1]},
            "inputs": [{**i, "value": _random_value(rng)} for i in dep["inputs"]],
            "state": [{**s, "value": _random_value(rng)} for s in dep["state"]],
            "changedPropIds": [f"{dep['inputs'][0]['id']}.{dep['inputs'][0]['property']}"],
        }
        status, text = _post(server, body)
        statuses[status] = statuses.get(status, 0) + 1
        assert status in (200, 204), (status, text[:300], body)
        assert b"Traceback" not in text
        assert time.monotonic() - t0 < 240, "the fuzz ran out of time"
    # Still alive and still right: the page loads and a good point runs.
    with urllib.request.urlopen(server, timeout=5) as r:
        assert r.status == 200
    assert statuses.get(200, 0) > count // 10


# ---- the pieces, against closed forms -----------------------------------------------------
def test_physical_responses_start_at_the_test_state_and_faces_are_omega():
    from symhyd.paper.explore.compute import cylinder_view

    c = cylinder_view(FIGURE2_WITH_UNITS, 0.02, 0.01)
    M, D, L, Ap, Am, b, C, P = (c.theta[n] for n in ("M", "D", "L", "A+", "A-", "b", "C", "P"))
    # Section IV-A: x(0) = (0, 0, P/2, (A+/A-) P/2), so f(0) = A+ p+ - A- p- = 0.
    y0 = c.y_phys[0]
    assert y0[0] == pytest.approx(P / 2, rel=1e-12)
    assert y0[1] == pytest.approx(Ap / Am * P / 2, rel=1e-12)
    assert abs(y0[2]) < 1e-9 * Ap * P and abs(y0[3]) < 1e-12
    assert c.t_s[-1] == pytest.approx(5 / 0.02 * math.sqrt(M * L / (b * Ap)), rel=1e-9)
    faces = {name: v for per in c.faces_phys for v, name in per}
    assert faces == pytest.approx(
        {
            "p_plus_low": 0.0,
            "p_plus_high": P,
            "p_minus_low": 0.0,
            "p_minus_high": P,
            "s_upper": L / 2,
            "s_lower": -L / 2,
        }
    )


def test_perturbation_arrows_follow_the_groups_closed_form():
    from symhyd.paper.explore.compute import perturbation_arrows

    g = {"D*": 4.1, "A*": 0.75, "P*": 0.028}
    to = {a["parameter"]: a["to"] for a in perturbation_arrows(g, 0.2)}
    # D* = D sqrt(L/(M b A+)), A* = A-/A+, P* = P/b.
    assert to["M"]["D*"] == pytest.approx(4.1 / math.sqrt(1.2))
    assert to["L"]["D*"] == pytest.approx(4.1 * math.sqrt(1.2))
    assert to["A+"]["A*"] == pytest.approx(0.75 / 1.2)
    assert to["A+"]["D*"] == pytest.approx(4.1 / math.sqrt(1.2))
    assert to["b"]["P*"] == pytest.approx(0.028 / 1.2)
    assert to["P"] == pytest.approx({"D*": 4.1, "A*": 0.75, "P*": 0.028 * 1.2})
    assert "C" not in to  # C enters no group


def test_target_region_is_design_region_nodes(sweep_file):
    from symhyd.paper.explore.app import Explorer
    from symhyd.paper.explore.mapdata import MapData

    ex = Explorer(MapData.from_file(sweep_file))
    mask, msg = ex.region("force=80@0.02")
    ref = json.loads(
        _cli("design-region", "--results", str(sweep_file), "--fit", "force=80@0.02", "--json")
    )
    assert mask.astype(int).tolist() == ref["node_mask"]
    assert f"{ref['nodes_in_region']} of 27" in msg


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("abc", 0.75, 0.03, -1.7, -2), "D*"),
        ((4.1, 1.5, 0.03, -1.7, -2), "A*"),
        ((4.1, 0.75, "-1", -1.7, -2), "P*"),
        ((4.1, 0.75, 0.03, 7, -2), "f*"),
        ((4.1, 0.75, 0.03, -1.7, None), "A_u*"),
        ((4.1, 0.75, "nan", -1.7, -2), "P*"),
    ],
)
def test_point_form_errors_name_the_field(args, needle):
    from symhyd.paper.explore.forms import point_inputs

    with pytest.raises(ParameterError, match=needle.replace("*", r"\*")):
        point_inputs(*args)


def test_explore_bad_options_exit_2(tmp_path):
    bad = subprocess.run(
        [sys.executable, "-m", "symhyd", "explore", str(tmp_path / "none.nc")],
        capture_output=True,
        text=True,
        env=env(),
        timeout=60,
    )
    assert bad.returncode == 2 and "does not exist" in bad.stderr and "Traceback" not in bad.stderr
    port = subprocess.run(
        [sys.executable, "-m", "symhyd", "explore", "--port", "70000"],
        capture_output=True,
        text=True,
        env=env(),
        timeout=60,
    )
    assert port.returncode == 2 and "--port" in port.stderr


def test_on_demand_grid_reports_progress_and_matches_the_sweep(sweep_file):
    import xarray as xr

    from symhyd.paper.explore.app import Explorer
    from symhyd.paper.explore.mapdata import MapData

    md = MapData.on_demand()
    ex = Explorer(md)
    seen = []
    deadline = time.monotonic() + 120
    while True:
        text, finished = ex.progress_text()
        seen.append(text)
        if finished or time.monotonic() > deadline:
            break
        time.sleep(0.05)
    assert finished and "216 cells" in text
    assert any("of 216 cells" in t for t in seen[:-1]) or len(seen) == 1
    ds = xr.open_dataset(sweep_file)
    for f in (0.001, 0.02):
        q = md.freq_index(f)
        ref = ds["exists"].sel(freq=f).transpose("Dstar", "Astar", "Pstar").values
        assert np.array_equal(md.exists[..., q].astype(bool), ref)
        why = ds["escape_reason"].sel(freq=f).transpose("Dstar", "Astar", "Pstar").values
        assert (md.escape_reason[..., q] == why.astype(str)).all()


def test_reproduce_says_how_to_open_the_explorer(tmp_path, capsys, monkeypatch):
    import symhyd.report.reproduce as rep
    from symhyd.cli import main

    monkeypatch.setattr(rep, "reproduce", lambda out, **kw: out / "report.md")
    assert main(["reproduce", "--out", str(tmp_path), "--no-progress"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last == f"explore the map in the browser: symhyd explore {tmp_path / 'results.nc'}"


def test_arrow_exponents_are_remark2_perturbation_map():
    from symhyd.models import get
    from symhyd.models.hydraulic_cylinder.paper import proposition1
    from symhyd.paper.explore.compute import perturbation_arrows
    from symhyd.symbolic.groups import perturbation_map

    model = get("cylinder")
    pm = perturbation_map(model, proposition1())
    arrows = {
        a["parameter"]: a["exponents"] for a in perturbation_arrows({"D*": 1, "A*": 1, "P*": 1})
    }
    for gi, g in enumerate(pm.exact):
        for j, name in enumerate(model.parameter_names):
            e = float(pm.sensitivity[gi, j])
            assert arrows.get(name, {}).get(g, 0.0) == e, (g, name)


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["--host", "192.0.2.1"], "--host"),  # TEST-NET-1: never an address of this machine
        (["--host", "nonexistent.invalid"], "--host"),  # .invalid never resolves (RFC 2606)
        (["--port", "70000"], "--port"),
    ],
)
def test_an_address_that_cannot_be_listened_on_is_one_line(argv, names):
    proc = subprocess.run(
        [sys.executable, "-m", "symhyd", "explore", *argv],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and names in lines[0], proc.stderr
