"""The floor of a sweep measured on this host: what its C steps and grid points cost.

:func:`measured_floor_costs` times the model's C step (``ros_step_loop``: the Jacobian,
the stages, the error norm and its power of a step, four lanes side by side as
``ros_experiment`` computes them, in a tight loop) and the marginal cost of a grid point
(the same points on a grid 8x finer), with all the sweep's workers computing at once;
:func:`floor_estimate` multiplies them by a sweep's counts. Used by ``bench_sweep``
(``wall_over_floor``), ``bench_floor_gap`` and ``bench_layout``.

Two statistics of the same timings (:class:`FloorCosts`):

- *sustained* (``step``, ``grid``): the time of all the loops over all their steps, and
  of all the grid runs. This is the speed the host gives work that runs on, as a sweep
  does, and the floor ``wall_over_floor`` divides by.
- *burst* (``step_burst``, ``grid_burst``): the fastest of the short loops and grid
  runs. On a shared host a vCPU's speed drifts over seconds and dips for milliseconds.
  On one 2-vCPU host the 500-step loop took 277 ns a step at its fastest and 406 ns
  in the median over 6 s of loops on one vCPU (367 and 379 on the other). The fastest
  sub-millisecond window is a speed that no job lasting seconds keeps, so the burst
  floor is reported under its own name.
"""

from __future__ import annotations

import functools
from dataclasses import astuple, dataclass

import numpy as np

from symhyd.experiment.compiled_experiment import LANES

#: The point whose steps time the model's C step (mid-range groups, a low frequency).
FLOOR_POINT = (1.0, 0.8, 0.035, 0.02)


@dataclass(frozen=True)
class FloorCosts:
    """Seconds per step and per grid point of the sweep's C experiment on this host."""

    #: sustained: all the loops' time over all their steps [s]
    step: float
    #: sustained: the grid runs' added time over their added grid points [s]
    grid: float
    #: the fastest 500-step loop, per step [s]
    step_burst: float
    #: the fastest grid runs, per added grid point [s]
    grid_burst: float

    @staticmethod
    def mean(costs) -> FloorCosts:
        """The mean of several measurements (processes, or before and after a run)."""
        rows = [astuple(c) for c in costs]
        return FloorCosts(*(float(np.mean(col)) for col in zip(*rows, strict=True)))


def measured_floor_costs(workers: int = 1, repeats: int = 40) -> FloorCosts:
    """The costs of the sweep's C experiment on this host, with ``workers`` processes
    computing at once.

    Each of ``workers`` processes (forked, started together at a barrier) times
    :func:`_one_process_costs`; the costs are the mean over the processes. With
    ``workers`` = 1 this process alone does it.

    Why at once: a sweep keeps all its workers busy, and on hosts whose cores share
    execution units (SMT siblings; the virtual CPUs of a cloud host) a core computes
    slower while its sibling computes too. On the 2-vCPU host this benchmark was written
    on the tight loop took 360 ns a step alone and 530 ns while the other vCPU ran a
    Python busy loop, so a floor timed in one process on an idle sibling prices the
    sweep's steps at a speed its workers never have.
    """
    if workers <= 1:
        return _one_process_costs(repeats)
    import multiprocessing as mp

    _step_loop_inputs()  # build once, before the fork
    ctx = mp.get_context("fork")
    barrier, queue = ctx.Barrier(workers), ctx.Queue()
    procs = [
        ctx.Process(target=_costs_at_barrier, args=(barrier, queue, repeats))
        for _ in range(workers)
    ]
    for pr in procs:
        pr.start()
    costs = [queue.get(timeout=120) for _ in procs]
    for pr in procs:
        pr.join()
    return FloorCosts.mean(costs)


def _costs_at_barrier(barrier, queue, repeats):
    barrier.wait()
    queue.put(_one_process_costs(repeats))


