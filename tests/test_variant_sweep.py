"""Sweeps of library variants on workers, with checkpoints and resume.

The independent truths: the paper's cylinder at a group of 0 (run_point, the compiled
experiment, not the variant's CVODES path); which points the point function was called
on (counted in this process); the checkpoint files on disk; the processes alive after a
SIGTERM; the settings typed in the test.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_sweep_faults import sigterm_after_checkpoints

from symhyd.cli import main
from symhyd.errors import ParameterError
from symhyd.experiment import generic_sweep
from symhyd.experiment.store import checkpoint_dir
from symhyd.paper.experiment.variant_sweep import run_variant_sweep

ROOT = Path(__file__).resolve().parents[1]
#: 2 x 2 x 1 x 2 points x K* in {0, 0.5}: 16 variant points.
GRID = {"Dstar": [0.5, 4.0], "Astar": [0.7, 0.95], "Pstar": [0.05], "freq": [0.02, 0.3]}
K_AXIS = {"K*": [0.0, 0.5]}


def _same(a, b):
    assert np.array_equal(a.exists, b.exists)
    assert np.array_equal(np.isnan(a.escape_time), np.isnan(b.escape_time))
    np.testing.assert_array_equal(a.escape_time, b.escape_time)
    assert (a.escape_reason == b.escape_reason).all()
    np.testing.assert_array_equal(a.fit, b.fit)


def test_workers_at_group_zero_give_the_paper_cylinder(tmp_path):
    """On 2 workers, K* = 0 of the spring-load variant is the paper's model: its points
    equal run_point's (the compiled experiment of the cylinder itself)."""
    from symhyd.paper.experiment.point import run_point

    out = tmp_path / "k.nc"
    sw = run_variant_sweep("cylinder-spring-load", **GRID, group_axes=K_AXIS, out=out, workers=2)
    assert sw.executor == "process pool (2 workers)" and sw.computed == 16 and sw.reused == 0
    assert out.exists() and not checkpoint_dir(out).exists()
    for idx in np.ndindex(*sw.exists.shape[:4]):
        D, A, P, f = (GRID[a][i] for a, i in zip(GRID, idx, strict=True))
        ref = run_point(D, A, P, f)
        at = (*idx, 0)  # K* = 0
        assert sw.exists[at] == ref.exists and sw.escape_reason[at] == ref.escape_reason
        if ref.escape_time is not None:
            assert math.isclose(sw.escape_time[at], ref.escape_time, rel_tol=1e-4)
        for i, k in enumerate(("p_plus", "p_minus", "force", "s")):
            assert abs(sw.fit[at][i] - ref.fit[k]) < 0.05, (idx, k)
    # K* = 0.5 is another model: the spring pulls the piston back, s differs.
    assert np.nanmax(np.abs(sw.fit[..., 1, 3] - sw.fit[..., 0, 3])) > 0.1
    # The same sweep in this process: the same numbers (the workers are not another model).
    _same(sw, run_variant_sweep("cylinder-spring-load", **GRID, group_axes=K_AXIS))


class _Stop(KeyboardInterrupt):
    pass


