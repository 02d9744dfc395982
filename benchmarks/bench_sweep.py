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
   equations (3)(4) and of the linearized model, FIT on the same uniform grid.

The last line is ``speedup_vs_scipy=<x>``: odeint time / toolkit time on the 64 points.

Usage::

    python benchmarks/bench_sweep.py                 # everything (paper grid, both representations)
    python benchmarks/bench_sweep.py --no-original   # proposed representation only
    python benchmarks/bench_sweep.py --grid small    # quick check of the script
"""

from __future__ import annotations

import argparse
import cProfile
import io
import math
import os
import pstats
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from symhyd.grid import paper_grid, small_grid  # noqa: E402
from symhyd.sweep import (  # noqa: E402
    PAPER_TABLE_I,
    SweepSettings,
    compare_representations,
    format_table_one,
    run_sweep,
    table_one,
)

PAPER_TOTAL_PROPOSED = 15710.0
PAPER_TOTAL_ORIGINAL = 31455.0
AMPLITUDE = 0.01
PERIODS = 5.0


# ---- the baseline: scipy odeint with a plain Python RHS of (3)(4) --------------------------
def _B(r, u, P):
    # B*(r, u) of (4); the absolute value is dropped in the paper, guarded here so that
    # LSODA does not produce NaN after the state has left Omega.
    if u > 0:
        return math.sqrt(max(P - r, 0.0))
    if u < 0:
        return math.sqrt(max(r, 0.0))
    return 0.0


def _nominal_rhs(x, t, D, A, P, f):
    s, v, pp, pm = x
    u = AMPLITUDE * math.sin(2.0 * math.pi * f * t)
    qp = _B(pp, u, P) * u
    qm = _B(pm, -u, P) * u
    sp = min(max(s, -0.499999), 0.499999)
    return [v, -D * v + pp - A * pm, (-v + qp) / (0.5 + sp), (v - qm / A) / (0.5 - sp)]


def _linear_rhs(x, t, D, A, P, f):
    s, v, pp, pm = x
    q = math.sqrt(P / 2.0) * AMPLITUDE * math.sin(2.0 * math.pi * f * t)
    return [v, -D * v + pp - A * pm, (-v + q) / 0.5, (v - q / A) / 0.5]


def _fit(y, yhat):
    den = np.sqrt(np.sum((y - y.mean()) ** 2))
    return (1.0 - np.sqrt(np.sum((yhat - y) ** 2)) / den) * 100.0 if den > 0 else -np.inf


def _sample_step(f):
    # The uniform FIT grid of the toolkit (issue 3): resolves the input period and resonance.
    try:
        from symhyd.experiment import fit_grid_step

        return float(fit_grid_step(f))
    except (ImportError, AttributeError, TypeError):
        return min(1.0 / (200.0 * f), 0.05)


def scipy_point(D, A, P, f, rtol, atol):
    """The experiment at one point with odeint: existence, escape time, 4 FITs."""
    from scipy.integrate import odeint

    T = PERIODS / f
    h = _sample_step(f)
    t = np.linspace(0.0, T, int(round(T / h)) + 1)
    x0 = [0.0, 0.0, P / 2.0, P / (2.0 * A)]
    x = odeint(_nominal_rhs, x0, t, args=(D, A, P, f), rtol=rtol, atol=atol, mxstep=100000)
    out = (
        (np.abs(x[:, 0]) >= 0.5)
        | (x[:, 2] < 0)
        | (x[:, 2] > P)
        | (x[:, 3] < 0)
        | (x[:, 3] > P * (1 + 1e-12))
    )
    n = int(np.argmax(out)) if out.any() else len(t)
    n = max(n, 2)
    xl = odeint(_linear_rhs, x0, t[:n], args=(D, A, P, f), rtol=rtol, atol=atol)
    y = np.column_stack([x[:n, 2], x[:n, 3], x[:n, 2] - A * x[:n, 3], x[:n, 0]])
    yl = np.column_stack([xl[:, 2], xl[:, 3], xl[:, 2] - A * xl[:, 3], xl[:, 0]])
    return {"exists": not out.any(), "fit": [_fit(y[:, i], yl[:, i]) for i in range(4)]}


def subset_points(grid, n_per_freq=8, seed=20240):
    rng = np.random.default_rng(seed)
    pts = []
    for f in grid.freq:
        for _ in range(n_per_freq):
            pts.append(
                (rng.choice(grid.Dstar), rng.choice(grid.Astar[1:]), rng.choice(grid.Pstar), f)
            )
    return pts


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

    from symhyd.experiment import run_point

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
        print("\nTable I (sum of per-point wall times over the grid):")
        print(format_table_one(table_one(ds, ds_orig)))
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
    pts = subset_points(paper_grid())
    import inspect

    sig = inspect.signature(run_point).parameters
    rtol = sig["rtol"].default if "rtol" in sig else 1e-8
    atol = sig["atol"].default if "atol" in sig else 1e-10
    t0 = time.perf_counter()
    ours = [run_point(*p) for p in pts]
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    base = [scipy_point(*p, rtol, atol) for p in pts]
    t_scipy = time.perf_counter() - t0
    agree = sum(o.exists == b["exists"] for o, b in zip(ours, base, strict=True))
    print(
        f"\n# 64 points (8 per f*), serial, rtol={rtol:g} atol={atol:g}: toolkit {t_ours:.2f} s, "
        f"odeint {t_scipy:.2f} s; existence agrees at {agree}/64"
    )
    print(f"speedup_vs_scipy={t_scipy / t_ours:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
