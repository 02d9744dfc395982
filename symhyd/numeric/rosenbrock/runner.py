"""Build, load (ctypes) and call the compiled Rosenbrock integrator."""

from __future__ import annotations

import ctypes
import math
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symhyd import toolchain
from symhyd.numeric.defaults import ERROR_CONTROLS
from symhyd.numeric.rosenbrock.source import PREFIX, library_source_for, model_key
from symhyd.numeric.rosenbrock.tableaus import DEFAULT_TABLEAU, TABLEAUS

__all__ = [
    "FAILURES",
    "ArgumentBlock",
    "argument_block",
    "CompiledIntegratorBuildError",
    "RosenbrockRun",
    "build_shared_library",
    "clear_libraries",
    "load_library",
    "default_cache_dir",
    "input_breakpoints",
    "integrate",
    "library_for",
    "library_generation",
]

#: Failure status codes of the C driver (0 inside, 1 escaped).
FAILURES = {
    2: "maximum number of steps between two output times (max_steps) reached",
    3: "step size too small",
    4: "non-finite right-hand side or state (repeated step reductions did not help)",
    5: "singular iteration matrix (I/(h gamma) - J)",
}


class CompiledIntegratorBuildError(toolchain.BuildError):
    """The compiled integrator could not be built (no compiler, or compiling failed)."""


def default_cache_dir() -> Path:
    """Where compiled integrators are cached (:func:`symhyd.toolchain.default_cache_dir`)."""
    return toolchain.default_cache_dir("compiled_integrator")


def build_shared_library(
    source: str, name: str, build_dir: Path | None = None, compiler: str | None = None
) -> Path:
    """Compile C ``source`` into ``<build_dir>/lib<name>-<hash>.so`` unless it exists.

    :func:`symhyd.toolchain.compile_shared` with the integrator's flags
    (:func:`symhyd.toolchain.integrator_flags`: built for this CPU where it is
    identified, the CPU then part of the name); raises :class:`CompiledIntegratorBuildError`.
    """
    return toolchain.compile_shared(
        source,
        name,
        build_dir=default_cache_dir() if build_dir is None else build_dir,
        compiler=compiler,
        extra_flags=toolchain.integrator_flags(),
        error=CompiledIntegratorBuildError,
        what="the compiled integrator (method='rosenbrock'; or use method='cvodes')",
    )


_LOCK = threading.Lock()
_LIBS: dict = {}


def load_library(
    key: str,
    signal_cls: type,
    tableau: str | None = None,
    problem_factory=None,
    unity: tuple[int, ...] = (),
):
    """``(ctypes library, integrate entry point)`` of the model keyed ``key``.

    Built on first use (:func:`build_shared_library`) from :func:`library_source_for`
    (``unity``: θ entries fixed at 1, folded into the model code); raises
    :class:`CompiledIntegratorBuildError` if building fails.
    """
    tableau = tableau or DEFAULT_TABLEAU
    memo = (key, signal_cls.kind, tableau, unity)
    if memo in _LIBS:
        return _LIBS[memo]
    with _LOCK:
        src = library_source_for(key, signal_cls, tableau, problem_factory, unity)
        safe = "".join(c if c.isalnum() else "_" for c in key.split(":", 1)[-1])[:24]
        tag = "_special" if unity else ""
        path = build_shared_library(src.text, f"{PREFIX}_{tableau}_{safe}_{signal_cls.kind}{tag}")
        lib = ctypes.CDLL(str(path))
    fn = lib.ros_integrate
    fn.restype = ctypes.c_int
    vp, lg, db = ctypes.c_void_p, ctypes.c_long, ctypes.c_double
    # z0, p, n_out, tau_out, n_break, tau_break, rtol, atol, max_steps, escape_rtol, h0,
    # x_out, result, counts
    fn.argtypes = [vp, vp, lg, vp, lg, vp, db, db, lg, db, db, vp, vp, vp]
    fw = lib.ros_integrate_w
    fw.restype = ctypes.c_int
    fw.argtypes = [*fn.argtypes, lg]  # ..., errw (ERROR_CONTROLS index)
    ex = lib.ros_experiment
    ex.restype = ctypes.c_long
    # npts, np, z0, p, n_out, boff, brk, na, Abar, zh0, hstep, Cy, rtol, atol, max_steps,
    # escape_rtol, status, face, res, counts, n_fit, fit, x_keep, xhat_keep, lanes, seconds
    ex.argtypes = [lg, lg, *[vp] * 10, db, db, lg, db, *[vp] * 8, lg, vp]
    sm = lib.ros_simulate_many
    sm.restype = ctypes.c_long
    # npts, np, n_out, z0, p, tau_out, boff, brk, rtol, atol, max_steps, escape_rtol,
    # status, x_out, res, counts, lanes
    sm.argtypes = [lg, lg, lg, *[vp] * 5, db, db, lg, db, *[vp] * 4, lg]
    smw = lib.ros_simulate_many_w
    smw.restype = ctypes.c_long
    smw.argtypes = [*sm.argtypes, lg]  # ..., lanes, errw
    sl = lib.ros_step_loop
    sl.restype = ctypes.c_double
    sl.argtypes = [vp, vp, db, db, lg, lg]  # z0, p, tau, h, n, lanes
    _LIBS[memo] = (lib, fn)
    return lib, fn


