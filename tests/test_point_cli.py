"""``symhyd point``: the acceptance example and clean errors."""

import json

from symhyd.cli import main


def test_case_a_acceptance(capsys):
    rc = main(
        [
            "point",
            "--dstar",
            "0.0006",
            "--astar",
            "0.5",
            "--pstar",
            "0.07",
            "--freq",
            "0.001",
            "--json",
        ]
    )
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("exists", "escape_time", "escape_reason", "fit", "steps", "rhs_evals"):
        assert key in d
    assert d["exists"] is False
    assert d["escape_reason"] == "s_upper" and d["escape_time"] < 450
    assert set(d["fit"]) == {"p_plus", "p_minus", "force", "s"}


def test_text_output_and_original_representation(capsys):
    rc = main(
        [
            "point",
            "--dstar",
            "6",
            "--astar",
            "0.9",
            "--pstar",
            "0.07",
            "--freq",
            "0.3",
            "--representation",
            "original",
        ]
    )
    assert rc == 0
    out = capsys.readouterr().out
    assert "numerical existence: yes" in out and "FIT" in out


def test_bad_input_is_one_clean_line(capsys):
    rc = main(["point", "--dstar", "1", "--astar", "0.8", "--pstar", "0.02", "--freq", "0"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "f*" in err[0] and "Traceback" not in err[0]
