"""Numerical existence in Step 1 of Remark 3: the design's own response, and the samples.

Two checks, both reported at the Step 1 optimum; :class:`~symhyd.paper.design.settings.DesignSettings`
``existence`` says which one is the constraint.

* :func:`design_existence`: the design's own response, the numerical existence of Section
  IV-A at θ*. The experiment on the model's card
  (:meth:`symhyd.design.map_model.MapModel.run_points`; for the cylinder the paper's
  :func:`~symhyd.paper.experiment.point.run_point`, bit for bit): the test
  initial state X_s⁻¹x(0) = (0, 0, P*/2, P*/(2A*)) driven by u* = A_u* sin(2π f* t*) over
  [0, 5/f*] must stay in Ω at every test frequency. Feasible in Remark 3's box.
* :func:`sample_escape`: the sampled free responses of the objective (random x(0) in Ω,
  u ≡ 0). The fraction that leaves Ω is reported. Requiring it to be zero is infeasible
  everywhere (READING-NOTES §6).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

__all__ = [
    "CRITERIA",
    "DesignExistence",
    "SampleEscape",
    "design_existence",
    "design_existences",
    "sample_escape",
    "bisect_feasible",
]

#: What each ``existence`` mode requires, in words (recorded in the JSON).
CRITERIA = {
    "design": "the design's own response: the test state X_s^-1 x(0) under the test input "
    "stays in Omega over [0, 5/f*] at every f* listed (Section IV-A, run_point)",
    "all-samples": "every sampled free response (random x(0), u = 0) keeps p* in [0, P*]",
    "off": "none (the design-response verdict is reported)",
}


@dataclass(frozen=True)
class DesignExistence:
    """Numerical existence of Section IV-A at θ* (the design's own response).

    Attributes
    ----------
    theta_star : tuple of 3 floats
        (D*, A*, P*).
    exists : bool
        The test response stays in Ω at every frequency.
    per_frequency : list of dict
        ``freq`` (f*), ``exists``, ``escape_time`` (t*, None if none), ``escape_reason``
        (the face crossed).
    """

    theta_star: tuple
    exists: bool
    per_frequency: list

    def as_dict(self) -> dict:
        return asdict(self)


def design_existence(theta_star, freqs, model=None) -> DesignExistence:
    """Run the experiment at θ* at each f* in ``freqs`` (see the module docstring).

    Parameters
    ----------
    theta_star : sequence of float
        The groups in the map's axis order ((D*, A*, P*) for the paper's cylinder).
    freqs : sequence of float
        Test frequencies f*.
    model : optional
        Anything :func:`symhyd.design.map_model.map_model` takes (default the paper's
        cylinder); its card's experiment runs the points, all frequencies in one C call.

    Returns
    -------
    DesignExistence
    """
    return design_existences([theta_star], freqs, model)[0]


def design_existences(thetas, freqs, model=None) -> list[DesignExistence]:
    """:func:`design_existence` at each θ* of ``thetas``, all points and frequencies in
    one C call (the grid search asks it at every grid point).

    Parameters
    ----------
    thetas : sequence of sequences of float
        Group points in the map's axis order.
    freqs : sequence of float
        Test frequencies f*.
    model : optional
        As :func:`design_existence`.

    Returns
    -------
    list of DesignExistence
        One per θ*, each the one :func:`design_existence` gives alone.

    Examples
    --------
    >>> from symhyd.paper.design.existence import design_existences
    >>> a, b = design_existences([(1.0, 0.9, 0.035), (11.2, 1.0, 0.07)], [0.02])
    >>> isinstance(a.exists, bool)
    True
    """
    from symhyd.design.map_model import map_model

    mm = map_model(model)
    fs = [float(f) for f in freqs]
    ths = [tuple(float(v) for v in th) for th in thetas]
    points = [dict(zip(mm.group_axes, th, strict=True)) for th in ths for _ in fs]
    results = iter(mm.run_points(points, fs * len(ths)))
    out = []
    for th in ths:
        rows = []
        for f in fs:
            r = next(results)
            rows.append(
                {
                    "freq": f,
                    "exists": bool(r.exists),
                    "escape_time": r.escape_time,
                    "escape_reason": r.escape_reason,
                }
            )
        out.append(DesignExistence(th, all(r["exists"] for r in rows), rows))
    return out


@dataclass(frozen=True)
class SampleEscape:
    """How many sampled free responses of the Step 1 objective leave Ω at θ*.

    Attributes
    ----------
    n_samples, n_escaped : int
        K and how many of the K responses leave [0, P*] in a pressure.
    fraction : float
        n_escaped / n_samples.
    p_min_over_P, p_max_over_P : float
        Range of p±*/P* over all samples and times.
    """

    n_samples: int
    n_escaped: int
    fraction: float
    p_min_over_P: float
    p_max_over_P: float

    @property
    def all_in_omega(self) -> bool:
        return self.n_escaped == 0

    def as_dict(self) -> dict:
        return {**asdict(self), "all_in_omega": self.all_in_omega}


def sample_escape(objective, theta_star) -> SampleEscape:
    """Count the sampled free responses (objective's K starts) that leave Ω at θ*."""
    th = [float(v) for v in theta_star]
    p = objective.trajectories(th)[:, 2:4, :] / th[2]  # (K, 2, n): p±*/P*
    out = (p < 0).any(axis=(1, 2)) | (p > 1).any(axis=(1, 2))
    K = int(p.shape[0])
    return SampleEscape(K, int(out.sum()), float(out.sum()) / K, float(p.min()), float(p.max()))


def bisect_feasible(
    inside, outside, feasible: Callable[[np.ndarray], bool], n_iter: int = 30
) -> tuple:
    """The feasible end of a bisection on the segment from ``inside`` to ``outside``.

    ``feasible(inside)`` is assumed true and ``feasible(outside)`` false. Returns the last
    feasible point found, within 2^-n_iter of the segment length of the first change.
    """
    a = np.asarray(inside, dtype=float)
    b = np.asarray(outside, dtype=float)
    lo, hi = 0.0, 1.0
    for _ in range(int(n_iter)):
        mid = 0.5 * (lo + hi)
        if feasible(a + mid * (b - a)):
            lo = mid
        else:
            hi = mid
    return tuple(float(v) for v in a + lo * (b - a))
