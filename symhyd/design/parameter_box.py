"""Parameter boxes for tolerance analysis, and the exact range of a monomial over one.

A :class:`ParameterBox` is a nominal θ with intervals on some parameters (relative
tolerances or explicit [lo, hi]) and a distribution on them. Every group and scale of
Proposition 1 is a monomial Π θ_j^e_j, so its exact extremes over the box sit at corners:
the lower end takes lo_j where e_j > 0 and hi_j where e_j < 0 (:func:`monomial_range`). Its
log-spread is Σ |e_j| ln(hi_j/lo_j); the parameter with the largest term dominates it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from symhyd.design.map_model import MapModel, map_model, monomial_value
from symhyd.errors import ParameterError

__all__ = [
    "DISTRIBUTIONS",
    "NORMAL_SIGMAS",
    "ParameterBox",
    "MonomialRange",
    "make_box",
    "parse_intervals",
    "monomial_range",
]

DISTRIBUTIONS = ("uniform", "normal")
#: By default a normal distribution spans its interval with +-3 standard deviations
#: (truncated there).
NORMAL_SIGMAS = 3.0


@dataclass(frozen=True)
class ParameterBox:
    """Intervals of the uncertain parameters around a nominal θ.

    Attributes
    ----------
    nominal : dict
        Parameter name -> nominal value [SI].
    intervals : dict
        Uncertain parameter -> (lo, hi) [SI]; the others are fixed at their nominal value.
    distribution : {"uniform", "normal"}
        Independent uniform on [lo, hi], or normal with mean (lo+hi)/2 and standard
        deviation (hi-lo)/(2 sigmas), truncated to [lo, hi].
    sigmas : float
        Half-width of the interval in standard deviations (normal only).
    """

    nominal: dict
    intervals: dict
    distribution: str = "uniform"
    sigmas: float = NORMAL_SIGMAS

    def lo(self, name: str) -> float:
        return self.intervals.get(name, (self.nominal[name],) * 2)[0]

    def hi(self, name: str) -> float:
        return self.intervals.get(name, (self.nominal[name],) * 2)[1]

    def corners(self) -> list[dict]:
        """The 2^k corners of the box (k uncertain parameters) as full θ mappings."""
        names = [n for n, (lo, hi) in self.intervals.items() if hi > lo]
        out = []
        for ends in itertools.product((0, 1), repeat=len(names)):
            th = dict(self.nominal)
            for n, e in zip(names, ends, strict=True):
                th[n] = self.intervals[n][e]
            out.append(th)
        return out

    def sample(self, n: int, seed: int, order) -> np.ndarray:
        """n independent samples (rows) of θ in the parameter order ``order``."""
        rng = np.random.default_rng(seed)
        cols = []
        for name in order:
            lo, hi = self.lo(name), self.hi(name)
            if hi == lo:
                cols.append(np.full(n, lo))
            elif self.distribution == "uniform":
                cols.append(rng.uniform(lo, hi, n))
            else:
                cols.append(_truncated_normal(rng, lo, hi, n, self.sigmas))
        return np.column_stack(cols)

    def as_dict(self) -> dict:
        return {
            "nominal": dict(self.nominal),
            "intervals": {k: list(v) for k, v in self.intervals.items()},
            "distribution": self.distribution,
            "sigmas": self.sigmas if self.distribution == "normal" else None,
        }


def _truncated_normal(rng, lo, hi, n, sigmas) -> np.ndarray:
    mu, sd = 0.5 * (lo + hi), (hi - lo) / (2 * sigmas)
    out = np.empty(0)
    while out.size < n:  # rejection: at least 68 % are accepted (sigmas >= 1)
        x = rng.normal(mu, sd, 2 * n)
        out = np.concatenate([out, x[(x >= lo) & (x <= hi)]])
    return out[:n]


def parse_intervals(text: str) -> dict[str, tuple[float, float]]:
    """Parse ``NAME=LO:HI,NAME=LO:HI`` (SI units); errors name the parameter."""
    from symhyd.design.map_model import parse_assignments

    out = {}
    for name, spec in parse_assignments(text, "--interval").items():
        parts = spec.split(":")
        if len(parts) != 2:
            raise ParameterError(f"--interval {name}={spec!r}: expected {name}=LO:HI")
        try:
            lo, hi = float(parts[0]), float(parts[1])
        except ValueError:
            raise ParameterError(f"--interval {name}={spec!r}: LO and HI must be numbers") from None
        out[name] = (lo, hi)
    return out


def make_box(
    theta,
    *,
    rel: float | Mapping[str, float] | None = None,
    intervals: Mapping[str, tuple[float, float]] | None = None,
    distribution: str = "uniform",
    sigmas: float = NORMAL_SIGMAS,
    model: MapModel | str | None = None,
) -> ParameterBox:
    """The parameter box of a nominal θ with relative tolerances or explicit intervals.

    Parameters
    ----------
    theta : mapping or sequence
        Nominal parameters [SI] (all of the model's parameters).
    rel : float or mapping, optional
        Relative half-width: θ_j in [θ_j (1 - rel), θ_j (1 + rel)], 0 <= rel < 1; one value
        for every parameter, or per parameter name.
    intervals : mapping, optional
        name -> (lo, hi) [SI], 0 < lo <= hi. Parameters not named stay fixed. Given with
        ``rel``, these override it.
    distribution : {"uniform", "normal"}
    sigmas : float
        For "normal": the interval is mean +- sigmas standard deviations (>= 1).

    Raises
    ------
    ParameterError
        Unknown parameter, lo > hi, lo <= 0, rel outside [0, 1), or a box that lets
        A- exceed A+ (the model needs A* <= 1).
    """
    mm = map_model(model)
    nominal = mm.theta_mapping(theta)
    if distribution not in DISTRIBUTIONS:
        raise ParameterError(f"distribution {distribution!r} is unknown: allowed {DISTRIBUTIONS}")
    if not (math.isfinite(float(sigmas)) and float(sigmas) >= 1):
        raise ParameterError(f"--sigmas = {sigmas!r} is out of range: need >= 1")
    if rel is None and not intervals:
        raise ParameterError("give the tolerances: --rel REL or --interval NAME=LO:HI,...")
    box: dict[str, tuple[float, float]] = {}
    if rel is not None:
        rels = rel if isinstance(rel, Mapping) else {n: rel for n in mm.parameters}
        mm.check_names(rels)
        for n, r in rels.items():
            r = float(r)
            if not (math.isfinite(r) and 0 <= r < 1):
                what = f"--rel for {n}" if isinstance(rel, Mapping) else "--rel"
                raise ParameterError(f"{what} = {r!r} is out of range: need 0 <= rel < 1")
            box[n] = (nominal[n] * (1 - r), nominal[n] * (1 + r))
    for n, (lo, hi) in (intervals or {}).items():
        mm.check_names([n])
        lo, hi = float(lo), float(hi)
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ParameterError(f"interval of {n} = [{lo!r}, {hi!r}] must be finite")
        if lo > hi:
            raise ParameterError(
                f"interval of {n}: lo = {lo:g} > hi = {hi:g} [{mm.units[n]}]; need lo <= hi"
            )
        if lo <= 0:
            raise ParameterError(
                f"interval of {n}: lo = {lo:g} is out of range: need 0 < lo [{mm.units[n]}]"
            )
        box[n] = (lo, hi)
    out = ParameterBox(nominal, box, distribution, float(sigmas))
    _check_area_ratio(out, mm)
    return out


def _check_area_ratio(box: ParameterBox, mm: MapModel) -> None:
    # The cylinder needs A- <= A+; a box that reaches past it leaves the model.
    if "A-" in mm.parameters and "A+" in mm.parameters:
        worst = box.hi("A-") / box.lo("A+")
        if worst > 1 + 1e-12:
            raise ParameterError(
                f"the intervals allow A- > A+ (A* up to {worst:.4g}); the model needs "
                "A- <= A+: narrow the interval of A- or A+"
            )


@dataclass(frozen=True)
class MonomialRange:
    """Exact range of one group or scale over the parameter box.

    Attributes
    ----------
    name, unit : str
    exponents : dict
        Parameter -> exponent (as a string fraction).
    nominal, lo, hi : float
        At the nominal θ, and the exact extremes over the box.
    lo_corner, hi_corner : dict
        The uncertain parameters' ends that give lo and hi ("lo"/"hi" per name).
    spread_share : dict
        Parameter -> share of the log-spread Σ|e_j| ln(hi_j/lo_j) [0..1].
    dominant : str or None
        The parameter with the largest share, or the tied ones joined by ", " (None: the box
        does not move this monomial).
    """

    name: str
    unit: str
    exponents: dict
    nominal: float
    lo: float
    hi: float
    lo_corner: dict
    hi_corner: dict
    spread_share: dict
    dominant: str | None

    def as_dict(self) -> dict:
        return asdict(self)


def monomial_range(name: str, exponents, box: ParameterBox, unit: str = "1") -> MonomialRange:
    """The exact extremes of Π θ_j^e_j over the box, and which parameter drives its spread."""
    lo_th, hi_th, lo_c, hi_c, widths = {}, {}, {}, {}, {}
    for n, e in exponents.items():
        a, b = box.lo(n), box.hi(n)
        up = float(e) > 0
        lo_th[n], hi_th[n] = (a, b) if up else (b, a)
        if b > a:
            lo_c[n], hi_c[n] = ("lo", "hi") if up else ("hi", "lo")
            widths[n] = abs(float(e)) * math.log(b / a)
    total = sum(widths.values())
    share = {n: w / total for n, w in widths.items()} if total > 0 else {}
    top = max(share.values(), default=0.0)
    # Equal shares (e.g. four parameters with exponent 1/2 and the same rel) are a tie.
    dominant = ", ".join(n for n, v in share.items() if v >= top * (1 - 1e-9)) if share else None
    return MonomialRange(
        name=name,
        unit=unit,
        exponents={n: str(e) for n, e in exponents.items()},
        nominal=monomial_value(exponents, box.nominal),
        lo=monomial_value(exponents, lo_th),
        hi=monomial_value(exponents, hi_th),
        lo_corner=lo_c,
        hi_corner=hi_c,
        spread_share=share,
        dominant=dominant,
    )
