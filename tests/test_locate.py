"""``symhyd locate``: groups and scales by Proposition 1's formulas, f = f*/T_s, and the
experiment at the point checked against the same experiment run in SI units (Theorem 1)."""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest

from symhyd.cli import main
from symhyd.identification.locate import FrequencyRow, verdict

THETA = {"M": 20.0, "D": 2500.0, "L": 0.1, "A+": 8e-4, "A-": 5e-4, "b": 7e8, "C": 1.4e-4, "P": 9e6}
ARG = ",".join(f"{k}={v!r}" for k, v in THETA.items())


def _run(argv):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(argv)
    return rc, buf.getvalue()


@pytest.fixture(scope="module")
def located():
    rc, out = _run(["locate", "--theta", ARG, "--freq", "0.02,0.3", "--json", "--quiet"])
    assert rc == 0
    return json.loads(out)


def test_groups_and_scales_by_proposition1(located):
    t = THETA
    Ts = math.sqrt(t["M"] * t["L"] / (t["b"] * t["A+"]))
    Us = math.sqrt(t["A+"] ** 3 * t["L"] / t["M"]) / t["C"]
    g = located["groups"]
    assert g["D*"] == pytest.approx(t["D"] * math.sqrt(t["L"] / (t["M"] * t["b"] * t["A+"])), 1e-12)
    assert g["A*"] == pytest.approx(t["A-"] / t["A+"], 1e-12)
    assert g["P*"] == pytest.approx(t["P"] / t["b"], 1e-12)
    s = located["scales"]
    assert s["T_s"] == pytest.approx(Ts, 1e-12)
    assert s["U_s"] == pytest.approx(Us, 1e-12)
    assert s["X_s[p_m]"] == pytest.approx(math.sqrt(t["M"] * t["L"] * t["b"] * t["A+"]), 1e-12)
    for row in located["frequencies"]:
        assert set(row) >= {"fstar", "f_hz", "exists", "fit"}
        assert row["f_hz"] == pytest.approx(row["fstar"] / Ts, 1e-12)
        assert set(row["fit"]) == {"p_plus", "p_minus", "force", "s"}
    assert isinstance(located["verdict"], str) and "Hz" in located["verdict"]


def test_experiment_matches_the_physical_simulation(located):
    """The same test run in SI units at f = f*/T_s (Theorem 1) gives the same FIT."""
    from symhyd.paper.experiment.point import run_point

    g = located["groups"]
    for row in located["frequencies"]:
        pr = run_point(
            g["D*"],
            g["A*"],
            g["P*"],
            row["fstar"],
            representation="original",
            base_theta=tuple(THETA.values()),
        )
        assert pr.exists == row["exists"]
        for k, v in pr.fit.items():
            assert row["fit"][k] == pytest.approx(v, abs=0.5), k


def test_verdict_sentence_names_the_band_and_the_reason():
    def row(f, exists, fit, reason=None):
        return FrequencyRow(f, 100 * f, exists, None if exists else 1.0, reason, {"s": fit})

    rows = [
        row(0.001, False, 10.0, "p_plus_low"),
        row(0.1, True, 90.0),
        row(0.3, True, 85.0),
        row(10.0, True, 20.0),
    ]
    v = verdict(rows, 80.0, 0.01, 1e-4)
    assert "band 10-30 Hz" in v
    assert "fails below 10 Hz, where the cap chamber empties" in v
    assert "fails above 30 Hz" in v


def test_neighbouring_grid_points(tmp_path):
    import xarray as xr

    from symhyd.paper.experiment.sweep import DATA_VARS

    axes = {"Dstar": [0.1, 1.0], "Astar": [0.5, 0.75], "Pstar": [0.005, 0.02], "freq": [0.02, 0.3]}
    shape = (2, 2, 2, 2)
    data = {}
    for name, (kind, fill, units, _) in DATA_VARS.items():
        dtype = {"bool": bool, "float": float, "int": np.int64, "str": object}[kind]
        arr = np.full(shape, fill, dtype=dtype)
        if name == "exists":
            arr[:] = True
        if name.startswith("fit_"):
            arr[:] = 50.0
        data[name] = (tuple(axes), arr, {"units": units})
    ds = xr.Dataset(data, coords={k: (k, v) for k, v in axes.items()})
    ds["escape_reason"] = ds["escape_reason"].astype(str)
    path = tmp_path / "r.nc"
    ds.to_netcdf(path, engine="netcdf4")
    rc, out = _run(
        ["locate", "--theta", ARG, "--freq", "0.02", "--results", str(path), "--json", "--quiet"]
    )
    assert rc == 0
    nb = json.loads(out)["neighbours"]
    # The point (D*, A*, P*) ≈ (0.24, 0.625, 0.0129) lies inside the cell: its 8 corners.
    assert len(nb) == 8
    assert {(n["Dstar"], n["Astar"], n["Pstar"]) for n in nb} == {
        (d, a, p) for d in axes["Dstar"] for a in axes["Astar"] for p in axes["Pstar"]
    }
    assert all(len(n["frequencies"]) == 2 and n["frequencies"][0]["exists"] for n in nb)


def test_bad_theta_is_one_line_and_exit_2(capsys):
    assert main(["locate", "--theta", "M=1,D=2", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "missing" in err


def test_a_frequency_whose_integrator_failed_prints_so_in_both_locate_tables():
    # Not existing without leaving Ω (no escape face, no time) is an integrator failure; the
    # paper's and any model's tables both print it instead of formatting a missing time.
    from types import SimpleNamespace

    from symhyd.identification.locate import escape_text

    row = SimpleNamespace(exists=False, escape_reason=None, escape_time_s=None)
    assert escape_text(row) == "the integrator failed (no escape face)"
    row = SimpleNamespace(exists=False, escape_reason="s_upper", escape_time_s=0.0123)
    assert escape_text(row) == "s_upper at 0.0123 s"
    assert escape_text(SimpleNamespace(exists=True, escape_reason=None, escape_time_s=None)) == ""
