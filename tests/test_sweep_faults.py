"""Sweeps under faults: SIGTERM, concurrent writers, changed grids, dying Dask workers.

The independent truths are process and file facts: which processes exist after the
sweep ended, which points the point function was called on (its own log), which points
the checkpoint files held, and what the settings were (typed in the test).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from test_sweep import TINY, _checkpointed_points, _read_log, fake_point

from symhyd.errors import ParameterError
from symhyd.experiment.grid import SweepGrid, make_grid
from symhyd.paper.experiment.sweep import (
    SweepSettings,
    checkpoint_dir,
    open_results,
    run_sweep,
)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def fake_log(tmp_path, monkeypatch):
    log = tmp_path / "calls.log"
    monkeypatch.setenv("SYMHYD_FAKE_LOG", str(log))
    return log


# ---- 4. the recorded settings are the resolved ones -------------------------------------
def test_default_boundary_is_recorded_resolved_and_equal_to_explicit(tmp_path):
    pytest.importorskip("symhyd.paper.experiment.point")
    out = tmp_path / "b.nc"
    grid = SweepGrid((1.0,), (0.9,), (0.035,), (10.0,))
    # What `symhyd sweep` passes when --boundary is not given (argparse default).
    from symhyd.cli import build_parser

    args = build_parser().parse_args(["sweep", "--out", str(out)])
    ds = run_sweep(grid, SweepSettings(boundary=args.boundary), out=out, progress=False)
    assert ds.attrs["boundary_convention"] == "closed"  # READING-NOTES §3: closed by default
    assert open_results(out).attrs["boundary_convention"] == "closed"
    again = run_sweep(grid, SweepSettings(boundary="closed"), out=out, progress=False)
    assert again.attrs["reused"] == 1 and again.attrs["computed"] == 0
    # None (the point function's default) is the same setting as the explicit "closed".
    third = run_sweep(grid, SweepSettings(boundary=None), out=out, progress=False)
    assert third.attrs["reused"] == 1


# ---- 5. no silent loss -------------------------------------------------------------------
def test_a_smaller_grid_does_not_drop_points_silently(tmp_path, fake_log):
    out = tmp_path / "g.nc"
    run_sweep(
        make_grid("small", freq=["0.02"]),
        out=out,
        workers=1,
        progress=False,
        point_function=fake_point,
    )
    narrow = make_grid("small", Astar="0.9:1:3", freq=["0.02"])
    with pytest.raises(ParameterError, match=r"--out .* 18 points outside .*--no-resume"):
        run_sweep(narrow, out=out, workers=1, progress=False, point_function=fake_point)
    # 3 D* x 2 A* (0.5, 0.75; A* = 1 is shared) x 3 P*: still in the file.
    assert list(open_results(out).Astar.values) == [0.5, 0.75, 1.0]
    ds = run_sweep(
        narrow, out=out, resume=False, workers=1, progress=False, point_function=fake_point
    )
    assert list(ds.Astar.values) == [0.9, 0.95, 1.0]


def test_a_larger_grid_extends_the_file(tmp_path, fake_log):
    out = tmp_path / "g.nc"
    small = make_grid("small", freq=["0.02"])
    run_sweep(small, out=out, workers=1, progress=False, point_function=fake_point)
    n = len(_read_log(fake_log))
    bigger = make_grid("small", freq=["0.02", "10"])
    ds = run_sweep(bigger, out=out, workers=1, progress=False, point_function=fake_point)
    assert ds.attrs["reused"] == 27 and ds.attrs["computed"] == 27
    assert {c[3] for c in _read_log(fake_log)[n:]} == {10.0}


def test_a_second_sweep_on_the_same_out_is_refused(tmp_path, fake_log):
    from symhyd.experiment.output_lock import OutputLock

    out = tmp_path / "l.nc"
    with OutputLock(out):  # another sweep holds it (flock is per open file, even in-process)
        with pytest.raises(ParameterError, match=r"being written by another sweep.*another --out"):
            run_sweep(TINY, out=out, workers=1, progress=False, point_function=fake_point)
    assert not _read_log(fake_log) and not out.exists()
    # Released: the sweep runs, and leaves no lock file behind.
    run_sweep(TINY, out=out, workers=1, progress=False, point_function=fake_point)
    assert out.exists() and not out.with_name("l.nc.lock").exists()


FORKING_HOLDER = """
import os, signal, sys, time
from symhyd.experiment.output_lock import OutputLock
lock = OutputLock({out!r}).acquire()
child = os.fork()
if child == 0:  # a pool worker forked while the sweep holds its lock
    null = os.open(os.devnull, os.O_RDWR)
    os.dup2(null, 1), os.dup2(null, 2)  # the test reads the holder's output to its end
    time.sleep(60)
    os._exit(0)
