"""One simulator for the nominal model, with numerical existence (escape from Ω).

:func:`simulate` integrates the original representation (1)(2) with casadi's CVODES
(variable-step, variable-order BDF with Newton iterations and the exact Jacobian from
casadi's algorithmic differentiation). The nondimensional model (3)(4) is *the same call*
with θ_special(θ*) = (1, D*, 1, 1, A*, 1, 1, P*), the scaled initial state X_s⁻¹x(0) and
the scaled input (Theorem 1): there is no second code path.

How a call works
----------------
1. The integrator is built once per (output-grid shape, signal kind, tolerances,
   backend) and reused: θ, the signal's numbers, the time span and the boundary
   convention are integrator *parameters*. Time is normalized, τ = (t − t0)/(t_N − t0),
   so every uniform grid with the same number of points shares one integrator.
2. The state is integrated in units of a per-state scale ``x_scale`` (the error weights).
   The default scales (L, sqrt(M L A+ P), P, P) transform like the state under
   Proposition 1, so the error control is invariant under the scaling: the original and
   the nondimensional run take the same steps.
3. Inside Ω the dynamics are exactly the model's. Outside, the right-hand side is
   *frozen* (zero): the integrator steps across the boundary once, reduces its step at
   the discontinuity and then coasts to the end for free, so an escape never costs the
   step-size collapse of integrating into s → ±L/2. A clock state (dc/dτ = 1 inside,
   0 outside) records where the freeze happened. The right-hand side is evaluated at the
   state projected onto the closed box (s clamped to ±L/2 (1 − 1e-12), pressures to
   [0, P]) and with guarded square roots, so nothing outside Ω is NaN.
4. The escape time is then root-found: from the last grid point inside, the *unfrozen*
   (continuously continued) dynamics are re-integrated to trial times and the first
   crossing of the smallest normalized face margin is located by the Illinois method to
   a relative accuracy of ``escape_rtol`` (default 1e-9) in t_e − t0, within a bracket
   started around the clock's estimate.

``method="rosenbrock"`` integrates *the same* dynamics (this module's ``_dae``: translated
right-hand side, clamps, freeze) with a compiled Rodas5P instead, one C call per
simulation (:mod:`symhyd.numeric.rosenbrock`); :func:`symhyd.experiment.point.run_point`
uses it by default.

Region and boundary conventions (READING-NOTES §3)
--------------------------------------------------
Ω = (−L/2, L/2) × R × [0, P]²: open in s, closed in the pressures. Escape reasons are
the faces ``s_upper`` (s ≥ L/2), ``s_lower`` (s ≤ −L/2), ``p_plus_low``, ``p_plus_high``,
``p_minus_low``, ``p_minus_high``.

``boundary="closed"`` (default)
    A pressure in [−tol P, (1 + tol) P] is inside (tol = ``boundary_tol``, default 1e-9,
    covers rounding such as (A+/A−)·P/2 = P(1 + 1 ulp)). Leaving means going strictly
    beyond. A start *on* the boundary whose pressure moves inward stays inside: on the
    slice A* = 0.5 the test start has p−*(0) = P*, and CASE-a at f* = 0.001 then escapes
    through ``s_upper`` at t* ≈ 288, as the paper's narrative (Figure 4(a)) says.
``boundary="open"`` (alias ``"paper"``)
    Only the interior counts: a pressure within tol·P of 0 or P has left. A start on
    the boundary is an escape at t = t0. This reproduces the paper's "no numerical
    existence for A* ≤ 0.5 at every frequency" (Figure 3); it is not the reading of the
    closed Ω the paper defines.

Tolerances
----------
``rtol = 1e-9`` and ``atol = 1e-11`` (``atol`` in units of ``x_scale``: 1e-11 L for s,
1e-11 P for the pressures). The escape time is the most demanding quantity (an error δx
in the state moves t_e by δx divided by the speed at which the face is approached, which
is small for a tangential crossing). Against a reference at rtol = 1e-11 on 27 points of
the paper's grid (all 8 frequencies, 8 escapes; ``benchmarks/bench_point.py`` points):

========  =======================  ==================  ====================
rtol      worst rel. error of t*_e  worst FIT error     time (rtol 1e-8 = 1)
========  =======================  ==================  ====================
1e-6      8.6e-5                    7.0 points          0.73
1e-8      2.2e-6                    0.07 points         1
1e-9      3.5e-7                    0.006 points        1.2
========  =======================  ==================  ====================

The worst case is CASE-a at f* = 0.3, where p-* grazes P*. rtol = 1e-9 is the loosest
of these that meets the 1e-6 escape-time requirement everywhere on the sample.
``max_steps`` caps the CVODES steps between two output times (CVODES' own semantics).
"""