def test_an_interrupted_sweep_resumes_without_recomputing(tmp_path, monkeypatch):
    calls = []  # the points the sweep ran (flat indices), in this process (workers=1)
    real = generic_sweep.run_chunk

    def counting(source, options, tasks):
        calls.extend(int(t[0]) for t in tasks)
        return real(source, options, tasks)

    monkeypatch.setattr(generic_sweep, "run_chunk", counting)
    out = tmp_path / "r.nc"

    def stop_after_two_chunks(done, total):
        if done >= 4:
            raise _Stop

    kw = {"group_axes": K_AXIS, "out": out, "chunk_size": 2}
    with pytest.raises(_Stop):
        run_variant_sweep("cylinder-spring-load", **GRID, **kw, progress=stop_after_two_chunks)
    saved = list(checkpoint_dir(out).glob("chunk-*.json"))
    assert len(saved) == 2 and not out.exists() and len(calls) == 4
    first = set(calls)
    # Other settings may not reuse the checkpoint.
    with pytest.raises(ParameterError, match="checkpoint .* other settings"):
        run_variant_sweep("cylinder-spring-load", **GRID, **kw, rtol=1e-7)
    calls.clear()
    sw = run_variant_sweep("cylinder-spring-load", **GRID, **kw)
    assert sw.reused == 4 and sw.computed == 12 and len(calls) == 12
    assert not first & set(calls)  # no checkpointed point ran again
    assert out.exists() and not checkpoint_dir(out).exists()
    # Finished: a rerun reads the file and computes nothing.
    calls.clear()
    again = run_variant_sweep("cylinder-spring-load", **GRID, **kw)
    assert again.computed == 0 and again.reused == 16 and calls == []
    _same(sw, again)
    # ... and equals a sweep that was never interrupted.
    _same(sw, run_variant_sweep("cylinder-spring-load", **GRID, group_axes=K_AXIS))
    # The finished file of other settings is refused, then replaced with --no-resume.
    with pytest.raises(ParameterError, match="other settings"):
        run_variant_sweep("cylinder-spring-load", **GRID, **kw, rtol=1e-7)
    calls.clear()
    run_variant_sweep("cylinder-spring-load", **GRID, **kw, rtol=1e-7, resume=False)
    assert len(calls) == 16


