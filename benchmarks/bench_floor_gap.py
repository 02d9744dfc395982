"""Benchmark: where a chunk's C time goes above the sweep's floor, part by part.

``bench_sweep`` compares the paper sweep with a floor: the model's C step timed in a
tight loop (``ros_step_loop``: the Jacobian, the stages, the error norm, four lanes) times
the accepted steps, plus the cost of a grid point times the grid points. The chunks' own
C time is above it. This benchmark says by how much, and in which part of the step.

It builds a copy of the sweep's library with time-stamp counter reads (``rdtsc``, a few
ns each) around the parts of ``ros_experiment``'s step iteration and of
``ros_step_loop``'s, runs ``run_chunk`` on that copy and the loop beside it, and prints,
per lane-step (one lane's share of one iteration; an iteration steps up to four lanes):

- ``prepare``: ``prepare_lanes`` (the Jacobians, the margins, the step's set-up); in the
  loop, the Jacobians alone;
- ``stages``: ``ros_steps``, the same code in both;
- ``error``: ``run_error`` (the error norm and its power); in the loop the same sums;
- ``after``: ``run_after`` (step control, the dense-output coefficients, the margins at
  the step's end, the grid points); ``grid``, inside it: ``emit_dense`` (the grid points'
  states and the observer), which the floor prices apart (its cost per grid point).

Two chunks: four copies of the floor's own point (all lanes step together, as in the
loop), and seeded points of the paper's grid (``--points``, lanes refilled as points
end). The library's results are those of the plain library (checked). Counter ticks are
converted to ns with the counter's rate measured here against ``time.perf_counter``.

The last line is ``c_over_floor=<x>``: the paper points' C time (``c_seconds``, the
uninstrumented library, the mean of ``--repeats`` runs) over their floor (steps x the
loop's step + grid points x the cost of a grid point, sustained costs measured just
before and just after those runs; see :mod:`sweep_floor`). ``c_over_burst_floor`` is the
fastest run over the floor at the fastest loop.

Run: ``python benchmarks/bench_floor_gap.py [--points 256] [--repeats 5]``. x86-64 only
(the time-stamp counter).
"""

from __future__ import annotations

import argparse
import ctypes
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from bench_point import grid_points  # noqa: E402
from bench_rober import cpu_model  # noqa: E402
from sweep_floor import (  # noqa: E402
    FLOOR_POINT,
    FloorCosts,
    _one_process_costs,
    _step_loop_inputs,
    floor_estimate,
)

import symhyd.experiment.compiled_experiment as compiled_experiment  # noqa: E402
from symhyd.numeric.rosenbrock import library_source_for, load_library, runner  # noqa: E402
from symhyd.numeric.signals import Sine  # noqa: E402
from symhyd.paper.experiment import chunk  # noqa: E402

PARTS = ("prepare", "stages", "error", "after", "grid")
#: Counter slots: 0-4 the chunk's PARTS, 5-7 the loop's prepare, stages, error.
LOOP_SLOT = {"prepare": 5, "stages": 6, "error": 7}

_T = "__rdtsc()"
_EXPERIMENT_MARKS = [
    (
        "    prepare_lanes(runs, active, nl, want);\n",
        f"    unsigned long long T0 = {_T};\n    prepare_lanes(runs, active, nl, want);\n"
        f"    GAP_TICKS[0] += {_T} - T0;\n",
    ),
    (
        "    if (ns) ros_steps(ns, s, rs);\n",
        f"    GAP_LANES[ns]++;\n    T0 = {_T};\n    if (ns) ros_steps(ns, s, rs);\n"
        f"    GAP_TICKS[1] += {_T} - T0;\n"
        f"    T0 = {_T};\n",
    ),
    (
        "      if (want[l]) run_error(&L[l].r, rc[l]);\n",
        f"      if (want[l]) run_error(&L[l].r, rc[l]);\n    GAP_TICKS[2] += {_T} - T0;\n"
        f"    T0 = {_T};\n",
    ),
    (
        "      if (want[l] && !run_after(&L[l].r, rc[l])) "
        "lane_end(&k, L, l, active, nl, &t_last, seconds);\n",
        "      if (want[l] && !run_after(&L[l].r, rc[l])) "
        f"lane_end(&k, L, l, active, nl, &t_last, seconds);\n    GAP_TICKS[3] += {_T} - T0;\n",
    ),
]
_AFTER_MARKS = [
    (
        "    emit_dense(c, kend, z, zn, q, r->tau, r->h);\n",
        f"    unsigned long long T0 = {_T};\n    emit_dense(c, kend, z, zn, q, r->tau, r->h);\n"
        f"    GAP_TICKS[4] += {_T} - T0;\n",
    )
]
_LOOP_MARKS = [
    (
        "    step_io s[NL_MAX];\n    int rc[NL_MAX] = {0};\n",
        f"    step_io s[NL_MAX];\n    int rc[NL_MAX] = {{0}};\n    unsigned long long T0 = {_T};\n",
    ),
    (
        "    ros_steps(nl, s, rc);\n",
        f"    GAP_TICKS[5] += {_T} - T0;\n    T0 = {_T};\n    ros_steps(nl, s, rc);\n"
        f"    GAP_TICKS[6] += {_T} - T0;\n    T0 = {_T};\n",
    ),
    ("    tau += h;\n  }\n", f"    GAP_TICKS[7] += {_T} - T0;\n    tau += h;\n  }}\n"),
]
_HEADER = (
    "#include <x86intrin.h>\n"
    '__attribute__((visibility("default"))) unsigned long long GAP_TICKS[8];\n'
    '__attribute__((visibility("default"))) unsigned long long GAP_LANES[8];\n'
    '__attribute__((visibility("default"))) unsigned long long gap_rdtsc(void) '
    "{ return __rdtsc(); }\n"
)