def library_for(problem, tableau: str | None = None):
    """:func:`load_library` of a :class:`~symhyd.numeric.problem.ScaledProblem`."""
    return load_library(model_key(problem.model), problem.signal_cls, tableau, lambda: problem)


@dataclass
class ArgumentBlock:
    """The arguments of a library entry point in one block, for its ``<name>_args`` twin
    (``ros_experiment_args``, ``ros_simulate_many_w_args``): a caller fills :attr:`values`
    once and calls :attr:`call` with :attr:`ref`, so that ctypes converts one pointer a
    call (26 arguments cost 2.1 µs, one 0.3 µs).

    Attributes
    ----------
    values : ctypes.Structure
        Field ``a<i>`` is argument i, typed from the entry point's argtypes.
    ref : ctypes.c_void_p
        Its address.
    call : ctypes function
        The ``_args`` entry point (restype that of the entry point).
    """

    values: ctypes.Structure
    ref: ctypes.c_void_p
    call: object


def argument_block(lib, name: str, args) -> ArgumentBlock:
    """:class:`ArgumentBlock` of ``lib.<name>`` (its argtypes set) with ``args``.

    Examples
    --------
    >>> from symhyd.numeric.signals import Sine
    >>> from symhyd.paper.experiment import chunk
    >>> lib, _ = load_library("library:cylinder", Sine, None, chunk._problem, chunk.UNITY)
    >>> block = argument_block(lib, "ros_simulate_many_w", [0] * 18)
    >>> block.values.a17, block.call(block.ref)  # no point to run
    (0, 0)
    """
    fn = getattr(lib, name)
    fields = [(f"a{i}", t) for i, t in enumerate(fn.argtypes)]
    values = type(f"{name}_args", (ctypes.Structure,), {"_fields_": fields})(
        *(a.value if isinstance(a, ctypes._SimpleCData) else a for a in args)
    )
    # A handle without argtypes: the one argument passes as it is.
    call = getattr(ctypes.CDLL(lib._name, handle=lib._handle), f"{name}_args")
    call.restype = fn.restype
    return ArgumentBlock(values, ctypes.c_void_p(ctypes.addressof(values)), call)


_GENERATION = [0]


def library_generation() -> int:
    """How many times :func:`clear_libraries` has run in this process: a caller that keeps
    a library's entry points (a prepared experiment) compares it to know they are current."""
    return _GENERATION[0]


def clear_libraries() -> None:
    """Forget the loaded libraries and sources of this process (tests)."""
    import symhyd.numeric.rosenbrock.source as source

    _LIBS.clear()
    source._SOURCES.clear()
    _GENERATION[0] += 1


def input_breakpoints(signal, t0: float, T: float) -> np.ndarray:
    """Normalized times τ in (0, 1) where the input changes sign.

    The valve flows B(r, u) switch branch with the sign of u, so the right-hand side is
    not smooth there; the compiled integrator ends steps exactly at these times.
    Zeros of a sine amplitude·sin(ω t + φ) are t = (kπ − φ)/ω; other signals have none.

    Parameters
    ----------
    signal : Signal
    t0, T : float
        Start and length of the time span [s or t*].
    """
    from symhyd.numeric.signals import Sine

    if not isinstance(signal, Sine) or signal.amplitude == 0.0:
        return np.zeros(0)
    amp, w, phase = signal.parameters()
    k0 = math.ceil((w * t0 + phase) / math.pi)
    k1 = math.floor((w * (t0 + T) + phase) / math.pi)
    if k1 < k0:
        return np.zeros(0)
    t = (np.arange(k0, k1 + 1) * math.pi - phase) / w
    tau = (t - t0) / T
    return tau[(tau > 0.0) & (tau < 1.0)]


