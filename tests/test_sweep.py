"""The sweep engine: schema, checkpoints, resume, kill & resume, pool and Dask equality.

Most tests use ``fake_point``, a deterministic stand-in for the one-point experiment
(milliseconds of nothing), so that they test the engine and not the numerics. The tests
at the end run the real experiment on tiny grids.
"""

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from symhyd.errors import ParameterError
from symhyd.experiment.grid import SweepGrid, make_grid, small_grid
from symhyd.paper.experiment.sweep import (
    DATA_VARS,
    FIT_OUTPUTS,
    WARMUP_POINT,
    SweepSettings,
    checkpoint_dir,
    compare_representations,
    fit_excess,
    format_table_one,
    open_results,
    run_sweep,
    table_one,
    write_table_one,
)

TESTS_DIR = Path(__file__).resolve().parent


def fake_expected(D, A, P, f):
    """What fake_point returns, computed independently of the engine."""
    exists = A > 0.6 and not (f < 0.0015 and P > 0.06)
    return {
        "exists": exists,
        "escape_time": None if exists else 1.0 / f + D,
        "escape_reason": None if exists else ("s_upper" if A <= 0.6 else "p_minus_high"),
        "fit": {"p_plus": 100 - D, "p_minus": 90 - A, "force": 80 + P, "s": -1000.0 * f},
    }


