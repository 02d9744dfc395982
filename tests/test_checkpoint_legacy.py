"""Checkpoints and files of an older symhyd still resume.

Before ac2199b the paper's experiment lived in ``symhyd.experiment.point``, and the
settings key of a paper sweep hashed that qualified name of its point function; the
generic sweep's key hashed its axis values. The keys below are worked out here with the
formulas of that code, and the checkpoints are written by hand in its format (a manifest
and one JSON file a chunk). A marker in the fabricated chunk (an impossible step count)
shows that the sweep took the point from it instead of running it again.
"""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np

from symhyd._version import __version__
from symhyd.experiment.grid import SweepGrid
from symhyd.experiment.store import _jsonable, checkpoint_dir

MARKER = 123_456_789  # steps no integration takes


def _key(blob: dict) -> str:
    return hashlib.sha256(json.dumps(blob, sort_keys=True).encode()).hexdigest()[:16]


def _write_checkpoint(out, key: str, columns: dict) -> None:
    d = checkpoint_dir(out)
    d.mkdir(parents=True)
    (d / "manifest.json").write_text(json.dumps({"settings_key": key}))
    payload = {"settings_key": key, "columns": columns}
    (d / "chunk-00000000-0123abcd.json").write_text(json.dumps(payload))


def _record(**axes) -> dict:
    return {
        "flat": [0],
        **{a: [v] for a, v in axes.items()},
        "exists": [True],
        "escape_time": [math.nan],
        "escape_reason": [""],
        "steps": [MARKER],
        "rhs_evals": [MARKER],
        "wall_time": [0.1],
        "cpu_time": [0.1],
    }


def test_a_paper_checkpoint_keyed_before_the_move_resumes(tmp_path):
    from symhyd.experiment.store import write_results
    from symhyd.paper.experiment.point import run_point
    from symhyd.paper.experiment.sweep import SweepSettings, run_sweep

    settings = SweepSettings()
    old = _key(
        {
            "settings": _jsonable(settings.resolved(run_point)),
            "point_function": "symhyd.experiment.point.run_point",
            "version": __version__,
        }
    )
    grid = SweepGrid((0.5, 2.0), (0.5,), (0.01,), (0.3,))
    out = tmp_path / "old.nc"
    rec = _record(Dstar=0.5, Astar=0.5, Pstar=0.01, freq=0.3)
    fits = {"fit_p_plus": [99.0], "fit_p_minus": [98.0], "fit_force": [97.0], "fit_s": [96.0]}
    _write_checkpoint(out, old, {**rec, **fits})
    ds = run_sweep(grid, settings, out=out, workers=1, progress=False)
    assert (ds.attrs["reused"], ds.attrs["computed"]) == (1, 1)
    assert int(ds["steps"].values[0, 0, 0, 0]) == MARKER  # taken from the old checkpoint
    assert 0 < int(ds["steps"].values[1, 0, 0, 0]) < MARKER  # computed now
    assert float(ds["fit_s"].values[0, 0, 0, 0]) == 96.0
    # A finished file of that older symhyd resumes too: nothing computed.
    old_file = tmp_path / "old_file.nc"
    ds.attrs["settings_key"] = old
    write_results(ds, old_file)
    again = run_sweep(grid, settings, out=old_file, workers=1, progress=False)
    assert (again.attrs["reused"], again.attrs["computed"]) == (2, 0)


def test_a_generic_checkpoint_keyed_with_its_axis_values_resumes(tmp_path):
    from symhyd.cache import model_fingerprint
    from symhyd.experiment.generic_sweep import run_generic_sweep
    from symhyd.models import get_card

    card = get_card("cylinder-spring-load")
    axes = {"K": [0.0, 0.5], "freq": [0.3]}
    held = {"D": 2.0, "A-": 0.8, "P": 0.05}
    options = {"method": "rosenbrock"}
    old = _key(
        {
            "model": model_fingerprint(card.model),
            "card": _jsonable(card.as_dict()),
            "axes": axes,
            "held": held,
            "options": options,
            "version": __version__,
        }
    )
    out = tmp_path / "old.nc"
    fits = {card.fit_variable(k): [90.0] for k in card.fit_output_names}
    _write_checkpoint(out, old, {**_record(K=0.0, freq=0.3), **fits})
    sw = run_generic_sweep(
        "cylinder-spring-load", {"K*": [0.0, 0.5], "freq": [0.3]}, {"D*": 2.0, "A*": 0.8,
        "P*": 0.05}, out=out,
    )  # fmt: skip
    assert (sw.reused, sw.computed) == (1, 1)
    assert int(sw.diagnostics["steps"][0, 0]) == MARKER
    assert np.all(sw.fit[0, 0] == 90.0)
