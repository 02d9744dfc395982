"""Benchmark: the full paper sweep (Section IV, Table I) and a scipy odeint baseline.

Runs, in one process:

0. the paper sweep through the chunk-level C entry point (:func:`symhyd.paper.experiment.chunk.run_chunk`:
   one C call per chunk of points, the whole experiment in C) on ``--workers`` processes
   (default 2), twice: on a bare process pool forked from this warm process, with
   run_sweep's own chunks (``chunked_pool_wall_s``, the step and grid counts), and
   through :func:`~symhyd.paper.experiment.sweep.run_sweep`, whose workers call run_chunk once
   per chunk (``sweep_wall_s``, what ``symhyd sweep`` and ``reproduce`` pay; the ratio
   of the two is the machinery's cost: worker start-up, records, the dataset,
   ``overhead_over_bare_pool``); its ratio to a floor *measured in the same run*
   (:func:`sweep_floor.measured_floor_costs`: the model's C step timed in a tight loop on this host
   times the sweep's step count, plus the measured cost per grid point times its grid
   points, over the workers: ``wall_over_floor``; timed with all the workers computing at
   once, the sweep's occupancy, just before and just after each timed run, which is
   priced at their mean, since a shared host's speed drifts; the costs are sustained, the
   loops' total time over their steps, and ``wall_over_burst_floor`` prices the run at
   the fastest loop instead, see :mod:`sweep_floor`). Both run ``--repeats`` times
   (default 3; run_sweep each time on a fresh pool, so its start counts) and the ratios
   are the medians, each run listed: on a shared host the same pool's wall time moved by
   1.5x between consecutive runs. The process's one-time imports (the sweep module, the
   dataset's xarray with the dask and pint it probes for) are paid before the timing and
   printed on their own. Then the full check against
   the reference, the
   original-representation sweep (physical θ in SI units on the *general* model
   functions, in the same C loop; Theorem 1 says both give the same experiment):
   existence and escape faces identical, escape times within 1e-6 relative, FITs within
   0.05 points (tests/test_chunk.py also checks a sample against CVODES);
1. the paper sweep (per-point ``run_point``), 11^3 points x 8 frequencies = 10,648 nominal simulations plus the
   linearized model and FIT, on all cores; wall time and per-frequency times (sum of
   per-point wall times) beside the paper's Table I (20-sim: 15710 s proposed, 31455 s
   original), optionally also in the original representation;
2. a profile of the low frequencies f* = 0.001 and 0.002 (t* up to 5000, lightly damped
   ringing), which dominate the cost: steps, RHS evaluations, time per point, and the
   top functions by cumulative time;
3. a fixed subset of 64 points (8 per frequency, seeded) through the toolkit (serial) and
   through scipy's odeint (LSODA, compiled) with a plain Python right-hand side of
   equations (3)(4) and of the linearized model, FIT on the same uniform grid (the
   baseline of ``bench_point.py``).

The last line is ``speedup_vs_scipy=<x>``: total odeint time / total toolkit time on the
64 points (what a sweep of them costs). The machine may be shared: compare ratios of one run.

Usage::

    python benchmarks/bench_sweep.py                 # everything (paper grid, both representations)
    python benchmarks/bench_sweep.py --no-original   # proposed representation only
    python benchmarks/bench_sweep.py --grid small    # quick check of the script
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import sys
import time
from pathlib import Path

# One BLAS thread in this process too (the sweep's workers set it themselves): the
# matrices are 4x4..6x6, and threads only spin on a shared 2-core machine.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

# The odeint baseline (plain Python RHS of (3)(4) and (12), FIT on the same grid) is the
# one of the per-point benchmark, so both benchmarks compare against the same thing.
from bench_point import baseline_odeint, grid_points  # noqa: E402
from sweep_floor import FloorCosts, floor_estimate, measured_floor_costs  # noqa: E402

from symhyd.experiment.compiled_experiment import LANES  # noqa: E402
from symhyd.experiment.grid import SweepGrid, paper_grid, small_grid  # noqa: E402
from symhyd.paper.experiment.sweep import (  # noqa: E402
    PAPER_TABLE_I,
    SweepSettings,
    _prefetch_dataset_imports,
    compare_representations,
    format_table_one,
    run_sweep,
    table_one,
)

PAPER_TOTAL_PROPOSED = 15710.0
PAPER_TOTAL_ORIGINAL = 31455.0


def pool_startup(workers: int) -> tuple[float, str]:
    """Wall time [s] of run_sweep on a fresh pool for two cheap one-point chunks.

    What a sweep pays before its workers compute: the one-time set-up and the workers'
    fork (from this process, when it is single-threaded; else a forkserver's start and
    imports, and the set-up run there), two f* = 10
    points and a two-point dataset (its imports are already paid in this process). The
    pool of the run measured before is stopped first, so this one starts from nothing.
    """
    from symhyd.experiment.executors import stop_helper_processes

    stop_helper_processes()
    tiny = SweepGrid((1.0,), (0.9,), (0.035, 0.07), (10.0,))
    t0 = time.perf_counter()
    run_sweep(tiny, workers=workers, progress=False, chunk_size=1)
    wall = time.perf_counter() - t0
    start = started_by(workers)
    stop_helper_processes()
    return wall, start


def started_by(workers: int) -> str:
    """How the workers of the kept pool of ``workers`` were started: fork (from this
    process) or forkserver."""
    from symhyd.experiment import executors

    pool = executors._POOLS.get(workers)
    return pool._mp_context.get_start_method() if pool is not None else "none"


def import_seconds(module: str) -> float:
    """Wall time [s] of ``import <module>`` in a new interpreter, less that of an empty one
    (the best of three)."""
    import subprocess

    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}

    def best(code: str) -> float:
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], env=env, check=True)
            times.append(time.perf_counter() - t0)
        return min(times)

    return best(f"import {module}") - best("pass")


def cpu_counters() -> tuple[int, int] | None:
    """(steal, total) CPU jiffies of this machine since boot, or None off Linux.

    Steal time is what the hypervisor gave other tenants while this VM wanted the CPU:
    the difference between a quiet machine and a contended one, which the load average
    (this VM's own queue) does not show.
    """
    try:
        with open("/proc/stat") as fh:
            fields = [int(v) for v in fh.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    return (fields[7] if len(fields) > 7 else 0), sum(fields[:8])


def steal_percent(before, after) -> str:
    """Steal time between two :func:`cpu_counters` readings, as text."""
    if before is None or after is None or after[1] <= before[1]:
        return "n/a"
    return f"{100.0 * (after[0] - before[0]) / (after[1] - before[1]):.1f} %"


def family_cpu() -> tuple[float, float]:
    """(this process's, its descendants') CPU seconds so far: reaped children and live ones.

    The workers of run_sweep's pool are alive when it returns (the pool is kept), children
    or (forked by a forkserver) grandchildren: they are read one by one.
    """
    import psutil

    me = psutil.Process()
    t = me.cpu_times()
    kids = t.children_user + t.children_system
    for child in me.children(recursive=True):
        try:
            c = child.cpu_times()
        except psutil.Error:  # ended meanwhile
            continue
        kids += c.user + c.system
    return t.user + t.system, kids


def _chunk_worker(points):
    from symhyd.paper.experiment.chunk import run_chunk

    # The simulator's default tolerances, the closed boundary, the paper's test signal.
    r = run_chunk(points, amplitude=0.01, periods=5.0)
    reasons = [r.escape_reason(i) or "" for i in range(len(points))]
    return r.exists, r.escape_time, reasons, r.fit, r.steps, r.n_fit


def chunked_sweep(grid, workers: int, chunk_size: int | None = None):
    """The grid through run_chunk on a process pool: arrays in AXES order and the wall time.

    ``chunk_size=None``: run_sweep's own chunks (about equal expected cost, the most
    expensive first), so that this pool and run_sweep differ only in their machinery;
    a number: interleaved chunks of that size (each gets all frequencies).
    """
    import multiprocessing as mp

    from symhyd.paper.experiment.sweep import _chunks

    axes = [np.asarray(getattr(grid, a)) for a in ("Dstar", "Astar", "Pstar", "freq")]
    mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 4)
    n = len(mesh)
    if chunk_size is None:
        # grid.tasks() numbers the points in the same (C, AXES) order as mesh.
        order = [np.array([t[0] for t in c]) for c in _chunks(list(grid.tasks()), None, workers)]
    else:
        n_chunks = max(1, n // chunk_size)
        order = [np.arange(k, n, n_chunks) for k in range(n_chunks)]
    import resource

    ctx = mp.get_context("fork")
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    with ctx.Pool(workers) as pool:
        outs = pool.map(_chunk_worker, [mesh[o] for o in order], chunksize=1)
    wall = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU seconds of the workers: on a shared machine the wall time also counts waiting.
    cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    exists = np.zeros(n, dtype=bool)
    te = np.full(n, np.nan)
    reason = np.empty(n, dtype=object)
    fit = np.full((n, 4), np.nan)
    steps = grid_pts = 0
    for o, (ex, t_e, rs, ft, st, nf) in zip(order, outs, strict=True):
        exists[o], te[o], fit[o] = ex, t_e, ft
        reason[o] = rs
        steps += int(st.sum())
        grid_pts += int(nf.sum())
    shape = tuple(len(a) for a in axes)
    return {
        "wall": wall,
        "cpu": cpu,
        "exists": exists.reshape(shape),
        "escape_time": te.reshape(shape),
        "escape_reason": reason.reshape(shape),
        "fit": fit.reshape(shape + (4,)),
        "steps": steps,
        "grid_points": grid_pts,
    }


def timed_pair(grid, args, before) -> dict:
    """The bare pool and then run_sweep on a fresh pool, each priced at the floor measured
    just before and just after it (``before``: the floor costs measured last), with their
    wall and CPU times and the host's steal."""
    from symhyd.experiment.executors import stop_helper_processes

    c0 = cpu_counters()
    ch = chunked_sweep(grid, args.workers, args.chunk_size)
    pool_steal = steal_percent(c0, cpu_counters())
    between = measured_floor_costs(args.workers)
    # The real sweep (what `symhyd sweep` / `reproduce` run): run_sweep, whose workers
    # call run_chunk once per chunk in this representation, with its executors, records
    # and progress; no --out, so no checkpoint files. A fresh pool: its start counts.
    stop_helper_processes()
    c0, f0 = cpu_counters(), family_cpu()
    t0 = time.perf_counter()
    ds = run_sweep(grid, workers=args.workers, progress=False)
    wall = time.perf_counter() - t0
    f1 = family_cpu()
    start = started_by(args.workers)
    steal = steal_percent(c0, cpu_counters())
    after = measured_floor_costs(args.workers)

    def floor_of(c0, c1, burst=False):
        costs = FloorCosts.mean([c0, c1])
        return floor_estimate(ch["steps"], ch["grid_points"], args.workers, costs, burst)

    return {
        "ch": ch,
        "ds": ds,
        "wall": wall,
        "before": before,
        "between": between,
        "after": after,
        "pool_floor": floor_of(before, between),
        "sweep_floor": floor_of(between, after),
        "sweep_floor_burst": floor_of(between, after, burst=True),
        "pool_steal": pool_steal,
        "steal": steal,
        "cpu_parent": f1[0] - f0[0],
        "cpu_workers": f1[1] - f0[1],
        "start": start,
    }