def test_the_netcdf_file_has_cf_units_and_the_run(tmp_path):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "cf.nc"
    run_variant_sweep("cylinder-spring-load", [2.0], [0.8], [0.05], [0.3], K_AXIS, out=out)
    with xr.open_dataset(out) as ds:
        assert ds.attrs["Conventions"].startswith("CF-")
        assert ds["fit_s"].attrs["units"] == "percent" and ds["Kstar"].attrs["units"] == "1"
        assert ds.attrs["computed"] == 2 and ds.attrs["model"] == "cylinder-spring-load"
    assert not list(tmp_path.glob(".*.tmp"))  # written through a renamed temporary file


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        # Refused while the command line is read (symhyd.cli_options), naming the option.
        (["--workers", "0"], "--workers: WORKERS = 0 is out of range: allowed 1 <= WORKERS"),
        (["--chunk-size", "0"], "--chunk-size: CHUNK_SIZE = 0 is out of range"),
        (["--scheduler", "tcp://127.0.0.1:1"], "--scheduler is not available with --model"),
        (["--representation", "both"], "--representation both is not available"),
    ],
)
def test_bad_options_give_one_line(tmp_path, capsys, extra, message):
    argv = ["sweep", "--model", "cylinder-spring-load", "--dstar", "2", "--astar", "0.8"]
    argv += ["--pstar", "0.05", "--freq", "0.3", "--out", str(tmp_path / "b.nc"), *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_sigterm_keeps_the_checkpoint_leaves_no_child_and_resumes(tmp_path):
    out = tmp_path / "t.nc"
    # 2 x 10 x 10 x 1 points x 2 levels of C_i*, one point a chunk, on 2 workers.
    cmd = [sys.executable, "-m", "symhyd.cli", "sweep", "--model", "cylinder-internal-leakage"]
    cmd += ["--dstar", "0.5:11:10", "--astar", "0.6:1:10", "--pstar", "0.05", "--freq", "0.02"]
    cmd += ["--axis", "C_i*=0,0.01", "--workers", "2", "--chunk-size", "1", "--no-progress"]
    cmd += ["--out", str(out)]
    rc, err = sigterm_after_checkpoints(cmd, out, 3)
    assert rc == 128 + signal.SIGTERM, err
    assert "terminated" in err and "rerun the same command to resume" in err
    assert "Traceback" not in err and not out.exists()
    ck = checkpoint_dir(out)
    saved = [json.loads(p.read_text())["columns"]["flat"] for p in ck.glob("chunk-*.json")]
    n_saved = sum(len(f) for f in saved)
    assert n_saved >= 3
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    assert f"computed {200 - n_saved}, reused {n_saved}" in r.stdout
    assert out.exists() and not ck.exists()


#: (model, swept group) of the compiled-path check: an extra state (the spool), every
#: addition at once (5 states), a load spring.
COMPILED_CASES = [
    ("cylinder-servo-valve", {"tau*": [0.0, 0.5]}, None),
    (
        "cylinder-extended",
        None,
        {"C_i*": 0.01, "C_e*": 0.01, "F_c*": 0.001, "K*": 0.5, "tau*": 0.5},
    ),
    ("cylinder-spring-load", {"K*": [0.0, 0.5]}, None),
]


@pytest.mark.parametrize(("name", "axes", "groups"), COMPILED_CASES)
def test_the_compiled_variant_experiment_agrees_with_cvodes(name, axes, groups):
    """method="rosenbrock": the chunk's experiment in one C call (Rodas5P on the variant's
    specialised library, the linearized response and FIT in C) against CVODES (BDF, the
    linear response and FIT in numpy) point by point; well-conditioned points (f* >= 0.02:
    at f* = 0.001 some K* > 0 escapes turn on rounding, which the two CVODES/Rosenbrock
    runs in Python show as well)."""
    grid = {**GRID, "freq": [0.02, 0.3]}
    c = run_variant_sweep(name, *grid.values(), axes, groups, method="rosenbrock", chunk_size=4)
    ref = run_variant_sweep(name, *grid.values(), axes, groups, method="cvodes")
    assert c.exists.any() and np.array_equal(c.exists, ref.exists)
    assert (c.escape_reason == ref.escape_reason).all()
    both = np.isfinite(ref.escape_time) & (ref.escape_time > 0)
    np.testing.assert_allclose(c.escape_time[both], ref.escape_time[both], rtol=1e-4)
    assert np.array_equal(np.isnan(c.fit), np.isnan(ref.fit))
    d = np.abs(c.fit - ref.fit)
    assert np.nanmax(d) < 0.05, np.nanmax(d)


def test_the_compiled_variant_at_group_zero_is_the_paper_chunk():
    """K* = 0 on the compiled path (the reduced variant's own library, its linearization by
    AD) equals the paper cylinder's run_chunk (its library, the symbolic (12))."""
    from symhyd.paper.experiment.chunk import run_chunk

    sw = run_variant_sweep(
        "cylinder-spring-load", **GRID, group_axes={"K*": [0.0]}, method="rosenbrock"
    )
    pts = [
        (D, A, P, f)
        for D in GRID["Dstar"]
        for A in GRID["Astar"]
        for P in GRID["Pstar"]
        for f in GRID["freq"]
    ]
    ref = run_chunk(pts, amplitude=0.01, periods=5.0)
    assert np.array_equal(sw.exists.ravel(), ref.exists)
    np.testing.assert_allclose(sw.fit.reshape(-1, 4), ref.fit, atol=1e-6)
    te = sw.escape_time.ravel()
    np.testing.assert_allclose(
        te[np.isfinite(te)], ref.escape_time[np.isfinite(ref.escape_time)], rtol=1e-9
    )


def test_the_chunk_linearization_is_the_point_linearization():
    """The mapped (A, B, c, Cy) of a chunk equal linearization() and output_matrix() point by
    point (the functions the Python path and run_variant_point use), on every library model."""
    from symhyd.experiment.generic_points import linear_all
    from symhyd.models import get, get_card, names
    from symhyd.numeric.functions import output_matrix
    from symhyd.paper.experiment.variants import _theta, extra_groups, linearization

    for name in names():
        m = get(name)
        g = {k: (1e-4 if k == "v_s" else 0.3) for k in extra_groups(m)}
        ths = [_theta(m, D, A, 0.05, g) for D, A in ((0.5, 0.7), (4.0, 0.95))]
        theta = np.array([m.theta_values(t) for t in ths])
        A_all, B_all, c_all, Cy = linear_all(get_card(name), theta)
        for i, t in enumerate(ths):
            a, b, c = linearization(m, t)
            assert np.array_equal(A_all[i], a) and np.array_equal(B_all[i], b), name
            np.testing.assert_allclose(c_all[i], c, atol=1e-15)
            assert np.array_equal(Cy[i], output_matrix(m, t)), name
