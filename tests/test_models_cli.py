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
