"""Benchmark: the map tools' direct simulations, the card's experiment vs the paper's run_point.

The map tools (``symhyd design-region``, ``symhyd tolerance``) confirm what a map says by
direct simulation. They run the one experiment of the model's card
(:class:`symhyd.design.map_model.MapModel`, in C by
:func:`symhyd.experiment.generic_points.compiled_points`); for the paper's cylinder the
same numbers as :func:`symhyd.paper.experiment.point.run_point`, whose nondimensional path
is the prepared one-point experiment (:mod:`symhyd.paper.experiment.prepared`). This script
times both routes side by side in one process, alternating, on the same questions:

* ``design_region`` on the paper grid at f* = 0.02 and 0.3 with ``--confirm`` crossings
  (both sides each, then the bisections), target FIT(force) >= 80 % at f* = 0.02 and
  existence at 0.3 (each point at both f*);
* ``tolerance`` of Figure 2's cylinder at +-5 % with the corner and box checks (its
  ``seconds["direct_checks"]``; the corners in the physical representation);
* ``brute_force``: sampled cylinders simulated in physical units.

The "paper" route is the same MapModel with the paper's ``run_point`` as its point
function (one call per point, as before the change). Timed: the CPU time (process time,
the host being shared) spent in the point function, and the simulations it ran. The last line is
``card_over_paper=<x>``: the card route's time / the paper route's over all three (< 1:
the card route is faster).

Usage::

    python benchmarks/bench_map_confirm.py --results paper.nc   # symhyd sweep --freq 0.02 0.3
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from symhyd.design.group_map import GroupMap  # noqa: E402
from symhyd.design.map_model import map_model  # noqa: E402
from symhyd.design.parameter_box import make_box  # noqa: E402
from symhyd.design.region import design_region  # noqa: E402
from symhyd.design.target import Target, parse_requirement  # noqa: E402
from symhyd.design.tolerance import brute_force, tolerance  # noqa: E402
from symhyd.paper.experiment.point import run_point  # noqa: E402

THETA = {"M": 14.0, "D": 3200.0, "L": 0.075, "A+": 7e-4, "A-": 5.4e-4, "b": 5.3e8}
THETA.update({"C": 1.6e-4, "P": 7e6})


class _Timed:
    """A point function that adds up the CPU time of its calls (``many`` kept if any)."""

    def __init__(self, inner):
        self.inner, self.seconds, self.points = inner, 0.0, 0
        if hasattr(inner, "many"):
            self.params = inner.params
            self.many = self._many

    def _clock(self, fn, n, *a, **k):
        t0 = time.process_time()
        try:
            return fn(*a, **k)
        finally:
            self.seconds += time.process_time() - t0
            self.points += n

    def __call__(self, *a, **k):
        return self._clock(self.inner, 1, *a, **k)

    def _many(self, values, freqs, **k):
        return self._clock(self.inner.many, len(values), values, freqs, **k)


def _with(mm, point_function):
    return dataclasses.replace(mm, point_function=point_function)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", required=True, help="paper-format sweep at f* = 0.02, 0.3")
    ap.add_argument("--confirm", type=int, default=8, help="crossings to confirm")
    ap.add_argument("--samples", type=int, default=200, help="brute-force samples")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    gm = GroupMap.open(args.results)
    card = map_model()
    paper = dataclasses.replace(card, point_function=run_point)
    target = Target((parse_requirement("fit", "force=80@0.02"), parse_requirement("exists", "0.3")))
    box = make_box(THETA, rel=0.05)

    def region(mm):
        t = _Timed(mm.point_function)
        design_region(gm, target, confirm=args.confirm, model=_with(mm, t))
        return t.seconds, t.points

    def tol(mm):
        t = _Timed(mm.point_function)
        tolerance(box, gm, samples=2000, seed=0, freqs=[0.02, 0.3], model=_with(mm, t))
        return t.seconds, t.points

    def brute(mm):
        t = _Timed(mm.point_function)
        brute_force(box, 0.3, samples=args.samples, seed=1, model=_with(mm, t))
        return t.seconds, t.points

    routes = {"card": card, "paper": paper}
    for mm in routes.values():  # warm up: libraries, caches
        region(mm), tol(mm), brute(mm)
    times = {(k, job): [] for k in routes for job in ("region", "tolerance", "brute")}
    counts = {}
    for _ in range(args.repeats):
        for k, mm in routes.items():
            for job, fn in (("region", region), ("tolerance", tol), ("brute", brute)):
                t, n = fn(mm)
                times[k, job].append(t)
                counts[job] = n
    print("CPU seconds of the direct simulations (process time: the host is shared)")
    print(f"{'job':10s} {'points':>11s} {'card [s]':>9s} {'paper [s]':>9s} {'ratio':>6s}")
    tot = {"card": 0.0, "paper": 0.0}
    for job in ("region", "tolerance", "brute"):
        c = statistics.median(times["card", job])
        p = statistics.median(times["paper", job])
        tot["card"] += c
        tot["paper"] += p
        print(f"{job:10s} {counts[job]:11d} {c:9.4f} {p:9.4f} {c / p:6.2f}")
    print(f"card_over_paper={tot['card'] / tot['paper']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
