"""``symhyd derive``: numbers from the README example and clean errors."""

import json
import math
import subprocess
import sys

from symhyd.cli import main


def test_derive_theta_json(capsys):
    rc = main(
        [
            "derive",
            "--theta",
            "14,3200,0.075,7e-4,5.4e-4,5.3e8,1.6e-4,7e6",
            "--json",
            "--no-enumeration",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert math.isclose(out["T_s"], math.sqrt(14 * 0.075 / (5.3e8 * 7e-4)))
    assert math.isclose(out["U_s"], math.sqrt(7e-4**3 * 0.075 / 14) / 1.6e-4)
    assert len(out["X_s"]) == 4 and math.isclose(
        out["X_s"][1], math.sqrt(14 * 0.075 * 5.3e8 * 7e-4)
    )
    assert math.isclose(out["Astar"], 5.4e-4 / 7e-4)
    assert math.isclose(out["Pstar"], 7e6 / 5.3e8)
    assert math.isclose(out["Dstar"], 3200 * math.sqrt(0.075 / (14 * 5.3e8 * 7e-4)))
    names = [s["name"] for s in out["scalings"]]
    assert names == ["Proposition 1", "Example 1", "Example 2"]
    assert out["scalings"][1]["structure_preserving"]["preserved"] is False


def test_derive_bad_theta_names_the_parameter():
    for theta, word in (
        ("14,-1,0.075,7e-4,5.4e-4,5.3e8,1.6e-4,7e6", "D"),
        ("14,3200,0.075,7e-4,8e-4,5.3e8,1.6e-4,7e6", "A-"),
        ("1,2,3", "8"),
    ):
        r = subprocess.run(
            [sys.executable, "-m", "symhyd.cli", "derive", "--theta", theta],
            capture_output=True,
            text=True,
        )
        assert r.returncode != 0
        assert word in r.stderr and "Traceback" not in r.stderr


def test_every_command_has_help():
    from symhyd.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name in sub.choices:
        r = subprocess.run(
            [sys.executable, "-m", "symhyd.cli", name, "--help"], capture_output=True, text=True
        )
        assert r.returncode == 0 and "usage" in r.stdout
