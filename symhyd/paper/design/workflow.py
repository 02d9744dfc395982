"""Remark 3 as a design workflow: search in D*A*P*, the gain for zero undershoot, similarity.

:func:`run_design` runs the three steps of Remark 3 on a :class:`DesignSettings`
(the paper's case by default; every number is an option):

Step 1. Map the working constraints into bounds on (D*, A*, P*)
  (:func:`symhyd.paper.design.problem.map_constraints`). Run a direct search on an
  (n+1)³ grid (n = 10 as in the paper) of the Step 1 objective
  (:class:`symhyd.paper.design.free_response.FreeResponseObjective`). Refine with IPOPT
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
is measured from. :mod:`symhyd.paper.design.free_response` documents our choices. Under them the
overshoot falls monotonically with D*, and none of the constraints bounds D*.
It rises with A*. It is flat in P*: with u ≡ 0 the nondimensional free response
contains no P*, which enters only through the starts and is scaled out. The optimum
therefore lies on the D* search limit, at the smallest admissible A*, and, after a
documented tie-break toward the lowest supply pressure, on the disturbance-holding
limit of P*. :func:`explain_paper_optimum` quantifies the paper's (4.1, 0.75, 0.028)
against this, and ``reading="paper"`` (READING-NOTES §6) picks it by the paper's rule.

Numerical existence is a Step 1 constraint (``existence``, default ``"design"``): the
design's own response, the paper's Section IV-A experiment at θ*, must stay in Ω at the
test frequencies. Requiring every sampled free response to stay in Ω
(``"all-samples"``) is infeasible everywhere (READING-NOTES §6); the fraction of samples
that leave Ω is reported instead.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from symhyd.errors import ParameterError
from symhyd.models.hydraulic_cylinder.paper import numeric_scales
from symhyd.paper.design.closed_loop import (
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
from symhyd.paper.design.problem import (
    InfeasibleDesign,
    physical_design,
)
from symhyd.paper.design.search import (  # noqa: F401 - Step 1, re-exported
    critical_damping,
    explain_paper_optimum,
    grid_search,
    refine_nlp,
    step1,
)
from symhyd.paper.design.settings import (  # noqa: F401 - re-exported
    PAPER_FSTAR_MAX,
    PAPER_GAINS,
    PAPER_PHYSICAL,
    PAPER_SMALL_M,
    PAPER_THETA_STAR,
    DesignSettings,
    paper_theta,
)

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
]


# --------------------------------------------------------------------------------------
# Steps 2 and 3
# --------------------------------------------------------------------------------------
def _verdict(resp: ClosedLoopResponse, rtol: float, until_escape: bool = False) -> bool:
    if until_escape:
        return bool(resp.undershoot_until_escape > rtol * max(resp.peak_until_escape, 1e-300))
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


def _check_paper_choice(settings: DesignSettings) -> None:
    # Before Step 1 (minutes): Step 2 at the paper's physical choice needs it to be a
    # cylinder of the given problem (its A- at most the given A+).
    a_minus, a_plus = settings.paper_physical["A_minus"], settings.problem.A_plus
    if a_minus > a_plus:
        raise ParameterError(
            f"A+ = {a_plus:g} m^2 is out of range for --step2-design paper: allowed "
            f"A+ >= {a_minus:g} m^2 (the paper's A-); use --step2-design optimum"
        )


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
                # Over the whole horizon, as the paper measures it ...
                "undershoot_nominal": rn.undershoot,
                "undershoot_linear": rl.undershoot,
                "undershoot_nominal_mm": 1e3 * rn.undershoot,
                "undershoot_linear_mm": 1e3 * rl.undershoot,
                "undershoots_nominal": _verdict(rn, settings.undershoot_rtol),
                "undershoots_linear": _verdict(rl, settings.undershoot_rtol),
                # ... and only while in Ω: up to the escape, if any (the span says which).
                "undershoot_nominal_until_escape": rn.undershoot_until_escape,
                "undershoot_linear_until_escape": rl.undershoot_until_escape,
                "undershoot_nominal_until_escape_mm": 1e3 * rn.undershoot_until_escape,
                "undershoot_linear_until_escape_mm": 1e3 * rl.undershoot_until_escape,
                "undershoots_nominal_until_escape": _verdict(rn, settings.undershoot_rtol, True),
                "undershoots_linear_until_escape": _verdict(rl, settings.undershoot_rtol, True),
                "undershoot_nominal_span": rn.undershoot_span,
                "undershoot_linear_span": rl.undershoot_span,
                "peak_nominal_mm": 1e3 * rn.peak,
                "peak_linear_mm": 1e3 * rl.peak,
                "region_nominal": rn.region.as_dict(),
                "region_linear": rl.region.as_dict(),
                "opposite_direction": {
                    "F_d": -pr.disturbance,
                    "undershoot_nominal_mm": 1e3 * on.undershoot,
                    "undershoot_linear_mm": 1e3 * ol.undershoot,
                    "undershoot_nominal_until_escape_mm": 1e3 * on.undershoot_until_escape,
                    "undershoot_linear_until_escape_mm": 1e3 * ol.undershoot_until_escape,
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
                    "undershoot_small_until_escape_mm": 1e3 * r.undershoot_until_escape,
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
                "existence": s1["existence"],
                "box_edge": s1["box_edge"],
                "is_design": bool(s1["existence"]["optimum_stays_in_omega"]),
                "reading": s1["reading"],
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
    if st.step2_design == "paper":
        _check_paper_choice(st)
    t0 = time.perf_counter()
    s1 = step1(st, log)
    t1 = time.perf_counter()
    if st.step2_design == "paper":
        theta = paper_theta(st)
    else:
        ex = s1["existence"]
        if ex["constraint"] and not ex["optimum_stays_in_omega"]:
            raise InfeasibleDesign(
                f"numerical existence (Step 1 constraint, --existence {ex['mode']}): theta* "
                f"fails it ({ex['criterion']}); Step 2 at the optimum is refused: use "
                "--step2-design paper, --existence design, other initial states, or another box"
            )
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
