"""Remark 3 as a design workflow: search in D*A*P*, the gain for zero undershoot, similarity.

:func:`run_design` runs the three steps of Remark 3 on a :class:`DesignSettings`
(the paper's case by default; every number is an option):

Step 1. Map the working constraints into bounds on (D*, A*, P*)
  (:func:`symhyd.design.problem.map_constraints`). Run a direct search on an
  (n+1)³ grid (n = 10 as in the paper) of the Step 1 objective
  (:class:`symhyd.design.free_response.FreeResponseObjective`). Refine with IPOPT
  (``casadi.nlpsol``) through CVODES sensitivities, from the grid optimum and from
  seeded random starts. Then report θ* and the physical parameters it implies:
  L/M, A-, P, with M and C free.
Step 2. F*_max(D*, A*, P*) from the linear closed-loop polynomial, F <-> F*, and the
  step-disturbance responses of the nominal and the linearized loop for each gain.
  These run at the paper's physical choice by default (M = 100 kg, C = 1.8e-4,
  L = 14.4 m, A- = 0.0016 m², P = 14e6 Pa), or at our optimum
  (``step2_design="optimum"``). Each response reports its undershoot and its Ω check,
  in both disturbance directions.
Step 3. Scale to M = 25 kg keeping (D*, A*, P*), F* and f*_d. The small design and
  its gains are derived, not typed. Theorem 1 in closed loop is then checked: the
  large- and small-scale responses, mapped to nondimensional coordinates, coincide.

Nothing here retypes an equation. The model, the scalings, the linearization and the
bound all come from the symbolic layer.

Objective choices and the paper's optimum
-----------------------------------------
Remark 3 does not say how x̄(0) is drawn, how the overshoot is normalized, or where x̄
is measured from. :mod:`symhyd.design.free_response` documents our choices. Under them the
overshoot falls monotonically with D*, and none of the constraints bounds D*.
It rises with A*. It is flat in P*: with u ≡ 0 the nondimensional free response
contains no P*, which enters only through the starts and is scaled out. The optimum
therefore lies on the D* search limit, at the smallest admissible A*, and, after a
documented tie-break toward the lowest supply pressure, on the disturbance-holding
limit of P*. :func:`explain_paper_optimum` quantifies the paper's (4.1, 0.75, 0.028)
against this.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import casadi as ca
import numpy as np
import sympy as sp

from symhyd.design.closed_loop import (
    MODELS,
    ClosedLoopResponse,
    default_horizon_star,
    disturbance_fstar,
    disturbance_response,
    gain_bound,
    gain_F,
    gain_Fstar,
    similarity_error,
)
from symhyd.design.free_response import FreeResponseObjective, ObjectiveSettings
from symhyd.design.problem import (
    DesignProblem,
    InfeasibleDesign,
    MappedBounds,
    holding_constraints,
    map_constraints,
    mass_range,
    physical_design,
)
from symhyd.errors import ParameterError
from symhyd.models.hydraulic_cylinder.linear import (
    closed_loop_polynomial,
    group_symbols,
    laplace_variable,
)
from symhyd.models.hydraulic_cylinder.paper import numeric_scales
from symhyd.numeric.translate import sympy_function

__all__ = [
    "PAPER_THETA_STAR",
    "PAPER_PHYSICAL",
    "PAPER_GAINS",
    "PAPER_SMALL_M",
    "PAPER_FSTAR_MAX",
    "DesignSettings",
    "DesignResult",
    "grid_search",
    "refine_nlp",
    "step1",
    "step2",
    "step3",
    "run_design",
    "explain_paper_optimum",
    "critical_damping",
    "figure6",
    "design_report_markdown",
    "add_report_section",
    "write_design_outputs",
]

#: Remark 3's Step 1 answer (D*, A*, P*).
PAPER_THETA_STAR = (4.1, 0.75, 0.028)
#: The physical choice of Remark 3: (M, L, A-, C, P) [kg, m, m², sqrt(m^5/kg), Pa].
PAPER_PHYSICAL = {"M": 100.0, "L": 14.4, "A_minus": 0.0016, "C": 1.8e-4, "P": 14e6}
#: The gains of Step 2 [m/m].
PAPER_GAINS = (0.0128, 0.0345)
#: The small-scale mass of Step 3 [kg].
PAPER_SMALL_M = 25.0
#: The bound printed in Remark 3 ("about 1.82").
PAPER_FSTAR_MAX = 1.82


@dataclass(frozen=True)
class DesignSettings:
    """All options of the design workflow (defaults: the paper's case).

    Parameters
    ----------
    problem : DesignProblem
        Given parameters, constraints, disturbance, search ranges.
    objective : ObjectiveSettings
        Step 1 objective (starts, Q, reference, horizon).
    grid_n : int
        Intervals per axis of the direct search (n + 1 values per axis; paper: n = 10).
    n_starts : int
        Seeded random NLP starts, in addition to the grid optimum.
    start_seed : int
        Seed of the random starts.
    pressure_tiebreak : float
        Weight λ of λ P*/P*_max added to the objective (grid and NLP). J is flat in P*
        (|∂J/∂P*| ~ 1e-4), so without it P* would be undetermined. The weight breaks the
        tie toward the lowest supply pressure. Set 0 to switch it off.
    nlp_tol, nlp_max_iter : float, int
        IPOPT tolerance and iteration cap.
    step2_design : {"paper", "optimum"}
        Physical design of Steps 2-3: the paper's choice (M, L, A-, C, P) below, or our
        θ* with mass ``M`` and flow gain ``C``.
    M, C : float
        Free parameters for ``step2_design="optimum"`` [kg, sqrt(m^5/kg)].
    paper_physical : dict
        The paper's choice (M, L, A_minus, C, P).
    gains : tuple of float
        Physical gains F of Step 2 [m/m].
    small_M : float
        Mass of the small scale in Step 3 [kg].
    horizon_star : float or None
        Closed-loop horizon in t*. None means 25 time constants of the slowest linear
        closed-loop root.
    n_time : int
        Samples per closed-loop response.
    undershoot_rtol : float
        A response counts as undershooting when U > undershoot_rtol · peak. This keeps
        integration noise (~1e-12 m) out of the verdict; U itself is always reported.
    """

    problem: DesignProblem = field(default_factory=DesignProblem)
    objective: ObjectiveSettings = field(default_factory=ObjectiveSettings)
    grid_n: int = 10
    n_starts: int = 3
    start_seed: int = 1
    pressure_tiebreak: float = 1e-3
    nlp_tol: float = 1e-10
    nlp_max_iter: int = 200
    step2_design: str = "paper"
    M: float = 100.0
    C: float = 1.8e-4
    paper_physical: dict = field(default_factory=lambda: dict(PAPER_PHYSICAL))
    gains: tuple = PAPER_GAINS
    small_M: float = PAPER_SMALL_M
    horizon_star: float | None = None
    n_time: int = 4001

    undershoot_rtol: float = 1e-6

    def __post_init__(self) -> None:
        if int(self.grid_n) < 1:
            raise ParameterError(f"grid_n = {self.grid_n!r} is out of range: need >= 1")
        if int(self.n_starts) < 0:
            raise ParameterError(f"n_starts = {self.n_starts!r} is out of range: need >= 0")
        if self.step2_design not in ("paper", "optimum"):
            raise ParameterError(
                f"step2_design = {self.step2_design!r}: allowed 'paper', 'optimum'"
            )
        if not self.gains or any(not (math.isfinite(g) and g > 0) for g in self.gains):
            raise ParameterError(f"gains = {self.gains!r} are out of range: need F > 0 [m/m]")
        if not (math.isfinite(self.small_M) and self.small_M > 0):
            raise ParameterError(f"small_M = {self.small_M!r} is out of range: need > 0 [kg]")
        if self.pressure_tiebreak < 0:
            raise ParameterError(
                f"pressure_tiebreak = {self.pressure_tiebreak!r} is out of range: need >= 0"
            )

    @classmethod
    def quick(cls, **overrides) -> DesignSettings:
        """A small, fast configuration (n = 4 grid, 6 starts, coarse time grids)."""
        base = {
            "grid_n": 4,
            "objective": ObjectiveSettings(n_initial_states=12, n_time=401, horizon=30.0),
            "n_starts": 3,
            "n_time": 1501,
        }
        base.update(overrides)
        return cls(**base)

    def as_dict(self) -> dict:
        d = asdict(self)
        d["problem"] = self.problem.as_dict()
        return d


# --------------------------------------------------------------------------------------
# Step 1
# --------------------------------------------------------------------------------------
def _tiebreak(theta_star, bounds: MappedBounds, weight: float) -> float:
    return weight * theta_star[2] / bounds.Pstar.search_upper


def grid_search(
    objective: FreeResponseObjective,
    bounds: MappedBounds,
    n: int = 10,
    pressure_tiebreak: float = 1e-3,
    log: Callable | None = None,
) -> dict:
    """Direct search of J on the (n+1)³ grid spanning the searched box.

    Points that violate the disturbance-holding constraint are skipped (NaN).

    Returns
    -------
    dict
        ``axes`` (3 arrays), ``J`` ((n+1)³ array), ``theta_star`` (best point by
        J + tie-break), ``J_best``, ``evaluations``, ``seconds``, and
        ``J_spread_over_Pstar``, the range of J over P* at the best (D*, A*).
    """
    t0 = time.perf_counter()
    axes = [np.linspace(b.search_lower, b.search_upper, int(n) + 1) for b in bounds]
    J = np.full((len(axes[0]), len(axes[1]), len(axes[2])), np.nan)
    count = 0
    for i, Ds in enumerate(axes[0]):
        for j, As in enumerate(axes[1]):
            for k, Ps in enumerate(axes[2]):
                th = (Ds, As, Ps)
                if bounds.feasible(th):
                    J[i, j, k] = objective(th)
                    count += 1
        if log:
            log(f"  grid: D* = {Ds:.4g} done ({i + 1}/{len(axes[0])})")
    if count == 0:
        raise InfeasibleDesign("no grid point satisfies the constraints (disturbance holding)")
    score = J + pressure_tiebreak * axes[2][None, None, :] / bounds.Pstar.search_upper
    i, j, k = np.unravel_index(np.nanargmin(score), score.shape)
    column = J[i, j, :]
    return {
        "axes": [a.tolist() for a in axes],
        "J": J,
        "theta_star": (float(axes[0][i]), float(axes[1][j]), float(axes[2][k])),
        "J_best": float(J[i, j, k]),
        "evaluations": count,
        "seconds": time.perf_counter() - t0,
        "J_spread_over_Pstar": float(np.nanmax(column) - np.nanmin(column)),
    }


def _holding_casadi() -> ca.Function:
    As, Ps = group_symbols()[1:]
    fs = sp.Symbol("f^*_d", real=True)
    g = sp.Matrix(list(holding_constraints()))
    return sympy_function("holding", [("AP", [As, Ps]), ("fstar_d", [fs])], [("g", g)])


def refine_nlp(
    objective: FreeResponseObjective,
    bounds: MappedBounds,
    starts,
    *,
    pressure_tiebreak: float = 1e-3,
    tol: float = 1e-10,
    max_iter: int = 200,
) -> dict:
    """Refine with IPOPT from several starts; J_smooth is differentiated through CVODES.

    Variables are scaled to the unit box, θ* = lo + (hi - lo) y with y in [0, 1]³. The
    disturbance-holding margins (if on) are inequality constraints, divided by f*_d.
    The Hessian is approximated by L-BFGS.

    Parameters
    ----------
    starts : sequence of θ*
        Starting points (inside the box).

    Returns
    -------
    dict
        ``runs`` (one per start: start, theta_star, J (exact max), status, iterations,
        seconds), ``theta_star`` (the best run), ``J``, ``same_optimum`` (all runs
        succeeded and agree to 1e-4 of the box width), ``spread`` (the largest distance
        from the best, as a fraction of the box width), ``active`` (which bound binds
        each group), ``gradient`` (∂J_smooth/∂θ* at the optimum, without the tie-break).
    """
    lo = np.array(bounds.lower())
    hi = np.array(bounds.upper())
    width = hi - lo
    y = ca.MX.sym("y", 3)
    th = lo + width * y
    J = objective.smooth(th)
    f = J + pressure_tiebreak * th[2] / hi[2]
    nlp = {"x": y, "f": f}
    if bounds.fstar_d is not None:
        g = _holding_casadi()(th[1:3], bounds.fstar_d) / abs(bounds.fstar_d)
        nlp["g"] = g
    opts = {
        "ipopt.hessian_approximation": "limited-memory",
        "ipopt.tol": tol,
        "ipopt.max_iter": int(max_iter),
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        # Strict bounds: the optimum must lie inside the mapped box, not 1e-8 outside.
        "ipopt.bound_relax_factor": 0.0,
        "print_time": 0,
    }
    solver = ca.nlpsol("design_step1", "ipopt", nlp, opts)
    grad = ca.Function("dJ", [y], [ca.gradient(J, y) / width])
    runs = []
    for start in starts:
        y0 = np.clip((np.asarray(start, dtype=float) - lo) / width, 0.0, 1.0)
        t0 = time.perf_counter()
        kw = {"x0": y0, "lbx": 0.0, "ubx": 1.0}
        if "g" in nlp:
            kw.update(lbg=0.0, ubg=ca.inf)
        sol = solver(**kw)
        st = solver.stats()
        ys = np.asarray(sol["x"], dtype=float).ravel()
        ths = lo + width * ys
        runs.append(
            {
                "start": [float(v) for v in start],
                "theta_star": [float(v) for v in ths],
                "y": ys,
                "J": objective(ths),
                "objective_nlp": float(sol["f"]),
                "status": st["return_status"],
                "success": bool(st["success"]),
                "iterations": int(st["iter_count"]),
                "seconds": time.perf_counter() - t0,
            }
        )
    best = min(runs, key=lambda r: r["objective_nlp"])
    spread = max(float(np.max(np.abs(r["y"] - best["y"]))) for r in runs)
    active = {}
    for name, yi in zip(("D*", "A*", "P*"), best["y"], strict=True):
        active[name] = "lower" if yi < 1e-6 else "upper" if yi > 1 - 1e-6 else "interior"
    if bounds.fstar_d is not None:
        gval = np.asarray(
            _holding_casadi()(best["theta_star"][1:3], bounds.fstar_d), dtype=float
        ).ravel() / abs(bounds.fstar_d)
        if float(gval[0]) < 1e-6:
            active["P*"] = active["P*"] if active["P*"] != "interior" else "holding"
            active["holding"] = "active"
        else:
            active["holding"] = "inactive"
    g_opt = np.asarray(grad(best["y"]), dtype=float).ravel()
    for r in runs:
        r.pop("y")
    return {
        "runs": runs,
        "theta_star": tuple(best["theta_star"]),
        "J": best["J"],
        "same_optimum": bool(spread < 1e-4 and all(r["success"] for r in runs)),
        "spread": spread,
        "active": active,
        "gradient": {"dJ/dD*": g_opt[0], "dJ/dA*": g_opt[1], "dJ/dP*": g_opt[2]},
    }


def _random_starts(bounds: MappedBounds, n: int, seed: int) -> list[tuple]:
    rng = np.random.default_rng(seed)
    lo, hi = np.array(bounds.lower()), np.array(bounds.upper())
    return [tuple(lo + (hi - lo) * rng.uniform(0.05, 0.95, 3)) for _ in range(int(n))]


def critical_damping(Astar: float) -> float:
    """D*_c = 2 sqrt(2(1+A*)): the free (F* = 0) linear loop is critically damped there.

    Derived from the closed-loop polynomial at F* = 0, divided by p: the discriminant
    of p² + D* p + 2(1+A*) vanishes.
    """
    p = laplace_variable()
    Ds, As, _ = group_symbols()
    quad = sp.cancel(closed_loop_polynomial().subs(sp.Symbol("F^*", positive=True), 0) / p)
    disc = sp.discriminant(sp.Poly(quad, p))
    sol = [s for s in sp.solve(sp.Eq(disc, 0), Ds) if s.subs(As, 1).is_positive]
    return float(sol[0].subs(As, Astar))


def explain_paper_optimum(
    settings: DesignSettings, bounds: MappedBounds, objective: FreeResponseObjective
) -> dict:
    """Numbers that place the paper's (4.1, 0.75, 0.028) relative to our objective.

    * J at the paper's point and at the exact groups of its physical choice.
    * The origin-referenced reading (the paper's literal x̄). Along D* at
      (A*, P*) = (0.75, 0.028) it reaches a plateau near critical damping D*_c: it is
      flat where the max sits at t → ∞. We report the onset of the plateau (the first D*
      on a 0.05 scan within 1e-5 of the value at the D* limit). We also report the best
      feasible (A*, P*) of an 11 × 11 grid at that D*.
    * The rounding of the paper's physical numbers (READING-NOTES §5).
    * The disturbance-holding limit of P* at A* = 0.75 and the paper's P* grid.
    """
    pr = settings.problem
    Dp, Ap, Pp = PAPER_THETA_STAR
    phys = settings.paper_physical
    th_choice = _paper_theta(settings)
    sc = numeric_scales(th_choice)
    choice_groups = (sc["Dstar"], sc["Astar"], sc["Pstar"])
    origin = FreeResponseObjective(replace(objective.settings, reference="origin"))
    D_scan = np.arange(0.5, bounds.Dstar.search_upper + 1e-12, 0.05)
    J_scan = np.array([origin((d, Ap, Pp)) for d in D_scan])
    tail = J_scan[-1]
    onset = float(D_scan[np.argmax(np.abs(J_scan - tail) < 1e-5 * max(abs(tail), 1.0))])
    eq_scan = np.array([objective((d, Ap, Pp)) for d in D_scan])
    # Under the origin reading, which (A*, P*) wins at the plateau onset?
    best_AP, best_J = None, math.inf
    for a in np.linspace(bounds.Astar.search_lower, bounds.Astar.search_upper, 11):
        for q in np.linspace(bounds.Pstar.search_lower, bounds.Pstar.search_upper, 11):
            if bounds.feasible((onset, a, q)):
                val = origin((onset, a, q))
                if val < best_J:
                    best_AP, best_J = (float(a), float(q)), val
    holding_P = None
    if bounds.fstar_d is not None:
        holding_P = bounds.fstar_d / Ap
    paper_grid_P = 1.4e-5 + 0.007 * np.arange(11)
    first_grid = None
    if holding_P is not None:
        above = paper_grid_P[paper_grid_P >= holding_P]
        first_grid = float(above[0]) if above.size else None
    r = physical_design(PAPER_THETA_STAR, phys["M"], phys["C"], pr, check=False)
    return {
        "paper_theta_star": list(PAPER_THETA_STAR),
        "J_paper_point": objective(PAPER_THETA_STAR),
        "J_paper_choice_groups": objective(choice_groups),
        "paper_choice_groups": list(choice_groups),
        "paper_point_feasible": bounds.feasible(PAPER_THETA_STAR),
        "exact_mapping_of_paper_point": {
            "L_over_M": r.L_over_M,
            "A_minus": r.A_minus,
            "P": r.P,
            "paper_rounded": {"L_over_M": 0.144, "A_minus": 0.0016, "P": 14e6},
        },
        "critical_damping_at_paper_Astar": critical_damping(Ap),
        "origin_reading": {
            "D_scan": D_scan.tolist(),
            "J_origin": J_scan.tolist(),
            "J_equilibrium": eq_scan.tolist(),
            "plateau_onset_Dstar": onset,
            "plateau_tolerance": 1e-5,
            "best_Astar_Pstar_at_onset": best_AP,
            "J_origin_best_at_onset": best_J,
        },
        "holding_Pstar_min_at_paper_Astar": holding_P,
        "first_paper_grid_Pstar_above_holding": first_grid,
        "Astar_max_from_A_minus_constraint": bounds.Astar.mapped_upper,
    }


def step1(settings: DesignSettings, log: Callable | None = None) -> dict:
    """Step 1: map the bounds, grid search, NLP refinement and the physical design."""
    pr = settings.problem
    bounds = map_constraints(pr)
    t0 = time.perf_counter()
    objective = FreeResponseObjective(settings.objective)
    build = time.perf_counter() - t0
    if log:
        log(f"Step 1: grid search on {settings.grid_n + 1}^3 points ...")
    grid = grid_search(objective, bounds, settings.grid_n, settings.pressure_tiebreak)
    starts = [grid["theta_star"], *_random_starts(bounds, settings.n_starts, settings.start_seed)]
    if log:
        log(f"Step 1: IPOPT from {len(starts)} starts ...")
    t1 = time.perf_counter()
    nlp = refine_nlp(
        objective,
        bounds,
        starts,
        pressure_tiebreak=settings.pressure_tiebreak,
        tol=settings.nlp_tol,
        max_iter=settings.nlp_max_iter,
    )
    nlp_seconds = time.perf_counter() - t1
    th = nlp["theta_star"]
    m_lo, m_hi = mass_range(th, pr)
    des = physical_design(th, max(m_lo, 1.0), settings.C, pr, check=False)
    physical = {
        "L_over_M": des.L_over_M,
        "L": f"{des.L_over_M:.4g} M",
        "A_minus": des.A_minus,
        "P": des.P,
        "M": "free",
        "C": "free",
        "M_range": [m_lo, m_hi if math.isfinite(m_hi) else "inf"],
    }
    explanation = explain_paper_optimum(settings, bounds, objective)
    return {
        "bounds": bounds,
        "objective": objective,
        "grid": grid,
        "nlp": nlp,
        "theta_star": th,
        "J": nlp["J"],
        "details": objective.details(th),
        "physical": physical,
        "explanation": explanation,
        "seconds": {
            "build": build,
            "grid": grid["seconds"],
            "nlp": nlp_seconds,
        },
    }


# --------------------------------------------------------------------------------------
# Steps 2 and 3
# --------------------------------------------------------------------------------------
def _paper_theta(settings: DesignSettings) -> tuple:
    pr, ph = settings.problem, settings.paper_physical
    return (ph["M"], pr.D, ph["L"], pr.A_plus, ph["A_minus"], pr.b, ph["C"], ph["P"])


def _verdict(resp: ClosedLoopResponse, rtol: float) -> bool:
    return bool(resp.undershoot > rtol * max(resp.peak, 1e-300))


def _responses(theta, gains, F_d, horizon, n_time) -> dict:
    out = {}
    for F in gains:
        for model in MODELS:
            for sign in (+1, -1):
                out[(F, model, sign)] = disturbance_response(
                    model, theta, F, sign * F_d, horizon_star=horizon, n_time=n_time
                )
    return out


def step2(settings: DesignSettings, theta, log: Callable | None = None) -> dict:
    """Step 2 at a physical design θ: F*_max, F <-> F*, the disturbance responses.

    Returns
    -------
    dict
        ``theta`` (the design), ``theta_star``, ``Fstar_max``, ``F_max`` (the physical
        gain at F*_max), ``horizon_star``, ``cases`` (one per gain), ``responses``
        (keyed (F, model, ±1)).
    """
    pr = settings.problem
    sc = numeric_scales(theta)
    ts = (sc["Dstar"], sc["Astar"], sc["Pstar"])
    Fmax = gain_bound(*ts)
    Fstars = [gain_Fstar(F, theta) for F in settings.gains]
    horizon = settings.horizon_star or default_horizon_star(ts, Fstars, 25.0)
    if log:
        log(
            f"Step 2: {4 * len(settings.gains)} disturbance responses, t* in [0, {horizon:.4g}] ..."
        )
    t0 = time.perf_counter()
    resp = _responses(theta, settings.gains, pr.disturbance, horizon, settings.n_time)
    cases = []
    for F, Fs in zip(settings.gains, Fstars, strict=True):
        rn, rl = resp[(F, "nominal", 1)], resp[(F, "linear", 1)]
        on, ol = resp[(F, "nominal", -1)], resp[(F, "linear", -1)]
        cases.append(
            {
                "F": F,
                "Fstar": Fs,
                "Fstar_below_bound": bool(Fs < Fmax),
                "F_d": pr.disturbance,
                "undershoot_nominal": rn.undershoot,
                "undershoot_linear": rl.undershoot,
                "undershoot_nominal_mm": 1e3 * rn.undershoot,
                "undershoot_linear_mm": 1e3 * rl.undershoot,
                "undershoots_nominal": _verdict(rn, settings.undershoot_rtol),
                "undershoots_linear": _verdict(rl, settings.undershoot_rtol),
                "peak_nominal_mm": 1e3 * rn.peak,
                "peak_linear_mm": 1e3 * rl.peak,
                "region_nominal": rn.region.as_dict(),
                "region_linear": rl.region.as_dict(),
                "opposite_direction": {
                    "F_d": -pr.disturbance,
                    "undershoot_nominal_mm": 1e3 * on.undershoot,
                    "undershoot_linear_mm": 1e3 * ol.undershoot,
                    "region_nominal": on.region.as_dict(),
                    "region_linear": ol.region.as_dict(),
                },
            }
        )
    return {
        "theta": list(theta),
        "theta_star": list(ts),
        "Fstar_max": Fmax,
        "F_max": gain_F(Fmax, theta) if Fmax > 0 else 0.0,
        "fstar_d": disturbance_fstar(pr.disturbance, theta),
        "horizon_star": horizon,
        "T_s": sc["T_s"],
        "cases": cases,
        "responses": resp,
        "seconds": time.perf_counter() - t0,
    }


def step3(settings: DesignSettings, s2: dict, log: Callable | None = None) -> dict:
    """Step 3: the design at M = small_M with the same (D*, A*, P*), F* and f*_d.

    L = (L/M) M, A- = A* A+, P = P* b (from the groups), C kept, F = F(F*) and
    F_d = F_d(f*_d) from the symbolic conversions. The responses are simulated in
    physical coordinates at both scales and compared in X_s⁻¹ coordinates.
    """
    pr = settings.problem
    big = tuple(s2["theta"])
    des = physical_design(s2["theta_star"], settings.small_M, big[6], pr, check=False)
    small = des.theta()
    # Constraints were stated for the large scale; report, do not enforce, violations.
    violations = []
    try:
        physical_design(s2["theta_star"], settings.small_M, big[6], pr, check=True)
    except InfeasibleDesign as exc:
        violations.append(str(exc))
    fs_per_newton = disturbance_fstar(1.0, small)
    F_d_small = s2["fstar_d"] / fs_per_newton
    gains_small = [gain_F(c["Fstar"], small) for c in s2["cases"]]
    if log:
        log(
            f"Step 3: small scale M = {settings.small_M:g} kg, {4 * len(gains_small)} responses ..."
        )
    t0 = time.perf_counter()
    sims = {}
    errors = []
    for c, Fs_small in zip(s2["cases"], gains_small, strict=True):
        for model in MODELS:
            r = disturbance_response(
                model,
                small,
                Fs_small,
                F_d_small,
                horizon_star=s2["horizon_star"],
                n_time=settings.n_time,
            )
            sims[(c["F"], model)] = r
            err = similarity_error(s2["responses"][(c["F"], model, 1)], r)
            errors.append(
                {
                    "F_large": c["F"],
                    "F_small": Fs_small,
                    "model": model,
                    "relative_error": err["max"],
                    "per_state": err["per_state"],
                    "undershoot_small_mm": 1e3 * r.undershoot,
                    "region_small": r.region.as_dict(),
                }
            )
    return {
        "small_scale": {
            "M": des.M,
            "L": des.L,
            "A_minus": des.A_minus,
            "C": des.C,
            "P": des.P,
            "F": gains_small[0],
            "gains": gains_small,
            "F_d": F_d_small,
            "constraint_violations": violations,
        },
        "similarity": errors,
        "similarity_max_error": max(e["relative_error"] for e in errors),
        "responses": sims,
        "seconds": time.perf_counter() - t0,
    }


# --------------------------------------------------------------------------------------
# The workflow
# --------------------------------------------------------------------------------------
@dataclass
class DesignResult:
    """Everything :func:`run_design` computed (``as_dict`` is the JSON form)."""

    settings: DesignSettings
    step1: dict
    step2: dict
    step3: dict
    seconds: dict

    def as_dict(self) -> dict:
        s1, s2, s3 = self.step1, self.step2, self.step3
        grid = s1["grid"]
        cases = s2["cases"]
        return _jsonable(
            {
                "theta_star": list(s1["theta_star"]),
                "J": s1["J"],
                "physical": s1["physical"],
                "paper": {
                    "theta_star": list(PAPER_THETA_STAR),
                    "physical": {"L": "0.144 M", "A_minus": 0.0016, "P": 14e6},
                    "Fstar_max_printed": PAPER_FSTAR_MAX,
                },
                "bounds": s1["bounds"].as_dict(),
                "grid": {
                    "n": self.settings.grid_n,
                    "evaluations": grid["evaluations"],
                    "theta_star": list(grid["theta_star"]),
                    "J_best": grid["J_best"],
                    "J_spread_over_Pstar": grid["J_spread_over_Pstar"],
                },
                "nlp": {k: v for k, v in s1["nlp"].items()},
                "free_response_at_optimum": s1["details"],
                "explanation": s1["explanation"],
                "Fstar_max": s2["Fstar_max"],
                "Fstar_max_by_point": {
                    "paper_theta_star": gain_bound(*PAPER_THETA_STAR),
                    "step2_design": s2["Fstar_max"],
                    "optimum": gain_bound(*s1["theta_star"]),
                },
                "step2_design": {
                    "kind": self.settings.step2_design,
                    "theta": s2["theta"],
                    "theta_star": s2["theta_star"],
                    "F_max": s2["F_max"],
                    "fstar_d": s2["fstar_d"],
                    "horizon_star": s2["horizon_star"],
                    "T_s": s2["T_s"],
                },
                "cases": cases,
                "small_scale": s3["small_scale"],
                "similarity": s3["similarity"],
                "similarity_max_error": s3["similarity_max_error"],
                "settings": self.settings.as_dict(),
                "seconds": self.seconds,
            }
        )


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else str(f)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.bool_,)):
        return bool(v)
    if isinstance(v, (str, int, bool)) or v is None:
        return v
    return str(v)


def run_design(settings: DesignSettings | None = None, log: Callable | None = None) -> DesignResult:
    """Run Steps 1-3 of Remark 3 (see the module docstring).

    Parameters
    ----------
    settings : DesignSettings, optional
        Defaults to the paper's case.
    log : callable, optional
        Progress messages (e.g. ``print``).

    Returns
    -------
    DesignResult

    Raises
    ------
    InfeasibleDesign
        If the constraints admit no design (the message names the binding one).
    """
    st = settings or DesignSettings()
    t0 = time.perf_counter()
    s1 = step1(st, log)
    t1 = time.perf_counter()
    if st.step2_design == "paper":
        theta = _paper_theta(st)
    else:
        theta = physical_design(s1["theta_star"], st.M, st.C, st.problem).theta()
    s2 = step2(st, theta, log)
    t2 = time.perf_counter()
    s3 = step3(st, s2, log)
    t3 = time.perf_counter()
    seconds = {
        "step1": t1 - t0,
        "step1_detail": s1["seconds"],
        "step2": t2 - t1,
        "step3": t3 - t2,
        "total": t3 - t0,
    }
    return DesignResult(st, s1, s2, s3, seconds)


# --------------------------------------------------------------------------------------
# Figure 6, the report section, files
# --------------------------------------------------------------------------------------
def figure6(result: DesignResult, out_dir, stem: str = "figure6") -> list[Path]:
    """Figure 6: disturbance responses at large (left) and small (right) scale.

    Top row: s(t) [mm] for both models (black: nominal, red: linearized) and both gains
    (solid: lower gain, dashed: higher gain), in physical units. Bottom row: s*(t*) of
    both scales overlaid (lines: large, dots: small), which shows Theorem 1 in closed
    loop. Saved as PNG and PDF.
    """
    from symhyd.report.figures import _agg, save_figure

    plt = _agg()
    s2, s3 = result.step2, result.step3
    gains = [c["F"] for c in s2["cases"]]
    small_gains = s3["small_scale"]["gains"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    colors = {"nominal": "black", "linear": "tab:red"}
    styles = ["-", "--", ":", "-."]
    labels = {"nominal": "nominal", "linear": "linearized (12)"}
    for col, (title, gset) in enumerate((("large scale", gains), ("small scale", small_gains))):
        ax = axes[0, col]
        for gi, (F_large, F) in enumerate(zip(gains, gset, strict=True)):
            for model in MODELS:
                if col == 0:
                    r = s2["responses"][(F_large, model, 1)]
                else:
                    r = s3["responses"][(F_large, model)]
                ax.plot(
                    r.t,
                    1e3 * r.x[:, 0],
                    styles[gi % 4],
                    color=colors[model],
                    lw=1.4,
                    label=f"{labels[model]}, F = {F:.4g} (F* = {r.Fstar:.3g}), "
                    f"undershoot {1e3 * r.undershoot:.3g} mm",
                )
        ax.axhline(0.0, color="0.6", lw=0.7)
        th = s2["theta"] if col == 0 else None
        if col == 0:
            sub = f"M = {th[0]:g} kg, L = {th[2]:.4g} m"
        else:
            ss = s3["small_scale"]
            sub = f"M = {ss['M']:g} kg, L = {ss['L']:.4g} m"
        ax.set_title(f"{title}: {sub}, step force {s2['cases'][0]['F_d']:g} N", fontsize=10)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("s [mm]")
        ax.legend(fontsize=7.5, loc="upper right")
        ax.grid(alpha=0.3)
        # Zoom on the undershoot region in an inset.
        ins = ax.inset_axes([0.45, 0.15, 0.5, 0.35])
        for gi, (F_large, _F) in enumerate(zip(gains, gset, strict=True)):
            for model in MODELS:
                r = (
                    s2["responses"][(F_large, model, 1)]
                    if col == 0
                    else s3["responses"][(F_large, model)]
                )
                ins.plot(r.t, 1e3 * r.x[:, 0], styles[gi % 4], color=colors[model], lw=1.1)
        r0 = (
            s2["responses"][(gains[0], "nominal", 1)]
            if col == 0
            else s3["responses"][(gains[0], "nominal")]
        )
        peak = max(
            (s2["responses"][(g, m, 1)] if col == 0 else s3["responses"][(g, m)]).peak
            for g in gains
            for m in MODELS
        )
        ins.set_ylim(-0.012 * 1e3 * peak, 0.03 * 1e3 * peak)
        ins.set_xlim(r0.t[0], 0.3 * r0.t[-1])
        ins.axhline(0.0, color="0.6", lw=0.7)
        ins.set_title("zoom near s = 0", fontsize=7)
        ins.tick_params(labelsize=6)
    for col, model in enumerate(MODELS):
        ax = axes[1, col]
        for gi, F_large in enumerate(gains):
            a = s2["responses"][(F_large, model, 1)]
            b = s3["responses"][(F_large, model)]
            err = next(
                e["relative_error"]
                for e in s3["similarity"]
                if e["F_large"] == F_large and e["model"] == model
            )
            ax.plot(
                a.t_star,
                a.x_star[:, 0],
                styles[gi % 4],
                color=colors[model],
                lw=1.4,
                label=f"large, F* = {a.Fstar:.3g}",
            )
            step = max(1, len(b.t_star) // 60)
            ax.plot(
                b.t_star[::step],
                b.x_star[::step, 0],
                "o",
                ms=3,
                mfc="none",
                color="tab:blue",
                label=f"small, max rel. difference {err:.1e}",
            )
        ax.set_title(f"nondimensional, {labels[model]}: both scales coincide", fontsize=10)
        ax.set_xlabel("t* = t / T_s")
        ax.set_ylabel("s* = s / L")
        ax.legend(fontsize=7.5)
        ax.grid(alpha=0.3)
    fig.suptitle(
        "Figure 6: disturbance responses of u = -F s (left: large scale, right: small scale)",
        fontsize=11,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return save_figure(fig, out_dir, stem)


def _fmt(v, digits=4) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, str):
        return v
    return f"{v:.{digits}g}"


def design_report_markdown(result: DesignResult, figure_paths=()) -> str:
    """The design step as markdown (for ``symhyd reproduce`` and ``symhyd design --out``)."""
    d = result.as_dict()
    s1 = result.step1
    b = d["bounds"]
    ex = d["explanation"]
    nlp = d["nlp"]
    ph = d["physical"]
    lines = []
    lines.append(
        "Remark 3 as a design workflow (symhyd.design.workflow). Given (D, A+, b) = "
        f"({_fmt(result.settings.problem.D)} N s/m, {_fmt(result.settings.problem.A_plus)} m^2, "
        f"{_fmt(result.settings.problem.b)} Pa); constraints: "
        + ", ".join(result.settings.problem.constraint_labels())
        + "."
    )
    lines.append("**Mapped bounds** (symbolic, from Proposition 1's groups):\n")
    rows = [
        "| group | mapped range | lower from | upper from | searched |",
        "|---|---|---|---|---|",
    ]
    for g in ("D*", "A*", "P*"):
        r = b[g]
        rows.append(
            f"| {g} | [{_fmt(r['mapped'][0])}, {_fmt(r['mapped'][1])}] | {r['lower_source']} | "
            f"{r['upper_source']} | [{_fmt(r['search'][0])}, {_fmt(r['search'][1])}] |"
        )
    lines.append("\n".join(rows))
    if b.get("fstar_d") is not None:
        lines.append(f"Disturbance holding (our addition): A* P* >= f*_d = {_fmt(b['fstar_d'])}.")
    lines.append(
        f"**Step 1.** Grid search ({d['grid']['evaluations']} evaluations, n = "
        f"{d['grid']['n']}) gives {tuple(round(v, 4) for v in d['grid']['theta_star'])}; "
        f"IPOPT from {len(nlp['runs'])} starts gives θ* = "
        f"({_fmt(d['theta_star'][0])}, {_fmt(d['theta_star'][1])}, {_fmt(d['theta_star'][2])}), "
        f"J = {_fmt(d['J'], 6)}, same optimum from all starts: {nlp['same_optimum']} "
        f"(spread {nlp['spread']:.1e} of the box). Active: {nlp['active']}. "
        f"Gradient at the optimum: {', '.join(f'{k} = {v:.2e}' for k, v in nlp['gradient'].items())}."
    )
    lines.append(
        f"Physical design: L = {ph['L']}, A- = {_fmt(ph['A_minus'])} m^2, P = "
        f"{_fmt(ph['P'])} Pa, M and C free (M in [{_fmt(ph['M_range'][0])}, "
        f"{_fmt(ph['M_range'][1])}] kg so that L/2 >= 2.5 m)."
    )
    lines.append(
        "| | D* | A* | P* | L/M | A- [m^2] | P [Pa] | J |\n|---|---|---|---|---|---|---|---|\n"
        f"| ours | {_fmt(d['theta_star'][0])} | {_fmt(d['theta_star'][1])} | "
        f"{_fmt(d['theta_star'][2])} | {_fmt(ph['L_over_M'])} | {_fmt(ph['A_minus'])} | "
        f"{_fmt(ph['P'])} | {_fmt(d['J'], 6)} |\n"
        f"| paper (printed) | 4.1 | 0.75 | 0.028 | 0.144 | 0.0016 | 1.4e+07 | "
        f"{_fmt(ex['J_paper_point'], 6)} |\n"
        f"| paper point, exact mapping | 4.1 | 0.75 | 0.028 | "
        f"{_fmt(ex['exact_mapping_of_paper_point']['L_over_M'])} | "
        f"{_fmt(ex['exact_mapping_of_paper_point']['A_minus'])} | "
        f"{_fmt(ex['exact_mapping_of_paper_point']['P'])} | |"
    )
    active = ", ".join(f"{k}: {v}" for k, v in nlp["active"].items())
    lines.append(
        f"Where the optimum sits: {active} (spread of J over the P* axis at the grid "
        f"optimum: {d['grid']['J_spread_over_Pstar']:.1e})."
    )
    if result.settings.objective.reference == "equilibrium":
        lines.append(
            "Why ours differs from the paper's: under our objective (free response measured "
            "from its rest point, normalized by its initial Q-norm, starts at rest) the "
            "overshoot falls monotonically with D* (more damping, less transient growth of "
            "the Q-norm). No constraint bounds D*, so the optimum sits on the D* search "
            "limit. The overshoot rises with A*, so A* sits on its lower bound. It is flat in "
            "P*, because the free response contains no P*, and the tie-break toward low "
            "supply pressure puts P* on the disturbance-holding limit. The paper's point is "
            "not a minimizer of this objective."
        )
    op = ex["origin_reading"]
    lines.append(
        "The paper's numbers fit the literal reading, x̄ = φ[θ, x(0), 0] measured from the "
        "origin. (1) Along D* at (A*, P*) = (0.75, 0.028) that overshoot stops improving "
        f"at D* ≈ {_fmt(op['plateau_onset_Dstar'], 3)} (the paper has 4.1; the linear "
        f"critical damping is D*_c = {_fmt(ex['critical_damping_at_paper_Astar'], 3)}), because "
        "beyond it the maximum sits at t → ∞. (2) At that D* the best (A*, P*) on an "
        f"11 × 11 grid is ({', '.join(_fmt(v) for v in op['best_Astar_Pstar_at_onset'] or [])}): the largest A* (A- <= 0.0016 "
        f"gives A* <= {_fmt(ex['Astar_max_from_A_minus_constraint'], 3)}; the paper has 0.75) "
        "and the smallest P* that holds the disturbance. (3) The holding limit at "
        f"A* = 0.75 is P* >= {_fmt(ex['holding_Pstar_min_at_paper_Astar'], 3)}, whose next "
        f"value on the paper's P* grid is {_fmt(ex['first_paper_grid_Pstar_above_holding'], 3)} "
        "(the paper has 0.028). The paper's physical numbers are rounded at the 5 % level: "
        f"D* = 4.1 implies L/M = {_fmt(ex['exact_mapping_of_paper_point']['L_over_M'], 3)} "
        f"(paper 0.144), and P* = 0.028 implies "
        f"P = {_fmt(ex['exact_mapping_of_paper_point']['P'], 3)} Pa (paper 14e6)."
    )
    s2d = d["step2_design"]
    lines.append(
        f"**Step 2** at the {s2d['kind']} design θ = (M, D, L, A+, A-, b, C, P) = "
        f"({', '.join(_fmt(v) for v in s2d['theta'])}), whose groups are "
        f"({', '.join(_fmt(v) for v in s2d['theta_star'])}): F*_max = {_fmt(d['Fstar_max'])} "
        f"(at the paper's (4.1, 0.75, 0.028): {_fmt(d['Fstar_max_by_point']['paper_theta_star'])}; "
        f"printed 'about 1.82'), i.e. F_max = {_fmt(s2d['F_max'])}. "
        "Undershoot U = the largest excursion of s past its start opposite to the push."
    )
    rows = [
        "| F | F* | F* < F*_max | U nominal [mm] | U linear [mm] | nominal in Omega (+F_d) | "
        "linear in Omega (+F_d) | max p-/P nominal | nominal in Omega (-F_d) | linear in Omega (-F_d) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in d["cases"]:
        o = c["opposite_direction"]
        rn = c["region_nominal"]
        rows.append(
            f"| {_fmt(c['F'])} | {_fmt(c['Fstar'])} | {c['Fstar_below_bound']} | "
            f"{c['undershoot_nominal_mm']:.4g} | {c['undershoot_linear_mm']:.4g} | "
            f"{rn['stays_in_omega']} ({rn['exit_face'] or '-'}) | "
            f"{c['region_linear']['stays_in_omega']} ({c['region_linear']['exit_face'] or '-'}) | "
            f"{rn['p_minus_max_over_P']:.4f} | {o['region_nominal']['stays_in_omega']} | "
            f"{o['region_linear']['stays_in_omega']} |"
        )
    lines.append("\n".join(rows))
    ss = d["small_scale"]
    lines.append(
        f"**Step 3** (M = {_fmt(ss['M'])} kg, same D*, A*, P*, F*, f*_d): L = {_fmt(ss['L'])} m, "
        f"A- = {_fmt(ss['A_minus'])} m^2, C = {_fmt(ss['C'])}, P = {_fmt(ss['P'])} Pa, "
        f"F = {', '.join(_fmt(g) for g in ss['gains'])} (derived), F_d = {_fmt(ss['F_d'])} N. "
        f"Largest relative difference of the nondimensional responses (both models, both "
        f"gains): {d['similarity_max_error']:.2e}."
        + (
            " Note: "
            + "; ".join(ss["constraint_violations"])
            + " (the constraints are the large scale's)."
            if ss["constraint_violations"]
            else ""
        )
    )
    for p in figure_paths:
        if str(p).endswith(".png"):
            lines.append(f"![Figure 6]({Path(p).name})")
    del s1
    return "\n\n".join(lines)


def write_design_outputs(result: DesignResult, out_dir) -> dict:
    """Write ``design.json``, ``design.md`` and Figure 6 (PNG, PDF) into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = figure6(result, out)
    (out / "design.json").write_text(json.dumps(result.as_dict(), indent=2))
    (out / "design.md").write_text(
        "# Remark 3: scaling design\n\n" + design_report_markdown(result, figs) + "\n"
    )
    return {"json": out / "design.json", "markdown": out / "design.md", "figures": figs}


def add_report_section(builder, ctx) -> None:
    """Report hook for ``symhyd reproduce`` (found by :func:`symhyd.report.builder.report_hooks`).

    Runs the design workflow (``DesignSettings.quick()`` when ``ctx.quick``), writes
    Figure 6 into ``<out>/figures`` and ``design.json`` into ``<out>``, adds a section,
    and stores the JSON summary in ``ctx.results["design"]``.
    """
    log = getattr(ctx, "log", None)
    settings = DesignSettings.quick() if getattr(ctx, "quick", False) else DesignSettings()
    result = run_design(settings, log=log)
    out = Path(ctx.out_dir)
    figs = figure6(result, out / "figures")
    (out / "design.json").write_text(json.dumps(result.as_dict(), indent=2))
    builder.section("Remark 3: scaling design (Figure 6)", design_report_markdown(result))
    png = [p for p in figs if str(p).endswith(".png")]
    if png:
        builder.add_figure(
            png[0],
            "Figure 6: step-disturbance responses at large and small scale, both models, "
            "both gains; bottom row: the two scales in nondimensional coordinates.",
        )
    ctx.results["design"] = result.as_dict()
