"""Steps 2 and 3 of Remark 3: u = -F s against a step force on the piston.

The disturbance
---------------
A step force F_d [N] on the piston adds to the momentum balance:
M s'' = -D s' + A+ p+ - A- p- + F_d. In the port-Hamiltonian form (5) this is a second
input port, dx/dt = F∇H + g u + g_d F_d with g_d = (0, 1, 0, 0). Its conjugate output is
g_dᵀ∇H = v, so the power balance becomes dH/dt = -D v² + y u + v F_d. The tests check
this. :func:`disturbed_rhs` adds g_d F_d to the model's right-hand side (sympy, from
:mod:`symhyd.models.hydraulic_cylinder.model`) and then substitutes u = -F s. The linearized closed loop is
A x + B(-F s) + g_d F_d, with (A, B) from :func:`symhyd.symbolic.linearization.linearized_model`.
In the absolute coordinates of (12) it needs no offset. Both loops are translated
to casadi once, by :mod:`symhyd.numeric.translate`.

Scaling
-------
Proposition 1 gives u* = u/U_s and s = L s*, so u* = -F* s* with F* = F L/U_s
(:func:`symhyd.symbolic.linearization.gain_to_nondimensional`). The disturbance enters the
momentum row, so f*_d = T_s F_d / X_pm = F_d/(b A+) (:func:`disturbance_to_nondimensional`,
derived from the scales). In closed loop Theorem 1 therefore reads: two designs with
the same (D*, A*, P*), the same F* and the same f*_d have the same x*(t*).

Undershoot
----------
The loop rejects a step disturbance: s leaves its start s(0), is pushed toward
σ = sign(F_d), and returns to s(0), because the valve integrates and the steady state
needs u = 0. The **undershoot** is the largest excursion past the start on the other
side, U = max(0, max_t -σ (s(t) - s(0))) [m]. It is zero exactly when s never crosses
its start. :func:`undershoot` also handles a general final value
(``reference="final"``): the excursion past s(∞) opposite to the approach direction.

Initial state
-------------
x(0) = (0, 0, P/2, (A+/A-) P/2) from :func:`symhyd.symbolic.linearization.test_initial_state`.
This is the rest state with f = 0 at s = 0. It lies in Ω for A* >= 1/2.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np
import sympy as sp

from symhyd.models import get as get_model
from symhyd.models.hydraulic_cylinder.linear import (
    closed_loop_polynomial,
    gain_to_nondimensional,
    group_symbols,
    laplace_variable,
    linearized_model,
    test_initial_state,
    zero_undershoot_gain_bound,
)
from symhyd.models.hydraulic_cylinder.model import nominal_model
from symhyd.models.hydraulic_cylinder.paper import numeric_scales, proposition1
from symhyd.models.hydraulic_cylinder.parameters import ParameterError, as_theta
from symhyd.numeric.problem import natural_state_scale, scaled_problem
from symhyd.numeric.signals import Constant
from symhyd.numeric.translate import sympy_function

__all__ = [
    "MODELS",
    "disturbance_symbol",
    "gain_symbol",
    "disturbance_input_vector",
    "disturbed_rhs",
    "closed_loop_rhs",
    "disturbance_to_nondimensional",
    "gain_Fstar",
    "gain_F",
    "disturbance_fstar",
    "gain_bound",
    "closed_loop_roots",
    "initial_state",
    "undershoot",
    "RegionCheck",
    "region_check",
    "ClosedLoopResponse",
    "disturbance_response",
    "default_horizon_star",
    "similarity_error",
]

#: Closed-loop models: the nominal model (1)(2) and the linearized model (12).
MODELS = ("nominal", "linear")


@cache
def disturbance_symbol() -> sp.Symbol:
    """F_d: step force on the piston [N], positive in +s."""
    return sp.Symbol("F_d", real=True)


@cache
def gain_symbol() -> sp.Symbol:
    """F: gain of u = -F s [m of spool per m of stroke], the same symbol as
    :func:`symhyd.symbolic.linearization.gain_to_nondimensional` uses."""
    return sp.Symbol("F", positive=True)


@cache
def disturbance_input_vector() -> sp.Matrix:
    """g_d = ∂(dx/dt)/∂F_d = (0, 1, 0, 0): an external force enters dp_m/dt only."""
    m = nominal_model()
    # The force is a momentum source: it adds to dp_m/dt like the pressure forces do,
    # read off the momentum equation as ∂(dp_m/dt)/∂(A+ p+) = 1 / A+ ... = 1 per newton.
    f_row = m.rhs("pos")[1]
    per_newton = sp.simplify(sp.diff(f_row, m.x[2]) / m.params["A+"])
    return sp.Matrix([0, per_newton, 0, 0])


@cache
def disturbed_rhs(model: str = "nominal") -> sp.Matrix:
    """Open-loop dx/dt with the disturbance: nominal f(x, u) + g_d F_d, or A x + B u + g_d F_d."""
    _check_model(model)
    m = nominal_model()
    gd = disturbance_input_vector() * disturbance_symbol()
    if model == "nominal":
        return m.rhs() + gd
    lm = linearized_model()
    return lm.A * m.x + lm.B * m.u + gd


@cache
def closed_loop_rhs(model: str = "nominal") -> sp.Matrix:
    """dx/dt of the loop u = -F s (sympy, in x, θ, F and F_d)."""
    m = nominal_model()
    return disturbed_rhs(model).subs(m.u, -gain_symbol() * m.x[0])


def _check_model(model: str) -> None:
    if model not in MODELS:
        raise ParameterError(f"model = {model!r} is unknown: allowed {MODELS}")


# --------------------------------------------------------------------------------------
# Conversions, derived once
# --------------------------------------------------------------------------------------
@cache
def disturbance_to_nondimensional() -> sp.Expr:
    """f*_d = T_s F_d / X_pm = F_d/(b A+) (Proposition 1's scales on the momentum row)."""
    sc = proposition1()
    return sp.simplify(sc.T * disturbance_symbol() / sc.X[1])


@cache
def _conversion_functions():
    m = nominal_model()
    F, Fd = gain_symbol(), disturbance_symbol()
    Fs = sp.Symbol("F^*", positive=True)
    Fstar = gain_to_nondimensional()
    (F_of_Fstar,) = sp.solve(sp.Eq(Fstar, Fs), F)
    Ds, As, Ps = group_symbols()
    bound = zero_undershoot_gain_bound()
    return {
        "Fstar": sp.lambdify((F, m.theta), Fstar, "math"),
        "F": sp.lambdify((Fs, m.theta), F_of_Fstar, "math"),
        "fstar_d": sp.lambdify((Fd, m.theta), disturbance_to_nondimensional(), "math"),
        "bound": sp.lambdify((Ds, As, Ps), bound, "math"),
    }


def gain_Fstar(F: float, theta) -> float:
    """F* = F L/U_s = F C sqrt(L M)/A+^(3/2) for a physical gain F [m/m] at θ."""
    return float(_conversion_functions()["Fstar"](float(F), as_theta(theta)))


def gain_F(Fstar: float, theta) -> float:
    """The physical gain F [m/m] with nondimensional gain F* at θ (inverse of :func:`gain_Fstar`)."""
    return float(_conversion_functions()["F"](float(Fstar), as_theta(theta)))


def disturbance_fstar(F_d: float, theta) -> float:
    """f*_d = F_d/(b A+) for a force F_d [N] at θ."""
    return float(_conversion_functions()["fstar_d"](float(F_d), as_theta(theta)))


def gain_bound(Dstar: float, Astar: float, Pstar: float) -> float:
    """F*_max(D*, A*, P*): all closed-loop roots of (12) are real for F* below it (0 if none)."""
    return float(_conversion_functions()["bound"](Dstar, Astar, Pstar))


@cache
def _poly_coefficients():
    p = laplace_variable()
    Fs = sp.Symbol("F^*", positive=True)
    poly = sp.Poly(closed_loop_polynomial(), p)
    return sp.lambdify((*group_symbols(), Fs), poly.all_coeffs(), "math")


def closed_loop_roots(Dstar: float, Astar: float, Pstar: float, Fstar: float) -> np.ndarray:
    """Roots of p³ + D* p² + 2(1+A*) p + sqrt(8P*) F* (the linear loop, per unit t*)."""
    return np.roots(np.array(_poly_coefficients()(Dstar, Astar, Pstar, Fstar), dtype=float))


def default_horizon_star(theta_star, Fstars, n_time_constants: float = 12.0) -> float:
    """t* horizon: n time constants of the slowest linear closed-loop root over all gains."""
    slow = min(float(np.min(np.abs(closed_loop_roots(*theta_star, f).real))) for f in Fstars)
    if slow <= 0:
        raise ParameterError("the linear closed loop is not asymptotically stable")
    return n_time_constants / slow


def initial_state(theta) -> np.ndarray:
    """x(0) = (0, 0, P/2, (A+/A-) P/2) [m, kg m/s, Pa, Pa] at θ (from the sympy test state)."""
    m = nominal_model()
    x0 = test_initial_state().subs(dict(zip(m.theta, as_theta(theta), strict=True)))
    return np.array([float(v) for v in x0], dtype=float)


# --------------------------------------------------------------------------------------
# Undershoot and the region
# --------------------------------------------------------------------------------------
def undershoot(s, direction: float, reference: str = "start") -> float:
    """Largest excursion of s past its reference, opposite to ``direction``.

    Parameters
    ----------
    s : array
        Displacement samples s(t_k) [any unit]; s[0] is the start, s[-1] the final value.
    direction : float
        The sign of the push: +1 if the disturbance pushes s up, -1 if down. For
        ``reference="final"`` it is the direction of the approach to the final value.
    reference : {"start", "final"}
        "start" (disturbance rejection, the final value equals the start):
        U = max(0, max_k -σ (s_k - s_0)). "final" (a step response):
        U = max(0, max_k σ (s_k - s_end)), the overshoot past the final value.

    Returns
    -------
    float
        U >= 0, in the unit of ``s``.
    """
    s = np.asarray(s, dtype=float)
    if s.ndim != 1 or s.size < 2:
        raise ParameterError("s must be a 1-D array with at least 2 samples")
    sig = float(np.sign(direction))
    if sig == 0:
        raise ParameterError("direction must be nonzero (+1 or -1)")
    if reference == "start":
        return float(max(0.0, np.max(-sig * (s - s[0]))))
    if reference == "final":
        return float(max(0.0, np.max(sig * (s - s[-1]))))
    raise ParameterError(f"reference = {reference!r}: allowed 'start', 'final'")


@dataclass(frozen=True)
class RegionCheck:
    """Where a trajectory is relative to Ω = (-L/2, L/2) × R × [0, P]².

    Attributes
    ----------
    stays_in_omega : bool
    exit_time : float or None
        First sample time [s] outside Ω (None if it stays).
    exit_face : str or None
        A face name of the cylinder's Ω (``get('cylinder').face_names``).
    s_range, p_plus_range, p_minus_range : (float, float)
        Min and max over the trajectory [m, Pa, Pa].
    P : float
        Source pressure [Pa], for reading the ranges.
    """

    stays_in_omega: bool
    exit_time: float | None
    exit_face: str | None
    s_range: tuple[float, float]
    p_plus_range: tuple[float, float]
    p_minus_range: tuple[float, float]
    P: float

    def as_dict(self) -> dict:
        return {
            "stays_in_omega": self.stays_in_omega,
            "exit_time": self.exit_time,
            "exit_face": self.exit_face,
            "s_range": list(self.s_range),
            "p_plus_range": list(self.p_plus_range),
            "p_minus_range": list(self.p_minus_range),
            "p_minus_max_over_P": self.p_minus_range[1] / self.P,
            "p_plus_max_over_P": self.p_plus_range[1] / self.P,
        }


def region_check(t, x, theta, boundary_tol: float = 1e-9) -> RegionCheck:
    """Check samples x(t_k) (N×4) against the closed-in-pressure Ω (tolerance ``boundary_tol``·P)."""
    th = as_theta(theta)
    P = th[7]
    x = np.asarray(x, dtype=float)
    # The simulator's faces of the library cylinder (model.domain), same tolerance rule.
    cyl = get_model("cylinder")
    problem = scaled_problem(cyl, Constant)
    margins = problem.margins_numpy(x, th, natural_state_scale(cyl, th), boundary_tol)
    inside = problem.inside_numpy(margins)
    exit_time = exit_face = None
    if not inside.all():
        k = int(np.argmin(inside))
        exit_time = float(np.asarray(t)[k])
        exit_face = problem.face_names[int(np.argmin(margins[k]))]
    return RegionCheck(
        bool(inside.all()),
        exit_time,
        exit_face,
        (float(x[:, 0].min()), float(x[:, 0].max())),
        (float(x[:, 2].min()), float(x[:, 2].max())),
        (float(x[:, 3].min()), float(x[:, 3].max())),
        float(P),
    )


# --------------------------------------------------------------------------------------
# Simulation
# --------------------------------------------------------------------------------------
@cache
def _loop_function(model: str) -> ca.Function:
    m = nominal_model()
    ins = [
        ("x", list(m.x)),
        ("theta", list(m.theta)),
        ("F", [gain_symbol()]),
        ("F_d", [disturbance_symbol()]),
    ]
    # Guarded square roots: outside Ω (p- > P under +F_d) the orifice flow is continued
    # by sqrt(max(·, 0)) instead of turning NaN; the region check reports the excursion.
    return sympy_function(f"loop_{model}", ins, [("xdot", closed_loop_rhs(model))], guard_sqrt=True)


@cache
def _loop_integrator(model: str, n_time: int, rtol: float, atol: float) -> ca.Function:
    """Integrator in z = x / x_scale and τ = t / t_end on a uniform grid of n_time points."""
    f = _loop_function(model)
    z = ca.SX.sym("z", 4)
    th = ca.SX.sym("theta", 8)
    F = ca.SX.sym("F")
    Fd = ca.SX.sym("F_d")
    xs = ca.SX.sym("x_scale", 4)
    T = ca.SX.sym("t_end")
    ode = T * f(z * xs, th, F, Fd) / xs
    grid = list(np.linspace(0.0, 1.0, n_time)[1:])
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 500000}
    return ca.integrator(
        f"disturbance_{model}",
        "cvodes",
        {"x": z, "p": ca.vertcat(th, F, Fd, xs, T), "ode": ode},
        0.0,
        grid,
        opts,
    )


