"""Benchmark: the paper sweep at scale on a Dask LocalCluster, with checkpoints.

For each grid size n (default 11 and 41), the paper's (D*, A*, P*) box on an n x n x n
grid at the paper's 8 frequencies (41^3 x 8 = 551,368 experiments) runs through
:func:`symhyd.paper.experiment.sweep.run_sweep` with ``scheduler=`` the address of a fresh
``distributed.LocalCluster`` (``--workers`` worker processes, one thread each, on
loopback) and ``out=`` a NetCDF file in ``--dir``, so every finished chunk is
checkpointed in ``<out>.partial/``. It prints, per size:

* the start-up, timed on its own: this process's dataset and NetCDF imports, the
  cluster's start and each worker's one-time set-up of the chunk path (symbolic
  derivations, the compiled library);
* the wall time of ``run_sweep`` (dataset assembly, NetCDF write and checkpoint clean-up
  included) and the **cost per experiment** [core-ms], (start-up + wall) x workers /
  experiments computed (``cost_per_experiment_<n>``), and without the start-up, wall x
  workers / experiments (``cost_per_experiment_excluding_startup_<n>``); the workers'
  CPU time per experiment after their set-up (robust to other load);
* the cluster runs with :data:`BATCH_DASK_CONFIG` (distributed's profiler off, its
  in-memory logs short: ``--dask-defaults`` keeps distributed's own settings);
* the peak resident memory of the parent (which also hosts the LocalCluster's scheduler)
  and of each worker, sampled with psutil during the run, and each worker's ``ru_maxrss``;
  the workers' RSS at ~10 % of the run beside their peak (flat memory: no growth);
* the size of the output file and of the checkpoint directory at mid-run;
* the steps per experiment and the cost per integrator step: the grids' mix of points
  differs (the box's expensive faces, such as P* = 1.4e-5, are 1/n of an n^3 grid), so
  the cost per experiment of a larger grid is lower for a reason that is not the
  machinery (``cost_per_step_ratio_excluding_startup_<big>_over_<small>``);
* where the small grid is every k-th point of the big one (11 in 41), the cost of the
  same experiments: the small grid's points inside the big run, by the per-point CPU
  time both files hold, over the small run (``cost_ratio_same_experiments_<big>_over_
  <small>``, with a check that they took the same steps): the cost per experiment with
  the mix of points held fixed.

Every size but the largest runs ``--small-repeats`` times (default 3), each in a
subfolder ``rep<k>``, and the median run counts: a small grid runs for seconds, where a
shared host's drift decides its cost.

The last lines are ``cost_ratio_excluding_startup_<big>_over_<small>=<x>`` and
``cost_ratio_<big>_over_<small>=<x>`` (start-up included; target: within 10 % of 1).

Resumable: ``--dir`` (default ``/tmp/symhyd-bench-scale``) keeps the checkpoints, so a run
that was killed continues where it stopped when the same command is rerun (its cost is
then over the part computed in that run, the cheaper chunks: the chunks run most
expensive first, so it is marked ``resumed``). A finished size is not rerun: its record
(``scale_<n>.json``) is printed again. ``--fresh`` starts afresh.

Usage::

    python benchmarks/bench_scale.py                  # 11^3 and 41^3 (many minutes on 2 cores)
    python benchmarks/bench_scale.py --sizes 11 21    # a quicker check
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import signal
import sys
import threading
import time
from pathlib import Path

#: Paper ranges (Section IV-B) of the three groups, as LO:HI for ``make_grid``.
RANGES = {"Dstar": "0.0006:11.2006", "Astar": "0.5:1", "Pstar": "1.4e-05:0.070014"}
#: A cheap point (f* = 10) that each worker runs before the timing: library load, caches.
WARM_POINT = (1.0, 0.9, 0.035, 10.0)
MB = 1024.0 * 1024.0
#: Dask settings for a long batch of small tasks (``--dask-defaults``: distributed's own).
#: A worker's statistical profiler keeps a tree a second, and its logs keep up to 10,000
#: (admin) and 1,000 (low-level: transitions, stimuli) entries: bounded histories that
#: fill while the tasks run, and that a batch sweep never reads. Measured on one worker
#: over 600 chunks of 64 points (bench_worker_memory): +2.9 MB after the first tenth with
#: the defaults, +0.8 MB with these, +0.4 MB for the same chunks in one process.
BATCH_DASK_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.log-length": 10,
    "distributed.admin.low-level-log-length": 10,
    "distributed.admin.system-monitor.log-length": 10,
}


class RssSampler:
    """Peak and latest resident memory of some processes, sampled in a daemon thread."""

    def __init__(self, pids: dict[str, int], period: float = 0.25):
        import psutil

        self.procs = {name: psutil.Process(pid) for name, pid in pids.items()}
        self.peak = dict.fromkeys(self.procs, 0)
        self.latest = dict.fromkeys(self.procs, 0)
        self.period = period
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rss-sampler", daemon=True)

    def sample(self) -> None:
        for name, proc in self.procs.items():
            try:
                rss = proc.memory_info().rss
            except Exception:  # a process that ended: keep its last values
                continue
            self.latest[name] = rss
            self.peak[name] = max(self.peak[name], rss)

    def _run(self) -> None:
        while not self._stop.wait(self.period):
            self.sample()

    def __enter__(self) -> RssSampler:
        self.sample()
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()
        self.sample()


def cpu_seconds(pids) -> float:
    """User + system CPU seconds of these processes so far."""
    import psutil

    total = 0.0
    for pid in pids:
        t = psutil.Process(pid).cpu_times()
        total += t.user + t.system
    return total


def dir_size(path: Path) -> int:
    try:
        return sum(e.stat().st_size for e in os.scandir(path) if e.is_file())
    except OSError:
        return 0


def steal_counters():
    # (steal, total) CPU jiffies since boot: time the hypervisor gave other tenants.
    try:
        with open("/proc/stat") as fh:
            f = [int(v) for v in fh.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    return (f[7] if len(f) > 7 else 0), sum(f[:8])


def steal_percent(a, b) -> str:
    if a is None or b is None or b[1] <= a[1]:
        return "n/a"
    return f"{100.0 * (b[0] - a[0]) / (b[1] - a[1]):.1f} %"


def same_experiments_ratio(small: dict, big: dict) -> tuple[float, bool] | None:
    """The small grid's experiments inside the big run: their CPU time there (the files'
    per-point ``cpu_time``) over their CPU time in the small run, and whether they took
    the same steps. None when the small grid is not every k-th point of the big one
    (11 in 41: every 4th)."""
    import numpy as np
    import xarray as xr

    na, nb = small["n"], big["n"]
    if na < 2 or (nb - 1) % (na - 1) or "out" not in small or "out" not in big:
        return None
    every = slice(None, None, (nb - 1) // (na - 1))
    with xr.open_dataset(small["out"]) as a, xr.open_dataset(big["out"]) as b:
        sub = b.isel({axis: every for axis in RANGES})
        if any(not np.allclose(sub[c].values, a[c].values, rtol=1e-12) for c in a.coords):
            return None
        ratio = float(sub["cpu_time"].sum()) / float(a["cpu_time"].sum())
        return ratio, bool(np.array_equal(sub["steps"].values, a["steps"].values))


def size_grid(n: int):
    from symhyd.experiment.grid import make_grid

    return make_grid("paper", **{a: f"{r}:{n}" for a, r in RANGES.items()})


def run_size(
    n: int,
    workers: int,
    folder: Path,
    say,
    chunk_size: int | None = None,
    dask_config: dict | None = None,
) -> dict:
    """Run the n^3 x 8 sweep on a fresh LocalCluster; return its record."""
    import psutil
    from distributed import Client, LocalCluster

    from symhyd.paper.experiment.point import run_point
    from symhyd.paper.experiment.settings import SweepSettings
    from symhyd.paper.experiment.sweep import _chunk_source, checkpoint_dir, run_sweep

    grid = size_grid(n)
    out = folder / f"scale_{n}.nc"
    record_path = folder / f"scale_{n}.json"
    if out.exists() and record_path.exists():
        rec = json.loads(record_path.read_text())
        rec["from_earlier_run"] = True
        rec["out"] = str(out)
        if "steps" not in rec and "wall_s" in rec:  # a record from before the step count
            import xarray as xr

            with xr.open_dataset(out) as ds:
                rec["steps"] = int(ds["steps"].sum())
            rec["cost_excl_startup_core_us_per_step"] = (
                1e6 * rec["wall_s"] * rec["workers"] / rec["steps"]
            )
        return rec
    if out.exists():
        # Finished, but killed before its record was written: nothing left to time.
        say(f"# {out} is complete but has no record ({record_path.name}); computing it again")
        out.unlink()
    partial = checkpoint_dir(out)
    resumed = partial.exists()
    load_before = os.getloadavg()
    say(
        f"# {n}^3 x {len(grid.freq)} = {grid.size:,} experiments on a LocalCluster of "
        f"{workers} worker processes x 1 thread; out {out}"
        + ("; resuming from checkpoints" if resumed else "")
        + f"; load average {load_before[0]:.2f}"
    )
    # The start-up, timed on its own (the same for every size): this process's imports of
    # the dataset and the NetCDF file (paid by the first size only, so done here for both),
    # the cluster's start, and each worker's one-time set-up of the chunk path (the
    # model's symbolic derivations and the compiled library, ~3 s of CPU a worker).
    t_start = time.perf_counter()
    _dataset_imports()
    t_imports = time.perf_counter()
    import dask

    with (
        dask.config.set(dask_config or {}),
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=40,
        ) as cluster,
        Client(cluster, set_as_default=False) as client,
    ):
        address = cluster.scheduler_address
        client.wait_for_workers(workers, timeout=120)
        t_cluster = time.perf_counter()
        # Load the compiled library and the symbolic caches in every worker, as the
        # chunks use them (run_point alone does not set up the chunk path).
        client.run(run_point, *WARM_POINT)
        client.run(_chunk_source(run_point).warm_up, SweepSettings().point_kwargs())
        t_warm = time.perf_counter()
        pids = client.run(os.getpid)
        names = {f"worker{i}": pid for i, pid in enumerate(sorted(pids.values()))}
        names["parent"] = os.getpid()
        worker_pids = [pid for k, pid in names.items() if k != "parent"]

        state = {"chunks": 0, "last": 0.0, "mid_ckpt": None, "rss10": None, "first": None}
        t0 = time.perf_counter()

        def on_chunk(done: int, total: int) -> None:
            now = time.perf_counter()
            state["chunks"] += 1
            if state["first"] is None:
                state["first"] = done  # reused + the first chunk
            frac = done / total
            if state["rss10"] is None and frac >= 0.1:
                sampler.sample()
                state["rss10"] = {k: v for k, v in sampler.latest.items() if k != "parent"}
            if state["mid_ckpt"] is None and frac >= 0.5:
                state["mid_ckpt"] = dir_size(partial)
            if now - state["last"] >= 30.0 or done == total:
                state["last"] = now
                el = now - t0
                rate = max(done - (state["first"] or 0), 1) / max(el, 1e-9)
                eta = (total - done) / rate
                rss = ", ".join(f"{k} {v / MB:.0f}" for k, v in sampler.latest.items())
                say(
                    f"  {done:,}/{total:,} ({100 * frac:.1f} %) {el:.0f} s, "
                    f"{rate:.0f} exp/s, ETA {eta:.0f} s; RSS MB: {rss}"
                )

        steal0 = steal_counters()
        cpu0 = cpu_seconds(worker_pids)
        pcpu0 = cpu_seconds([os.getpid()])
        with RssSampler(names) as sampler:
            t0 = time.perf_counter()
            ds = run_sweep(
                grid,
                out=out,
                scheduler=address,
                progress=False,
                on_chunk=on_chunk,
                chunk_size=chunk_size,
            )
            wall = time.perf_counter() - t0
        cpu = cpu_seconds(worker_pids) - cpu0
        pcpu = cpu_seconds([os.getpid()]) - pcpu0
        steal = steal_percent(steal0, steal_counters())
        maxrss = client.run(lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
    computed = int(ds.attrs["computed"])
    rec = {
        "n": n,
        "out": str(out),
        "experiments": grid.size,
        "computed": computed,
        "dask_config": "defaults" if not dask_config else "batch",
        "resumed": resumed or computed < grid.size,
        "workers": workers,
        "chunks": state["chunks"],
        "wall_s": wall,
        "startup_s": {
            "imports": t_imports - t_start,
            "cluster": t_cluster - t_imports,
            "workers_setup": t_warm - t_cluster,
        },
        "chunk_phase_s": float(ds.attrs["elapsed_s"]),
        "cost_core_ms": 1e3 * (wall + t_warm - t_start) * workers / max(computed, 1),
        "cost_excl_startup_core_ms": 1e3 * wall * workers / max(computed, 1),
        "worker_cpu_ms": 1e3 * cpu / max(computed, 1),
        # The grid's mix of points sets the steps an experiment takes (the paper box's
        # expensive faces, such as P* = 1.4e-5, are 1/n of an n^3 grid): the cost per
        # integrator step does not depend on it.
        "steps": int(ds["steps"].sum()),
        "cost_excl_startup_core_us_per_step": 1e6 * wall * workers / max(int(ds["steps"].sum()), 1),
        "parent_cpu_ms": 1e3 * pcpu / max(computed, 1),
        "parent_peak_mb": sampler.peak["parent"] / MB,
        "parent_ru_maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "worker_peak_mb": [sampler.peak[k] / MB for k in names if k != "parent"],
        "worker_rss10_mb": [v / MB for v in (state["rss10"] or {}).values()],
        "worker_ru_maxrss_mb": sorted(v / 1024.0 for v in maxrss.values()),
        "file_mb": out.stat().st_size / MB,
        "checkpoint_mid_mb": (state["mid_ckpt"] or 0) / MB,
        "load_before": load_before[0],
        "load_after": os.getloadavg()[0],
        "steal": steal,
        "from_earlier_run": False,
    }
    del psutil
    record_path.write_text(json.dumps(rec, indent=1))
    return rec


def _dataset_imports() -> None:
    # What run_sweep's first dataset and NetCDF file import (xarray, its duck-array probes,
    # netCDF4, distributed): once a process, so the first size would pay them alone.
    from symhyd.experiment.grid import SweepGrid
    from symhyd.experiment.store import GridResults
    from symhyd.paper.experiment.sweep import _dataset

    one = SweepGrid((1.0,), (1.0,), (1.0,), (1.0,))
    _dataset(one, GridResults(one), {})
    import netCDF4  # noqa: F401


def _noop(x):
    return x


def client_costs(say) -> None:
    """The client's work per experiment (o_p) and a bare Dask task's (docs/performance.md)."""
    import tempfile

    import numpy as np
    import psutil
    from distributed import Client, LocalCluster
    from distributed import wait as dask_wait

    from symhyd.experiment.store import (
        ChunkRecords,
        GridResults,
        _Checkpoint,
        write_results,
    )
    from symhyd.paper.experiment.sweep import _dataset

    me = psutil.Process()

    def cpu() -> float:
        t = me.cpu_times()
        return t.user + t.system

    grid = size_grid(41)
    results = GridResults(grid)
    with tempfile.TemporaryDirectory() as tmp:
        ck = _Checkpoint(Path(tmp) / "x.nc", "key", {})
        ck.create()
        k, n = 2048, 40
        one = np.ones(k)
        chunk = ChunkRecords.from_columns(
            {"flat": np.arange(k), **dict.fromkeys(("Dstar", "Astar", "Pstar", "freq"), one)}
        )
        c0 = cpu()
        for _ in range(n):
            ck.save(chunk)
            results.put(chunk)
        store_us = 1e6 * (cpu() - c0) / (n * k)
        results.done[:] = True
        c0 = cpu()
        write_results(_dataset(grid, results, {}), Path(tmp) / "x.nc")
        write_us = 1e6 * (cpu() - c0) / grid.size
        c0 = cpu()
        list(grid.tasks())
        tasks_us = 1e6 * (cpu() - c0) / grid.size
    say(
        f"client per experiment: checkpoint + store {store_us:.1f} us (2,048-point chunks), "
        f"dataset + NetCDF {write_us:.1f} us (41^3 grid), task list {tasks_us:.1f} us: "
        f"o_p={store_us + write_us + tasks_us:.1f} us"
    )
    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=40,
        ) as cluster,
        Client(cluster, set_as_default=False) as client,
    ):
        client.run(os.getpid)
        todo, running, m = list(range(600)), set(), 600
        c0 = cpu()
        while todo or running:
            while todo and len(running) < 6:
                running.add(client.submit(_noop, todo.pop(), pure=False))
            with client.as_current():
                done, _ = dask_wait(list(running), return_when="FIRST_COMPLETED")
            for fut in done:
                running.discard(fut)
                fut.result()
                fut.release()
        say(f"a trivial Dask task: {1e3 * (cpu() - c0) / m:.1f} ms of this process's CPU")


def report(rec: dict, say) -> None:
    n = rec["n"]
    tag = " (record of an earlier run)" if rec.get("from_earlier_run") else ""
    part = (
        f", resumed: {rec['computed']:,} computed in this run (the cheaper chunks)"
        if rec["resumed"]
        else ""
    )
    config = rec.get("dask_config", "defaults")
    say(f"## {n}^3 x 8 = {rec['experiments']:,} experiments{tag}{part}; Dask settings: {config}")
    say(
        f"wall_s_{n}={rec['wall_s']:.1f} ({rec['workers']} workers; load average "
        f"{rec['load_before']:.2f} before, {rec['load_after']:.2f} after; CPU steal {rec['steal']})"
    )
    st = rec.get("startup_s")
    if st is not None:
        say(
            f"startup_s_{n}={sum(st.values()):.1f} (this process's dataset/NetCDF imports "
            f"{st['imports']:.1f} s, the LocalCluster {st['cluster']:.1f} s, the workers' "
            f"one-time set-up of the chunk path {st['workers_setup']:.1f} s); run_sweep "
            f"{rec['wall_s']:.1f} s, of it the chunk phase {rec['chunk_phase_s']:.1f} s"
        )
        say(
            f"cost_per_experiment_{n}={rec['cost_core_ms']:.3f} core-ms ((start-up + "
            f"run_sweep wall) x workers / experiments)"
        )
        say(
            f"cost_per_experiment_excluding_startup_{n}={rec['cost_excl_startup_core_ms']:.3f} "
            f"core-ms (run_sweep wall x workers / experiments, workers set up before)"
        )
        if "steps" in rec:
            say(
                f"{rec['steps'] / rec['experiments']:.0f} steps per experiment; "
                f"{rec['cost_excl_startup_core_us_per_step']:.3f} core-us per step without the "
                "start-up"
            )
    else:  # a record of the earlier script: run_sweep's wall only
        say(f"cost_per_experiment_{n}={rec['cost_core_ms']:.3f} core-ms (run_sweep only)")
    say(
        f"workers' CPU {rec['worker_cpu_ms']:.3f} ms, parent's CPU "
        f"{rec['parent_cpu_ms']:.3f} ms per experiment; {rec['chunks']} chunks"
    )
    w = ", ".join(f"{v:.0f}" for v in rec["worker_peak_mb"])
    w10 = ", ".join(f"{v:.0f}" for v in rec["worker_rss10_mb"])
    wmax = ", ".join(f"{v:.0f}" for v in rec["worker_ru_maxrss_mb"])
    say(
        f"peak_rss_parent_mb_{n}={rec['parent_peak_mb']:.0f} (parent + scheduler; ru_maxrss "
        f"{rec['parent_ru_maxrss_mb']:.0f})"
    )
    say(f"peak_rss_workers_mb_{n}=[{w}] (at 10 % of the run: [{w10}]; ru_maxrss [{wmax}])")
    say(
        f"output_file_mb_{n}={rec['file_mb']:.2f} ({rec['file_mb'] * MB / rec['experiments']:.1f} "
        f"B per experiment); checkpoint dir at mid-run {rec['checkpoint_mid_mb']:.1f} MB"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--sizes", type=int, nargs="+", default=[11, 41], help="grid points per axis")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    ap.add_argument("--dir", type=Path, default=Path("/tmp/symhyd-bench-scale"))
    ap.add_argument(
        "--chunk-size", type=int, default=None, help="points per task (default: run_sweep's)"
    )
    ap.add_argument(
        "--client-costs",
        action="store_true",
        help="only time the client's work per experiment and a trivial Dask task",
    )
    ap.add_argument("--fresh", action="store_true", help="discard earlier runs and checkpoints")
    ap.add_argument(
        "--dask-defaults",
        action="store_true",
        help="run the cluster with distributed's own settings (default: BATCH_DASK_CONFIG)",
    )
    ap.add_argument(
        "--small-repeats",
        type=int,
        default=3,
        help="runs of each size but the largest; the median counts (default 3)",
    )
    args = ap.parse_args(argv)
    # SIGTERM as Ctrl-C: the cluster shuts down, the checkpoints stay for a rerun.
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    if args.fresh:
        shutil.rmtree(args.dir, ignore_errors=True)
    args.dir.mkdir(parents=True, exist_ok=True)

    def say(msg: str) -> None:
        print(msg, flush=True)

    import platform

    cpu = "?"
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    say(f"# {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}")
    if args.client_costs:
        client_costs(say)
        return 0
    records = []
    for k, n in enumerate(args.sizes):
        # A small grid runs in seconds, where a shared host's drift (a busy neighbour on
        # the same core: 1.45x the step time) decides its cost; it runs several times and
        # the median counts. The largest runs once (minutes: the drift averages out).
        reps = 1 if k == len(args.sizes) - 1 else max(1, args.small_repeats)
        runs = [
            run_size(n, args.workers, args.dir / f"rep{r}" if reps > 1 else args.dir, say,
                     args.chunk_size, None if args.dask_defaults else BATCH_DASK_CONFIG)
            for r in range(reps)
        ]  # fmt: skip
        runs.sort(key=lambda r: r["cost_excl_startup_core_ms"])
        rec = runs[len(runs) // 2]
        if reps > 1:
            say(
                f"# {n}^3: {reps} runs, cost per experiment without the start-up "
                + ", ".join(f"{r['cost_excl_startup_core_ms']:.3f}" for r in runs)
                + " core-ms; the median run:"
            )
        report(rec, say)
        records.append(rec)
    if len(records) >= 2:
        a, b = records[0], records[-1]
        say(
            f"workers' CPU per experiment {b['n']}^3 / {a['n']}^3: "
            f"{b['worker_cpu_ms'] / a['worker_cpu_ms']:.3f}"
        )
        if "steps" in a and "steps" in b:
            say(
                f"steps per experiment {b['n']}^3 / {a['n']}^3: "
                f"{b['steps'] / b['experiments'] / (a['steps'] / a['experiments']):.3f} "
                "(the grids' mix of points)"
            )
            say(
                f"cost_per_step_ratio_excluding_startup_{b['n']}_over_{a['n']}="
                f"{b['cost_excl_startup_core_us_per_step'] / a['cost_excl_startup_core_us_per_step']:.3f}"
            )
        same = same_experiments_ratio(a, b)
        if same is not None:
            say(
                f"cost_ratio_same_experiments_{b['n']}_over_{a['n']}={same[0]:.3f} (the "
                f"{a['experiments']:,} experiments of the {a['n']}^3 grid inside the "
                f"{b['n']}^3 run, by their CPU time in the files, over the {a['n']}^3 run's "
                f"median repeat; the same steps: {'yes' if same[1] else 'NO'})"
            )
        if "cost_excl_startup_core_ms" in a and "cost_excl_startup_core_ms" in b:
            say(
                f"cost_ratio_excluding_startup_{b['n']}_over_{a['n']}="
                f"{b['cost_excl_startup_core_ms'] / a['cost_excl_startup_core_ms']:.3f}"
            )
        say(f"cost_ratio_{b['n']}_over_{a['n']}={b['cost_core_ms'] / a['cost_core_ms']:.3f}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    sys.exit(main())