from __future__ import annotations

import math
import re
from collections import OrderedDict
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from symhyd.models.hydraulic_cylinder.parameters import ParameterError, as_theta
from symhyd.numeric.signals import FunctionSignal, Signal, as_signal

__all__ = [
    "ESCAPE_REASONS",
    "BOUNDARY_CONVENTIONS",
    "BACKENDS",
    "METHODS",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "DEFAULT_BOUNDARY_TOL",
    "DEFAULT_MAX_STEPS",
    "SimulationResult",
    "simulate",
    "natural_state_scale",
    "region_margins",
]

#: Faces of Ω, in the order of :func:`region_margins`.
ESCAPE_REASONS: tuple[str, ...] = (
    "s_upper",
    "s_lower",
    "p_plus_low",
    "p_plus_high",
    "p_minus_low",
    "p_minus_high",
)
#: Boundary conventions; "paper" is an alias of "open".
BOUNDARY_CONVENTIONS: tuple[str, ...] = ("closed", "open", "paper")
#: Right-hand-side backends.
BACKENDS: tuple[str, ...] = ("casadi", "generated")
#: Integration methods: casadi's CVODES (BDF), or the compiled Rosenbrock (Rodas5P) of
#: :mod:`symhyd.numeric.rosenbrock` (named signals only).
METHODS: tuple[str, ...] = ("cvodes", "rosenbrock")

DEFAULT_RTOL = 1e-9
DEFAULT_ATOL = 1e-11
DEFAULT_BOUNDARY_TOL = 1e-9
DEFAULT_MAX_STEPS = 100_000
DEFAULT_ESCAPE_RTOL = 1e-9

#: s is clamped to ±L/2 (1 − S_CLAMP) inside the right-hand side (finite volumes).
S_CLAMP = 1e-12

# Parameter vector layout of the integrators.
_N_FIXED = 16  # theta(8), x_scale(4), t0, T, eps, freeze


@dataclass
class SimulationResult:
    """Result of :func:`simulate`.

    Attributes
    ----------
    t : ndarray (N,)
        Output times reached inside Ω (the grid up to the escape) [s or t*].
    x : ndarray (N, 4)
        State (s, p_m, p+, p-) at ``t`` [m, kg m/s, Pa, Pa]; never NaN.
    y : ndarray (N, 4)
        Measured outputs y0 = (p+, p-, f, s) at ``t`` [Pa, Pa, N, m] (a property).
    theta : tuple
        The θ simulated.
    status : str
        ``"inside"`` (no escape on the grid's span), ``"escaped"`` or
        ``"integrator_failure"``.
    escape_time : float or None
        First time the state leaves Ω (root-found), else None.
    escape_reason : str or None
        One of :data:`ESCAPE_REASONS`, else None.
    x_escape : ndarray (4,) or None
        State at ``escape_time`` (on the outer side of the crossing, within
        ``escape_rtol``).
    message : str
        Human-readable summary; the integrator's own message on a failure.
    steps, rhs_evals : int
        CVODES steps and right-hand-side evaluations, over all integrator calls.
    boundary : str
        The boundary convention used.
    """

    t: np.ndarray
    x: np.ndarray
    theta: tuple
    status: str
    escape_time: float | None = None
    escape_reason: str | None = None
    x_escape: np.ndarray | None = None
    message: str = ""
    steps: int = 0
    rhs_evals: int = 0
    boundary: str = "closed"
    _y: np.ndarray | None = field(default=None, repr=False)

    @property
    def y(self) -> np.ndarray:
        """Measured outputs y0 = (p+, p-, f, s) at ``t`` (computed on first access)."""
        if self._y is None:
            from symhyd.numeric.functions import outputs

            self._y = outputs(self.x, self.theta)
        return self._y

    @property
    def exists(self) -> bool:
        """Numerical existence: the state stayed in Ω over the whole grid."""
        return self.status == "inside"