def _maybe_die(point):
    # SYMHYD_FAKE_DIE=<dir>: a worker process (not the sweep's own) kills itself with
    # SIGKILL on a real point, once per file <dir>/death-<k> it may create (at most
    # SYMHYD_FAKE_DEATHS of them, default 1), as the kernel's OOM killer would.
    import multiprocessing

    where = os.environ.get("SYMHYD_FAKE_DIE")
    if not where or multiprocessing.parent_process() is None or point == WARMUP_POINT:
        return
    for k in range(int(os.environ.get("SYMHYD_FAKE_DEATHS", "1"))):
        try:
            fd = os.open(os.path.join(where, f"death-{k}"), os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            continue
        os.close(fd)
        os.kill(os.getpid(), signal.SIGKILL)


def fake_point(
    Dstar,
    Astar,
    Pstar,
    freq,
    *,
    amplitude=0.01,
    periods=5,
    representation="nondimensional",
    base_theta=None,
    rtol=1e-9,
    atol=1e-11,
    boundary="closed",
):
    log = os.environ.get("SYMHYD_FAKE_LOG")
    if log:
        with open(log, "a") as fh:
            fh.write(json.dumps([Dstar, Astar, Pstar, freq]) + "\n")
    time.sleep(float(os.environ.get("SYMHYD_FAKE_DELAY", "0")))
    _maybe_die((Dstar, Astar, Pstar, freq))
    out = fake_expected(Dstar, Astar, Pstar, freq)
    out.update(steps=7, rhs_evals=11, wall_time=0.002 if representation == "original" else 0.001)
    return out


def _read_log(path):
    # Calls of the point function, without the engine's one warm-up call per process.
    if not Path(path).exists():
        return []
    calls = [tuple(json.loads(line)) for line in Path(path).read_text().splitlines() if line]
    return [c for c in calls if c != WARMUP_POINT]


def _check_against_fake(ds):
    for _flat, D, A, P, f in SweepGrid(
        ds.Dstar.values, ds.Astar.values, ds.Pstar.values, ds.freq.values
    ).tasks():
        pt = ds.sel(Dstar=D, Astar=A, Pstar=P, freq=f)
        exp = fake_expected(D, A, P, f)
        assert bool(pt.exists) == exp["exists"]
        if exp["exists"]:
            assert math.isnan(float(pt.escape_time)) and str(pt.escape_reason.values) == ""
        else:
            assert float(pt.escape_time) == pytest.approx(exp["escape_time"])
            assert str(pt.escape_reason.values) == exp["escape_reason"]
        assert float(pt.fit_p_plus) == pytest.approx(exp["fit"]["p_plus"])
        assert float(pt.fit_s) == pytest.approx(exp["fit"]["s"])


@pytest.fixture
def fake_log(tmp_path, monkeypatch):
    log = tmp_path / "calls.log"
    monkeypatch.setenv("SYMHYD_FAKE_LOG", str(log))
    return log


TINY = make_grid("small", freq=["0.001", "0.02", "10"])  # 81 simulations


def test_schema_and_roundtrip(tmp_path, fake_log):
    out = tmp_path / "s.nc"
    ds = run_sweep(TINY, out=out, workers=1, progress=False, point_function=fake_point)
    assert tuple(ds.sizes) == ("Dstar", "Astar", "Pstar", "freq")
    assert dict(ds.sizes) == {"Dstar": 3, "Astar": 3, "Pstar": 3, "freq": 3}
    assert set(DATA_VARS) <= set(ds.data_vars)
    assert ds.exists.dtype == bool
    for key in (
        "toolkit_version",
        "rtol",
        "atol",
        "boundary_convention",
        "initial_state_convention",
    ):
        assert key in ds.attrs
    # Defaults of the point function are resolved into the attributes.
    assert ds.attrs["rtol"] == 1e-9 and ds.attrs["boundary_convention"] == "closed"
    assert "P*/(2 A*)" in ds.attrs["initial_state_convention"]
    _check_against_fake(ds)
    assert out.exists() and not checkpoint_dir(out).exists()
    back = open_results(out)
    assert back.exists.dtype == bool and back.escape_reason.dtype.kind in "UO"
    for name in DATA_VARS:
        a, b = ds[name].values, back[name].values
        if a.dtype.kind == "f":
            np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
            np.testing.assert_allclose(a[~np.isnan(a)], b[~np.isnan(b)])
        else:
            assert (a == b).all(), name
    assert len(_read_log(fake_log)) == TINY.size


def test_rerun_computes_nothing_and_grid_extension_reuses(tmp_path, fake_log):
    out = tmp_path / "s.nc"
    run_sweep(TINY, out=out, workers=1, progress=False, point_function=fake_point)
    n = len(_read_log(fake_log))
    mtime = out.stat().st_mtime_ns
    again = run_sweep(TINY, out=out, workers=1, progress=False, point_function=fake_point)
    assert len(_read_log(fake_log)) == n and again.attrs["computed"] == 0
    assert out.stat().st_mtime_ns == mtime  # nothing new: the file is left alone
    _check_against_fake(again)
    # One more frequency: only its 27 points are new.
    bigger = make_grid("small", freq=["0.001", "0.02", "0.3", "10"])
    ds = run_sweep(bigger, out=out, workers=1, progress=False, point_function=fake_point)
    new = _read_log(fake_log)[n:]
    assert len(new) == 27 and {c[3] for c in new} == {0.3}
    _check_against_fake(ds)


def test_checkpoint_of_one_dict_per_point_still_resumes(tmp_path, fake_log):
    """A chunk file in the earlier format (a list of point records) is reused as it is."""
    from symhyd.experiment.store import _Checkpoint
    from symhyd.paper.experiment.sweep import _settings_key

    out = tmp_path / "s.nc"
    key = _settings_key(SweepSettings().resolved(fake_point), fake_point)
    ckpt = _Checkpoint(out, key, {})
    ckpt.create()
    old = []
    for flat, D, A, P, f in list(TINY.tasks())[:5]:
        exp = fake_expected(D, A, P, f)
        rec = {
            "flat": flat, "Dstar": D, "Astar": A, "Pstar": P, "freq": f,
            "exists": exp["exists"], "escape_time": exp["escape_time"] or math.nan,
            "escape_reason": exp["escape_reason"] or "", "steps": 123, "rhs_evals": 11,
            "wall_time": 0.5,
        }  # fmt: skip
        rec.update({var: exp["fit"][k] for k, var in FIT_OUTPUTS.items()})
        old.append(rec)  # no cpu_time: the earliest records lacked it
    (ckpt.dir / "chunk-00000000-legacy.json").write_text(
        json.dumps({"settings_key": key, "records": old})
    )
    ds = run_sweep(TINY, out=out, workers=1, progress=False, point_function=fake_point)
    assert ds.attrs["reused"] == 5 and ds.attrs["computed"] == TINY.size - 5
    assert not {tuple(r[a] for a in ("Dstar", "Astar", "Pstar", "freq")) for r in old} & set(
        _read_log(fake_log)
    )
    steps = ds["steps"].values.reshape(-1)
    assert list(steps[:5]) == [123] * 5 and set(steps[5:]) == {7}
    assert np.isnan(ds["cpu_time"].values.reshape(-1)[:5]).all()
    _check_against_fake(ds)


def test_interrupt_keeps_finished_chunks(tmp_path, fake_log):
    out = tmp_path / "s.nc"
    calls = []

    def stop_after_three(done, total):
        calls.append(done)
        if len(calls) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            TINY,
            out=out,
            workers=1,
            chunk_size=5,
            progress=False,
            point_function=fake_point,
            on_chunk=stop_after_three,
        )
    assert not out.exists() and len(list(checkpoint_dir(out).glob("chunk-*.json"))) == 3
    first = _read_log(fake_log)
    assert len(first) == 15
    ds = run_sweep(TINY, out=out, workers=1, progress=False, point_function=fake_point)
    second = _read_log(fake_log)[15:]
    assert len(second) == TINY.size - 15 and not set(first) & set(second)
    assert ds.attrs["reused"] == 15
    _check_against_fake(ds)