print(child, flush=True)
os.kill(os.getpid(), signal.SIGKILL)  # the sweep killed outright
"""


def test_a_worker_forked_under_the_lock_does_not_keep_it(tmp_path):
    """The holder SIGKILLed while a child it forked lives on: the output is free at once
    (flock releases a lock when every copy of its descriptor is closed)."""
    from symhyd.experiment.output_lock import OutputLock

    out = tmp_path / "f.nc"
    r = subprocess.run(
        [sys.executable, "-c", FORKING_HOLDER.format(out=str(out))],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert r.returncode == -signal.SIGKILL, r.stderr
    child = int(r.stdout.split()[0])
    try:
        os.kill(child, 0)  # the forked child is still running
        with OutputLock(out):
            pass
    finally:
        os.kill(child, signal.SIGKILL)


LOCK_HOLDER = """
import sys, time
sys.path.insert(0, {tests!r})
from symhyd.experiment.grid import make_grid
from symhyd.paper.experiment.sweep import run_sweep
from test_sweep import fake_point
run_sweep(make_grid("small", freq=["0.001", "0.02", "10"]), out={out!r}, workers=1,
          chunk_size=1, progress=False, point_function=fake_point)
"""


def test_two_concurrent_processes(tmp_path, monkeypatch):
    """A real second process: the first holds the lock while it runs, the second is refused."""
    out = tmp_path / "c.nc"
    monkeypatch.setenv("SYMHYD_FAKE_DELAY", "0.05")
    script = LOCK_HOLDER.format(tests=str(ROOT / "tests"), out=str(out))
    first = subprocess.Popen([sys.executable, "-c", script])
    try:
        deadline = time.time() + 60
        while not list(checkpoint_dir(out).glob("chunk-*.json")) and time.time() < deadline:
            time.sleep(0.05)
        r = subprocess.run(
            [sys.executable, "-m", "symhyd.cli", "sweep", "--grid", "small", "--out", str(out)],
            capture_output=True,
            text=True,
            timeout=60,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
        )
        assert r.returncode == 2 and "another sweep" in r.stderr and "Traceback" not in r.stderr
        assert f"process {first.pid}" in r.stderr
    finally:
        first.kill()
        first.wait()


# ---- 3. SIGTERM behaves like Ctrl-C --------------------------------------------------------
def _session_processes(sid: int) -> list[str]:
    ps = subprocess.run(["ps", "-eo", "pid=,sid=,args="], capture_output=True, text=True).stdout
    rows = [line.split(None, 2) for line in ps.splitlines() if line.strip()]
    return [" ".join(r) for r in rows if len(r) >= 2 and r[1] == str(sid)]


def sigterm_after_checkpoints(cmd, out, n_chunks: int, sig=signal.SIGTERM) -> tuple[int, str]:
    """Run ``cmd`` (a sweep on 2 workers writing ``out``) in its own session, send it
    ``sig`` once ``n_chunks`` chunks are checkpointed; return (exit code, stderr) after
    checking that no process of the session outlives it."""
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own session: every child it starts is found by sid
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    ck = checkpoint_dir(out)
    try:
        deadline = time.time() + 120
        while len(list(ck.glob("chunk-*.json"))) < n_chunks:
            assert proc.poll() is None, proc.communicate()
            assert time.time() < deadline, "no checkpoint within 120 s"
            time.sleep(0.05)
        # The sweep and its 2 workers (forked from it; from a forkserver if it had threads).
        assert len(_session_processes(proc.pid)) >= 3
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    deadline = time.time() + 10
    while _session_processes(proc.pid) and time.time() < deadline:
        time.sleep(0.1)
    assert _session_processes(proc.pid) == []  # workers, a forkserver, resource tracker: gone
    return proc.returncode, err


def test_sigterm_keeps_the_checkpoint_and_leaves_no_child(tmp_path):
    pytest.importorskip("symhyd.paper.experiment.point")
    out = tmp_path / "t.nc"
    # About 1000 real simulations at f* = 0.001 in chunks of 2: long enough to be killed.
    cmd = [sys.executable, "-m", "symhyd.cli", "sweep", "--dstar", "0.5:11:10"]
    cmd += ["--astar", "0.6:1:10", "--pstar", "0.01:0.07:10", "--freq", "0.001"]
    cmd += ["--workers", "2", "--chunk-size", "2", "--no-progress", "--out", str(out)]
    rc, err = sigterm_after_checkpoints(cmd, out, 2)
    assert rc == 128 + signal.SIGTERM
    assert "terminated" in err and "rerun the same command to resume" in err
    assert "Traceback" not in err
    saved = list(checkpoint_dir(out).glob("chunk-*.json"))
    assert len(saved) >= 2 and not out.exists()
    assert all(json.loads(p.read_text())["columns"]["Dstar"] for p in saved)


def test_sigkill_of_the_sweep_leaves_no_worker_and_the_rerun_resumes(tmp_path):
    """SIGKILL gives the sweep no chance to stop its pool: the workers notice it is gone."""
    out = tmp_path / "k.nc"
    cmd = [sys.executable, "-m", "symhyd.cli", "sweep", "--dstar", "0.5:11:10"]
    cmd += ["--astar", "0.6:1:10", "--pstar", "0.01:0.07:10", "--freq", "0.001"]
    cmd += ["--workers", "2", "--chunk-size", "2", "--no-progress", "--out", str(out)]
    rc, _ = sigterm_after_checkpoints(cmd, out, 2, sig=signal.SIGKILL)
    assert rc == -signal.SIGKILL and not out.exists()
    kept = _checkpointed(out)
    assert len(kept) >= 4
    r = subprocess.run(
        cmd,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert r.returncode == 0, r.stderr
    assert f"reused {len(kept)}" in r.stdout


# ---- 4. A local worker dies (the OOM killer, a stray kill -9) ------------------------------
@pytest.fixture
def fresh_pool():
    # The workers fork from the forkserver, whose environment is the one it started with:
    # start it again after the test has set its variables, and end it after the test.
    from symhyd.experiment.executors import stop_helper_processes

    stop_helper_processes()
    yield
    stop_helper_processes()


def _checkpointed(out) -> set:
    return set().union(*(_checkpointed_points(p) for p in checkpoint_dir(out).glob("chunk-*")))


def test_a_dead_worker_is_replaced_and_its_chunk_runs_again(
    tmp_path, fake_log, monkeypatch, capfd, fresh_pool
):
    monkeypatch.setenv("SYMHYD_FAKE_DIE", str(tmp_path))
    monkeypatch.setenv("SYMHYD_FAKE_DEATHS", "2")
    out = tmp_path / "w.nc"
    ds = run_sweep(
        TINY, out=out, workers=2, chunk_size=1, progress=False, point_function=fake_point
    )
    assert sorted(p.name for p in tmp_path.glob("death-*")) == ["death-0", "death-1"]
    assert "a worker process died; restarting the pool" in capfd.readouterr().err
    # Every point, each with the fake's own numbers (typed there), none lost or doubled.
    assert ds.attrs["computed"] == TINY.size and out.exists()
    for f in ds["freq"].values:
        for D in ds["Dstar"].values:
            for A in ds["Astar"].values:
                for P in ds["Pstar"].values:
                    v = ds["fit_p_plus"].sel(Dstar=D, Astar=A, Pstar=P, freq=f)
                    assert float(v) == 100 - D
    # The points the dead workers held ran again: every point at least once.
    assert set(_read_log(fake_log)) >= {tuple(map(float, t[1:])) for t in TINY.tasks()}


def test_a_worker_that_keeps_dying_ends_the_sweep_with_the_checkpoint_kept(
    tmp_path, fake_log, monkeypatch, fresh_pool
):
    from symhyd.experiment.executors import POOL_RESTARTS, WorkerLost

    monkeypatch.setenv("SYMHYD_FAKE_DIE", str(tmp_path))
    monkeypatch.setenv("SYMHYD_FAKE_DEATHS", "100")
    monkeypatch.setenv("SYMHYD_FAKE_DELAY", "0.02")
    out = tmp_path / "d.nc"
    with pytest.raises(WorkerLost, match=f"died {POOL_RESTARTS + 1} times.*rerunning the same"):
        run_sweep(TINY, out=out, workers=2, chunk_size=1, progress=False, point_function=fake_point)
    # Both workers of a pool may die before it is replaced: at least one death a pool.
    assert len(list(tmp_path.glob("death-*"))) >= POOL_RESTARTS + 1
    assert not out.exists() and checkpoint_dir(out).exists()
    # Without deaths, the rerun resumes: only the points not checkpointed run.
    monkeypatch.delenv("SYMHYD_FAKE_DIE")
    kept = _checkpointed(out)
    fake_log.unlink(missing_ok=True)
    ds = run_sweep(TINY, out=out, workers=1, progress=False, point_function=fake_point)
    assert ds.attrs["reused"] == len(kept) and ds.attrs["computed"] == TINY.size - len(kept)
    assert not set(_read_log(fake_log)) & kept


def test_the_command_line_reports_a_lost_worker_in_one_line(monkeypatch, capsys, tmp_path):
    from symhyd.cli import main
    from symhyd.experiment import executors

    def lost(*a, **k):
        raise executors.WorkerLost("a worker process died 4 times (...)")

    monkeypatch.setattr("symhyd.paper.experiment.sweep.run_sweep", lost)
    assert main(["sweep", "--grid", "small", "--out", str(tmp_path / "x.nc")]) == 1
    err = capsys.readouterr().err
    assert "error: a worker process died 4 times" in err and "Traceback" not in err


# ---- 6. Dask: dying workers, no workers, threaded workers ---------------------------------
def _cluster(distributed, n_workers, **kw):
    return distributed.LocalCluster(
        n_workers=n_workers,
        threads_per_worker=1,
        protocol="tcp",
        host="127.0.0.1",
        scheduler_port=0,
        dashboard_address=None,
        **kw,
    )


def test_dask_worker_death_recomputes_no_checkpointed_chunk(tmp_path, fake_log, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setenv("SYMHYD_FAKE_DELAY", "0.02")
    out = tmp_path / "d.nc"
    ck = checkpoint_dir(out)
    killed = {}

    with _cluster(distributed, 1, processes=True) as cluster:
        nanny = next(iter(cluster.workers.values()))

        def kill_when_half_done():
            # A real death (SIGKILL of the worker process); the nanny starts a new one.
            while len(list(ck.glob("chunk-*.json"))) < 6:
                time.sleep(0.01)
            saved = set()
            for p in ck.glob("chunk-*.json"):
                saved |= _checkpointed_points(p)
            killed["saved"] = saved
            killed["calls"] = len(_read_log(fake_log))
            os.kill(nanny.process.process.pid, signal.SIGKILL)

        t = threading.Thread(target=kill_when_half_done, daemon=True)
        t.start()
        ds = run_sweep(
            TINY,
            out=out,
            scheduler=cluster.scheduler_address,
            chunk_size=3,
            progress=False,
            point_function=fake_point,
        )
        t.join(5)
    assert killed, "the worker was never killed"
    later = set(_read_log(fake_log)[killed["calls"] :])
    assert len(killed["saved"]) >= 18
    assert not (killed["saved"] & later)  # nothing the client had saved ran again
    assert int(ds.sizes["Dstar"] * ds.sizes["Astar"] * ds.sizes["Pstar"] * ds.sizes["freq"]) == 81
    assert ds.attrs["computed"] == 81


def test_dask_without_workers_reports_and_gives_up(tmp_path, fake_log):
    distributed = pytest.importorskip("distributed")
    from symhyd.paper.experiment.sweep import WorkerTimeout

    out = tmp_path / "n.nc"
    messages = []
    with _cluster(distributed, 0, processes=False) as cluster:
        t0 = time.perf_counter()
        with pytest.raises(WorkerTimeout, match=r"no Dask worker.*--scheduler.*rerun the same"):
            run_sweep(
                TINY,
                out=out,
                scheduler=cluster.scheduler_address,
                progress=False,
                point_function=fake_point,
                worker_timeout=2.0,
                log=messages.append,
            )
        assert time.perf_counter() - t0 < 30
    assert any("waiting for a Dask worker" in m and "2 s" in m for m in messages)
    assert not _read_log(fake_log)


def test_dask_threaded_worker_is_warned_about():
    distributed = pytest.importorskip("distributed")
    from test_sweep import _loopback_cluster  # one in-process worker with two threads

    grid = make_grid("small", freq=["10"])
    with _loopback_cluster(distributed) as cluster:
        with pytest.warns(RuntimeWarning, match=r"2 threads.*--nthreads 1"):
            run_sweep(
                grid, scheduler=cluster.scheduler_address, progress=False, point_function=fake_point
            )


# ---- 2 (reproduce). a truncated results.nc is recomputed, not fatal on every rerun --------
def test_reproduce_recomputes_an_unreadable_results_file(tmp_path, fake_log):
    from symhyd.report.reproduce import sweep_or_recompute

    out = tmp_path / "results.nc"
    grid = make_grid("small", freq=["10"])
    kw = {"workers": 1, "progress": False, "point_function": fake_point}
    sweep_or_recompute(grid, SweepSettings(), out, log=lambda m: None, **kw)
    data = out.read_bytes()
    out.write_bytes(data[: len(data) // 3])  # truncated, as by a full disk
    messages = []
    ds = sweep_or_recompute(grid, SweepSettings(), out, log=messages.append, **kw)
    assert ds.attrs["computed"] == 27
    assert open_results(out).sizes["Dstar"] == 3
    assert out.with_name("results.nc.unreadable").stat().st_size == len(data) // 3
    assert any("unreadable" in m and "recomputing" in m for m in messages)
