"""The scaling-design problem of Remark 3: given parameters, unknowns, constraints.

Remark 3 designs a cylinder from a few given parameters. Only (D, A+, b) are given; the
unknowns are (M, L, A-, C, P) and the gain F of u = -F s. The working constraints are
bounds on the unknowns (the paper's: L/2 >= 2.5 m, A- <= 0.0016 m^2, P <= 21e6 Pa).

Proposition 1 turns the 5-dimensional search into a 3-dimensional one over
(D*, A*, P*). :func:`map_constraints` maps the physical bounds into bounds on the
groups. Each group is a monomial in θ, so its range over a box of unknowns has its ends
at corners of the box. A lower bound on a positive exponent gives the group's lower end,
a lower bound on a negative exponent gives its upper end, and so on. The groups come
from :func:`symhyd.symbolic.scaling.proposition1`; nothing is typed.

With the paper's data
---------------------
* D* = D sqrt(L/(M b A+)) depends on the unknowns only through L/M. M is free, so
  L >= 5 m bounds neither end of D*: any L/M is reached with L >= 5 m by choosing
  M = L/(L/M). **D* is unbounded (0, inf)**. It gets bounded only if M is bounded too, or
  L from above. The search range of D* is therefore an option, by default the paper's
  [0.0006, 11.2006].
* A* = A-/A+. A- <= 0.0016 m^2 gives A* <= 0.0016/0.0021 = 0.762. The model's A- <= A+
  gives A* <= 1. The test initial state (0, 0, P/2, (A+/A-)P/2) lies in Ω only if
  (A+/A-)P/2 <= P, which gives **A* >= 1/2**. This bound is derived from the state, and
  it is an option (``require_operating_point_in_omega``).
* P* = P/b. P <= 21e6 Pa gives **P* <= 0.0396**. There is no lower bound, so the
  search range starts at the paper's 1.4e-5.
* C enters no group. It is free and only sets the gain conversion F <-> F*.
  M enters D* only through L/M. A design θ* therefore fixes (L/M, A-, P) and leaves
  (M, C) free. The remaining constraints then restrict M, here M >= L_min / (L/M).

* **Holding the disturbance (our addition, on by default).** The Step 2 loop returns
  to s = 0 with the valve closed, so at rest A+ p+ - A- p- + F_d = 0 must hold with
  p± in [0, P]. For F_d = +20000 N this gives A- P >= F_d, that is
  A* P* >= f*_d = F_d/(b A+) = 0.0180 (:func:`holding_constraints`). This is the one
  constraint that couples two groups. It is the reason for P* >= 0.0236 at A* = 0.762,
  and the paper's P* = 0.028 is the first value of its P* grid above that.

:class:`InfeasibleDesign` names the constraint that makes a problem infeasible.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from functools import cache

import sympy as sp

from symhyd.models.hydraulic_cylinder.linear import group_symbols, test_initial_state
from symhyd.models.hydraulic_cylinder.model import nominal_model
from symhyd.models.hydraulic_cylinder.paper import proposition1
from symhyd.models.hydraulic_cylinder.parameters import PARAMETER_UNITS
from symhyd.paper.design.settings import (  # noqa: E402 F401 - re-exported
    GIVEN,
    GROUPS,
    UNKNOWNS,
    DesignProblem,
    InfeasibleDesign,
    _label,
    _positive,
)

__all__ = [
    "GIVEN",
    "UNKNOWNS",
    "GROUPS",
    "DesignProblem",
    "GroupBound",
    "MappedBounds",
    "PhysicalDesign",
    "InfeasibleDesign",
    "map_constraints",
    "physical_design",
    "mass_range",
    "operating_point_Astar_bound",
    "length_to_mass_ratio",
    "holding_constraints",
    "holding_margins",
    "disturbance_star",
]


# --------------------------------------------------------------------------------------
# Symbolic pieces
# --------------------------------------------------------------------------------------
@cache
def _group_exponents() -> dict[str, dict[str, sp.Rational]]:
    """Exponent of each parameter in each group, read off Proposition 1's monomials."""
    params = nominal_model().params
    by_symbol = {s: n for n, s in params.items()}
    out = {}
    for g, expr in proposition1().groups.items():
        powers = sp.powsimp(sp.expand_power_base(expr, force=True)).as_powers_dict()
        exps = {}
        for base, e in powers.items():
            if base not in by_symbol:
                raise AssertionError(f"group {g} = {expr} is not a monomial in θ")
            exps[by_symbol[base]] = sp.Rational(e)
        out[g] = exps
    return out


