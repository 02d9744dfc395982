"""Benchmark: the one-point experiment, toolkit against plain scipy, per point.

On a fixed, seeded set of points of the paper's grid (D* = 0.0006 + 1.12 k,
A* = 0.5 + 0.05 k, P* = 1.4e-5 + 0.007 k, k = 0..10), spread evenly over all 8
frequencies, the same experiment (test initial state, A_u* = 0.01, test period 5/f*,
numerical existence, FIT of the four outputs on the same uniform grid) runs in this
process, at the same tolerances, three ways:

- ``toolkit``: :func:`symhyd.experiment.point.run_point` with its default integration method
  (:func:`symhyd.experiment.point.default_point_method`; RHS translated from the sympy model,
  escape root-found, linearized model solved exactly). The other methods of
  :data:`symhyd.numeric.simulation.METHODS` (CVODES through casadi, the compiled Rosenbrock) are
  timed on the same points too and reported per method;
- ``odeint``: scipy's ``odeint`` (LSODA, compiled Fortran) with a plain Python RHS typed
  from the paper's equations (3)(4); the RHS returns zeros outside Ω (so that odeint
  survives the escape), the escape is taken at the first grid point outside Ω (odeint
  has no root finding), and the linearized model (12), typed as plain Python too, is
  integrated by odeint on the same grid: what a user writes;
- ``solve_ivp``: scipy's ``solve_ivp(method="LSODA")`` with the same Python RHS, the six
  faces of Ω as terminal events (root-found), output on the grid (``t_eval``), and the
  linearized model by ``solve_ivp`` too.

FIT is the same numpy function for all three. Tolerances: rtol and atol of the toolkit;
for scipy atol is given per state as atol × (1, sqrt(P*), P*, P*), which is what the
toolkit's absolute tolerance means (errors in units of its natural state scale).

Each method is timed ``--repeats`` times per point, interleaved, and the minimum is kept
(the machine is shared). The printed ratios are medians over points of
(scipy time / toolkit time) for the whole experiment; the integration-only ratios (the
nominal model alone) are printed as well. The line before last is the median ratio
against solve_ivp, the last line ``speedup_vs_scipy=<x>`` the median ratio against
odeint.

Outside anchor: the paper's 20-sim sweep took 15710 s for 8 × 1331 simulations in the
proposed representation (Table I), about 1.48 s per simulation.

Usage::

    python benchmarks/bench_point.py            # 40 points (5 per frequency), 3 repeats
    python benchmarks/bench_point.py --quick    # 16 points (2 per frequency), 1 repeat
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
import warnings
from pathlib import Path

# One BLAS thread: the arrays are small, and threads that spin on a shared 2-core
# machine make every method's timing noisy (measured: up to 20x outliers).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from scipy.integrate import ODEintWarning, odeint, solve_ivp  # noqa: E402

from symhyd.experiment.grid import PAPER_FREQUENCIES  # noqa: E402
from symhyd.experiment.point import default_point_method, run_point, test_setup  # noqa: E402
from symhyd.numeric.fit import fit_outputs  # noqa: E402
from symhyd.numeric.simulation import DEFAULT_ATOL, DEFAULT_RTOL, METHODS, simulate  # noqa: E402

PAPER_SECONDS_PER_SIM = 15710.0 / (8 * 1331)
#: The toolkit's default integration method here (builds the compiled one if needed).
DEFAULT_POINT_METHOD = default_point_method()


def grid_points(per_freq: int, seed: int) -> list[tuple[float, float, float, float]]:
    """Seeded points of the paper's grid, ``per_freq`` at each of the 8 frequencies."""
    rng = np.random.default_rng(seed)
    pts = []
    for f in PAPER_FREQUENCIES:
        for _ in range(per_freq):
            kD, kA, kP = rng.integers(0, 11, 3)
            pts.append((0.0006 + 1.12 * kD, 0.5 + 0.05 * kA, 1.4e-5 + 0.007 * kP, f))
    return pts


# --------------------------------------------------------------------------------------
# The baseline users write: equations (3)(4) and (12) typed as plain Python.
# --------------------------------------------------------------------------------------


