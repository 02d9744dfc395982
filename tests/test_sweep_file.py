"""The one sweep file writer (experiment/store.grid_dataset, write_results).

Independent truth: ``tests/data/paper_sweep_file_schema.json``, the variables, their
dimensions, stored dtypes and attributes and the global attribute names of a paper sweep
file written by symhyd main 6661f04 (before the paper's and the generic file writers
became one) with the command recorded in the file.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from symhyd.cli import main

SCHEMA = Path(__file__).parent / "data" / "paper_sweep_file_schema.json"
GRID = ["--dstar", "0.5:2:2", "--astar", "0.5:1:2", "--pstar", "0.01:0.05:2", "--freq", "0.3", "1"]


def _schema(path):
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        return {
            "attrs": sorted(ds.attrs),
            "variables": {
                v: {
                    "dims": list(ds[v].dims),
                    "dtype": str(ds[v].encoding.get("dtype")),
                    "attrs": {k: str(x) for k, x in ds[v].attrs.items()},
                }
                for v in ds.variables
            },
        }


def test_the_paper_file_is_the_one_written_before_the_writers_merged(tmp_path, capsys):
    out = tmp_path / "paper.nc"
    assert main(["sweep", *GRID, "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    capsys.readouterr()
    want = json.loads(SCHEMA.read_text())
    got = _schema(out)
    assert got["attrs"] == want["attrs"]
    assert got["variables"] == want["variables"]


def test_a_card_file_takes_the_paper_files_units_and_dtypes(tmp_path):
    pytest.importorskip("xarray")
    from symhyd.experiment.generic_sweep import run_generic_sweep

    out = tmp_path / "cyl.nc"
    grid = {"D*": [0.5, 2.0], "A*": [0.5], "P*": [0.01], "freq": [0.3]}
    run_generic_sweep("cylinder", grid, out=out)
    want = json.loads(SCHEMA.read_text())["variables"]
    got = _schema(out)["variables"]
    assert set(want) <= set(got)  # the card's file has the paper file's variables
    for v, spec in want.items():
        if v in ("Astar", "Dstar", "Pstar", "freq"):
            continue  # the card's axes carry its group formulas
        assert got[v]["dtype"] == spec["dtype"], v
        assert got[v]["dims"] == spec["dims"], v
        assert got[v]["attrs"]["units"] == spec["attrs"]["units"], v
