"""``symhyd models`` and the ``--model`` options of the commands (issue 10)."""

from __future__ import annotations

import json
import math

import pytest
from test_models_library import ALL

from symhyd.cli import main

SEVEN = ALL  # the seven registered names, in registration order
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


ISSUE_THETA = "M=14,D=3200,L=0.075,A+=7e-4,A-=5.4e-4,b=5.3e8,C=1.6e-4,P=7e6,C_i=1e-12"


def _derive_json(capsys, *extra):
    argv = ["derive", "--model", "cylinder-internal-leakage", "--theta", ISSUE_THETA, "--json"]
    assert main([*argv, *extra]) == 0
    return json.loads(capsys.readouterr().out)


def _check_issue_example(out):
    # Hand: C_i* = C_i sqrt(M b/(A+^3 L)), D* = D sqrt(L/(M b A+)); 9 parameters - rank 5 = 4.
    th = out["theta_special"]
    want_ci = 1e-12 * math.sqrt(14 * 5.3e8 / (7e-4**3 * 0.075))
    assert math.isclose(th["C_i"]["value"], want_ci, rel_tol=1e-12)
    assert math.isclose(
        th["D"]["value"], 3200 * math.sqrt(0.075 / (14 * 5.3e8 * 7e-4)), rel_tol=1e-12
    )
    assert all(th[n]["value"] == 1.0 for n in ("M", "L", "A+", "b", "C"))
    assert out["minimum_groups"] == 4 and out["structure_preserving"]["preserved"] is True
    assert math.isclose(
        out["scales"]["T"]["value"], math.sqrt(14 * 0.075 / (5.3e8 * 7e-4)), rel_tol=1e-12
    )


def test_derive_model_issue_example_without_enumeration(capsys):
    out = _derive_json(capsys, "--no-enumeration")
    _check_issue_example(out)
    assert "enumeration" not in out


@pytest.mark.slow
def test_derive_model_issue_example_exact_command(capsys):
    """The issue's command as written (the 126-set enumeration takes ~30 s cold)."""
    out = _derive_json(capsys)
    _check_issue_example(out)
    assert out["enumeration"]["subsets"] == 126  # C(9, 5)


def test_derive_model_errors(capsys):
    base = ["derive", "--model", "cylinder-spring-load", "--no-enumeration"]
    assert main([*base, "--theta", "M=14,K=-1"]) == 2
    assert main([*base, "--unity", "M,L,Q"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "Q" in err


def test_derive_model_other_unity_sets(capsys):
    """Spring model with unity (M, L, C, P, K): D* must be the paper's introduction's
    mass-damper-spring ratio d* = d/sqrt(m k); unity (M, D, L, A+, A-) fixes A-/A+ -> refused."""
    import sympy as sp

    base = ["derive", "--model", "cylinder-spring-load", "--no-enumeration", "--json"]
    assert main([*base, "--unity", "M,L,C,P,K"]) == 0
    out = json.loads(capsys.readouterr().out)
    D, K, M = sp.symbols("D K M", positive=True)
    got = sp.sympify(out["theta_special"]["D"]["expression"], locals={"D": D, "K": K, "M": M})
    assert sp.simplify(got - D / sp.sqrt(K * M)) == 0
    assert main([*base, "--unity", "M,D,L,A+,A-"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["structure_preserving"]["preserved"] is False and "theta_special" not in out


def test_closed_pipe_ends_quietly():
    # `symhyd models --json | head -c0`: the reader is gone before the first write; the
    # writer stops without a traceback or an error line (exit 128 + SIGPIPE, as a
    # pipeline's writer).
    import signal
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "symhyd", "models", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 128 + signal.SIGPIPE
    assert err == ""