@cache
def operating_point_Astar_bound() -> sp.Expr:
    """Smallest A* for which the test initial state lies in Ω (p-(0) <= P): 1/2.

    Derived from :func:`symhyd.symbolic.linearization.test_initial_state`: its rod pressure
    divided by P, written in A* = A-/A+, must not exceed 1.
    """
    m = nominal_model()
    P, Ap, Am = m.params["P"], m.params["A+"], m.params["A-"]
    As = group_symbols()[1]
    ratio = sp.simplify((test_initial_state()[3] / P).subs(Am, As * Ap))
    (sol,) = sp.solve(sp.Eq(ratio, 1), As)
    # ratio decreases in A*, so ratio <= 1  <=>  A* >= sol.
    if sp.diff(ratio, As).subs(As, sol) >= 0:
        raise AssertionError("expected p-(0)/P to decrease with A*")
    return sol


@cache
def _inverse_groups():
    """Solve the groups for (L/M, A-, P) in terms of (D*, A*, P*) and the givens."""
    m = nominal_model()
    p = m.params
    Ds, As, Ps = group_symbols()
    r = sp.Symbol("r", positive=True)  # L/M
    g = proposition1().groups
    sol_r = sp.solve(sp.Eq(g["D*"].subs(p["L"], r * p["M"]), Ds), r)
    sol_A = sp.solve(sp.Eq(g["A*"], As), p["A-"])
    sol_P = sp.solve(sp.Eq(g["P*"], Ps), p["P"])
    if len(sol_r) != 1 or sol_r[0].has(p["M"]):
        raise AssertionError("D* should fix L/M (and only L/M)")
    return sol_r[0], sol_A[0], sol_P[0]


@cache
def _inverse_functions():
    m = nominal_model()
    p = m.params
    gs = group_symbols()
    args = (*gs, p["D"], p["A+"], p["b"])
    return tuple(sp.lambdify(args, e, modules="math") for e in _inverse_groups())


def length_to_mass_ratio(Dstar: float, problem: DesignProblem | None = None) -> float:
    """L/M [m/kg] implied by D* for the given (D, A+, b): L/M = D*² b A+ / D²."""
    pr = problem or DesignProblem()
    f = _inverse_functions()[0]
    return float(f(Dstar, 0.5, 0.01, pr.D, pr.A_plus, pr.b))


@cache
def holding_constraints() -> tuple[sp.Expr, sp.Expr]:
    """Conditions g >= 0 for holding a step force F_d at rest inside Ω, in (A*, P*, f*_d).

    At rest (v = 0, valve closed) the momentum equation with the disturbance,
    A+ p+ - A- p- + F_d = 0, must have a solution with p± in [0, P]. The left side is
    linear in p±, so it takes its extremes at the corners (p+, p-) = (0, P) and (P, 0),
    and a solution exists iff the minimum is <= 0 <= the maximum. Divided by b A+ (the
    force scale of Proposition 1) this gives

        g_low = A* P* - f*_d >= 0   (the rod side holds a push toward +s),
        g_high = P* + f*_d >= 0     (the cap side holds a push toward -s).

    Both are derived from :func:`symhyd.paper.design.closed_loop.disturbed_rhs`.
    """
    from symhyd.paper.design.closed_loop import disturbance_symbol, disturbed_rhs

    m = nominal_model()
    p = m.params
    Ds, As, Ps = group_symbols()
    fs = sp.Symbol("f^*_d", real=True)
    force = disturbed_rhs("nominal")[1].subs(m.x[1], 0)
    to_groups = {
        p["A-"]: As * p["A+"],
        p["P"]: Ps * p["b"],
        disturbance_symbol(): fs * p["b"] * p["A+"],
    }
    P = p["P"]
    corners = [force.subs({m.x[2]: a, m.x[3]: c}) for a, c in ((0, P), (P, 0))]
    scaled = [sp.simplify((c / (p["b"] * p["A+"])).subs(to_groups)) for c in corners]
    low, high = scaled
    # low is the minimum and high the maximum over the pressure box for 0 < A* <= 1.
    if sp.simplify(high - low).subs({As: sp.Rational(1, 2), Ps: 1}) <= 0:
        raise AssertionError("unexpected corner ordering of the rest force")
    return sp.expand(-low), sp.expand(high)