def costs_text(c0, c1) -> str:
    """The floor's costs measured before (c0) and after (c1) a run, as text."""
    c = FloorCosts.mean([c0, c1])
    return (
        f"{c.step * 1e9:.0f} ns/step ({c0.step * 1e9:.0f} before, {c1.step * 1e9:.0f} after; "
        f"the fastest loop {c.step_burst * 1e9:.0f}), {c.grid * 1e9:.1f} ns/grid point"
    )


def check_against(ch, ref) -> dict:
    """The issue-14 acceptance of chunked results ``ch`` against a reference sweep ``ref``."""
    ex_ref = ref["exists"].values.astype(bool)
    reason_ref = ref["escape_reason"].values.astype(str)
    te_ref = ref["escape_time"].values
    same_ex = int(np.sum(ch["exists"] != ex_ref))
    same_face = int(np.sum(ch["escape_reason"].astype(str) != reason_ref))
    both = np.isfinite(te_ref) & np.isfinite(ch["escape_time"])
    te_rel = float(np.max(np.abs(ch["escape_time"][both] - te_ref[both]) / te_ref[both]))
    dfit = 0.0
    for k, var in enumerate(("fit_p_plus", "fit_p_minus", "fit_force", "fit_s")):
        d = np.abs(ch["fit"][..., k] - ref[var].values)
        d = d[np.isfinite(d)]
        dfit = max(dfit, float(d.max()) if d.size else 0.0)
    ok = same_ex == 0 and same_face == 0 and te_rel <= 1e-6 and dfit <= 0.05
    return {
        "existence_mismatches": same_ex,
        "face_mismatches": same_face,
        "max_te_rel": te_rel,
        "max_fit_diff": dfit,
        "ok": ok,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--grid", choices=("paper", "small"), default="paper")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--repeats",
        type=int,
        default=3,
        help="timed pairs of the bare pool and run_sweep (the ratios are their medians)",
    )
    ap.add_argument(
        "--chunk-size",
        type=int,
        default=None,
        help="points per C call on the bare pool (default: run_sweep's chunks)",
    )
    ap.add_argument(
        "--only-chunked", action="store_true", help="only the chunked sweep and its full check"
    )
    ap.add_argument(
        "--no-original", action="store_true", help="skip the original-representation sweep"
    )
    ap.add_argument(
        "--no-sweep", action="store_true", help="only the profile and the odeint comparison"
    )
    ap.add_argument(
        "--profile-points", type=int, default=12, help="points per low frequency to profile"
    )
    args = ap.parse_args(argv)

    from symhyd.paper.experiment.point import run_point

    grid = paper_grid() if args.grid == "paper" else small_grid()
    print(
        f"# {grid.describe()}, {args.workers} workers, {os.cpu_count()} cores, load average "
        f"{os.getloadavg()[0]:.2f}"
    )

    # ---- 0. the chunked sweep and the full check against the original representation ---
    if not args.no_sweep:
        run_point(0.0006, 0.9, 0.035, 10.0)  # build and cache once, outside the timing
        # The dataset's first-time imports (xarray, and the dask and pint it probes for:
        # ~1.3 s of CPU), once per process like the sweep module's import, outside the
        # timing: else only the first pair pays them, on a core a worker needs.
        t0 = time.perf_counter()
        _prefetch_dataset_imports().join()
        dataset_imports = time.perf_counter() - t0
        # The floor's costs are timed with all workers computing at once (the sweep's
        # occupancy), just before and just after each timed run (a shared host's speed
        # drifts), and each run is priced at the mean of the two; also in one process
        # alone, reported under its own name.
        one = measured_floor_costs(1)
        runs, after = [], measured_floor_costs(args.workers)
        for _ in range(args.repeats):
            runs.append(timed_pair(grid, args, after))
            after = runs[-1]["after"]
        # The run printed in detail is the median one (by wall_over_floor); the ratios
        # below are the medians over the runs, each run listed.
        run = sorted(runs, key=lambda r: r["wall"] / r["sweep_floor"])[len(runs) // 2]
        ch, ds, before, between = run["ch"], run["ds"], run["before"], run["between"]
        floor, sweep_floor = run["pool_floor"], run["sweep_floor"]
        floor_one = floor_estimate(ch["steps"], ch["grid_points"], args.workers, one)
        print(
            f"chunked sweep: {grid.size} points, {ch['steps'] / 1e6:.2f} M steps, "
            f"{ch['grid_points'] / 1e6:.1f} M grid points; floor measured on this host "
            f"{floor:.2f} s with {args.workers} processes at once: {costs_text(before, between)} "
            f"in a tight C loop, {LANES} lanes. With one process alone "
            f"{one.step * 1e9:.0f} ns/step, {one.grid * 1e9:.1f} ns/grid point: floor "
            f"{floor_one:.2f} s, {floor_one / floor:.2f} of the floor at the sweep's occupancy"
        )
        for k, r in enumerate(runs):
            print(
                f"run {k + 1} of {len(runs)}: bare pool {r['ch']['wall']:.2f} s (floor "
                f"{r['pool_floor']:.2f} s), run_sweep {r['wall']:.2f} s (floor "
                f"{r['sweep_floor']:.2f} s): pool/floor {r['ch']['wall'] / r['pool_floor']:.2f}, "
                f"sweep/floor {r['wall'] / r['sweep_floor']:.2f}, sweep/pool "
                f"{r['wall'] / r['ch']['wall']:.2f}; run_sweep's workers started by {r['start']}"
            )
        print(
            f"workers' CPU time {ch['cpu']:.2f} s = {ch['cpu'] / args.workers:.2f} s per worker "
            f"(the wall time on an otherwise idle machine); floor ratio on CPU "
            f"{ch['cpu'] / args.workers / floor:.2f}"
        )
        print(
            f"chunked_pool_wall_s={ch['wall']:.2f} (run_chunk on a bare pool, {args.workers} "
            f"workers; CPU steal {run['pool_steal']})"
        )
        sweep_wall, steal = run["wall"], run["steal"]
        sweep_cpu_parent, sweep_cpu_workers = run["cpu_parent"], run["cpu_workers"]
        print(f"run_sweep's floor {sweep_floor:.2f} s ({costs_text(between, run['after'])})")
        same = check_against(ch, ds)
        print(
            f"run_sweep equals the bare-pool chunks: {'yes' if same['ok'] and same['max_fit_diff'] == 0 else 'NO'} "
            f"(max |dFIT| {same['max_fit_diff']:.1e})"
        )
        t0 = time.perf_counter()
        ref = run_sweep(
            grid, SweepSettings(representation="original"), workers=args.workers, progress=False
        )
        print(
            "reference (original representation, general functions in SI units): "
            f"{time.perf_counter() - t0:.1f} s"
        )
        chk = check_against(ch, ref)
        print(
            f"reference equality: {'PASS' if chk['ok'] else 'FAIL'} (existence mismatches "
            f"{chk['existence_mismatches']}, face mismatches {chk['face_mismatches']}, max "
            f"escape-time rel. diff {chk['max_te_rel']:.1e}, max |dFIT| {chk['max_fit_diff']:.3f})"
        )
        print(
            f"run_sweep over the bare pool: {sweep_wall / ch['wall']:.2f} (store, progress, "
            f"executor, worker start-up); load average now {os.getloadavg()[0]:.2f}; CPU steal "
            f"during run_sweep {steal} (time the host gave other tenants: ~0 on a quiet machine)"
        )
        # CPU seconds do not count the time the other processes of a shared host took: on
        # a loaded host this says whether the machinery costs work or only waits.
        sweep_cpu = sweep_cpu_parent + sweep_cpu_workers
        print(
            f"run_sweep CPU {sweep_cpu:.2f} s (this process {sweep_cpu_parent:.2f} s, workers and "
            f"forkserver {sweep_cpu_workers:.2f} s) against the bare pool's workers "
            f"{ch['cpu']:.2f} s: cpu_overhead_over_bare_pool={sweep_cpu / ch['cpu']:.2f}; "
            f"sweep floor ratio on CPU {sweep_cpu / args.workers / sweep_floor:.2f}"
        )
        # Where run_sweep's wall time goes beyond its chunks: the part outside the driver's
        # chunk phase (input checks, earlier work, plan, the dataset), and the start of a
        # fresh pool (forkserver, imports, the one-time set-up) measured on its own.
        outside = sweep_wall - float(ds.attrs["elapsed_s"])
        startup, startup_by = pool_startup(args.workers)
        print(
            f"run_sweep outside its chunk phase (checks, plan, dataset) {outside:.2f} s; "
            f"start of a fresh pool (the one-time set-up and the workers' fork, or a "
            f"forkserver's start and imports: run_sweep of 2 one-point chunks on a new pool, "
            f"its workers started by {startup_by}) worker_startup_s={startup:.2f}; "
            f"parent's import of the sweep module {import_seconds('symhyd.paper.experiment.sweep'):.2f} s and "
            f"the dataset's first-time imports {dataset_imports:.2f} s (once per process; not "
            f"in sweep_wall_s)"
        )
        print(f"sweep_wall_s={sweep_wall:.2f} (run_sweep, chunked C, {args.workers} workers)")

        def median(ratio, name, note=""):
            values = [ratio(r) for r in runs]
            listed = ", ".join(f"{v:.2f}" for v in values)
            print(f"{name}={float(np.median(values)):.2f} (median of {listed}){note}")

        median(lambda r: r["wall"] / r["ch"]["wall"], "overhead_over_bare_pool")
        median(
            lambda r: (r["wall"] - startup) / r["ch"]["wall"],
            "overhead_over_bare_pool_excluding_startup",
            " (the bare pool forks warm workers)",
        )
        median(lambda r: r["ch"]["wall"] / r["pool_floor"], "pool_wall_over_floor")
        print(
            f"wall_over_one_process_floor={sweep_wall / floor_one:.2f} (the median run; the "
            "floor timed in one process while the other cores idle)"
        )
        median(
            lambda r: (r["wall"] - startup) / r["sweep_floor"],
            "wall_over_floor_excluding_startup",
            " (sweep_wall_s less worker_startup_s, which the floor does not hold)",
        )
        median(
            lambda r: r["wall"] / r["sweep_floor_burst"],
            "wall_over_burst_floor",
            " (the floor at the fastest 500-step loop and grid runs of its measurement:"
            " a speed no run of seconds keeps on a shared host)",
        )
        median(lambda r: r["wall"] / r["sweep_floor"], "wall_over_floor")
        if args.only_chunked:
            return 0 if chk["ok"] else 1

    # ---- 1. the sweep -----------------------------------------------------------------
    if not args.no_sweep:
        run_point(0.0006, 0.9, 0.035, 10.0)  # import and build once, outside the timing
        t0 = time.perf_counter()
        ds = run_sweep(grid, workers=args.workers, progress=False)
        wall = time.perf_counter() - t0
        print(
            f"per-point sweep wall {wall:.2f} s (proposed representation, run_point per point, "
            f"{grid.size} points, with FIT)"
        )
        print(
            f"paper 20-sim proposed total: {PAPER_TOTAL_PROPOSED:.0f} s -> speedup x{PAPER_TOTAL_PROPOSED / wall:.0f}"
        )
        ds_orig = None
        if not args.no_original:
            t0 = time.perf_counter()
            ds_orig = run_sweep(
                grid, SweepSettings(representation="original"), workers=args.workers, progress=False
            )
            wall_o = time.perf_counter() - t0
            print(f"sweep_original_wall_s={wall_o:.2f} (paper: {PAPER_TOTAL_ORIGINAL:.0f} s)")
            cmp = compare_representations(ds, ds_orig)
            print(
                f"original vs proposed equal: {cmp['ok']} (existence mismatches {cmp['exists_mismatches']}, "
                f"max |dFIT| {max(cmp['max_fit_diff'].values()):.2e})"
            )
        rows = table_one(ds, ds_orig)
        print(f"\nTable I (sum of per-point {rows[0]['time']} over the grid):")
        print(format_table_one(rows))
        print("\nper frequency: existence, mean steps, mean RHS evals, mean ms/point")
        for f in ds.freq.values:
            sel = ds.sel(freq=f)
            print(
                f"  f*={f:<6g} exists {int(sel.exists.sum()):5d}/{grid.n_points}  steps {float(sel.steps.mean()):8.0f}  "
                f"rhs {float(sel.rhs_evals.mean()):8.0f}  {1e3 * float(sel.wall_time.mean()):7.2f} ms"
                + (
                    f"  (paper {PAPER_TABLE_I[float(f)][1] / 1331:.2f} s/point)"
                    if float(f) in PAPER_TABLE_I
                    else ""
                )
            )

    # ---- 2. profile of the low frequencies -------------------------------------------------
    rng = np.random.default_rng(7)
    print(f"\n# profile: {args.profile_points} points at each of f* = 0.001, 0.002 (serial)")
    low = [
        (rng.choice(grid.Dstar), rng.choice(grid.Astar[1:]), rng.choice(grid.Pstar), f)
        for f in (0.001, 0.002)
        for _ in range(args.profile_points)
    ]
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    res = [run_point(*p) for p in low]
    prof.disable()
    dt = time.perf_counter() - t0
    print(
        f"low-f: {1e3 * dt / len(low):.1f} ms/point, mean steps {np.mean([r.steps for r in res]):.0f}, "
        f"mean rhs {np.mean([r.rhs_evals for r in res]):.0f}, existence {sum(r.exists for r in res)}/{len(res)}"
    )
    s = io.StringIO()
    pstats.Stats(prof, stream=s).sort_stats("cumulative").print_stats(14)
    print("\n".join(line for line in s.getvalue().splitlines() if line.strip())[:4000])

    # ---- 3. the same 64 points: toolkit vs scipy odeint ----------------------------------------
    pts = grid_points(8, seed=20240)  # 8 per frequency, paper grid
    from symhyd.numeric.simulation import DEFAULT_ATOL, DEFAULT_RTOL

    t_ours, t_base, agree = [], [], 0
    for p in pts:
        t0 = time.perf_counter()
        r = run_point(*p)
        t_ours.append(time.perf_counter() - t0)
        b = baseline_odeint(p, DEFAULT_RTOL, DEFAULT_ATOL)
        t_base.append(b["total"])
        agree += r.exists == b["exists"]
    total_ours, total_base = sum(t_ours), sum(t_base)
    med = float(np.median(np.asarray(t_base) / np.asarray(t_ours)))
    print(
        f"\n# 64 points (8 per f*), serial, rtol={DEFAULT_RTOL:g} atol={DEFAULT_ATOL:g}: "
        f"toolkit {total_ours:.2f} s, odeint {total_base:.2f} s (median per-point ratio {med:.1f}); "
        f"existence agrees at {agree}/64"
    )
    print(f"speedup_vs_scipy={total_base / total_ours:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
