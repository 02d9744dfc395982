"""``symhyd models`` and the ``--model`` options of the commands (issue 10)."""

from __future__ import annotations

import json

import pytest

from symhyd.cli import main

SEVEN = (
    "cylinder",
    "cylinder-internal-leakage",
    "cylinder-external-leakage",
    "cylinder-coulomb-friction",
    "cylinder-servo-valve",
    "cylinder-spring-load",
    "cylinder-extended",
)
#: Hand list: the parameters each addition brings, with their SI units.
ADDED_UNITS = {
    "C_i": "m**3/(s*Pa)",
    "C_e": "m**3/(s*Pa)",
    "F_c": "N",
    "v_s": "m/s",
    "tau": "s",
    "K": "N/m",
}


def test_models_lists_the_seven(capsys):
    assert main(["models", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert tuple(m["name"] for m in out) == SEVEN
    for m in out:
        assert m["description"]
        params = {p["name"]: p for p in m["parameters"]}
        assert list(params)[:8] == ["M", "D", "L", "A+", "A-", "b", "C", "P"]
        for p in m["parameters"]:
            assert p["unit"] and p["description"], (m["name"], p)
            if p["name"] in ADDED_UNITS:
                assert p["unit"] == ADDED_UNITS[p["name"]]
    ext = {p["name"] for p in out[-1]["parameters"]}
    assert set(ADDED_UNITS) <= ext
    servo = out[4]
    assert [s["name"] for s in servo["states"]][-1] == "x_v"
    assert [i["name"] for i in servo["inputs"]] == ["u_ref"]


def test_models_text_and_unknown_name(capsys):
    assert main(["models", "cylinder-spring-load"]) == 0
    text = capsys.readouterr().out
    assert "cylinder-spring-load" in text and "K" in text and "N/m" in text
    assert main(["models", "cylinder-rocket"]) == 2
    err = capsys.readouterr().err
    assert "unknown model" in err and "Traceback" not in err


def test_models_help(capsys):
    with pytest.raises(SystemExit):
        main(["models", "--help"])
    assert "--json" in capsys.readouterr().out


def test_point_with_model_and_group(capsys):
    args = ["point", "--dstar", "2", "--astar", "0.8", "--pstar", "0.05", "--freq", "0.02"]
    assert main([*args, "--model", "cylinder-spring-load", "--group", "K*=0.5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "cylinder-spring-load" and out["groups"] == {"K*": 0.5}
    assert out["exists"] is True and set(out["fit"]) == {"p_plus", "p_minus", "force", "s"}
    assert main([*args, "--model", "cylinder-spring-load", "--group", "tau*=1"]) == 2
    assert "extra groups" in capsys.readouterr().err


def test_sweep_with_model_axis_writes_the_group_coordinate(tmp_path, capsys):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "k.nc"
    argv = ["sweep", "--model", "cylinder-spring-load", "--axis", "K*=0:5:3", "--dstar", "2"]
    argv += ["--astar", "0.8", "--pstar", "0.05", "--freq", "0.02", "--out", str(out)]
    assert main(argv) == 0
    ds = xr.open_dataset(out)
    assert list(ds["Kstar"].values) == [0.0, 2.5, 5.0]
    ds.close()
    assert main([*argv[:4], "K*=1:0:3", *argv[5:]]) == 2
    assert "START:STOP:NUM" in capsys.readouterr().err