def disturbance_star(problem: DesignProblem) -> float:
    """f*_d = F_d/(b A+) of the problem's disturbance (Proposition 1's force scale)."""
    from symhyd.paper.design.closed_loop import disturbance_symbol, disturbance_to_nondimensional

    p = nominal_model().params
    e = disturbance_to_nondimensional().subs(
        {disturbance_symbol(): problem.disturbance, p["b"]: problem.b, p["A+"]: problem.A_plus}
    )
    return float(e)


@cache
def _holding_function():
    Ds, As, Ps = group_symbols()
    fs = sp.Symbol("f^*_d", real=True)
    return sp.lambdify((As, Ps, fs), list(holding_constraints()), "math")


def holding_margins(Astar: float, Pstar: float, fstar_d: float) -> tuple[float, float]:
    """(g_low, g_high) of :func:`holding_constraints`; both >= 0 when F_d can be held."""
    g = _holding_function()(Astar, Pstar, fstar_d)
    return float(g[0]), float(g[1])


# --------------------------------------------------------------------------------------
# Mapping the constraints
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GroupBound:
    """Range of one group: mapped from the constraints, then intersected with the search range.

    Attributes
    ----------
    name : str
        "D*", "A*" or "P*".
    mapped_lower, mapped_upper : float
        Bounds implied by the constraints (0 / inf where a side is unbounded).
    lower_source, upper_source : str
        The constraint behind each mapped side, or why it is unbounded.
    search_lower, search_upper : float
        The box actually searched: mapped ∩ search range.
    """

    name: str
    mapped_lower: float
    mapped_upper: float
    lower_source: str
    upper_source: str
    search_lower: float
    search_upper: float

    @property
    def bounded(self) -> tuple[bool, bool]:
        return (self.mapped_lower > 0, math.isfinite(self.mapped_upper))

    def contains(self, value: float, rtol: float = 1e-9) -> bool:
        """True if ``value`` lies in the searched box (with a relative tolerance)."""
        tol = rtol * max(abs(self.search_upper), 1.0)
        return self.search_lower - tol <= value <= self.search_upper + tol

    def as_dict(self) -> dict:
        return {
            "mapped": [self.mapped_lower, _json_float(self.mapped_upper)],
            "lower_source": self.lower_source,
            "upper_source": self.upper_source,
            "search": [self.search_lower, self.search_upper],
        }


def _json_float(v: float):
    return v if math.isfinite(v) else "inf"


@dataclass(frozen=True)
class MappedBounds:
    """Bounds on (D*, A*, P*) implied by a :class:`DesignProblem`."""

    Dstar: GroupBound
    Astar: GroupBound
    Pstar: GroupBound
    symbolic: dict = field(default_factory=dict)
    fstar_d: float | None = None  # set when the disturbance-holding constraint is on

    def feasible(self, theta_star, tol: float = 1e-9) -> bool:
        """Inside the box and (if on) holding the disturbance."""
        if not self.contains(theta_star):
            return False
        if self.fstar_d is None:
            return True
        return min(holding_margins(theta_star[1], theta_star[2], self.fstar_d)) >= -tol

    def __iter__(self):
        return iter((self.Dstar, self.Astar, self.Pstar))

    def lower(self) -> tuple[float, float, float]:
        return tuple(b.search_lower for b in self)  # type: ignore[return-value]

    def upper(self) -> tuple[float, float, float]:
        return tuple(b.search_upper for b in self)  # type: ignore[return-value]

    def contains(self, theta_star, rtol: float = 1e-9) -> bool:
        return all(b.contains(v, rtol) for b, v in zip(self, theta_star, strict=True))

    def as_dict(self) -> dict:
        return {
            **{b.name: b.as_dict() for b in self},
            "fstar_d": self.fstar_d,
            "symbolic": {k: str(v) for k, v in self.symbolic.items()},
        }