def _one_process_costs(repeats: int = 40) -> FloorCosts:
    """The costs timed in this process.

    Step: ``ros_step_loop`` of the library the sweep runs (the nondimensional cylinder
    specialised to θ_special) at :data:`FLOOR_POINT`, ``LANES`` lanes side by side as
    ``ros_experiment`` computes them: the Jacobian, the stages and the error norm of a
    step, in a tight loop (no step control, no output, no Python), at the mean step size
    of a real run of that point, 4 x ``repeats`` short loops (500 steps each). Grid point:
    the C time of the same points with a FIT grid 8x finer, less that of the default
    grid, per added grid point (the steps are the same: the grid is dense output), over
    ``max(3, repeats // 4)`` runs. Sustained: the totals; burst: the fastest loop and the
    fastest run on each grid. Steps and grid runs alternate, so that in
    :func:`measured_floor_costs` the processes overlap for all of it and both see the
    same spells of the host.
    """
    import ctypes

    from symhyd.paper.experiment import chunk

    lib, z0, p, h = _step_loop_inputs()
    vp = ctypes.c_void_p
    D, A, P, f = FLOOR_POINT
    pts = [(D, A, P, f), (0.5, 0.9, 0.07, f)]
    loops, base, fine = [], [], []
    rounds = max(3, repeats // 4)
    for _ in range(rounds):
        a = chunk.run_chunk(pts, amplitude=0.01, periods=5.0)
        b = chunk.run_chunk(pts, amplitude=0.01, periods=5.0, step=float(a.fit_step[0]) / 8)
        base.append(float(a.c_seconds.sum()))
        fine.append(float(b.c_seconds.sum()))
        for _ in range(16):
            loops.append(
                lib.ros_step_loop(vp(z0.ctypes.data), vp(p.ctypes.data), 0.0, h, 500, LANES)
            )
    extra = int(b.n_fit.sum() - a.n_fit.sum())
    if not np.array_equal(a.steps, b.steps):
        raise SystemExit("the floor's grid-point timing needs equal steps on both grids")
    return FloorCosts(
        step=float(np.mean(loops)),
        grid=max(sum(fine) - sum(base), 0.0) / (extra * rounds),
        step_burst=min(loops),
        grid_burst=max(min(fine) - min(base), 0.0) / extra,
    )


@functools.cache
def _step_loop_inputs():
    # (library, z0, p, h) of FLOOR_POINT: the sweep's library, the scaled start, the
    # integrator parameters and the mean step of a real run of the point.
    from symhyd.models.hydraulic_cylinder.parameters import theta_special
    from symhyd.numeric.defaults import DEFAULT_BOUNDARY_TOL
    from symhyd.numeric.rosenbrock import load_library
    from symhyd.numeric.signals import Sine, sine
    from symhyd.paper.experiment import chunk
    from symhyd.paper.experiment.setup import initial_state_function

    D, A, P, f = FLOOR_POINT
    r = chunk.run_chunk([FLOOR_POINT], amplitude=0.01, periods=5.0)
    lib, _ = load_library(f"library:{chunk.MODEL}", Sine, None, chunk._problem, chunk.UNITY)
    th = np.array(theta_special(D, A, P))
    x0 = np.array(initial_state_function("nondimensional")(D, A, P), dtype=float)
    xs = chunk._mapped("x_scale", 1)(th)[0].reshape(-1).copy()
    p = np.concatenate(
        [th, xs, [0.0, 5.0 / f, DEFAULT_BOUNDARY_TOL, 1.0], sine(0.01, f).parameters()]
    )
    return lib, x0 / xs, p, 1.0 / int(r.steps[0])


def floor_estimate(
    steps: int, grid_points: int, workers: int, costs: FloorCosts, burst: bool = False
) -> float:
    """Wall-time floor [s] of a sweep with these counts on ``workers`` cores: the measured
    C step times the steps, plus the measured cost per grid point times the grid points
    (sustained costs; the burst ones with ``burst``)."""
    t_step, t_grid = (costs.step_burst, costs.grid_burst) if burst else (costs.step, costs.grid)
    return (steps * t_step + grid_points * t_grid) / workers