def paper_rhs(D, A, P, amp, freq):
    """dx*/dt of (3)(4): x* = (s*, v*, p+*, p-*); zeros outside Ω (freeze)."""
    w = 2.0 * math.pi * freq
    sqrt, sin = math.sqrt, math.sin

    def rhs(x, t):
        s, v, pp, pn = x
        if not (-0.5 < s < 0.5 and 0.0 <= pp <= P and 0.0 <= pn <= P):
            return [0.0, 0.0, 0.0, 0.0]
        u = amp * sin(w * t)
        if u > 0:
            Qp, Qm = sqrt(P - pp) * u, sqrt(pn) * u
        elif u < 0:
            Qp, Qm = sqrt(pp) * u, sqrt(P - pn) * u
        else:
            Qp = Qm = 0.0
        return [v, -D * v + pp - A * pn, (-v + Qp) / (0.5 + s), (v - Qm / A) / (0.5 - s)]

    return rhs


def paper_linear_rhs(D, A, P, amp, freq):
    """The linearized model (12), nondimensional: V±(0) = 1/2, 1/2 A*, Q±(P*/2, u)."""
    w = 2.0 * math.pi * freq
    g = math.sqrt(P / 2)
    sin = math.sin

    def rhs(x, t):
        s, v, pp, pn = x
        u = amp * sin(w * t)
        return [v, -D * v + pp - A * pn, 2 * (-v + g * u), 2 * (v - g * u / A)]

    return rhs


def _outputs(X, A):
    # y0* = (p+*, p-*, f*, s*) with f* = p+* - A* p-*.
    return np.column_stack([X[:, 2], X[:, 3], X[:, 2] - A * X[:, 3], X[:, 0]])


def _first_outside(X, P):
    s, pp, pn = X[:, 0], X[:, 2], X[:, 3]
    out = ~((s > -0.5) & (s < 0.5) & (pp >= 0) & (pp <= P) & (pn >= 0) & (pn <= P))
    return int(np.argmax(out)) if out.any() else None


def _baseline_setup(point, atol):
    """Grid, initial state (0, 0, P*/2, P*/(2A*)) and per-state atol shared by the baselines."""
    D, A, P, f = point
    t = test_setup(D, A, P, f)["t"]
    x0 = [0.0, 0.0, P / 2, P / (2 * A)]
    return t, x0, [atol, atol * math.sqrt(P), atol * P, atol * P]


def baseline_odeint(point, rtol, atol):
    D, A, P, f = point
    t, x0, atol_v = _baseline_setup(point, atol)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ODEintWarning)
        X, info = odeint(
            paper_rhs(D, A, P, 0.01, f),
            x0,
            t,
            rtol=rtol,
            atol=atol_v,
            mxstep=500000,
            full_output=True,
        )
    t1 = time.perf_counter()
    k = _first_outside(X, P)
    n = len(t) if k is None else k
    te = None if k is None else float(t[k])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ODEintWarning)
        Xl, info_l = odeint(
            paper_linear_rhs(D, A, P, 0.01, f),
            x0,
            t[:n],
            rtol=rtol,
            atol=atol_v,
            mxstep=500000,
            full_output=True,
        )
    fits = fit_outputs(_outputs(X[:n], A), _outputs(Xl, A)) if n >= 2 else {}
    t3 = time.perf_counter()
    return {
        "total": t3 - t0,
        "nominal": t1 - t0,
        "exists": k is None,
        "escape_time": te,
        "rhs_evals": int(info["nfe"][-1]),
        "fit": fits,
    }


def _events(P):
    def mk(fn):
        fn.terminal = True
        fn.direction = -1
        return fn

    return [
        mk(lambda t, x: 0.5 - x[0]),
        mk(lambda t, x: x[0] + 0.5),
        mk(lambda t, x: x[2]),
        mk(lambda t, x: P - x[2]),
        mk(lambda t, x: x[3]),
        mk(lambda t, x: P - x[3]),
    ]


def baseline_solve_ivp(point, rtol, atol):
    D, A, P, f = point
    t, x0, atol_v = _baseline_setup(point, atol)
    rhs = paper_rhs(D, A, P, 0.01, f)
    lin = paper_linear_rhs(D, A, P, 0.01, f)
    t0 = time.perf_counter()
    sol = solve_ivp(
        lambda tt, x: rhs(x, tt),
        (t[0], t[-1]),
        x0,
        method="LSODA",
        t_eval=t,
        events=_events(P),
        rtol=rtol,
        atol=atol_v,
    )
    t1 = time.perf_counter()
    te = None
    for ev in sol.t_events:
        if len(ev):
            te = float(ev[0]) if te is None else min(te, float(ev[0]))
    X = sol.y.T
    n = len(X)
    soll = solve_ivp(
        lambda tt, x: lin(x, tt),
        (t[0], t[n - 1]),
        x0,
        method="LSODA",
        t_eval=t[:n],
        rtol=rtol,
        atol=atol_v,
    )
    fits = fit_outputs(_outputs(X, A), _outputs(soll.y.T, A)) if n >= 2 else {}
    t3 = time.perf_counter()
    return {
        "total": t3 - t0,
        "nominal": t1 - t0,
        "exists": te is None,
        "escape_time": te,
        "rhs_evals": int(sol.nfev),
        "fit": fits,
    }