def map_constraints(problem: DesignProblem | None = None) -> MappedBounds:
    """Map the physical constraints into bounds on (D*, A*, P*).

    Each group g = Π θ_i^e_i is monotone in every unknown. Its smallest value over the
    box of unknowns takes the lower bound of unknowns with e_i > 0 and the upper bound
    of those with e_i < 0; its largest value does the opposite. An open side (no bound,
    so 0 or inf) makes that end of g unbounded. The source strings say which
    constraint, or which missing bound, sets each end.

    Parameters
    ----------
    problem : DesignProblem, optional
        Defaults to the paper's problem.

    Returns
    -------
    MappedBounds

    Raises
    ------
    InfeasibleDesign
        If the mapped range of a group, intersected with the model's own range
        (0 < A* <= 1) and the operating-point requirement, is empty. The message names
        the binding constraints.
    """
    pr = problem or DesignProblem()
    given = pr.given()
    exps = _group_exponents()
    groups = proposition1().groups
    out = {}
    symbolic = {}
    for g in GROUPS:
        ends = {}
        for end in ("lower", "upper"):
            val = 1.0
            sources = []
            open_by = []
            for name, e in exps[g].items():
                ef = float(e)
                if name in given:
                    val *= given[name] ** ef
                    continue
                lo, hi = pr.bound(name)
                # The end of g that needs this unknown's lower (or upper) bound.
                use_lower = (ef > 0) == (end == "lower")
                bnd = lo if use_lower else hi
                if bnd is None:
                    open_by.append(f"{name} has no {'lower' if use_lower else 'upper'} bound")
                    continue
                val *= bnd**ef
                sources.append(
                    _label(name, ">=" if use_lower else "<=", bnd, PARAMETER_UNITS[name])
                )
            if open_by:
                val = 0.0 if end == "lower" else math.inf
                src = f"unbounded: {'; '.join(open_by)}"
            else:
                src = " and ".join(sources) if sources else "given parameters only"
            ends[end] = (val, src)
        lo, lo_src = ends["lower"]
        hi, hi_src = ends["upper"]
        if g == "A*":
            # The model itself needs A- <= A+ (A* <= 1).
            if hi > 1.0:
                hi, hi_src = 1.0, "model requirement A- <= A+"
            if pr.require_operating_point_in_omega:
                a_min = float(operating_point_Astar_bound())
                if a_min > lo:
                    lo, lo_src = a_min, "test initial state (0, 0, P/2, (A+/A-)P/2) in Omega"
        if lo > hi:
            raise InfeasibleDesign(
                f"infeasible design problem: {g} = {groups[g]} would need {g} >= {lo:.6g} "
                f"({lo_src}) and {g} <= {hi:.6g} ({hi_src}); binding constraints: "
                f"{lo_src} vs {hi_src}"
            )
        s_lo, s_hi = (float(v) for v in pr.search_range(g))
        b_lo, b_hi = max(lo, s_lo), min(hi, s_hi)
        if b_lo > b_hi:
            side = f"{g} <= {hi:.6g} ({hi_src})" if hi < s_lo else f"{g} >= {lo:.6g} ({lo_src})"
            raise InfeasibleDesign(
                f"infeasible design problem: the search range {g} in [{s_lo:g}, {s_hi:g}] "
                f"misses the mapped range [{lo:.6g}, {hi:.6g}]; binding constraint: {side}"
            )
        out[g] = GroupBound(g, lo, hi, lo_src, hi_src, b_lo, b_hi)
        symbolic[g] = groups[g]
    holding = None
    if pr.require_disturbance_holding:
        fs = disturbance_star(pr)
        A, P = out["A*"], out["P*"]
        corners = [
            (a, q)
            for a in (A.search_lower, A.search_upper)
            for q in (P.search_lower, P.search_upper)
        ]
        best = [max(holding_margins(a, q, fs)[i] for a, q in corners) for i in (0, 1)]
        # Both margins are monotone in A* and P*, so the best corner decides feasibility.
        if best[0] < 0 or best[1] < 0:
            side = "A- P" if best[0] < 0 else "A+ P"
            need = abs(pr.disturbance)
            cap = (A.search_upper * pr.A_plus if best[0] < 0 else pr.A_plus) * P.search_upper * pr.b
            raise InfeasibleDesign(
                f"infeasible design problem: holding the disturbance F_d = {pr.disturbance:g} N "
                f"at rest in Omega needs {side} >= {need:g} N, but the constraints allow at "
                f"most {side} = {cap:.6g} N (A* <= {A.search_upper:.6g} from "
                f"{A.upper_source}; P* <= {P.search_upper:.6g} from {P.upper_source}); "
                "binding constraint: disturbance holding"
            )
        holding = fs
        symbolic["holding"] = holding_constraints()
    return MappedBounds(out["D*"], out["A*"], out["P*"], symbolic, holding)