@dataclass(frozen=True)
class ClosedLoopResponse:
    """A step-disturbance response of u = -F s.

    Attributes
    ----------
    model : str
        "nominal" or "linear".
    theta : tuple
        (M, D, L, A+, A-, b, C, P) [SI].
    F, F_d : float
        Gain [m/m] and disturbance [N].
    Fstar, fstar_d : float
        Their nondimensional values.
    t : array (N,)
        Time [s].
    x : array (N, 4)
        (s, p_m, p+, p-) [m, kg m/s, Pa, Pa].
    t_star : array (N,)
        t / T_s.
    x_star : array (N, 4)
        X_s⁻¹ x.
    undershoot : float
        [m] (see :func:`undershoot`) over the whole simulated horizon, as the paper
        measures it (Remark 3: the linearized loop undershoots by about 0.2 mm at
        F = 0.0345); ``undershoot_star`` = undershoot / L. Past an escape from Ω the
        response is the model's continuation outside its domain (a linearized model is
        defined there; the nominal one only by the guarded square roots).
    peak : float
        Largest excursion in the push direction [m], over the same span.
    region : RegionCheck
    undershoot_until_escape, peak_until_escape : float
        The same, measured only while the state is in Ω: up to the escape
        (``region.exit_time``) when it leaves; equal to the whole-horizon values when it
        stays.
    """

    model: str
    theta: tuple
    F: float
    F_d: float
    Fstar: float
    fstar_d: float
    t: np.ndarray
    x: np.ndarray
    t_star: np.ndarray
    x_star: np.ndarray
    undershoot: float
    peak: float
    region: RegionCheck
    undershoot_until_escape: float = 0.0
    peak_until_escape: float = 0.0

    @property
    def undershoot_star(self) -> float:
        return self.undershoot / self.theta[2]

    @property
    def undershoot_span(self) -> str:
        """Over which span ``undershoot_until_escape`` was measured, for labels."""
        if self.region.stays_in_omega:
            return "whole response"
        return f"up to the escape at t = {self.region.exit_time:.3g} s"

    def summary(self) -> dict:
        return {
            "model": self.model,
            "F": self.F,
            "Fstar": self.Fstar,
            "F_d": self.F_d,
            "undershoot": self.undershoot,
            "undershoot_mm": 1e3 * self.undershoot,
            "undershoot_star": self.undershoot_star,
            "undershoot_until_escape": self.undershoot_until_escape,
            "undershoot_until_escape_mm": 1e3 * self.undershoot_until_escape,
            "undershoot_span": self.undershoot_span,
            "peak_mm": 1e3 * self.peak,
            "region": self.region.as_dict(),
        }