def toolkit(point, rtol, atol, method=DEFAULT_POINT_METHOD):
    t0 = time.perf_counter()
    r = run_point(*point, rtol=rtol, atol=atol, method=method)
    total = time.perf_counter() - t0
    return {
        "total": total,
        "nominal": r.timings["integration"],
        "timings": r.timings,
        "exists": r.exists,
        "escape_time": r.escape_time,
        "rhs_evals": r.rhs_evals,
        "steps": r.steps,
        "fit": r.fit,
    }


def sampling_cost(point, rtol, atol, repeats, method=DEFAULT_POINT_METHOD):
    """Integration with the full output grid minus the same run with 2 output times."""
    D, A, P, f = point
    s = test_setup(D, A, P, f)
    kw = {"rtol": rtol, "atol": atol, "method": method}
    best_full = best_two = math.inf
    for _ in range(repeats):
        a = time.perf_counter()
        simulate(s["theta"], s["x0"], s["u"], s["t"], **kw)
        b = time.perf_counter()
        simulate(s["theta"], s["x0"], s["u"], [0.0, s["t"][-1]], **kw)
        c = time.perf_counter()
        best_full, best_two = min(best_full, b - a), min(best_two, c - b)
    return max(best_full - best_two, 0.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 points per frequency, 1 repeat")
    ap.add_argument("--per-freq", type=int, default=5, help="points per frequency")
    ap.add_argument("--repeats", type=int, default=3, help="timings per point (min kept)")
    ap.add_argument("--seed", type=int, default=20240607)
    ap.add_argument("--rtol", type=float, default=DEFAULT_RTOL)
    ap.add_argument("--atol", type=float, default=DEFAULT_ATOL)
    args = ap.parse_args(argv)
    per_freq, repeats = (2, 1) if args.quick else (args.per_freq, args.repeats)
    pts = grid_points(per_freq, args.seed)
    rtol, atol = args.rtol, args.atol
    print(
        f"bench_point: {len(pts)} points ({per_freq} per frequency), repeats={repeats}, "
        f"rtol={rtol:g}, atol={atol:g}, toolkit method {DEFAULT_POINT_METHOD!r}"
    )
    others = [m for m in METHODS if m != DEFAULT_POINT_METHOD]
    # Warm-up: build and cache the integrators (one per output-grid size), not timed.
    for f in PAPER_FREQUENCIES:
        for m in METHODS:
            run_point(0.0006, 0.9, 0.007014, f, rtol=rtol, atol=atol, method=m)

    rows = []
    hdr = (
        f"{'D*':>7} {'A*':>5} {'P*':>8} {'f*':>6} {'exists':>6} {'t*_e':>10} "
        f"{'toolkit':>8} {'odeint':>8} {'ivp':>8} {'x_odeint':>8} {'x_ivp':>7} "
        f"{'evals':>6} {'ode_ev':>7} {'ivp_ev':>7}"
    )
    print(hdr)
    for pt in pts:
        best = {}
        for _ in range(repeats):
            runs = [
                ("toolkit", toolkit),
                ("odeint", baseline_odeint),
                ("ivp", baseline_solve_ivp),
            ]
            runs += [(m, lambda p, r, a, m=m: toolkit(p, r, a, method=m)) for m in others]
            for name, fn in runs:
                r = fn(pt, rtol, atol)
                if name not in best or r["total"] < best[name]["total"]:
                    best[name] = r
        best["sampling"] = sampling_cost(pt, rtol, atol, repeats)
        rows.append((pt, best))
        tk, od, iv = best["toolkit"], best["odeint"], best["ivp"]
        te = "-" if tk["escape_time"] is None else f"{tk['escape_time']:.4g}"
        print(
            f"{pt[0]:7.4g} {pt[1]:5.3g} {pt[2]:8.3g} {pt[3]:6g} {str(tk['exists']):>6} "
            f"{te:>10} {tk['total'] * 1e3:7.2f}m {od['total'] * 1e3:7.2f}m "
            f"{iv['total'] * 1e3:7.1f}m {od['total'] / tk['total']:8.2f} "
            f"{iv['total'] / tk['total']:7.1f} {tk['rhs_evals']:6d} {od['rhs_evals']:7d} "
            f"{iv['rhs_evals']:7d}"
        )
        if od["exists"] != tk["exists"] or iv["exists"] != tk["exists"]:
            print(
                f"    note: existence differs (odeint {od['exists']}, solve_ivp "
                f"{iv['exists']}); boundary conventions/escape detection differ"
            )

    def med(xs):
        return statistics.median(xs)

    r_od = [b["odeint"]["total"] / b["toolkit"]["total"] for _, b in rows]
    r_iv = [b["ivp"]["total"] / b["toolkit"]["total"] for _, b in rows]
    r_od_nom = [b["odeint"]["nominal"] / b["toolkit"]["nominal"] for _, b in rows]
    r_iv_nom = [b["ivp"]["nominal"] / b["toolkit"]["nominal"] for _, b in rows]
    print()
    print("per frequency (median ratios, whole experiment):")
    for f in PAPER_FREQUENCIES:
        sel = [i for i, (pt, _) in enumerate(rows) if pt[3] == f]
        tk = [rows[i][1]["toolkit"]["total"] for i in sel]
        print(
            f"  f* = {f:6g}: toolkit {med(tk) * 1e3:7.2f} ms, vs odeint "
            f"{med([r_od[i] for i in sel]):6.2f}x, vs solve_ivp {med([r_iv[i] for i in sel]):6.1f}x"
        )
    tim = {
        k: sum(b["toolkit"]["timings"][k] for _, b in rows)
        for k in ("setup", "integration", "linear", "fit")
    }
    samp = sum(b["sampling"] for _, b in rows)
    tot = sum(b["toolkit"]["total"] for _, b in rows)
    n = len(rows)
    print("where the toolkit's time goes (mean per simulation):")
    print(
        f"  integration (steps + escape root finding)         "
        f"{(tim['integration'] - samp) / n * 1e3:7.3f} ms"
    )
    print(f"  output sampling on the FIT grid                   {samp / n * 1e3:7.3f} ms")
    print(f"  linearized model (exact, expm doubling)           {tim['linear'] / n * 1e3:7.3f} ms")
    print(f"  FIT                                               {tim['fit'] / n * 1e3:7.3f} ms")
    print(
        f"  setup and call overhead                           "
        f"{(tot - tim['integration'] - tim['linear'] - tim['fit']) / n * 1e3:7.3f} ms"
    )
    print(f"  total                                             {tot / n * 1e3:7.3f} ms")
    ev = [b["toolkit"]["rhs_evals"] for _, b in rows]
    st = [b["toolkit"]["steps"] for _, b in rows]
    print(
        f"RHS evaluations per simulation: toolkit median {med(ev):.0f} (steps {med(st):.0f}), "
        f"odeint {med([b['odeint']['rhs_evals'] for _, b in rows]):.0f}, "
        f"solve_ivp {med([b['ivp']['rhs_evals'] for _, b in rows]):.0f}"
    )
    print(
        f"nominal-model integration only: median ratio vs odeint {med(r_od_nom):.2f}, "
        f"vs solve_ivp {med(r_iv_nom):.1f}"
    )
    print(
        f"paper anchor (20-sim, Table I): {PAPER_SECONDS_PER_SIM:.3f} s/sim; toolkit "
        f"{tot / n * 1e3:.2f} ms/sim = {PAPER_SECONDS_PER_SIM / (tot / n):.0f}x faster "
        "(different machine and software)"
    )
    print("per integration method (median ratios over the same points, whole experiment):")
    for m in METHODS:
        key = "toolkit" if m == DEFAULT_POINT_METHOD else m
        tk = [b[key]["total"] for _, b in rows]
        print(
            f"  {m:10s}{' (default)' if key == 'toolkit' else '          '} "
            f"{statistics.mean(tk) * 1e3:7.2f} ms/sim mean, vs odeint "
            f"{med([b['odeint']['total'] / b[key]['total'] for _, b in rows]):6.2f}x, vs solve_ivp "
            f"{med([b['ivp']['total'] / b[key]['total'] for _, b in rows]):6.1f}x, integration "
            f"only vs odeint {med([b['odeint']['nominal'] / b[key]['nominal'] for _, b in rows]):6.2f}x"
        )
    print(f"median_ratio_vs_solve_ivp={med(r_iv):.1f}")
    print(f"speedup_vs_scipy={med(r_od):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