# ---------------------------------------------------------------------------------------
# The region
# ---------------------------------------------------------------------------------------


def region_margins(s, p_plus, p_minus, L, P, eps):
    """Normalized distances to the six faces of Ω (positive inside).

    Works on numpy arrays and on casadi expressions alike (plain arithmetic).

    Parameters
    ----------
    s, p_plus, p_minus : array or casadi expression
        Displacement [m] and pressures [Pa].
    L, P : float or casadi expression
        Stroke [m] and source pressure [Pa].
    eps : float or casadi expression
        Signed boundary tolerance: +tol for the closed convention, −tol for the open one.

    Returns
    -------
    list of 6
        In the order of :data:`ESCAPE_REASONS`. The s margins must be > 0 and the
        pressure margins >= 0 to be inside.
    """
    return [
        0.5 - s / L,
        0.5 + s / L,
        p_plus / P + eps,
        1.0 + eps - p_plus / P,
        p_minus / P + eps,
        1.0 + eps - p_minus / P,
    ]


def _inside_np(m) -> np.ndarray:
    return (m[0] > 0) & (m[1] > 0) & (m[2] >= 0) & (m[3] >= 0) & (m[4] >= 0) & (m[5] >= 0)


def _inside_grid(X: np.ndarray, L: float, P: float, eps: float) -> np.ndarray:
    # The same test as region_margins/_inside_np, with fewer temporaries (long grids).
    lo, hi = -eps * P, (1.0 + eps) * P
    pp, pn = X[:, 2], X[:, 3]
    ok = np.abs(X[:, 0]) < 0.5 * L
    ok &= pp >= lo
    ok &= pp <= hi
    ok &= pn >= lo
    ok &= pn <= hi
    return ok


def natural_state_scale(theta) -> np.ndarray:
    """Per-state error scales (L, sqrt(M L A+ P), P, P) [m, kg m/s, Pa, Pa].

    They transform like the state under Proposition 1 (X_s), so CVODES' error control is
    the same in the original and the nondimensional representation. sqrt(M L A+ P) is the
    momentum reached when the force A+ P acts over the stroke L.
    """
    M, D, L, Ap, Am, b, C, P = as_theta(theta)
    return np.array([L, math.sqrt(M * L * Ap * P), P, P])


# ---------------------------------------------------------------------------------------
# Integrator construction (cached)
# ---------------------------------------------------------------------------------------


def _backend_function(backend: str):
    if backend == "casadi":
        from symhyd.numeric.functions import guarded_rhs_function

        return guarded_rhs_function(), ca.SX
    if backend == "generated":
        try:
            from symhyd.codegen import load_generated_rhs
        except ImportError as exc:  # pragma: no cover - depends on the codegen package
            raise ParameterError(
                f"backend 'generated' needs symhyd.codegen.load_generated_rhs ({exc})"
            ) from None
        F = load_generated_rhs()
        if (
            F.n_in() != 3
            or F.n_out() != 1
            or [F.numel_in(i) for i in range(3)] != [4, 1, 8]
            or F.numel_out(0) != 4
        ):
            raise ParameterError(
                "backend 'generated': load_generated_rhs() must return a Function "
                f"(x[4], u, theta[8]) -> (xdot[4]), got {F}"
            )
        return F, ca.MX
    raise ParameterError(f"backend = {backend!r} is not known: allowed {list(BACKENDS)}")


