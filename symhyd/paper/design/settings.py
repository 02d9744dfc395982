"""Settings of the design workflow (Remark 3), each default written once.

:class:`DesignProblem` (given parameters, constraints, disturbance, search box),
:class:`ObjectiveSettings` (the Step 1 objective) and :class:`DesignSettings` (all
options of :func:`symhyd.paper.design.workflow.run_design`). Light to import (no sympy, no
casadi): ``symhyd design --help`` reads its defaults from here.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.grid import PAPER_FREQUENCIES
from symhyd.models.hydraulic_cylinder.parameters import PARAMETER_UNITS

__all__ = [
    "GIVEN",
    "UNKNOWNS",
    "GROUPS",
    "REFERENCES",
    "AGGREGATES",
    "PAPER_THETA_STAR",
    "PAPER_PHYSICAL",
    "PAPER_GAINS",
    "PAPER_SMALL_M",
    "PAPER_FSTAR_MAX",
    "EXISTENCE_MODES",
    "EXISTENCE_FREQUENCIES",
    "READINGS",
    "InfeasibleDesign",
    "DesignProblem",
    "ObjectiveSettings",
    "DesignSettings",
]

REFERENCES = ("equilibrium", "origin")
AGGREGATES = ("mean", "max")
#: What numerical existence constrains in Step 1 (see :class:`DesignSettings`).
EXISTENCE_MODES = ("design", "all-samples", "off")
#: Readings of Step 1 (READING-NOTES §6): our objective's optimum, or the paper's rule.
READINGS = ("objective", "paper")
#: Test frequencies f* of the "design" existence check: the paper's, without 0.001. At
#: f* = 0.001 the open-loop test input itself (A_u* = 0.01 for 5000 t*) drives the piston
#: into the end stop s* = +1/2 at every point of the mapped box of Remark 3 (0 of the 88
#: admissible points of the n = 10 grid; the paper's own (4.1, 0.75, 0.028) escapes at
#: t* = 2417). That is a stroke limit of the test signal, not a property of the design.
EXISTENCE_FREQUENCIES: tuple[float, ...] = tuple(f for f in PAPER_FREQUENCIES if f > 0.001)

#: Parameters given in Remark 3.
GIVEN: tuple[str, ...] = ("D", "A+", "b")
#: Unknown parameters of Remark 3 (the gain F is handled in Step 2).
UNKNOWNS: tuple[str, ...] = ("M", "L", "A-", "C", "P")
#: Nondimensional groups (the search space).
GROUPS: tuple[str, ...] = ("D*", "A*", "P*")

_FIELD = {"M": "M", "L": "L", "A-": "A_minus", "C": "C", "P": "P"}


class InfeasibleDesign(ParameterError):
    """The constraints admit no design. The message names the binding constraint(s)."""


@dataclass(frozen=True)
class DesignProblem:
    """Remark 3's design problem; every number is an option (paper's values by default).

    Parameters
    ----------
    D : float
        Given damping constant [N s/m].
    A_plus : float
        Given cap-side area A+ [m^2].
    b : float
        Given bulk modulus [Pa].
    M_min, M_max, L_min, L_max, A_minus_min, A_minus_max, C_min, C_max, P_min, P_max :
        float or None
        Working constraints on the unknowns [kg, m, m^2, sqrt(m^5/kg), Pa]. None means
        no bound. Paper: L_min = 5 m (L/2 >= 2.5 m), A_minus_max = 0.0016 m^2,
        P_max = 21e6 Pa.
    require_operating_point_in_omega : bool
        Require the test initial state (0, 0, P/2, (A+/A-)P/2) to lie in Ω, which gives
        A* >= 1/2 (derived in :func:`operating_point_Astar_bound`).
    disturbance : float
        The step force on the piston of Step 2 [N] (paper: 20000 N).
    require_disturbance_holding : bool
        Require the cylinder to hold the disturbance at rest with both pressures in
        [0, P] (A- P >= F_d for F_d > 0). The loop's steady state needs this, because it
        returns to s = 0 with the valve closed. This constraint is ours, not the paper's;
        see :func:`holding_constraints`.
    search_Dstar, search_Astar, search_Pstar : (float, float)
        Search range used where the mapped bounds leave a side open; it is intersected
        with the mapped bounds. Default: the paper's Section IV-B ranges.
    """

    D: float = 11000.0
    A_plus: float = 0.0021
    b: float = 5.3e8
    M_min: float | None = None
    M_max: float | None = None
    L_min: float | None = 5.0
    L_max: float | None = None
    A_minus_min: float | None = None
    A_minus_max: float | None = 0.0016
    C_min: float | None = None
    C_max: float | None = None
    P_min: float | None = None
    P_max: float | None = 21e6
    require_operating_point_in_omega: bool = True
    disturbance: float = 20000.0
    require_disturbance_holding: bool = True
    search_Dstar: tuple[float, float] = (0.0006, 11.2006)
    search_Astar: tuple[float, float] = (0.5, 1.0)
    search_Pstar: tuple[float, float] = (1.4e-5, 0.070014)

    def __post_init__(self) -> None:
        for name, v in (("D", self.D), ("A+", self.A_plus), ("b", self.b)):
            _positive(name, v, PARAMETER_UNITS[name])
        for name in UNKNOWNS:
            lo, hi = self.bound(name)
            unit = PARAMETER_UNITS[name]
            if lo is not None:
                _positive(f"{name} lower bound", lo, unit)
            if hi is not None:
                _positive(f"{name} upper bound", hi, unit)
            if lo is not None and hi is not None and lo > hi:
                raise InfeasibleDesign(
                    f"infeasible design problem: the constraints {name} >= {lo:g} and "
                    f"{name} <= {hi:g} [{unit}] contradict each other"
                )
        if not (math.isfinite(float(self.disturbance)) and float(self.disturbance) != 0):
            raise ParameterError(
                f"disturbance = {self.disturbance!r} is out of range: a nonzero force [N]"
            )
        for gname, rng in zip(
            GROUPS, (self.search_Dstar, self.search_Astar, self.search_Pstar), strict=True
        ):
            lo, hi = (float(v) for v in rng)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
                raise ParameterError(
                    f"search range of {gname} = {rng!r} is out of range: need 0 < lo < hi"
                )

    def bound(self, name: str) -> tuple[float | None, float | None]:
        """(lower, upper) constraint on an unknown ("M", "L", "A-", "C", "P")."""
        f = _FIELD[name]
        return getattr(self, f"{f}_min"), getattr(self, f"{f}_max")

    def given(self) -> dict[str, float]:
        """The given parameters {"D": ..., "A+": ..., "b": ...} [SI]."""
        return {"D": float(self.D), "A+": float(self.A_plus), "b": float(self.b)}

    def search_range(self, group: str) -> tuple[float, float]:
        return {"D*": self.search_Dstar, "A*": self.search_Astar, "P*": self.search_Pstar}[group]

    def constraint_labels(self) -> list[str]:
        """The working constraints as readable strings, e.g. ``'L >= 5 m'``."""
        out = []
        for name in UNKNOWNS:
            lo, hi = self.bound(name)
            unit = PARAMETER_UNITS[name]
            if lo is not None:
                out.append(_label(name, ">=", lo, unit))
            if hi is not None:
                out.append(_label(name, "<=", hi, unit))
        return out

    def as_dict(self) -> dict:
        d = asdict(self)
        d["constraints"] = self.constraint_labels()
        return d


def _label(name, op, value, unit) -> str:
    if name == "L" and op == ">=":
        return f"L/2 >= {value / 2:g} m (L >= {value:g} m)"
    return f"{name} {op} {value:g} {unit}"


def _positive(name, v, unit) -> None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(f) or f <= 0:
        raise ParameterError(f"{name} = {v!r} is out of range: it must be finite and > 0 [{unit}]")


@dataclass(frozen=True)
class ObjectiveSettings:
    """Options of the Step 1 objective (see the module docstring).

    Parameters
    ----------
    Q : 4 floats
        Weights on (s*, v*, p+*, p-*). Default (1, 1, 0.1, 0.1) as in Remark 3.
    n_initial_states : int
        K, the number of seeded random initial states.
    seed : int
        Seed of ``numpy.random.default_rng``.
    s_half_width : float
        s*(0) is drawn from [-w, w] with 0 < w < 1/2.
    velocity_scale : float
        v*(0) is drawn from [-c P*, c P*] (c >= 0; 0 starts at rest).
    reference : {"equilibrium", "origin"}
        Point the overshoot is measured from.
    aggregate : {"mean", "max"}
        Combine the K starts by their mean or by the worst one.
    horizon : float
        Simulated nondimensional time t*.
    n_time : int
        Number of time samples on [0, horizon].
    beta : float
        Sharpness of the smooth max used by the NLP.
    rtol, atol : float
        CVODES tolerances.
    """

    Q: tuple[float, float, float, float] = (1.0, 1.0, 0.1, 0.1)
    n_initial_states: int = 16
    seed: int = 0
    s_half_width: float = 0.45
    velocity_scale: float = 0.0
    reference: str = "equilibrium"
    aggregate: str = "mean"
    horizon: float = 40.0
    n_time: int = 801
    beta: float = 400.0
    rtol: float = 1e-9
    atol: float = 1e-12

    def __post_init__(self) -> None:
        if len(self.Q) != 4 or any(not np.isfinite(q) or q < 0 for q in self.Q) or sum(self.Q) == 0:
            raise ParameterError(f"Q = {self.Q!r} is out of range: 4 weights >= 0, not all 0")
        if int(self.n_initial_states) < 1:
            raise ParameterError(
                f"n_initial_states = {self.n_initial_states!r} is out of range: need >= 1"
            )
        if not 0 < self.s_half_width < 0.5:
            raise ParameterError(
                f"s_half_width = {self.s_half_width!r} is out of range: need 0 < w < 1/2"
            )
        if not self.velocity_scale >= 0:
            raise ParameterError(
                f"velocity_scale = {self.velocity_scale!r} is out of range: need >= 0"
            )
        if self.reference not in REFERENCES:
            raise ParameterError(f"reference = {self.reference!r}: allowed {REFERENCES}")
        if self.aggregate not in AGGREGATES:
            raise ParameterError(f"aggregate = {self.aggregate!r}: allowed {AGGREGATES}")
        if not self.horizon > 0 or int(self.n_time) < 3:
            raise ParameterError(
                f"horizon = {self.horizon!r}, n_time = {self.n_time!r}: need horizon > 0 "
                "and n_time >= 3"
            )
        if not self.beta > 0:
            raise ParameterError(f"beta = {self.beta!r} is out of range: need > 0")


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
    existence : {"design", "all-samples", "off"}
        Numerical existence as a Step 1 constraint (grid search and NLP).

        * ``"design"`` (default): the design's own response. θ* must have the numerical
          existence of Section IV-A: the paper's experiment at θ*, i.e. the test initial
          state X_s⁻¹x(0) = (0, 0, P*/2, P*/(2A*)) driven by the test input
          u* = 0.01 sin(2π f* t*) over [0, 5/f*], stays in Ω
          (:func:`symhyd.paper.experiment.point.run_point`) at every frequency of
          ``existence_freqs``. This is the existence that Figure 3 maps over D*A*P*,
          which the Step 1 search scans, and it is feasible (READING-NOTES §6). The
          free response from the test state alone is no test: it is an equilibrium
          (zero force, valve closed), inside Ω whenever A* >= 1/2.
        * ``"all-samples"``: every sampled free response of the objective keeps p±* in
          [0, P*]. READING-NOTES §6: infeasible everywhere (6-30 % of the samples
          leave Ω at every grid point); then the objective's optimum is reported as
          "NOT A DESIGN" and ``step2_design="optimum"`` is refused.
        * ``"off"``: no constraint; the design-response verdict is still reported.

        The fraction of sampled free responses that leave Ω is reported in every mode.
    existence_freqs : tuple of float
        Test frequencies f* of the ``"design"`` check (default
        :data:`EXISTENCE_FREQUENCIES`: the paper's eight without 0.001, whose test input
        reaches the end stop everywhere in the mapped box).
    reading : {"objective", "paper"}
        How Step 1 picks θ*. ``"objective"`` (default): the constrained minimum of the
        objective (grid search, then IPOPT). ``"paper"``: READING-NOTES §6's reading,
        which reproduces the paper's triple: x̄ measured from the origin, ties on its D*
        plateau broken toward the smaller D* (the plateau onset), A* the largest value
        of the paper's grid under the mapped bound (A- <= 0.0016 m² gives A* <= 0.762),
        and P* the disturbance-holding limit f*_d/A* rounded up on the paper's P* grid:
        about (4.1, 0.75, 0.028). The objective's optimum is still computed and
        reported beside it.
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
    existence: str = "design"
    existence_freqs: tuple = EXISTENCE_FREQUENCIES
    reading: str = "objective"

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
        if self.existence not in EXISTENCE_MODES:
            raise ParameterError(f"existence = {self.existence!r}: allowed {EXISTENCE_MODES}")
        if self.reading not in READINGS:
            raise ParameterError(f"reading = {self.reading!r}: allowed {READINGS}")
        fr = tuple(self.existence_freqs)
        if not fr or any(not (math.isfinite(f) and f > 0) for f in fr):
            raise ParameterError(
                f"existence_freqs = {self.existence_freqs!r} are out of range: need f* > 0"
            )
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


def paper_theta(settings: DesignSettings) -> tuple:
    """θ of the paper's physical choice (Remark 3) with the problem's (D, A+, b)."""
    pr, ph = settings.problem, settings.paper_physical
    return (ph["M"], pr.D, ph["L"], pr.A_plus, ph["A_minus"], pr.b, ph["C"], ph["P"])