def disturbance_response(
    model: str,
    theta,
    F: float,
    F_d: float = 20000.0,
    *,
    horizon_star: float = 100.0,
    n_time: int = 4001,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> ClosedLoopResponse:
    """Simulate the loop u = -F s from x(0) = (0, 0, P/2, (A+/A-)P/2) under a step F_d.

    Parameters
    ----------
    model : {"nominal", "linear"}
    theta : 8 floats
        (M, D, L, A+, A-, b, C, P) [SI].
    F : float
        Gain [m/m], > 0.
    F_d : float
        Step force on the piston [N], nonzero; + pushes s up.
    horizon_star : float
        Simulated time in units of T_s = sqrt(M L/(b A+)), so two similar designs share it.
    n_time : int
        Output samples.
    rtol, atol : float
        CVODES tolerances on x / (L, sqrt(M L A+ P), P, P), which makes the error
        control scale-invariant.

    Returns
    -------
    ClosedLoopResponse
        The simulation is not stopped at the boundary of Ω; ``region`` reports it.
    """
    _check_model(model)
    th = as_theta(theta)
    if not (np.isfinite(F) and F > 0):
        raise ParameterError(f"gain F = {F!r} is out of range: need F > 0 [m/m]")
    if not (np.isfinite(F_d) and F_d != 0):
        raise ParameterError(f"disturbance F_d = {F_d!r} is out of range: nonzero force [N]")
    if not (np.isfinite(horizon_star) and horizon_star > 0):
        raise ParameterError(f"horizon_star = {horizon_star!r} is out of range: need > 0")
    sc = numeric_scales(th)
    xs = natural_state_scale(get_model("cylinder"), th)
    t_end = float(horizon_star) * sc["T_s"]
    x0 = initial_state(th)
    integ = _loop_integrator(model, int(n_time), float(rtol), float(atol))
    p = np.concatenate([th, [F, F_d], xs, [t_end]])
    try:
        zf = np.asarray(integ(x0=x0 / xs, p=p)["xf"], dtype=float)
    except RuntimeError as exc:  # keep casadi's traceback out of the user's way
        raise ParameterError(f"closed-loop simulation failed ({model}, F = {F:g}): {exc}") from None
    x = np.vstack([x0, (zf * xs[:, None]).T])
    t = np.linspace(0.0, t_end, int(n_time))
    sig = float(np.sign(F_d))
    region = region_check(t, x, th)
    # Both measures: the paper's over the whole horizon, and the one that stops at the
    # escape (past it the state is outside the model's domain Ω).
    n_in = len(t) if region.stays_in_omega else max(2, int(np.searchsorted(t, region.exit_time)))
    s_all, s_in = x[:, 0], x[:n_in, 0]
    return ClosedLoopResponse(
        model=model,
        theta=th,
        F=float(F),
        F_d=float(F_d),
        Fstar=gain_Fstar(F, th),
        fstar_d=disturbance_fstar(F_d, th),
        t=t,
        x=x,
        t_star=t / sc["T_s"],
        x_star=x / sc["X_s"][None, :],
        undershoot=undershoot(s_all, sig),
        peak=float(max(0.0, np.max(sig * (s_all - s_all[0])))),
        region=region,
        undershoot_until_escape=undershoot(s_in, sig),
        peak_until_escape=float(max(0.0, np.max(sig * (s_in - s_in[0])))),
    )


def similarity_error(a: ClosedLoopResponse, b: ClosedLoopResponse) -> dict:
    """Relative distance of two responses in nondimensional coordinates (Theorem 1).

    Both must be sampled on the same t* grid. Per state, the error is
    max_k |x*_a - x*_b| / max_k |x*_a|. The result has the per-state values, their
    maximum ``"max"`` and the largest t* mismatch.
    """
    if a.t_star.shape != b.t_star.shape:
        raise ParameterError("responses must share the t* grid (same horizon_star, n_time)")
    dt = float(np.max(np.abs(a.t_star - b.t_star)) / max(a.t_star[-1], 1e-300))
    names = ("s*", "v*", "p+*", "p-*")
    per = {}
    for i, n in enumerate(names):
        ref = float(np.max(np.abs(a.x_star[:, i])))
        per[n] = float(np.max(np.abs(a.x_star[:, i] - b.x_star[:, i])) / max(ref, 1e-300))
    return {"per_state": per, "max": max(per.values()), "t_star_mismatch": dt}
