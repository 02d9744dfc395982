"""Step 1 of Remark 3: map the constraints, grid search and IPOPT refinement in D*A*P*.

See :mod:`symhyd.paper.design.workflow` for the whole workflow and the objective choices.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace

import casadi as ca
import numpy as np
import sympy as sp

from symhyd.errors import ParameterError
from symhyd.experiment.grid import paper_grid
from symhyd.models.hydraulic_cylinder.linear import (
    closed_loop_polynomial,
    group_symbols,
    laplace_variable,
)
from symhyd.models.hydraulic_cylinder.paper import numeric_scales
from symhyd.numeric.translate import sympy_function
from symhyd.paper.design.existence import (
    CRITERIA,
    bisect_feasible,
    design_existence,
    design_existences,
    sample_escape,
)
from symhyd.paper.design.free_response import FreeResponseObjective
from symhyd.paper.design.problem import (
    InfeasibleDesign,
    MappedBounds,
    holding_constraints,
    map_constraints,
    mass_range,
    physical_design,
)
from symhyd.paper.design.settings import (
    EXISTENCE_FREQUENCIES,
    PAPER_THETA_STAR,
    DesignSettings,
    paper_theta,
)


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
    existence: str = "design",
    existence_freqs=EXISTENCE_FREQUENCIES,
) -> dict:
    """Direct search of J on the (n+1)³ grid spanning the searched box.

    Points that violate the disturbance-holding constraint are skipped (NaN). Numerical
    existence (``existence``, see :class:`~symhyd.paper.design.settings.DesignSettings`) masks
    the points that fail it: ``"design"``, the design's own test response
    (:func:`~symhyd.paper.design.existence.design_existence` at ``existence_freqs``);
    ``"all-samples"``, every sampled free response; ``"off"``, none. If no point
    satisfies it, the best point without it is returned with
    ``existence_feasible = False``.

    Returns
    -------
    dict
        ``axes`` (3 arrays), ``J`` ((n+1)³ array), ``theta_star`` (best point by
        J + tie-break), ``J_best``, ``evaluations``, ``seconds``,
        ``J_spread_over_Pstar`` (the range of J over P* at the best (D*, A*)),
        ``p_max_over_P`` ((n+1)³: the largest p±*/P* of the sampled free responses),
        ``existence_feasible`` (some point satisfies the constraint),
        ``existence_points`` (how many), ``design_points`` and ``sample_points`` (how
        many points pass each criterion; None where not evaluated).
    """
    t0 = time.perf_counter()
    axes = [np.linspace(b.search_lower, b.search_upper, int(n) + 1) for b in bounds]
    J = np.full((len(axes[0]), len(axes[1]), len(axes[2])), np.nan)
    p_hi = np.full_like(J, np.nan)
    samples_in = np.zeros(J.shape, dtype=bool)
    design_in = np.zeros(J.shape, dtype=bool)
    feasible_points = []
    for i, Ds in enumerate(axes[0]):
        for j, As in enumerate(axes[1]):
            for k, Ps in enumerate(axes[2]):
                th = (Ds, As, Ps)
                if bounds.feasible(th):
                    J[i, j, k] = objective(th)
                    samples_in[i, j, k], _, p_hi[i, j, k] = objective.stays_in_omega(th)
                    feasible_points.append(((i, j, k), th))
        if log:
            log(f"  grid: D* = {Ds:.4g} done ({i + 1}/{len(axes[0])})")
    count = len(feasible_points)
    if count == 0:
        raise InfeasibleDesign("no grid point satisfies the constraints (disturbance holding)")
    if existence == "design":
        # The design's own test response at every feasible point, in one C call.
        if log:
            log(f"  grid: existence at {count} points x {len(existence_freqs)} frequencies")
        found = design_existences([th for _, th in feasible_points], existence_freqs)
        for (idx, _), dex in zip(feasible_points, found, strict=True):
            design_in[idx] = dex.exists
    score = J + pressure_tiebreak * axes[2][None, None, :] / bounds.Pstar.search_upper
    inside = {"design": design_in, "all-samples": samples_in}.get(existence)
    feasible = bool(inside.any()) if inside is not None else True
    if inside is not None and feasible:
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
        "existence_points": int(inside.sum()) if inside is not None else count,
        "design_points": int(design_in.sum()) if existence == "design" else None,
        "sample_points": int(samples_in.sum()),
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
    active = active_set(best["theta_star"], bounds)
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


def active_set(theta_star, bounds: MappedBounds) -> dict:
    """Which bound binds each group at θ* (lower / upper / interior / holding)."""
    lo, hi = np.array(bounds.lower()), np.array(bounds.upper())
    y = (np.asarray(theta_star, dtype=float) - lo) / (hi - lo)
    active = {}
    for name, yi in zip(("D*", "A*", "P*"), y, strict=True):
        active[name] = "lower" if yi < 1e-6 else "upper" if yi > 1 - 1e-6 else "interior"
    if bounds.fstar_d is not None:
        gval = np.asarray(
            _holding_casadi()(list(theta_star)[1:3], bounds.fstar_d), dtype=float
        ).ravel() / abs(bounds.fstar_d)
        if float(gval[0]) < 1e-6:
            active["P*"] = active["P*"] if active["P*"] != "interior" else "holding"
            active["holding"] = "active"
        else:
            active["holding"] = "inactive"
    return active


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


def plateau_onset(origin: FreeResponseObjective, Astar, Pstar, D_upper, tol=1e-5) -> tuple:
    """First D* of a 0.05 scan from 0.5 where the origin-referenced J is within ``tol``
    (relative) of its value at ``D_upper``: the onset of its D* plateau.

    Returns (onset, D_scan, J_scan).
    """
    D_scan = np.arange(0.5, D_upper + 1e-12, 0.05)
    J_scan = np.array([origin((d, Astar, Pstar)) for d in D_scan])
    tail = J_scan[-1]
    onset = float(D_scan[np.argmax(np.abs(J_scan - tail) < tol * max(abs(tail), 1.0))])
    return onset, D_scan, J_scan


def paper_reading(bounds: MappedBounds, origin: FreeResponseObjective) -> dict:
    """READING-NOTES §6's "paper" reading of Step 1, which reproduces (4.1, 0.75, 0.028).

    * A* is the largest value of the paper's A* grid (0.5 + 0.05 k) inside the mapped
      bounds (A- <= 0.0016 m² gives A* <= 0.762, so 0.75).
    * P* is the disturbance-holding limit f*_d/A* (the lowest mapped P* without a
      disturbance), rounded up on the paper's P* grid (1.4e-5 + 0.007 k): 0.024 -> 0.028.
    * D* is the onset of the D* plateau of the origin-referenced overshoot (x̄ measured
      from 0) at that (A*, P*): ties on the plateau break toward the smaller D*.

    Returns
    -------
    dict
        ``theta_star``, ``Pstar_limit`` (before rounding), ``J_origin`` at θ*.
    """
    grid = paper_grid()
    A_ok = [a for a in grid.Astar if bounds.Astar.mapped_lower <= a <= bounds.Astar.mapped_upper]
    if not A_ok:
        raise InfeasibleDesign("paper reading: no A* of the paper's grid is inside the bounds")
    As = float(max(A_ok))
    P_lim = max(bounds.Pstar.mapped_lower, (bounds.fstar_d or 0.0) / As)
    P_ok = [q for q in grid.Pstar if P_lim * (1 - 1e-12) <= q <= bounds.Pstar.mapped_upper]
    if not P_ok:
        raise InfeasibleDesign(
            f"paper reading: no P* of the paper's grid is in [{P_lim:.4g}, "
            f"{bounds.Pstar.mapped_upper:.4g}] at A* = {As:g}"
        )
    Ps = float(min(P_ok))
    Ds, _, _ = plateau_onset(origin, As, Ps, bounds.Dstar.search_upper)
    Ds = min(max(Ds, bounds.Dstar.search_lower), bounds.Dstar.search_upper)
    th = (Ds, As, Ps)
    return {"theta_star": th, "Pstar_limit": P_lim, "J_origin": origin(th)}


def explain_paper_optimum(
    settings: DesignSettings,
    bounds: MappedBounds,
    objective: FreeResponseObjective,
    origin: FreeResponseObjective | None = None,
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
    try:
        sc = numeric_scales(paper_theta(settings))
        choice_groups = (sc["Dstar"], sc["Astar"], sc["Pstar"])
    except ParameterError as exc:
        # The paper's physical choice (A- = 0.0016 m^2, ...) need not be a cylinder
        # under another problem (A+ < A-): the explanation then says so instead.
        choice_groups, choice_error = None, str(exc)
    else:
        choice_error = None
    if origin is None:
        origin = FreeResponseObjective(replace(objective.settings, reference="origin"))
    onset, D_scan, J_scan = plateau_onset(origin, Ap, Pp, bounds.Dstar.search_upper)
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
        "J_paper_choice_groups": None if choice_groups is None else objective(choice_groups),
        "paper_choice_groups": None if choice_groups is None else list(choice_groups),
        "paper_choice_not_applicable": choice_error,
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


#: Back-off from the bisected existence boundary, as a fraction of the way to the grid point.
BACKOFF = 0.01


def _existence_on_nlp(settings, objective, objective_bounds, grid, nlp) -> dict:
    """Impose the "design" existence on the NLP result (see :func:`step1`)."""
    freqs = tuple(settings.existence_freqs)
    th = nlp["theta_star"]
    active = dict(nlp["active"])
    if design_existence(th, freqs).exists:
        active["existence"] = "inactive"
        return {**nlp, "active": active}
    # The test responses' existence is a yes/no of θ*, not smooth: the NLP refines J
    # under the holding constraint only. Where its optimum fails, θ* is the last existing
    # point on the segment from the grid's best existing point toward it.

    def ok(x) -> bool:
        return design_existence(x, freqs).exists

    edge = np.asarray(bisect_feasible(grid["theta_star"], th, ok, n_iter=20))
    # The bisected point clears the failing face by ~1e-7 only; back off 1 % toward the
    # grid point so that another integrator (CVODES vs the compiled Rodas5P) agrees.
    inner = tuple(edge + BACKOFF * (np.asarray(grid["theta_star"]) - edge))
    cand = inner if ok(inner) else tuple(float(v) for v in edge)
    tb = settings.pressure_tiebreak / settings.problem.search_Pstar[1]
    if objective(cand) + tb * cand[2] > grid["J_best"] + tb * grid["theta_star"][2]:
        cand = tuple(grid["theta_star"])
    active.update(active_set(cand, objective_bounds), existence="active")
    return {
        **nlp,
        "theta_star": cand,
        "J": objective(cand),
        "active": active,
        "unconstrained_theta_star": list(th),
        "fallback": "the existence boundary, bisected from the best existing grid point "
        "toward the NLP optimum and backed off 1 % (not a KKT point)",
    }


def step1(settings: DesignSettings, log: Callable | None = None) -> dict:
    """Step 1: map the bounds, grid search, NLP refinement and the physical design.

    Numerical existence (``settings.existence``) constrains the grid search. In the NLP,
    ``"all-samples"`` is a smooth constraint (:meth:`FreeResponseObjective.omega_margins`).
    ``"design"`` is a yes/no of θ*: the NLP runs without it, and if its optimum fails,
    θ* is found by bisection toward it from the best existing grid point. With
    ``reading="paper"``, θ* is :func:`paper_reading`'s point, and the objective's optimum
    is reported beside it. Both existence verdicts (the design's own response and the
    fraction of sampled free responses that leave Ω) are reported at θ*.
    """
    pr = settings.problem
    mode = settings.existence
    freqs = tuple(settings.existence_freqs)
    bounds = map_constraints(pr)
    t0 = time.perf_counter()
    objective = FreeResponseObjective(settings.objective)
    origin = (
        objective
        if settings.objective.reference == "origin"
        else FreeResponseObjective(replace(settings.objective, reference="origin"))
    )
    build = time.perf_counter() - t0
    if log:
        log(f"Step 1: grid search on {settings.grid_n + 1}^3 points (existence: {mode}) ...")
    grid = grid_search(
        objective,
        bounds,
        settings.grid_n,
        settings.pressure_tiebreak,
        existence=mode,
        existence_freqs=freqs,
    )
    # Existence constrains the NLP only where some grid point satisfies it; else the
    # objective's own optimum is reported, marked as leaving Ω (not a design).
    feasible = grid["existence_feasible"]
    if mode != "off" and not feasible and log:
        log(
            f"Step 1: no grid point satisfies the existence constraint ({mode}); the optimum "
            "below is NOT a design"
        )
    starts = [grid["theta_star"], *_random_starts(bounds, settings.n_starts, settings.start_seed)]
    if log:
        log(f"Step 1: IPOPT from {len(starts)} starts ...")
    t1 = time.perf_counter()
    constrain = mode == "all-samples" and feasible
    nlp = refine_nlp(
        objective,
        bounds,
        starts,
        pressure_tiebreak=settings.pressure_tiebreak,
        tol=settings.nlp_tol,
        max_iter=settings.nlp_max_iter,
        require_existence=constrain,
    )
    if constrain and nlp["active"].get("existence_exact") == "violated":
        # The smooth constraint is conservative, so this is rare: fall back to the best
        # grid point that keeps every response in Ω.
        th = grid["theta_star"]
        nlp = {**nlp, "theta_star": th, "J": objective(th), "fallback": "grid optimum"}
    if mode == "design" and feasible:
        nlp = _existence_on_nlp(settings, objective, bounds, grid, nlp)
    nlp_seconds = time.perf_counter() - t1
    th = tuple(nlp["theta_star"])
    reading = {"name": settings.reading}
    if settings.reading == "paper":
        rd = paper_reading(bounds, origin)
        reading.update(rd, objective_theta_star=list(th), objective_J=nlp["J"])
        th = tuple(rd["theta_star"])
    dex = design_existence(th, freqs)
    samples = sample_escape(objective, th)
    existence = {
        "mode": mode,
        "constraint": mode != "off",
        "criterion": CRITERIA[mode],
        "frequencies": list(freqs),
        "feasible_in_box": bool(feasible),
        "grid_points_in_omega": grid["existence_points"],
        "grid_points_design_exists": grid["design_points"],
        "grid_points_samples_in_omega": grid["sample_points"],
        "least_p_max_over_P_on_grid": grid["least_p_max_over_P"],
        # The verdict: the constrained criterion ("off": the design's own response).
        "optimum_stays_in_omega": samples.all_in_omega if mode == "all-samples" else dex.exists,
        "design_response": dex.as_dict(),
        "samples": samples.as_dict(),
        "optimum_p_min_over_P": samples.p_min_over_P,
        "optimum_p_max_over_P": samples.p_max_over_P,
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
    explanation = explain_paper_optimum(settings, bounds, objective, origin)
    return {
        "bounds": bounds,
        "objective": objective,
        "grid": grid,
        "nlp": nlp,
        "theta_star": th,
        "J": objective(th),
        "reading": reading,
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