def _dae(backend: str, signal_cls: type):
    F, sym = _backend_function(backend)
    n_sig = signal_cls.n_params
    z = sym.sym("z", 5)
    tau = sym.sym("tau")
    p = sym.sym("p", _N_FIXED + n_sig)
    th, xs = p[0:8], p[8:12]
    t0, T, eps, freeze = p[12], p[13], p[14], p[15]
    L, P = th[2], th[7]
    x = z[0:4] * xs
    m = region_margins(x[0], x[2], x[3], L, P, eps)
    inside = ca.logic_and(m[0] > 0, m[1] > 0)
    for k in range(2, 6):
        inside = ca.logic_and(inside, m[k] >= 0)
    alive = ca.logic_or(inside, freeze == 0)
    half = 0.5 * L * (1.0 - S_CLAMP)
    x_c = ca.vertcat(
        ca.fmin(ca.fmax(x[0], -half), half),
        x[1],
        ca.fmin(ca.fmax(x[2], 0.0), P),
        ca.fmin(ca.fmax(x[3], 0.0), P),
    )
    t = t0 + tau * T
    dae = {"x": z, "t": tau, "p": p}
    if signal_cls is FunctionSignal:
        # Piecewise-linear input: control column k holds (u at interval start, slope in τ,
        # interval start τ) for the output interval ending at τ_k.
        uc = sym.sym("uc", 3)
        u = uc[0] + uc[1] * (tau - uc[2])
        dae["u"] = uc
    else:
        u = signal_cls.casadi_expr(t, p[_N_FIXED:])
    f = F(x_c, u, th)
    rate = ca.vertcat(T * f / xs, 1.0)
    dae["ode"] = ca.if_else(alive, rate, ca.DM.zeros(5))
    return dae


class _Runner:
    """A cached CVODES integrator with preallocated buffers (casadi FunctionBuffer)."""

    def __init__(self, dae, grid: np.ndarray, rtol: float, atol: float, max_steps: int, nu):
        opts = {
            "reltol": rtol,
            "abstol": atol,
            "max_num_steps": int(max_steps),
            "disable_internal_warnings": True,
        }
        self.n_out = len(grid)
        self.integrator = ca.integrator("nominal", "cvodes", dae, 0.0, list(grid), opts)
        self.x0 = np.zeros(5)
        self.p = np.zeros(self.integrator.numel_in(2))
        self.out = np.zeros((self.n_out, 5))
        self.buf, self._eval = self.integrator.buffer()
        self.buf.set_arg(0, memoryview(self.x0))
        self.buf.set_arg(2, memoryview(self.p))
        self.buf.set_res(0, memoryview(self.out))
        self.u = None
        if nu:
            self.u = np.zeros((self.n_out, nu))
            self.buf.set_arg(3, memoryview(self.u))

    def run(self) -> tuple[str | None, int, int]:
        """Integrate; returns (error message or None, steps, rhs evaluations)."""
        self.out.fill(np.nan)
        err = None
        try:
            self._eval()
        except RuntimeError as exc:
            err = _clean_message(str(exc))
        try:
            st = self.buf.stats()
            steps, evals = int(st.get("nsteps", 0)), int(st.get("nfevals", 0))
            if err is not None and "tcur" in st:
                err += f" at normalized time tau = {float(st['tcur']):.9g}"
        except Exception:  # pragma: no cover - stats are best effort
            steps, evals = 0, 0
        return err, steps, evals


def _clean_message(text: str) -> str:
    m = re.search(r'CVode returned "([A-Z_]+)"', text)
    if m:
        return f"CVODES failed with {m.group(1)}"
    return text.strip().splitlines()[-1] if text.strip() else "integrator failed"


_RUNNERS: OrderedDict = OrderedDict()
_MAX_RUNNERS = 48


def _runner(backend, signal: Signal, grid_key, grid, rtol, atol, max_steps) -> _Runner:
    key = (backend, type(signal), grid_key, rtol, atol, max_steps)
    r = _RUNNERS.get(key)
    if r is None:
        dae = _dae(backend, type(signal))
        r = _Runner(
            dae, grid, rtol, atol, max_steps, 3 if isinstance(signal, FunctionSignal) else 0
        )
        _RUNNERS[key] = r
        if len(_RUNNERS) > _MAX_RUNNERS:
            _RUNNERS.popitem(last=False)
    else:
        _RUNNERS.move_to_end(key)
    return r


