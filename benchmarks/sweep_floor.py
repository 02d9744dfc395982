"""The floor of a sweep measured on this host: what its C steps and grid points cost.

:func:`measured_floor_costs` times the model's C step (``ros_step_loop``: the Jacobian,
the stages, the error norm and its power of a step, four lanes side by side as
``ros_experiment`` computes them, in a tight loop) and the marginal cost of a grid point
(the same points on a grid 8x finer), with all the sweep's workers computing at once;
:func:`floor_estimate` multiplies them by a sweep's counts. Used by ``bench_sweep``
(``wall_over_floor``) and ``bench_layout``.
"""

from __future__ import annotations

import functools

import numpy as np

from symhyd.experiment.compiled_experiment import LANES

#: The point whose steps time the model's C step (mid-range groups, a low frequency).
FLOOR_POINT = (1.0, 0.8, 0.035, 0.02)


def measured_floor_costs(workers: int = 1, repeats: int = 40) -> tuple[float, float]:
    """(seconds per step, seconds per grid point) of the sweep's C experiment on this host,
    with ``workers`` processes computing at once.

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
    return tuple(float(np.mean(c)) for c in zip(*costs, strict=True))


def _costs_at_barrier(barrier, queue, repeats):
    barrier.wait()
    queue.put(_one_process_costs(repeats))


def _one_process_costs(repeats: int = 40) -> tuple[float, float]:
    """(seconds per step, seconds per grid point) timed in this process.

    Step: ``ros_step_loop`` of the library the sweep runs (the nondimensional cylinder
    specialised to θ_special) at :data:`FLOOR_POINT`, ``LANES`` lanes side by side as
    ``ros_experiment`` computes them: the Jacobian, the stages and the error norm of a
    step, in a tight loop (no step control, no output, no Python), at the mean step size
    of a real run of that point; the minimum over 4 x ``repeats`` short loops (500 steps,
    a few tenths of a millisecond: most of them run without preemption). Grid point: the
    C time of the same points with a FIT grid 8x finer, less that of the default grid,
    per added grid point (the steps are the same: the grid is dense output), the minimum
    over ``max(3, repeats // 4)`` runs. Steps and grid runs alternate, so that in
    :func:`measured_floor_costs` the processes overlap for all of it.
    """
    import ctypes

    from symhyd.paper.experiment import chunk

    lib, z0, p, h = _step_loop_inputs()
    vp = ctypes.c_void_p
    D, A, P, f = FLOOR_POINT
    pts = [(D, A, P, f), (0.5, 0.9, 0.07, f)]
    t_step, base, fine = np.inf, np.inf, np.inf
    for _ in range(max(3, repeats // 4)):
        a = chunk.run_chunk(pts, amplitude=0.01, periods=5.0)
        b = chunk.run_chunk(pts, amplitude=0.01, periods=5.0, step=float(a.fit_step[0]) / 8)
        base, fine = min(base, float(a.c_seconds.sum())), min(fine, float(b.c_seconds.sum()))
        for _ in range(16):
            t = lib.ros_step_loop(vp(z0.ctypes.data), vp(p.ctypes.data), 0.0, h, 500, LANES)
            t_step = min(t_step, t)
    extra = int(b.n_fit.sum() - a.n_fit.sum())
    if not np.array_equal(a.steps, b.steps):
        raise SystemExit("the floor's grid-point timing needs equal steps on both grids")
    return t_step, max(fine - base, 0.0) / extra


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
    steps: int, grid_points: int, workers: int, t_step: float, t_grid: float
) -> float:
    """Wall-time floor [s] of a sweep with these counts on ``workers`` cores: the measured
    C step times the steps, plus the measured cost per grid point times the grid points."""
    return (steps * t_step + grid_points * t_grid) / workers