# --------------------------------------------------------------------------------------
# Back to physical parameters
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PhysicalDesign:
    """Physical parameters implied by θ* (with M and C chosen).

    Attributes
    ----------
    Dstar, Astar, Pstar : float
    L_over_M : float
        L/M [m/kg] fixed by D* (M free).
    M, L, A_minus, C, P : float
        [kg, m, m^2, sqrt(m^5/kg), Pa]; M and C are the free choices.
    D, A_plus, b : float
        The given parameters.
    """

    Dstar: float
    Astar: float
    Pstar: float
    L_over_M: float
    M: float
    L: float
    A_minus: float
    C: float
    P: float
    D: float
    A_plus: float
    b: float

    def theta(self) -> tuple[float, ...]:
        """(M, D, L, A+, A-, b, C, P) [SI]."""
        return (self.M, self.D, self.L, self.A_plus, self.A_minus, self.b, self.C, self.P)

    def as_dict(self) -> dict:
        return asdict(self)


def physical_design(
    theta_star, M: float, C: float, problem: DesignProblem | None = None, *, check: bool = True
) -> PhysicalDesign:
    """The physical design of θ* = (D*, A*, P*) for chosen free parameters M and C.

    L = (L/M) M with L/M = D*² b A+/D², A- = A* A+, P = P* b (solved symbolically from
    Proposition 1's groups).

    Raises
    ------
    InfeasibleDesign
        If ``check`` and the design violates a working constraint (named).
    """
    pr = problem or DesignProblem()
    Ds, As, Ps = (float(v) for v in theta_star)
    _positive("M", M, PARAMETER_UNITS["M"])
    _positive("C", C, PARAMETER_UNITS["C"])
    fr, fA, fP = _inverse_functions()
    args = (Ds, As, Ps, pr.D, pr.A_plus, pr.b)
    r = float(fr(*args))
    des = PhysicalDesign(
        Ds,
        As,
        Ps,
        r,
        float(M),
        r * float(M),
        float(fA(*args)),
        float(C),
        float(fP(*args)),
        pr.D,
        pr.A_plus,
        pr.b,
    )
    if check:
        values = {"M": des.M, "L": des.L, "A-": des.A_minus, "C": des.C, "P": des.P}
        for name, v in values.items():
            lo, hi = pr.bound(name)
            unit = PARAMETER_UNITS[name]
            if lo is not None and v < lo * (1 - 1e-12):
                raise InfeasibleDesign(
                    f"design violates {_label(name, '>=', lo, unit)}: {name} = {v:.6g} {unit}"
                    + (_mass_hint(des, pr) if name in ("L", "M") else "")
                )
            if hi is not None and v > hi * (1 + 1e-12):
                raise InfeasibleDesign(
                    f"design violates {_label(name, '<=', hi, unit)}: {name} = {v:.6g} {unit}"
                    + (_mass_hint(des, pr) if name in ("L", "M") else "")
                )
    return des


def mass_range(theta_star, problem: DesignProblem | None = None) -> tuple[float, float]:
    """Range of the free mass M [kg] that satisfies the constraints on M and L = (L/M) M."""
    pr = problem or DesignProblem()
    r = length_to_mass_ratio(theta_star[0], pr)
    lo = max(pr.M_min or 0.0, (pr.L_min or 0.0) / r)
    hi = min(pr.M_max or math.inf, (pr.L_max or math.inf) / r)
    return lo, hi


def _mass_hint(des: PhysicalDesign, pr: DesignProblem) -> str:
    lo, hi = mass_range((des.Dstar, des.Astar, des.Pstar), pr)
    return f" (with L/M = {des.L_over_M:.6g} m/kg the mass must lie in [{lo:.6g}, {hi:.6g}] kg)"