# ---------------------------------------------------------------------------------------
# Validation
# ---------------------------------------------------------------------------------------


def check_positive(name, value, upper=None) -> float:
    """A finite number in (0, upper) (or > 0), else ParameterError naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0 or (upper is not None and v >= upper):
        rng = f"0 < {name} < {upper}" if upper is not None else f"{name} > 0"
        raise ParameterError(f"{name} = {value!r} is out of range: allowed {rng}")
    return v


def _boundary_eps(boundary: str, tol: float) -> float:
    if boundary not in BOUNDARY_CONVENTIONS:
        raise ParameterError(
            f"boundary = {boundary!r} is not known: allowed {list(BOUNDARY_CONVENTIONS)}"
        )
    return tol if boundary == "closed" else -tol


def _check_grid(t_grid) -> np.ndarray:
    try:
        t = np.asarray(t_grid, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ParameterError("t_grid must be a 1-D array of times") from None
    if t.size < 2:
        raise ParameterError(f"t_grid needs at least 2 times, got {t.size}")
    if not np.all(np.isfinite(t)):
        raise ParameterError("t_grid must be finite")
    if not np.all(np.diff(t) > 0):
        raise ParameterError("t_grid must be strictly increasing")
    return t


def _grid_key(t: np.ndarray) -> tuple[tuple, np.ndarray]:
    n = len(t) - 1
    tau = (t - t[0]) / (t[-1] - t[0])
    uniform = np.arange(n + 1) / n
    if np.max(np.abs(tau - uniform)) <= 1e-12:
        return ("uniform", n), uniform
    return ("grid", n, hash(tau.tobytes())), tau


# ---------------------------------------------------------------------------------------
# simulate
# ---------------------------------------------------------------------------------------


def simulate(
    theta,
    x0,
    u,
    t_grid,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    x_scale=None,
    boundary: str = "closed",
    boundary_tol: float = DEFAULT_BOUNDARY_TOL,
    backend: str = "casadi",
    max_steps: int = DEFAULT_MAX_STEPS,
    escape_rtol: float = DEFAULT_ESCAPE_RTOL,
    method: str = "cvodes",
) -> SimulationResult:
    """Simulate the nominal model (1)(2) on a time grid and detect the escape from Ω.

    Parameters
    ----------
    theta : sequence of 8 floats
        (M, D, L, A+, A-, b, C, P) in SI units; θ_special(D*, A*, P*) for the
        nondimensional model (3)(4).
    x0 : sequence of 4 floats
        Initial state (s, p_m, p+, p-) [m, kg m/s, Pa, Pa] at ``t_grid[0]``.
    u : Signal, float or callable
        Spool displacement u(t) [m]: a named signal (:func:`symhyd.numeric.signals.sine`,
        :func:`~symhyd.numeric.signals.constant`, evaluated inside the integrator), a number
        (constant), or a callable u(t) (sampled on the grid, linear in between).
    t_grid : 1-D array
        Strictly increasing output times [s] (t* for the nondimensional model).
    rtol, atol : float
        CVODES relative tolerance and absolute tolerance in units of ``x_scale``
        (defaults 1e-9 and 1e-11; see the module docstring).
    x_scale : sequence of 4 floats, optional
        Per-state error scales; default :func:`natural_state_scale` (θ).
    boundary : {"closed", "open", "paper"}
        Boundary convention of Ω (module docstring); "paper" = "open".
    boundary_tol : float
        Relative tolerance of the pressure faces (default 1e-9).
    backend : {"casadi", "generated"}
        Right-hand side: the in-process casadi Function translated from the sympy model,
        or the compiled generated code (``symhyd.codegen.load_generated_rhs()``).
    max_steps : int
        Maximum CVODES steps between two output times.
    escape_rtol : float
        Relative accuracy of the root-found escape time (in t_e − t_grid[0]).
    method : {"cvodes", "rosenbrock"}
        ``"cvodes"``: casadi's CVODES (default). ``"rosenbrock"``: the compiled Rodas5P
        integrator of :mod:`symhyd.numeric.rosenbrock` (the same casadi right-hand
        side, compiled with its driver; one C call per simulation, dense output on the
        grid, escape root-found on exact sub-steps). It needs a named signal and
        ``backend="casadi"``; ``max_steps`` then caps its steps between two output times.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ParameterError
        Bad θ, x0, grid, tolerance, boundary or backend (the message names it).
    """
    th = np.asarray(as_theta(theta), dtype=float)
    t = _check_grid(t_grid)
    try:
        x0v = np.asarray(x0, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ParameterError("x0 must be 4 numbers (s, p_m, p+, p-)") from None
    if x0v.size != 4 or not np.all(np.isfinite(x0v)):
        raise ParameterError(f"x0 must be 4 finite numbers (s, p_m, p+, p-), got {x0!r}")
    rtol = check_positive("rtol", rtol, 1.0)
    atol = check_positive("atol", atol)
    boundary_tol = check_positive("boundary_tol", boundary_tol, 0.5)
    escape_rtol = check_positive("escape_rtol", escape_rtol, 1.0)
    if not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
        raise ParameterError(f"max_steps = {max_steps!r} is out of range: an integer >= 1")
    eps = _boundary_eps(boundary, boundary_tol)
    if backend not in BACKENDS:
        raise ParameterError(f"backend = {backend!r} is not known: allowed {list(BACKENDS)}")
    if method not in METHODS:
        raise ParameterError(f"method = {method!r} is not known: allowed {list(METHODS)}")
    xs = natural_state_scale(th) if x_scale is None else np.asarray(x_scale, dtype=float)
    if xs.shape != (4,) or not np.all(np.isfinite(xs)) or np.any(xs <= 0):
        raise ParameterError(f"x_scale must be 4 positive numbers, got {x_scale!r}")
    sig = as_signal(u)
    L, P = th[2], th[7]

    def result(n_in, status, **kw):
        return SimulationResult(
            t=t[:n_in], x=X[:n_in], theta=tuple(th), status=status, boundary=boundary, **kw
        )

    # A start outside Ω (or on its boundary, for the open convention) escapes at t0.
    m0 = region_margins(x0v[0], x0v[2], x0v[3], L, P, eps)
    if not bool(_inside_np(m0)):
        X = x0v[None, :]
        reason = ESCAPE_REASONS[int(np.argmin(m0))]
        return result(
            1,
            "escaped",
            escape_time=float(t[0]),
            escape_reason=reason,
            x_escape=x0v.copy(),
            message=f"initial state is not inside Omega ({boundary} boundary): {reason}",
        )

    grid_key, tau = _grid_key(t)
    T = float(t[-1] - t[0])
    if method == "rosenbrock":
        return _simulate_compiled(
            th,
            xs,
            x0v,
            sig,
            t,
            tau,
            T,
            eps,
            rtol,
            atol,
            max_steps,
            escape_rtol,
            backend,
            boundary,
        )
    runner = _runner(backend, sig, grid_key, tau, rtol, atol, max_steps)
    runner.x0[:4] = x0v / xs
    runner.x0[4] = 0.0
    p = runner.p
    p[0:8], p[8:12] = th, xs
    # freeze = 1: stages beyond a face see zero, not the singular dynamics at the wall.
    p[12], p[13], p[14], p[15] = t[0], T, eps, 1.0
    p[_N_FIXED:] = sig.parameters()
    if runner.u is not None:
        uu = sig(t)
        runner.u[1:, 0] = uu[:-1]
        runner.u[1:, 1] = np.diff(uu) / np.diff(tau)
        runner.u[1:, 2] = tau[:-1]
        runner.u[0] = (uu[0], 0.0, 0.0)
    err, steps, evals = runner.run()
    Z = runner.out
    X = Z[:, :4] * xs
    # Outputs a failed run did not reach are NaN (the buffer is NaN-filled first).
    n_ok = len(t) if err is None else int(np.argmax(~np.isfinite(X[:, 0]))) or len(t)
    inside = _inside_grid(X[:n_ok], L, P, eps)
    if inside.all():
        if err is not None:
            return result(
                n_ok,
                "integrator_failure",
                message=f"{err} (last output time reached: t = {t[n_ok - 1]:.9g})",
                steps=steps,
                rhs_evals=evals,
            )
        return result(len(t), "inside", message="stayed inside Omega", steps=steps, rhs_evals=evals)

    k = int(np.argmin(inside))  # first grid index outside (k >= 1: x0 is inside)
    clock = float(Z[k, 4]) if np.isfinite(Z[k, 4]) else float(tau[k])
    te_tau, x_e, reason, s2, e2, note = _locate_escape(
        backend,
        sig,
        rtol,
        atol,
        max_steps,
        th,
        xs,
        float(t[0]),
        T,
        eps,
        tau,
        k,
        Z,
        clock,
        escape_rtol,
    )
    msg = f"left Omega through {reason} at t = {t[0] + te_tau * T:.12g}"
    if note:
        msg += f" ({note})"
    if err is not None:
        msg += f"; the integrator later reported: {err}"
    return result(
        k,
        "escaped",
        escape_time=float(t[0] + te_tau * T),
        escape_reason=reason,
        x_escape=x_e,
        message=msg,
        steps=steps + s2,
        rhs_evals=evals + e2,
    )


def _simulate_compiled(
    th, xs, x0v, sig, t, tau, T, eps, rtol, atol, max_steps, escape_rtol, backend, boundary
) -> SimulationResult:
    """``method="rosenbrock"``: :mod:`symhyd.numeric.rosenbrock` (compiled Rosenbrock)."""
    if isinstance(sig, FunctionSignal):
        raise ParameterError(
            "method = 'rosenbrock' needs a named signal (sine, constant) or a number for u; "
            "use method = 'cvodes' for a callable u(t)"
        )
    if backend != "casadi":
        raise ParameterError(
            f"method = 'rosenbrock' compiles the casadi backend's functions itself: "
            f"backend must be 'casadi', got {backend!r}"
        )
    from symhyd.numeric.rosenbrock import input_breakpoints, integrate

    p = np.empty(_N_FIXED + type(sig).n_params)
    p[0:8], p[8:12] = th, xs
    # freeze = 1: stages beyond a face see zero, not the singular dynamics at the wall.
    p[12], p[13], p[14], p[15] = t[0], T, eps, 1.0
    p[_N_FIXED:] = sig.parameters()
    brk = input_breakpoints(sig, float(t[0]), T)
    r = integrate(type(sig), x0v / xs, p, tau, rtol, atol, max_steps, escape_rtol, breakpoints=brk)
    X, n_in = r.x, len(r.x)
    common = {
        "t": t[:n_in],
        "x": X,
        "theta": tuple(th),
        "boundary": boundary,
        "steps": r.steps,
        "rhs_evals": r.rhs_evals,
    }
    if r.status == 0:
        return SimulationResult(status="inside", message="stayed inside Omega", **common)
    if r.status == 1:
        reason = ESCAPE_REASONS[r.face]
        te = float(t[0] + r.tau_escape * T)
        return SimulationResult(
            status="escaped",
            escape_time=te,
            escape_reason=reason,
            x_escape=r.x_escape,
            message=f"left Omega through {reason} at t = {te:.12g}",
            **common,
        )
    return SimulationResult(
        status="integrator_failure",
        message=f"{r.message} (last output time reached: t = {t[n_in - 1]:.9g})",
        **common,
    )


def _locate_escape(
    backend, sig, rtol, atol, max_steps, th, xs, t0, T, eps, tau, k, Z, clock, escape_rtol
):
    """Root-find the first crossing of the smallest face margin in (tau[k-1], tau[k]].

    Each trial integrates the unfrozen dynamics from the latest point known to be inside
    (so trials get shorter and cheaper as the bracket shrinks).
    """
    if isinstance(sig, FunctionSignal):
        # The grid-linear input of the main run on this interval.
        u_a = float(sig(t0 + tau[k - 1] * T))
        slope = (float(sig(t0 + tau[k] * T)) - u_a) / (tau[k] - tau[k - 1])
    short = _runner(backend, sig, ("short",), np.array([0.0, 1.0]), rtol, atol, max_steps)
    L, P = th[2], th[7]
    counts = [0, 0]
    start = {"tau": float(tau[k - 1]), "z": Z[k - 1, :4].copy()}

    def phi(tau_b: float):
        """(min margin at tau_b, scaled state) integrated from the current start."""
        d = tau_b - start["tau"]
        if d <= 0:
            z = start["z"]
        else:
            short.x0[:4], short.x0[4] = start["z"], 0.0
            p = short.p
            p[0:8], p[8:12] = th, xs
            p[12], p[13], p[14], p[15] = t0 + start["tau"] * T, d * T, eps, 0.0
            p[_N_FIXED:] = sig.parameters()
            if short.u is not None:
                short.u[:, 0] = u_a + slope * (start["tau"] - tau[k - 1])
                short.u[:, 1] = slope * d
                short.u[:, 2] = 0.0
            err, s, e = short.run()
            counts[0] += s
            counts[1] += e
            z = short.out[-1, :4].copy()
            if err is not None or not np.all(np.isfinite(z)):
                return None, None
        x = z * xs
        # Continuous in the state, > 0 inside (a tie at exactly 0 counts as outside).
        return float(min(region_margins(x[0], x[2], x[3], L, P, eps))), z

    def margins_of(z):
        x = z * xs
        return x, np.array(region_margins(x[0], x[2], x[3], L, P, eps), dtype=float)

    a, b_max = float(tau[k - 1]), float(tau[k])
    width = b_max - a
    # Bracket around the clock's estimate c of the crossing (the freeze of the main run).
    c = min(max(clock, a), b_max)
    delta = 1e-3 * width
    fa = phi(a)[0]
    cand_a = max(c - delta, a)
    if cand_a > a:
        f_ca, z_ca = phi(cand_a)
        if f_ca is not None and f_ca > 0:
            a, fa = cand_a, f_ca
            start["tau"], start["z"] = a, z_ca
    b = fb = z_b = None
    for cand_b in (min(c + delta, b_max), b_max):
        if cand_b <= a:
            continue
        f_cb, z_cb = phi(cand_b)
        if f_cb is None:
            continue
        if f_cb <= 0:
            b, fb, z_b = cand_b, f_cb, z_cb
            break
        a, fa = cand_b, f_cb
        start["tau"], start["z"] = a, z_cb
    if b is None:
        # The unfrozen re-integration did not leave where the main run did (a tolerance
        # effect at a tangential crossing): report the main run's discontinuity location.
        x, mm = margins_of(Z[k, :4])
        note = (
            "escape time from the integrator's discontinuity location; "
            "root refinement did not bracket"
        )
        return c, x, ESCAPE_REASONS[int(np.argmin(mm))], counts[0], counts[1], note
    # Illinois iteration on [a, b] with fa > 0 >= fb.
    note = ""
    xtol = escape_rtol * max(b, 1e-300)
    last = 0  # +1: the previous step moved a, -1: it moved b
    for _ in range(200):
        if b - a <= xtol:
            break
        m_ = b - fb * (b - a) / (fb - fa) if fa != fb else 0.5 * (a + b)
        if not (a < m_ < b):
            m_ = 0.5 * (a + b)
        fm, z_m = phi(m_)
        if fm is None:
            note = "root refinement stopped: integrator failure"
            break
        if fm > 0:
            a, fa = m_, fm
            start["tau"], start["z"] = a, z_m
            if last == 1:
                fb *= 0.5
            last = 1
        else:
            b, fb, z_b = m_, fm, z_m
            if last == -1:
                fa *= 0.5
            last = -1
    x_e, mm = margins_of(z_b)
    return b, x_e, ESCAPE_REASONS[int(np.argmin(mm))], counts[0], counts[1], note