def _checkpointed_points(path) -> set:
    """The (D*, A*, P*, f*) one checkpoint file holds (its JSON columns)."""
    cols = json.loads(Path(path).read_text())["columns"]
    return set(zip(cols["Dstar"], cols["Astar"], cols["Pstar"], cols["freq"], strict=True))


KILL_SCRIPT = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {tests!r})
    from test_sweep import fake_point
    from symhyd.experiment.grid import make_grid
    from symhyd.paper.experiment.sweep import run_sweep
    grid = make_grid("small", freq=["0.001", "0.02", "10"])
    run_sweep(grid, out={out!r}, workers=2, chunk_size=3, progress=False, point_function=fake_point)
    """
)


def test_kill_and_resume(tmp_path, fake_log, monkeypatch):
    """SIGKILL a sweep (parent and pool) mid-way: nothing finished is lost or recomputed."""
    out = tmp_path / "k.nc"
    monkeypatch.setenv("SYMHYD_FAKE_DELAY", "0.02")
    script = KILL_SCRIPT.format(tests=str(TESTS_DIR), out=str(out))
    proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True)
    ck = checkpoint_dir(out)
    deadline = time.time() + 60
    try:
        while time.time() < deadline and len(list(ck.glob("chunk-*.json"))) < 4:
            time.sleep(0.02)
            assert proc.poll() is None, "the sweep ended before it could be killed"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not out.exists()
    saved = set()
    for path in ck.glob("chunk-*.json"):
        saved |= _checkpointed_points(path)
    assert 12 <= len(saved) < TINY.size
    n_before = len(_read_log(fake_log))
    monkeypatch.setenv("SYMHYD_FAKE_DELAY", "0")
    ds = run_sweep(TINY, out=out, workers=1, progress=False, point_function=fake_point)
    recomputed = set(_read_log(fake_log)[n_before:])
    assert not saved & recomputed
    assert saved | recomputed == {t[1:] for t in TINY.tasks()}
    _check_against_fake(ds)


def test_process_pool_equals_serial(fake_log):
    a = run_sweep(TINY, workers=1, progress=False, point_function=fake_point)
    b = run_sweep(TINY, workers=2, chunk_size=4, progress=False, point_function=fake_point)
    assert b.attrs["executor"].startswith("process pool")
    for name in ("exists", "escape_reason", "fit_p_plus", "fit_s", "escape_time"):
        np.testing.assert_array_equal(a[name].values, b[name].values)


def _loopback_cluster(distributed):
    """A real Dask scheduler on loopback with one in-process worker of two threads."""
    return distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        scheduler_port=0,
        dashboard_address=None,
    )


def test_dask_local_cluster_equals_local():
    distributed = pytest.importorskip("distributed")
    grid = make_grid("small", freq=["0.02", "10"])
    local = run_sweep(grid, workers=1, progress=False, point_function=fake_point)
    with _loopback_cluster(distributed) as cluster:
        ds = run_sweep(
            grid, scheduler=cluster.scheduler_address, progress=False, point_function=fake_point
        )
    assert ds.attrs["executor"].startswith("dask tcp://127.0.0.1")
    for name in ("exists", "escape_reason", "fit_p_plus", "fit_force", "escape_time"):
        np.testing.assert_array_equal(local[name].values, ds[name].values)


def test_other_settings_refuse_to_resume(tmp_path):
    out = tmp_path / "s.nc"
    grid = make_grid("small", freq=["10"])
    run_sweep(grid, out=out, workers=1, progress=False, point_function=fake_point)
    other = SweepSettings(amplitude=0.02)
    with pytest.raises(ParameterError, match="other settings.*--no-resume"):
        run_sweep(grid, other, out=out, workers=1, progress=False, point_function=fake_point)
    ds = run_sweep(
        grid, other, out=out, resume=False, workers=1, progress=False, point_function=fake_point
    )
    assert (
        ds.attrs["amplitude_Au_star"] == 0.02
        and open_results(out).attrs["amplitude_Au_star"] == 0.02
    )


def test_bad_settings():
    with pytest.raises(ParameterError, match="representation 'physical'"):
        SweepSettings(representation="physical")
    with pytest.raises(ParameterError, match="amplitude"):
        SweepSettings(amplitude=-1)
    with pytest.raises(ParameterError, match="workers"):
        run_sweep(small_grid(), workers=0, point_function=fake_point)


def test_table_one_and_comparison(tmp_path):
    grid = make_grid("small", freq=["0.001", "10"])
    nd = run_sweep(grid, workers=1, progress=False, point_function=fake_point)
    orig = run_sweep(
        grid,
        SweepSettings(representation="original"),
        workers=1,
        progress=False,
        point_function=fake_point,
    )
    rows = table_one(nd, orig, time="wall_time")
    assert [r["freq"] for r in rows] == [0.001, 10.0, "total"]
    assert table_one(nd, orig)[0]["time"] == "cpu_time"  # measured by the engine per point
    assert np.isfinite(nd.cpu_time.values).all() and (nd.cpu_time.values >= 0).all()
    # fake: 1 ms per point nondimensional, 2 ms original, 27 points per frequency.
    assert rows[0]["proposed_s"] == pytest.approx(0.027) and rows[0]["ratio"] == pytest.approx(2.0)
    assert rows[0]["paper_original_s"] == 6942 and rows[-1]["paper_proposed_s"] == 3131 + 272
    md = format_table_one(rows)
    assert "| 0.001 |" in md and "| total |" in md
    js, mdp = write_table_one(rows, tmp_path / "table1")
    assert json.loads(js.read_text())["rows"][0]["freq"] == 0.001 and mdp.read_text().startswith(
        "# Table I"
    )
    cmp = compare_representations(nd, orig)
    assert cmp["ok"] and cmp["exists_mismatches"] == 0
    # 1e-3 points in [-100, 100] %, relative beyond: 0.1 at FIT = -14000 % is 7e-6 relative.
    assert fit_excess(50.0, 50.002) == pytest.approx(2.0)
    assert fit_excess(-14000.0, -14000.1) == pytest.approx(0.1 / 0.14)
    bad = orig.copy(deep=True)
    bad["fit_force"][0, 2, 0, 0] += 0.01
    bad["exists"][0, 0, 0, 0] = ~bad["exists"][0, 0, 0, 0]
    cmp = compare_representations(nd, bad)
    assert not cmp["ok"] and cmp["exists_mismatches"] == 1
    assert cmp["max_fit_diff"]["force"] == pytest.approx(0.01)


# ---- the real experiment ------------------------------------------------------------------


def test_original_equals_nondimensional_on_tiny_grid():
    """Theorem 1 over a grid: same existence, FIT within 1e-3, escape times equal.

    Tolerances 1e-9/1e-11: at the simulator's defaults (1e-8/1e-10) the lightly damped
    point (D*, A*) = (0.0006, 0.9) at f* = 0.02 differs by 2.8e-3 in FIT(f*), which is
    integration error, not a difference of the models (it shrinks with the tolerance).
    """
    pytest.importorskip("symhyd.paper.experiment.point")
    grid = SweepGrid((0.0006, 6.0), (0.5, 0.9), (0.035, 0.07), (0.02, 0.3))
    tight = {"rtol": 1e-9, "atol": 1e-11}
    nd = run_sweep(grid, SweepSettings(**tight), workers=1, progress=False)
    orig = run_sweep(
        grid, SweepSettings(representation="original", **tight), workers=1, progress=False
    )
    cmp = compare_representations(nd, orig, fit_tol=1e-3)
    assert cmp["exists_mismatches"] == 0, cmp
    assert cmp["ok"] and cmp["max_escape_time_rel_diff"] < 1e-6, cmp
    # Not trivially equal: the grid has both existing and escaping points.
    assert 0 < int(nd.exists.sum()) < grid.size


def test_compiled_sweep_calls_c_once_per_chunk_and_equals_run_point(monkeypatch):
    """The nondimensional compiled sweep runs each chunk in ONE call of the generic chunk
    (the experiment of any card on its plan, here the cylinder's), and each point's record
    equals what run_point gives for that point alone (the per-point path the sweep used
    before; the C loop runs the points independently, so equal exactly)."""
    pytest.importorskip("symhyd.paper.experiment.point")
    from symhyd.experiment import plan_points
    from symhyd.paper.experiment.point import run_point, uses_compiled_experiment

    if not uses_compiled_experiment():
        pytest.skip("no C compiler: the sweep runs CVODES per point")
    calls = []
    real = plan_points.plan_points

    def counting(plan, points, *args, **kw):
        out = real(plan, points, *args, **kw)
        calls.append(len(points) if out is not None else -len(points))
        return out

    monkeypatch.setattr(plan_points, "plan_points", counting)
    # escapes (low damping, f* = 0.02) and stays; 8 points in chunks of 3, 3, 2
    grid = SweepGrid((0.0006, 6.0), (0.5, 0.9), (0.035,), (0.02, 0.3))
    ds = run_sweep(grid, workers=1, chunk_size=3, progress=False)
    # the chunks, plus at most the executor's one-point warm-up (WARMUP_POINT)
    assert sorted(c for c in calls if c > 1) == [2, 3, 3] and calls.count(1) <= 1
    calls.clear()
    for D in grid.Dstar:
        for A in grid.Astar:
            for f in grid.freq:
                r = run_point(D, A, 0.035, f)
                sel = ds.sel(Dstar=D, Astar=A, Pstar=0.035, freq=f)
                assert bool(sel.exists) == r.exists
                assert str(sel.escape_reason.values) == (r.escape_reason or "")
                assert int(sel.steps) == r.steps
                for key, var in FIT_OUTPUTS.items():
                    assert float(sel[var]) == pytest.approx(r.fit[key], nan_ok=True, abs=0)
    assert 0 < int(ds.exists.sum()) < grid.size
    # wall_time: each point's C clock plus its share of the chunk's Python (> 0)
    assert np.all(ds.wall_time.values > 0)


def test_dask_threads_real_experiment_equals_serial():
    """Two threads in one Dask worker must not share the numerics (casadi is not
    thread-safe): results equal the serial run exactly."""
    pytest.importorskip("symhyd.paper.experiment.point")
    distributed = pytest.importorskip("distributed")
    grid = make_grid("small", freq=["0.3", "10"])
    serial = run_sweep(grid, workers=1, progress=False)
    with _loopback_cluster(distributed) as cluster:
        ds = run_sweep(grid, scheduler=cluster.scheduler_address, chunk_size=2, progress=False)
    for name in ("exists", "escape_reason", "steps", "fit_p_plus", "fit_s", "escape_time"):
        np.testing.assert_array_equal(serial[name].values, ds[name].values)


def test_cli_sweep_small_grid_and_resume(tmp_path, capsys):
    pytest.importorskip("symhyd.paper.experiment.point")
    from symhyd.cli import main

    out = tmp_path / "s.nc"
    args = [
        "sweep",
        "--grid",
        "small",
        "--freq",
        "0.02",
        "10",
        "--out",
        str(out),
        "--workers",
        "1",
        "--no-progress",
    ]
    assert main(args) == 0
    ds = open_results(out)
    assert dict(ds.sizes) == {"Dstar": 3, "Astar": 3, "Pstar": 3, "freq": 2}
    assert set(DATA_VARS) <= set(ds.data_vars)
    assert main(args) == 0
    assert "computed 0" in capsys.readouterr().out


def test_default_chunks_partition_the_grid_by_equal_expected_cost():
    # Default chunks: every task exactly once, the expensive ones first, about equal
    # expected cost (~16 a worker), the cheap ones in long chunks (at most MAX_CHUNK_POINTS).
    from symhyd.experiment.grid import paper_grid
    from symhyd.paper.experiment.sweep import MAX_CHUNK_POINTS, _chunks, _expected_cost

    tasks = list(paper_grid().tasks())
    chunks = _chunks(tasks, None, workers=2)
    flat = sorted(t[0] for c in chunks for t in c)
    assert flat == sorted(t[0] for t in tasks)
    firsts = [_expected_cost(c[0]) for c in chunks]
    assert firsts == sorted(firsts, reverse=True)
    cost = [sum(map(_expected_cost, c)) for c in chunks]
    target = sum(cost) / 32
    assert 32 <= len(chunks) <= 48
    assert max(cost) <= target + max(map(_expected_cost, tasks))
    assert max(len(c) for c in chunks) == MAX_CHUNK_POINTS
    # f* = 0.001 costs about 26x f* = 10 (mean steps on the paper grid: 3617 vs 137).
    assert 20 < _expected_cost((0, 1, 1, 1, 0.001)) / _expected_cost((0, 1, 1, 1, 10.0)) < 35
    # An explicit size is kept.
    assert {len(c) for c in _chunks(tasks, 100)[:-1]} == {100}


def test_dask_sweep_keeps_only_a_few_chunks_on_the_scheduler():
    # The scheduler (and the client) hold a few chunks per worker thread, not the whole
    # grid: memory and the cost of a poll then do not grow with the grid. One worker of
    # two threads: at most 2 x 2 + 2 chunks submitted at a time.
    distributed = pytest.importorskip("distributed")
    grid = make_grid("small", freq=["0.02", "10"])  # 54 simulations
    seen = []
    with _loopback_cluster(distributed) as cluster:
        ds = run_sweep(
            grid,
            scheduler=cluster.scheduler_address,
            chunk_size=1,
            progress=False,
            point_function=fake_point,
            on_chunk=lambda done, total: seen.append(len(cluster.scheduler.tasks)),
        )
    assert ds.attrs["computed"] == grid.size == len(seen)
    assert max(seen) <= 6 < grid.size