def _mark(src: str, start: str, marks) -> str:
    # Apply each (old, new) once, inside the function that begins at `start`.
    i = src.index(start)
    ends = [k for k in (src.find("\nROS_EXPORT", i + 1), src.find("\nstatic ", i + 1)) if k > 0]
    j = min(ends, default=len(src))
    body = src[i:j]
    for old, new in marks:
        if body.count(old) != 1:
            raise SystemExit(f"bench_floor_gap: the driver changed; cannot place {old.strip()!r}")
        body = body.replace(old, new)
    return src[:i] + body + src[j:]


def instrumented_libraries():
    """(plain library, instrumented library) of the sweep's model."""
    key = f"library:{chunk.MODEL}"
    plain, _ = load_library(key, Sine, None, chunk._problem, chunk.UNITY)
    src = library_source_for(key, Sine, runner.DEFAULT_TABLEAU, chunk._problem, chunk.UNITY).text
    src = _mark(src, "ROS_EXPORT long ros_experiment(", _EXPERIMENT_MARKS)
    src = _mark(src, "static int run_after(", _AFTER_MARKS)
    src = _mark(src, "ROS_EXPORT double ros_step_loop(", _LOOP_MARKS)
    lib = ctypes.CDLL(str(runner.build_shared_library(_HEADER + src, "floor_gap")))
    for name in ("ros_experiment", "ros_step_loop"):
        getattr(lib, name).restype = getattr(plain, name).restype
        getattr(lib, name).argtypes = getattr(plain, name).argtypes
    lib.gap_rdtsc.restype = ctypes.c_ulonglong
    return plain, lib


def ticks_per_second(lib) -> float:
    best = np.inf
    for _ in range(5):
        t0, c0 = time.perf_counter(), lib.gap_rdtsc()
        time.sleep(0.05)
        t1, c1 = time.perf_counter(), lib.gap_rdtsc()
        best = min(best, (t1 - t0) / (c1 - c0))
    return 1.0 / best


def _sweep_chunk(points):
    # The sweep's experiment settings, as sweep_floor times them.
    return chunk.run_chunk(points, amplitude=0.01, periods=5.0)


class _OnLibrary:
    """``run_chunk`` on a given library (the experiment's ``run_prepared`` redirected)."""

    def __init__(self, lib):
        self.lib, self.saved = lib, compiled_experiment.run_prepared
        self.counts = None

    def __enter__(self):
        saved = self.saved

        def run_prepared(_lib, **kw):
            out = saved(self.lib, **kw)
            self.counts = out.counts.copy()
            return out

        compiled_experiment.run_prepared = run_prepared
        return self

    def __exit__(self, *exc):
        compiled_experiment.run_prepared = self.saved


def chunk_parts(lib, points, repeats: int, ns_per_tick: float) -> tuple[dict, np.ndarray, object]:
    """ns per lane-step of each part for ``points`` run as one chunk, the share of the
    lane-steps taken with 1 .. 4 lanes stepping together, and the chunk's result."""
    ticks = (ctypes.c_ulonglong * 8).in_dll(lib, "GAP_TICKS")
    lanes = (ctypes.c_ulonglong * 8).in_dll(lib, "GAP_LANES")
    with _OnLibrary(lib) as on:
        best = None
        for _ in range(repeats):
            ctypes.memset(ticks, 0, ctypes.sizeof(ticks))
            ctypes.memset(lanes, 0, ctypes.sizeof(lanes))
            r = _sweep_chunk(points)
            total = sum(ticks[:4])
            if best is None or total < best[0]:
                best = (total, list(ticks), list(lanes), on.counts)
    _, t, by_lanes, counts = best
    lane_steps = int(counts[:, 1].sum() + counts[:, 5].sum())  # accepted + rejected
    taken = np.array(by_lanes[1:5], dtype=float) * np.arange(1, 5)
    parts = {p: t[i] * ns_per_tick / lane_steps for i, p in enumerate(PARTS)}
    return parts, taken / taken.sum(), r


