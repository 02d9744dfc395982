"""The paper's experiment prepared for its options: ``exp = Experiment(...)``, then ``exp(point)``.

:func:`symhyd.paper.experiment.point.run_point` (compiled path) goes through
:func:`~symhyd.paper.experiment.chunk.run_chunk` for a chunk of one point: it validates the
options, sets up the test signal and grid, maps the casadi functions, packs arrays and
builds messages on every call, which costs more than the C experiment itself at f* ≥ 0.02.
:class:`Experiment` does the option checks, the library, the casadi buffers and the C
call's arrays (their ctypes addresses converted) once, and the per-frequency set-up (the
grid length, the sine's parameters, zeros and linear generator) once per f*. A call then
writes θ_special's groups and x*(0) into place and evaluates ONE fused casadi function
(:class:`symhyd.experiment.prepared.PointCall`, the core shared with any card's
:class:`~symhyd.experiment.prepared.PreparedExperiment`) that computes the state scale,
the start test, the scaled x*(0), Ā and C_z straight into the C call's arrays, in the
operations of the chunk, then makes one ``ros_experiment`` call (one lane): the results
are bit-identical to the chunk path and to the sweep (tests/test_prepared_experiment.py).
Python floats (or numpy float64) in range at a prepared f* skip the checks that would
pass them unchanged: about 5 µs of Python around the C call.

The nondimensional representation is prepared; ``representation="original"`` is
accepted and runs :func:`~symhyd.paper.experiment.point.run_points_compiled` per call.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np

from symhyd.experiment.point_result import PointResult
from symhyd.models.hydraulic_cylinder.parameters import (
    FIGURE2_THETA,
    ParameterError,
    theta_special,
    validate_groups,
)
from symhyd.numeric.defaults import (
    DEFAULT_ATOL,
    DEFAULT_BOUNDARY_TOL,
    DEFAULT_ESCAPE_RTOL,
    DEFAULT_MAX_STEPS,
    DEFAULT_RTOL,
    boundary_eps,
)
from symhyd.numeric.defaults import check_positive as _check_positive
from symhyd.numeric.fit import FIT_KEYS
from symhyd.numeric.fit import fit_step as _fit_step
from symhyd.numeric.rosenbrock.runner import library_generation
from symhyd.paper.experiment.settings import DEFAULT_AMPLITUDE, DEFAULT_PERIODS, REPRESENTATIONS
from symhyd.paper.experiment.setup import (
    MODEL,
    _reject_bools,
    check_time_grid,
    initial_state_function,
    test_setup,
)

__all__ = ["Experiment", "experiment_for"]

_FLOATS = (float, np.float64)  # the types whose values the fast path takes as they are


class Experiment:
    """:func:`~symhyd.paper.experiment.point.run_point` prepared for one set of options.

    Parameters
    ----------
    amplitude, periods, rtol, atol, boundary, boundary_tol, fit_step, representation, base_theta
        As :func:`~symhyd.paper.experiment.point.run_point` (checked here, once).

    Raises
    ------
    ParameterError
        A bad option (named).
    symhyd.toolchain.BuildError
        The compiled library cannot be built.

    Notes
    -----
    One instance per thread: a call fills the instance's own buffers.

    Examples
    --------
    >>> from symhyd.paper.experiment.prepared import Experiment
    >>> exp = Experiment()
    >>> r = exp(1.0, 0.8, 0.07, 10.0)
    >>> r.exists, sorted(r.fit)
    (True, ['force', 'p_minus', 'p_plus', 's'])
    >>> exp((1.0, 0.8, 0.07, 10.0)).fit == r.fit
    True
    """

    def __init__(
        self,
        *,
        amplitude=DEFAULT_AMPLITUDE,
        periods=DEFAULT_PERIODS,
        rtol=None,
        atol=None,
        boundary=None,
        boundary_tol=None,
        fit_step=None,
        representation="nondimensional",
        base_theta=FIGURE2_THETA,
    ):
        if representation not in REPRESENTATIONS:
            raise ParameterError(
                f"representation = {representation!r} is not known: allowed {list(REPRESENTATIONS)}"
            )
        self.amplitude = _check_positive("amplitude", amplitude)
        self.periods = _check_positive("periods", periods)
        self.fit_step = None if fit_step is None else _check_positive("fit_step", fit_step)
        self.boundary = "closed" if boundary is None else boundary
        tol = _check_positive(
            "boundary_tol", DEFAULT_BOUNDARY_TOL if boundary_tol is None else boundary_tol, 0.5
        )
        self.eps = boundary_eps(self.boundary, tol)
        self.rtol = _check_positive("rtol", DEFAULT_RTOL if rtol is None else rtol, 1.0)
        self.atol = _check_positive("atol", DEFAULT_ATOL if atol is None else atol)
        self.representation = representation
        self.base_theta = base_theta
        self._options = {
            "amplitude": amplitude,
            "periods": periods,
            "rtol": rtol,
            "atol": atol,
            "boundary": boundary,
            "boundary_tol": boundary_tol,
            "fit_step": fit_step,
            "representation": representation,
            "base_theta": base_theta,
        }
        self._setup_kw = {"amplitude": self.amplitude, "periods": self.periods}
        self._setup_kw["step"] = self.fit_step
        self._freqs: dict = {}
        self._ready = False
        self._last = None  # the _Frequency whose numbers the C call's arrays hold

    # ---- preparation (on the first nondimensional call) -------------------------------
    def _prepare(self) -> None:
        from symhyd.experiment.prepared import PointCall, may_feed_through
        from symhyd.numeric.rosenbrock import FAILURES, TABLEAUS, load_library
        from symhyd.numeric.rosenbrock.tableaus import DEFAULT_TABLEAU
        from symhyd.numeric.signals import Sine
        from symhyd.paper.experiment import chunk

        pc = chunk._pieces()
        self.nz, self.ny = pc.nz, pc.ny
        self.face_names = pc.face_names
        # Outputs without feedthrough: checked per point only where D is not identically
        # zero (for the cylinder it is, so no call pays the check).
        self._check_D = may_feed_through(pc.linearized)
        self.failures = FAILURES
        self.method_name = TABLEAUS[DEFAULT_TABLEAU]["name"]
        self.x0_of = initial_state_function("nondimensional")
        self.generation = library_generation()
        lib, _ = load_library(f"library:{MODEL}", Sine, None, chunk._problem, chunk.UNITY)
        functions = {
            "x_scale": pc.x_scale,
            "margins": pc.margins,
            "linearized": pc.linearized,
            "output_matrix": pc.output_matrix,
            "rows": range(pc.ny),
            "input_index": 0,
            "open_faces": pc.open_faces,
        }
        self._core = core = PointCall(
            lib, functions, n_params=4 + Sine.n_params, eps=self.eps, rtol=self.rtol,
            atol=self.atol, escape_rtol=DEFAULT_ESCAPE_RTOL, max_steps=DEFAULT_MAX_STEPS,
            lanes=1, raw=self._check_D,
        )  # fmt: skip
        self.sec = core.sec  # the C clock of the last call (benchmarks)
        # θ_special = (1, D*, 1, 1, A*, 1, 1, P*): the unity entries written once.
        th = theta_special(0.5, 0.5, 0.5)
        self._groups = tuple(i for i, v in enumerate(th) if v != 1.0)
        core.theta[:] = [1.0 if v == 1.0 else 0.0 for v in th]
        self._ready = True

    def _frequency(self, f: float):
        fq = self._freqs.get(f)
        if fq is None:
            st = test_setup(1.0, 1.0, 1.0, f, grid=False, **self._setup_kw)
            T = st["T_s"] * (self.periods / f)  # as run_chunk: where the grid ends
            if len(self._freqs) > 64:
                self._freqs.clear()
            fq = self._freqs[f] = self._core.frequency(T, st["n_steps"], st["u"], st["T_s"])
        return fq

    # ---- a point ----------------------------------------------------------------------
    def __call__(self, Dstar, Astar=None, Pstar=None, freq=None):
        """The experiment at (D*, A*, P*, f*) (four numbers, or one 4-sequence).

        Returns
        -------
        PointResult
            As :func:`~symhyd.paper.experiment.point.run_point`; ``wall_time`` is this call's.
        """
        t_start = time.perf_counter()
        if Astar is None and Pstar is None and freq is None:
            Dstar, Astar, Pstar, freq = Dstar
        if self.representation != "nondimensional":
            from symhyd.paper.experiment.compiled_points import run_points_compiled

            return run_points_compiled([(Dstar, Astar, Pstar, freq)], **self._options)[0]
        floats = _FLOATS
        fq = self._freqs.get(freq) if self._ready and type(freq) in floats else None
        if (
            fq is not None
            and type(Dstar) in floats
            and type(Astar) in floats
            and type(Pstar) in floats
            and 0.0 < Dstar < math.inf
            and 0.0 < Astar <= 1.0
            and 0.0 < Pstar < math.inf
        ):
            # Floats in range at a prepared f* (its grid checked when prepared): the
            # checks below would pass them as these floats.
            D, A, P, f = float(Dstar), float(Astar), float(Pstar), float(freq)
        else:
            _reject_bools(Dstar=Dstar, Astar=Astar, Pstar=Pstar, freq=freq)
            D, A, P = validate_groups(Dstar, Astar, Pstar)
            f = _check_positive("freq (f*)", freq)
            h = _fit_step(f) if self.fit_step is None else self.fit_step
            check_time_grid(self.periods / f / h)
            if not self._ready:
                self._prepare()
            fq = self._frequency(f)
        core = self._core
        th = core.theta
        iD, iA, iP = self._groups
        th[iD], th[iA], th[iP] = D, A, P
        core.x0[:] = self.x0_of(D, A, P)
        inside = core.evaluate(fq)
        if self._check_D and core.D.any():
            raise ValueError("the FIT in C needs outputs without feedthrough (D = 0)")
        if inside:
            status, face, steps, evals, n_fit, fit, tau_e, res0 = core.run(fq)
            te = tau_e * fq.T / fq.T_s if status == 1 else math.nan
        else:
            # A start outside Ω (or on it, open convention) escapes at t = 0 (simulate()).
            status, face, steps, evals, n_fit = 1, int(np.argmin(core.m0)), 0, 0, 1
            fit, te, res0 = [math.nan] * self.ny, 0.0, 0.0
        names = self.face_names
        if status == 0:
            message, reason, te_out = "stayed inside Omega", None, None
        elif status == 1:
            reason, te_out = names[face], float(te)
            if inside:
                message = f"left Omega through {reason} at t = {te:.12g}"
            else:
                message = f"initial state is not inside Omega ({self.boundary} boundary): {reason}"
        else:
            reason, te_out = None, None
            t_last = (n_fit - 1) * fq.h / fq.T_s
            message = (
                f"{self.method_name} failed: {self.failures.get(status, status)} at normalized "
                f"time tau = {res0:.9g} (last output time reached: t = {t_last:.9g})"
            )
        wall = time.perf_counter() - t_start
        return PointResult(
            Dstar=D,
            Astar=A,
            Pstar=P,
            freq=f,
            exists=status == 0,
            escape_time=te_out,
            escape_reason=reason,
            fit=dict(zip(FIT_KEYS, fit, strict=True)),
            steps=steps,
            rhs_evals=evals,
            wall_time=wall,
            status="inside" if status == 0 else "escaped" if status == 1 else "integrator_failure",
            message=message,
            representation=self.representation,
            boundary=self.boundary,
            n_fit=n_fit,
            fit_step=fq.h / fq.T_s,
            timings={"experiment": wall},
        )


_EXPERIMENTS: dict = {}


def experiment_for(**options) -> Experiment:
    """The nondimensional :class:`Experiment` of these options, from a small cache (the
    last 8 option sets): a loop of :func:`~symhyd.paper.experiment.point.run_point` calls
    prepares once.

    Parameters
    ----------
    **options
        Keyword options of :class:`Experiment` (amplitude, periods, rtol, atol,
        boundary, boundary_tol, fit_step).

    Returns
    -------
    Experiment

    Examples
    --------
    >>> from symhyd.paper.experiment.prepared import experiment_for
    >>> experiment_for(rtol=1e-8) is experiment_for(rtol=1e-8)
    True
    """
    try:
        # Per thread: an Experiment's buffers are its own (the numerics are not thread-safe).
        key = (threading.get_ident(), *sorted(options.items()))
        hit = _EXPERIMENTS.get(key)
    except TypeError:  # unhashable option values: prepared, not kept
        key = hit = None
    if hit is not None and hit._ready:
        if hit.generation != library_generation():  # the libraries were cleared: rebuild
            hit = None
    if hit is None:
        hit = Experiment(**options)
        if key is not None:
            if len(_EXPERIMENTS) >= 8:
                _EXPERIMENTS.clear()
            _EXPERIMENTS[key] = hit
    return hit
