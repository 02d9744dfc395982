"""Step 1 of Remark 3: map the constraints, grid search and IPOPT refinement in D*A*P*.

See :mod:`symhyd.design.workflow` for the whole workflow and the objective choices.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace

import casadi as ca
import numpy as np
import sympy as sp

from symhyd.design.free_response import FreeResponseObjective
from symhyd.design.problem import (
    InfeasibleDesign,
    MappedBounds,
    holding_constraints,
    map_constraints,
    mass_range,
    physical_design,
)
from symhyd.design.settings import PAPER_THETA_STAR, DesignSettings, paper_theta
from symhyd.models.hydraulic_cylinder.linear import (
    closed_loop_polynomial,
    group_symbols,
    laplace_variable,
)
from symhyd.models.hydraulic_cylinder.paper import numeric_scales
from symhyd.numeric.translate import sympy_function


# --------------------------------------------------------------------------------------
# Step 1
# --------------------------------------------------------------------------------------
def _tiebreak(theta_star, bounds: MappedBounds, weight: float) -> float:
    return weight * theta_star[2] / bounds.Pstar.search_upper


def search_box_edges(theta_star, bounds: MappedBounds, rtol: float = 1e-6) -> list[str]:
    """The groups whose optimum sits on a search-box edge that no constraint sets.

    Such an optimum moves with the box (e.g. ``--dstar-range``): it is an artefact of the
    search range, not a property of the design problem. Returns readable entries like
    ``"D* = 11.2 at the upper search limit (the constraints allow up to inf)"``.
    """
    out = []
    for b, v in zip(bounds, theta_star, strict=True):
        width = b.search_upper - b.search_lower
        hi_cut = b.search_upper < b.mapped_upper * (1 - 1e-12)
        lo_cut = b.search_lower > b.mapped_lower * (1 + 1e-12)
        if hi_cut and v >= b.search_upper - rtol * width:
            out.append(
                f"{b.name} = {v:.6g} at the upper search limit (the constraints allow up to "
                f"{b.mapped_upper:.6g})"
            )
        if lo_cut and v <= b.search_lower + rtol * width:
            out.append(
                f"{b.name} = {v:.6g} at the lower search limit (the constraints allow down to "
                f"{b.mapped_lower:.6g})"
            )
    return out


def grid_search(
    objective: FreeResponseObjective,
    bounds: MappedBounds,
    n: int = 10,
    pressure_tiebreak: float = 1e-3,
    log: Callable | None = None,
    require_existence: bool = True,
) -> dict:
    """Direct search of J on the (n+1)³ grid spanning the searched box.

    Points that violate the disturbance-holding constraint are skipped (NaN). With
    ``require_existence``, so are the points where a free response leaves Ω (numerical
    existence is a constraint); if no point keeps every response in Ω, the best point
    without it is returned with ``existence_feasible = False``.

    Returns
    -------
    dict
        ``axes`` (3 arrays), ``J`` ((n+1)³ array), ``theta_star`` (best point by
        J + tie-break), ``J_best``, ``evaluations``, ``seconds``,
        ``J_spread_over_Pstar`` (the range of J over P* at the best (D*, A*)),
        ``p_max_over_P`` ((n+1)³: the largest p±*/P* of the free responses),
        ``existence_feasible`` (some point keeps every response in Ω) and
        ``existence_points`` (how many).
    """
    t0 = time.perf_counter()
    axes = [np.linspace(b.search_lower, b.search_upper, int(n) + 1) for b in bounds]
    J = np.full((len(axes[0]), len(axes[1]), len(axes[2])), np.nan)
    p_hi = np.full_like(J, np.nan)
    inside = np.zeros(J.shape, dtype=bool)
    count = 0
    for i, Ds in enumerate(axes[0]):
        for j, As in enumerate(axes[1]):
            for k, Ps in enumerate(axes[2]):
                th = (Ds, As, Ps)
                if bounds.feasible(th):
                    J[i, j, k] = objective(th)
                    inside[i, j, k], _, p_hi[i, j, k] = objective.stays_in_omega(th)
                    count += 1
        if log:
            log(f"  grid: D* = {Ds:.4g} done ({i + 1}/{len(axes[0])})")
    if count == 0:
        raise InfeasibleDesign("no grid point satisfies the constraints (disturbance holding)")
    score = J + pressure_tiebreak * axes[2][None, None, :] / bounds.Pstar.search_upper
    feasible = bool(inside.any()) if require_existence else True
    if require_existence and feasible:
        score = np.where(inside, score, np.nan)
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
        "p_max_over_P": p_hi,
        "existence_feasible": feasible,
        "existence_points": int(inside.sum()),
        "least_p_max_over_P": float(np.nanmin(p_hi)),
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
    require_existence: bool = False,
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
    rows = []
    if bounds.fstar_d is not None:
        rows.append(_holding_casadi()(th[1:3], bounds.fstar_d) / abs(bounds.fstar_d))
    if require_existence:
        # Numerical existence: every free response keeps p±*/P* in [0, 1] (smooth, >= 0).
        rows.append(objective.omega_margins(th))
    if rows:
        nlp["g"] = ca.vertcat(*rows)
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
    if require_existence:
        ok, _, _ = objective.stays_in_omega(best["theta_star"])
        margins = np.asarray(objective.omega_margins(best["theta_star"]), dtype=float).ravel()
        # IPOPT stops within its tolerance of the (smooth) constraint: 1e-4 of P*.
        active["existence"] = "active" if float(margins.min()) < 1e-4 else "inactive"
        active["existence_exact"] = "satisfied" if ok else "violated"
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
    th_choice = paper_theta(settings)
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
    grid = grid_search(
        objective,
        bounds,
        settings.grid_n,
        settings.pressure_tiebreak,
        require_existence=settings.require_existence,
    )
    # Existence is a constraint of the NLP only where some grid point satisfies it; else
    # the objective's own optimum is reported, marked as leaving Ω (not a design).
    constrain = settings.require_existence and grid["existence_feasible"]
    if settings.require_existence and not grid["existence_feasible"] and log:
        log(
            "Step 1: no grid point keeps every free response in Omega (least max p*/P* = "
            f"{grid['least_p_max_over_P']:.4g}); the optimum below is NOT a design"
        )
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
        require_existence=constrain,
    )
    nlp_seconds = time.perf_counter() - t1
    th = nlp["theta_star"]
    if constrain and nlp["active"].get("existence_exact") == "violated":
        # The smooth constraint is conservative, so this is rare: fall back to the best
        # grid point that keeps every response in Ω.
        th = grid["theta_star"]
        nlp = {**nlp, "theta_star": th, "J": objective(th), "fallback": "grid optimum"}
    inside, p_lo, p_hi = objective.stays_in_omega(th)
    existence = {
        "constraint": bool(settings.require_existence),
        "feasible_in_box": bool(grid["existence_feasible"]),
        "grid_points_in_omega": grid["existence_points"],
        "least_p_max_over_P_on_grid": grid["least_p_max_over_P"],
        "optimum_stays_in_omega": inside,
        "optimum_p_min_over_P": p_lo,
        "optimum_p_max_over_P": p_hi,
    }
    box_edge = search_box_edges(th, bounds)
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
        "existence": existence,
        "box_edge": box_edge,
        "physical": physical,
        "explanation": explanation,
        "seconds": {
            "build": build,
            "grid": grid["seconds"],
            "nlp": nlp_seconds,
        },
    }
