"""Benchmark: the full paper sweep (Section IV, Table I) and a scipy odeint baseline.

Runs, in one process:

1. the paper sweep, 11^3 points x 8 frequencies = 10,648 nominal simulations plus the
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
64 points (what a sweep of them costs).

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

from symhyd.experiment.grid import paper_grid, small_grid  # noqa: E402
from symhyd.experiment.sweep import (  # noqa: E402
    PAPER_TABLE_I,
    SweepSettings,
    compare_representations,
    format_table_one,
    run_sweep,
    table_one,
)

PAPER_TOTAL_PROPOSED = 15710.0
PAPER_TOTAL_ORIGINAL = 31455.0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--grid", choices=("paper", "small"), default="paper")
    ap.add_argument("--workers", type=int, default=os.cpu_count())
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

    from symhyd.experiment.point import run_point

    grid = paper_grid() if args.grid == "paper" else small_grid()
    print(f"# {grid.describe()}, {args.workers} workers, {os.cpu_count()} cores")

    # ---- 1. the sweep -----------------------------------------------------------------
    if not args.no_sweep:
        run_point(0.0006, 0.9, 0.035, 10.0)  # import and build once, outside the timing
        t0 = time.perf_counter()
        ds = run_sweep(grid, workers=args.workers, progress=False)
        wall = time.perf_counter() - t0
        print(f"sweep_wall_s={wall:.2f} (proposed representation, {grid.size} points, with FIT)")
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