@dataclass
class RosenbrockRun:
    """One run of the compiled integrator.

    Attributes
    ----------
    status : int
        0 inside, 1 escaped, >= 2 a failure code (:data:`FAILURES`).
    message : str
        The failure, else "".
    x : ndarray (n_in, nz)
        States at the first ``n_in`` grid times.
    tau_stop, tau_escape : float
        Normalized time where it stopped; of the escape (NaN if none).
    x_escape : ndarray (nz,)
    face : int
        Index of the face crossed, or -1.
    steps, rhs_evals, jacobians, rejected : int
    """

    status: int
    message: str
    x: np.ndarray
    tau_stop: float
    tau_escape: float
    x_escape: np.ndarray
    face: int
    steps: int
    rhs_evals: int
    jacobians: int
    rejected: int


def integrate(
    problem,
    z0,
    p,
    tau,
    rtol,
    atol,
    max_steps,
    escape_rtol,
    tableau=None,
    breakpoints=None,
    error_control: str = "mixed",
) -> RosenbrockRun:
    """Run the compiled integrator once.

    Parameters
    ----------
    problem : ScaledProblem
        :func:`symhyd.numeric.problem.scaled_problem` (model, Sine or Constant).
    z0 : ndarray (nz,)
        Scaled initial state x0 / x_scale (inside Ω).
    p : ndarray
        The integrator parameter vector of the scaled problem (θ, x_scale, t0, T, eps,
        freeze, signal parameters).
    tau : ndarray (N,)
        Normalized output times, increasing, tau[0] = 0.
    rtol, atol, max_steps, escape_rtol
        As :func:`symhyd.numeric.simulation.simulate`.
    tableau : str, optional
        Key of :data:`TABLEAUS` (default :data:`DEFAULT_TABLEAU`).
    breakpoints : ndarray, optional
        Increasing τ where the right-hand side is not smooth (:func:`input_breakpoints`).
    error_control : {"mixed", "running-max"}
        The error weights (:data:`symhyd.numeric.defaults.ERROR_CONTROLS`): ``"mixed"``
        atol + rtol max(|z_i|, |z_new,i|); ``"running-max"`` the absolute part capped at
        rtol times the running maximum of |z_i| (``driver.c``, ``run_t.errw``).

    Returns
    -------
    RosenbrockRun
    """
    tableau = tableau or DEFAULT_TABLEAU
    lib, fn = library_for(problem, tableau)
    errw = ERROR_CONTROLS.index(error_control)
    nz = problem.n_x
    z0 = np.ascontiguousarray(z0, dtype=float)
    p = np.ascontiguousarray(p, dtype=float)
    tau = np.ascontiguousarray(tau, dtype=float)
    brk = np.ascontiguousarray(np.zeros(0) if breakpoints is None else breakpoints, dtype=float)
    n = len(tau)
    x_out = np.empty((n, nz))
    result = np.empty(2 + nz)
    counts = np.zeros(8, dtype=np.int_)
    args = (
        z0.ctypes.data,
        p.ctypes.data,
        n,
        tau.ctypes.data,
        len(brk),
        brk.ctypes.data,
        rtol,
        atol,
        int(max_steps),
        escape_rtol,
        0.0,
        x_out.ctypes.data,
        result.ctypes.data,
        counts.ctypes.data,
    )
    # The mixed test through the original entry point (the FMU's and the experiment's).
    status = lib.ros_integrate_w(*args, errw) if errw else fn(*args)
    message = ""
    if status in FAILURES:
        message = (
            f"{TABLEAUS[tableau]['name']} failed: {FAILURES[status]} "
            f"at normalized time tau = {result[0]:.9g}"
        )
    return RosenbrockRun(
        status=int(status),
        message=message,
        x=x_out[: int(counts[3])],
        tau_stop=float(result[0]),
        tau_escape=float(result[1]),
        x_escape=result[2:].copy(),
        face=int(counts[6]),
        steps=int(counts[1]),
        rhs_evals=int(counts[2]),
        jacobians=int(counts[4]),
        rejected=int(counts[5]),
    )