def loop_parts(lib, ns_per_tick: float, n: int = 500, repeats: int = 200) -> dict:
    ticks = (ctypes.c_ulonglong * 8).in_dll(lib, "GAP_TICKS")
    _, z0, p, h = _step_loop_inputs()
    vp, lanes = ctypes.c_void_p, compiled_experiment.LANES
    best = None
    for _ in range(repeats):
        ctypes.memset(ticks, 0, ctypes.sizeof(ticks))
        lib.ros_step_loop(vp(z0.ctypes.data), vp(p.ctypes.data), 0.0, h, n, lanes)
        tot = sum(ticks[5:8])
        if best is None or tot < best[0]:
            best = (tot, list(ticks))
    return {part: best[1][slot] * ns_per_tick / (n * lanes) for part, slot in LOOP_SLOT.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--points", type=int, default=256, help="seeded paper points (>= 8)")
    ap.add_argument("--repeats", type=int, default=5, help="chunk runs (best kept)")
    ap.add_argument("--seed", type=int, default=20240607)
    args = ap.parse_args(argv)
    if platform.machine() not in ("x86_64", "AMD64"):
        print("bench_floor_gap: needs x86-64 (the time-stamp counter)", file=sys.stderr)
        return 2
    if args.points < 8 or args.repeats < 1:
        print("bench_floor_gap: --points must be >= 8 and --repeats >= 1", file=sys.stderr)
        return 2

    plain, lib = instrumented_libraries()
    ns_tick = 1e9 / ticks_per_second(lib)
    paper = grid_points(max(1, args.points // 8), args.seed)
    cases = {"floor point x4": [FLOOR_POINT] * compiled_experiment.LANES, "paper points": paper}
    loop = loop_parts(lib, ns_tick)
    print(f"hardware: {cpu_model()}, {os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f}")
    print(f"time-stamp counter: {1.0 / ns_tick:.3f} GHz")
    print(f"\nns per lane-step    {'loop':>8}" + "".join(f"{c:>16}" for c in cases))
    rows = {name: chunk_parts(lib, pts, args.repeats * (10 if len(pts) < 8 else 1), ns_tick)
            for name, pts in cases.items()}  # fmt: skip
    for part in PARTS:
        lp = f"{loop[part]:8.0f}" if part in loop else f"{'-':>8}"
        print(f"  {part:<17} {lp}" + "".join(f"{rows[c][0][part]:16.0f}" for c in cases))
    print(f"  {'sum (grid inside after)':<17}{sum(loop.values()):8.0f}" + "".join(
        f"{sum(rows[c][0][p] for p in PARTS[:4]):16.0f}" for c in cases))  # fmt: skip
    for n in range(4, 0, -1):
        print(f"  lane-steps at {n} lane{'s' if n > 1 else ' '}{'':4}{'-':>8}" + "".join(
            f"{100 * rows[c][1][n - 1]:15.1f}%" for c in cases))  # fmt: skip

    # The instrumented copy computes what the plain library computes.
    with _OnLibrary(plain) as on:
        ref = _sweep_chunk(paper)
    attempts = int(on.counts[:, 1].sum() + on.counts[:, 5].sum())
    r = rows["paper points"][2]
    same = np.array_equal(ref.fit, r.fit, equal_nan=True) and np.array_equal(ref.steps, r.steps)
    print(f"\ninstrumented results equal the plain library's: {'PASS' if same else 'FAIL'}")

    # The floor measured just before and just after the plain library's chunk runs, at
    # their mean (the host's speed drifts); sustained: the mean chunk over the loops'
    # totals; burst: the fastest chunk over the fastest loop (sweep_floor).
    before = _one_process_costs(40)
    c_runs = []
    with _OnLibrary(plain):
        for _ in range(args.repeats):
            c_runs.append(float(np.nansum(_sweep_chunk(paper).c_seconds)))
    costs = FloorCosts.mean([before, _one_process_costs(40)])
    print(
        f"the counter reads' own cost: the loop {costs.step_burst * 1e9:.0f} ns a lane-step "
        f"without them; the paper points {min(c_runs) * 1e9 / attempts:.0f} ns a lane-step "
        f"({attempts - int(ref.steps.sum())} of {attempts} steps rejected)"
    )
    counts = (int(ref.steps.sum()), int(ref.n_fit.sum()), 1, costs)
    floor, burst = floor_estimate(*counts), floor_estimate(*counts, burst=True)
    print(
        f"paper points, plain library: C {np.mean(c_runs) * 1e3:.1f} ms (mean of "
        f"{len(c_runs)}; fastest {min(c_runs) * 1e3:.1f}), floor {floor * 1e3:.1f} ms "
        f"({counts[0]} accepted steps x {costs.step * 1e9:.0f} ns + {counts[1]} grid points "
        f"x {costs.grid * 1e9:.1f} ns; burst: {burst * 1e3:.1f} ms at the fastest loop's "
        f"{costs.step_burst * 1e9:.0f} ns)"
    )
    print(f"c_over_burst_floor={min(c_runs) / burst:.3f} (the fastest chunk over the burst floor)")
    print(f"c_over_floor={np.mean(c_runs) / floor:.3f}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
