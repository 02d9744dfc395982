"""Result dataclasses of ``identify`` (JSON through :meth:`IdentificationResult.as_dict`)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from symhyd.symbolic.identifiability import Identifiability

__all__ = [
    "Estimate",
    "StartResult",
    "FisherSummary",
    "Residual",
    "IdentificationResult",
    "Z95",
    "jsonable",
]

#: Two-sided 95 % quantile of the standard normal distribution.
Z95 = 1.959963984540054

ESTIMATED, FIXED, UNIDENTIFIABLE, PINNED = "estimated", "fixed", "unidentifiable", "pinned"


@dataclass(frozen=True)
class Estimate:
    """One estimated quantity.

    Attributes
    ----------
    name, unit : str
    value : float or None
        None when the data cannot determine it (``status == "unidentifiable"``).
    stderr : float or None
        Standard error [unit], from the Gauss-Newton covariance (delta method in log
        space for groups and scales); 0 for fixed values; None if unidentifiable.
    ci95 : (float, float) or None
        95 % interval exp(log value ± 1.96 stderr_log): positive by construction.
    status : str
        ``estimated``, ``fixed`` (given by the user) or ``unidentifiable``.
    representative : float or None
        For an unidentifiable parameter: the value on its family that the fit used
        (one point of a curve of equally good values, not an estimate).
    note : str
        For an unidentifiable parameter: why no interval is given.
    """

    name: str
    unit: str
    value: float | None
    stderr: float | None
    ci95: tuple | None
    status: str
    representative: float | None = None
    note: str = ""

    @classmethod
    def from_log(cls, name, unit, log_value, log_se, status, representative=None, note=""):
        if status == UNIDENTIFIABLE:
            return cls(name, unit, None, None, None, status, representative, note)
        v = math.exp(log_value)
        if status == FIXED:
            return cls(name, unit, v, 0.0, (v, v), status)
        return cls(
            name,
            unit,
            v,
            v * log_se,
            (math.exp(log_value - Z95 * log_se), math.exp(log_value + Z95 * log_se)),
            status,
        )

    def covers(self, truth: float) -> bool:
        return self.ci95 is not None and self.ci95[0] <= truth <= self.ci95[1]

    def as_dict(self) -> dict:
        d = {
            "value": self.value,
            "stderr": self.stderr,
            "ci95": None if self.ci95 is None else list(self.ci95),
            "unit": self.unit,
            "status": self.status,
        }
        if self.representative is not None:
            d["representative"] = self.representative
        if self.note:
            d["note"] = self.note
        return d


@dataclass(frozen=True)
class StartResult:
    """One start of the multi-start fit."""

    index: int
    theta_start: dict
    cost: float
    success: bool
    status: str
    iterations: int
    wall_time: float
    theta: dict


@dataclass(frozen=True)
class FisherSummary:
    """Numerical rank and condition of the Fisher information in log θ.

    ``all_*`` is over every parameter (initial states eliminated by the Schur
    complement), so its rank deficiency should equal the number of structural families
    without fixes; ``free_*`` is over the parameters actually estimated.
    """

    all_rank: int
    all_size: int
    all_condition: float
    all_singular_values: tuple
    null_directions: tuple  # mapping name -> component, max |component| = 1
    free_rank: int
    free_size: int
    free_condition: float

    def as_dict(self) -> dict:
        return {
            "rank_all_parameters": self.all_rank,
            "n_all_parameters": self.all_size,
            "condition_all_parameters": _finite(self.all_condition),
            "singular_values_all_parameters": [float(s) for s in self.all_singular_values],
            "numerical_null_directions": [dict(d) for d in self.null_directions],
            "rank_estimated": self.free_rank,
            "n_estimated": self.free_size,
            "condition_estimated": _finite(self.free_condition),
        }


@dataclass(frozen=True)
class Residual:
    """Residuals of one output (free run of the fitted model from the estimated x(0))."""

    output: str
    unit: str
    rms: float
    max_abs: float
    sigma: float
    fit_percent: float


@dataclass
class IdentificationResult:
    """Everything ``symhyd identify`` reports."""

    theta: dict  # name -> Estimate
    groups: dict  # name -> Estimate
    scales: dict  # name -> Estimate
    identifiability: Identifiability
    fisher: FisherSummary
    residuals: dict  # output -> Residual
    starts: list
    starts_agree: bool
    wall_time: float
    x0: dict  # state name -> value (representative when unidentifiable)
    outputs: tuple
    t: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    u: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    y_measured: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    y_fitted: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    settings: dict = field(default_factory=dict)
    locate: object = None
    #: Identifiable combinations of the rank test (directions that are not scalings),
    #: name -> Estimate (units not derived: "").
    combinations: dict = field(default_factory=dict)

    def theta_point(self) -> dict:
        """A full θ on the best fit (representatives for unidentifiable parameters)."""
        return {
            n: (e.value if e.value is not None else e.representative) for n, e in self.theta.items()
        }

    def as_dict(self) -> dict:
        ident = self.identifiability
        d = {
            "theta": {n: e.value for n, e in self.theta.items()},
            "stderr": {n: e.stderr for n, e in self.theta.items()},
            "ci95": {n: None if e.ci95 is None else list(e.ci95) for n, e in self.theta.items()},
            "status": {n: e.status for n, e in self.theta.items()},
            "representative": self.theta_point(),
            "groups": {n: e.as_dict() for n, e in self.groups.items()},
            "scales": {n: e.as_dict() for n, e in self.scales.items()},
            "combinations": {n: e.as_dict() for n, e in self.combinations.items()},
            "unidentifiable": [{n: _exp(e) for n, e in f.items()} for f in ident.families],
            "must_fix_one_of": [list(s) for s in ident.must_fix],
            "identifiability": ident.describe(),
            "identifiability_verdict": ident.verdict,
            "rank_test": None if ident.rank is None else ident.rank.as_dict(),
            "notes": {n: e.note for n, e in self.theta.items() if e.note},
            "fisher": self.fisher.as_dict(),
            "residuals": {
                k: {
                    "rms": r.rms,
                    "max_abs": r.max_abs,
                    "sigma": r.sigma,
                    "fit_percent": r.fit_percent,
                    "unit": r.unit,
                }
                for k, r in self.residuals.items()
            },
            "x0": dict(self.x0),
            "starts": [
                {
                    "index": s.index,
                    "cost": s.cost,
                    "success": s.success,
                    "status": s.status,
                    "iterations": s.iterations,
                    "wall_time": s.wall_time,
                }
                for s in self.starts
            ],
            "starts_agree": self.starts_agree,
            "wall_time": self.wall_time,
            "settings": dict(self.settings),
        }
        if self.locate is not None:
            d["locate"] = self.locate.as_dict()
        return d

    def to_json(self, **kw) -> str:
        return json.dumps(jsonable(self.as_dict()), allow_nan=False, **kw)


def _exp(e):
    f = float(e)
    return int(f) if f.is_integer() else f


def _finite(v):
    v = float(v)
    return v if math.isfinite(v) else None


def jsonable(obj):
    """Plain JSON-ready values: numpy scalars to Python, NaN/inf to None (recursively)."""
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, float | np.floating):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj
